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

__all__ = ["bench_renderer", "summary"]


def bench_renderer(renderer, frames: int = 30, warmup: int = 3, fps: float = 60.0, start_frame: int = 0,
                   readback: bool = True) -> list[float]:
    """Seconds per frame of `frames` timed frames after `warmup` untimed ones."""
    from ._renderer import FrameInputs

    ctx = renderer.ctx
    times = []
    for i in range(warmup + frames):
        frame = start_frame + i
        t0 = time.perf_counter()
        renderer.render(FrameInputs(time=frame / fps, time_delta=1.0 / fps, frame=frame))
        if readback:
            renderer.read_raw()
        else:
            ctx.finish()
        t1 = time.perf_counter()
        if i >= warmup:
            times.append(t1 - t0)
    return times


def summary(times: list[float]) -> dict[str, Any]:
    ms = [t * 1000.0 for t in times]
    return {"frames": len(ms), "median_ms": statistics.median(ms), "min_ms": min(ms), "max_ms": max(ms)}
