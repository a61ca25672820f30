# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``gipsy`` command line.

Each subcommand is a function ``cmd_<name>(args) -> int`` registered in :func:`build_parser`.
A :class:`~gipsy_cosim.errors.GipsyError` is printed as one line (no traceback) and turned into
its exit code; set ``GIPSY_DEBUG=1`` to see the traceback.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from gipsy_cosim import __version__
from gipsy_cosim.errors import GipsyError

__all__ = ["build_parser", "main"]


def cmd_doctor(args: argparse.Namespace) -> int:
    """Report the engine stack (see :mod:`gipsy_cosim.doctor`)."""
    from gipsy_cosim import doctor

    return doctor.main()


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="gipsy", description="Co-simulation of DEM particles (LIGGGHTS) and thin structures (dolfinx).")
    parser.add_argument("--version", action="version", version=f"gipsy-cosim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("doctor", help="report Python, dolfinx, PETSc, LIGGGHTS and MPI; refuse a mixed MPI")
    p.set_defaults(func=cmd_doctor)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gipsy`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] | None = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        return func(args)
    except GipsyError as exc:
        if os.environ.get("GIPSY_DEBUG"):
            raise
        print(f"gipsy {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"gipsy {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
