"""The inputs of one frame of a fixed-step (offline) run: the clock, iFrame, iMouse and iDate."""

from __future__ import annotations

from typing import Any

from ..base.uniforms import FIXED_DATE, FrameInputs

__all__ = ["offline_inputs"]


def offline_inputs(
    start: float, fps: float, index: int, mouse: tuple[float, ...] | None = None, camera: Any = None
) -> FrameInputs:
    """Frame `index` of a fixed-step run: time `start + index / fps`, the fixed offline iDate.

    `mouse` (x, y, click x, click y) is a button held at (x, y) since a click on frame 0, with
    Shadertoy's signs: iMouse.z > 0 while the button is down, iMouse.w > 0 only on the click frame.
    """
    t = start + index / fps
    imouse = (0.0, 0.0, 0.0, 0.0)
    if mouse is not None:
        x, y, cx, cy = mouse
        imouse = (x, y, abs(cx), abs(cy) if index == 0 else -abs(cy))
    return FrameInputs(
        time=t, time_delta=1.0 / fps, frame=index, mouse=imouse, date=FIXED_DATE + (t % 86400.0,), camera=camera
    )
