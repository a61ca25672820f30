"""The ``gipsy`` command line."""
from __future__ import annotations

import argparse
import sys

from gipsy_cosim import __version__


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gipsy`` console command."""
    parser = argparse.ArgumentParser(prog="gipsy")
    parser.add_argument("--version", action="version", version=f"gipsy-cosim {__version__}")
    parser.parse_args(argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
