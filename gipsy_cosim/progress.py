# SPDX-License-Identifier: GPL-3.0-or-later
"""A one-line text progress bar on stderr (rank 0 of a run, in a terminal)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """Redraws at most every 0.2 s: a bar, the percentage, the time, the step and an estimate."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled
        self.t0 = time.perf_counter()
        self.last = -1.0

    def update(self, i: int, t: float) -> None:
        """Step ``i`` of ``total`` is done, at time ``t`` [s]."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < 0.2 and i < self.total:
            return
        self.last = now
        frac = i / self.total
        width = 30
        done = int(width * frac)
        eta = (now - self.t0) * (1 - frac) / frac if frac > 0 else 0.0
        sys.stderr.write(
            f"\r[{'#' * done}{'.' * (width - done)}] {100 * frac:5.1f}%  t = {t:.4g} s  "
            f"step {i}/{self.total}  eta {eta:6.1f} s"
        )
        sys.stderr.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled:
            sys.stderr.write("\n")
