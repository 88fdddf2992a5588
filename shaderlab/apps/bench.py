"""`shaderlab bench`: milliseconds per frame of a scene, measured the way a user sees them.

Each timed frame renders every pass, then reads the screen target back to
memory (which waits for the GL work to finish), so the numbers include the
driver and the readback. Warm-up frames come first and are not counted
(shader compilation, `once` bakes, first-use allocations).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..lab.lab import Lab

__all__ = ["bench_lab", "bench_passes", "summary", "pass_table"]


def bench_lab(lab: Lab, frames: int = 30, warmup: int = 3, readback: bool = True) -> list[float]:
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


def bench_passes(lab: Lab, frames: int = 30, warmup: int = 3) -> dict[int, list[float]]:
    """GPU milliseconds of each pass that runs every frame, from timer queries, over `frames` frames."""
    executor = lab.executor
    executor.time_passes = True
    out: dict[int, list[float]] = {}
    try:
        for i in range(warmup + frames):
            lab.step()
            if i >= warmup:
                for index, ms in executor.pass_ms.items():
                    out.setdefault(index, []).append(ms)
    finally:
        executor.time_passes = False
    return out


def pass_table(lab: Lab, times: dict[int, list[float]]) -> list[dict[str, Any]]:
    """One row per timed pass: index, kind, program, median ms and share of the passes' total."""
    medians = {index: statistics.median(ms) for index, ms in times.items()}
    total = sum(medians.values()) or 1.0
    rows = []
    for p in lab.plan.passes:
        if p.index not in medians:
            continue
        program = ", ".join(Path(s).name for s in p.spec.sources)
        rows.append(
            dict(
                index=p.index + 1,
                kind=p.spec.kind,
                program=program,
                writes=",".join(p.spec.writes),
                median_ms=medians[p.index],
                share=medians[p.index] / total,
            )
        )
    return rows
