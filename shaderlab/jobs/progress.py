"""The one progress reporter of every job (frames, tiles, sweep cells, gallery entries, farm tasks).

One line on stderr, rewritten in place, only when stderr is a terminal (or when forced): items
done of the total, and once some are done, items per second and the time left.
"""

from __future__ import annotations

import math
import sys
import time

__all__ = ["Progress"]


class Progress:
    """`update(done)` sets how many items are done, `add(n)` counts n more."""

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, unit: str = ""):
        self.total, self.label, self.unit = total, label, unit
        self.enabled = (sys.stderr.isatty() if enabled is None else enabled) and total > 1
        self.start = time.monotonic()
        self.done = 0

    def add(self, n: int) -> None:
        self.update(self.done + n)

    def update(self, done: int) -> None:
        self.done = done
        if not self.enabled:
            return
        width = 30
        filled = int(width * done / self.total)
        line = f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total}"
        if self.unit:
            elapsed = max(time.monotonic() - self.start, 1e-9)
            rate = done / elapsed
            left = (self.total - done) / rate if rate > 0 else math.inf
            eta = f"{left:.0f} s left" if math.isfinite(left) else "-"
            line += f" {self.unit} {rate:.2f} {self.unit}/s {eta}   "
        sys.stderr.write(line)
        if done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()
