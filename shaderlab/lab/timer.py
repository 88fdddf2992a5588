"""Timers: `next_frame() -> (time, frametime)`. Offline renders and tests use the
fixed-step timer so output never depends on the clock."""

from __future__ import annotations

import time as _time

__all__ = ["FixedTimer", "ClockTimer"]


class FixedTimer:
    def __init__(self, fps: float, start: float = 0.0):
        self.step = 1.0 / fps
        self.start = start
        self.frame = -1

    def next_frame(self) -> tuple[float, float]:
        self.frame += 1
        return self.start + self.frame * self.step, self.step


class ClockTimer:
    """Wall-clock time that can pause, step, reset and run at a speed."""

    def __init__(self, step: float = 1.0 / 60.0):
        self.time = 0.0
        self.paused = False
        self.speed = 1.0
        self.step = step
        self._last = _time.perf_counter()
        self._pending_step = 0

    def next_frame(self) -> tuple[float, float]:
        now = _time.perf_counter()
        dt = now - self._last
        self._last = now
        if self.paused:
            if self._pending_step:
                delta = self._pending_step * self.step
                self._pending_step = 0
                self.time = max(0.0, self.time + delta)
                return self.time, abs(delta)
            return self.time, 0.0
        self.time += dt * self.speed
        return self.time, dt * self.speed

    def step_frames(self, n: int) -> None:
        self._pending_step += n

    def reset(self) -> None:
        self.time = 0.0
        self._last = _time.perf_counter()
