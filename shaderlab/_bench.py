"""`shaderlab bench`: milliseconds per frame of a scene, measured the way a user sees them.

Each timed frame renders every pass, then reads the screen target back to
memory (which waits for the GL work to finish), so the numbers include the
driver and the readback. Warm-up frames come first and are not counted
(shader compilation, `once` bakes, first-use allocations).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

__all__ = ["bench_lab", "summary"]


def bench_lab(lab, frames: int = 30, warmup: int = 3, readback: bool = True) -> list[float]:
    """Seconds per frame of `frames` timed frames after `warmup` untimed ones, through the lab's own loop."""
    ctx = lab.ctx
    times = []
    for i in range(warmup + frames):
        t0 = time.perf_counter()
        lab.step()
        if readback:
            lab.executor.read_raw()
        else:
            ctx.finish()
        t1 = time.perf_counter()
        if i >= warmup:
            times.append(t1 - t0)
    return times


def summary(times: list[float]) -> dict[str, Any]:
    ms = [t * 1000.0 for t in times]
    return {"frames": len(ms), "median_ms": statistics.median(ms), "min_ms": min(ms), "max_ms": max(ms)}
