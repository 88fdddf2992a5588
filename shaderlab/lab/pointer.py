"""Pointer input shared by the live window and the notebook view: iMouse and the camera orbit.

Both front ends turn their own events (glfw callbacks, browser pointer events) into calls on one
`Pointer`, in render pixels with y up (Shadertoy's iMouse convention), so a drag means the same in
either: iMouse follows the button (z > 0 while it is down, w > 0 only on the click frame), a left
drag turns the scene's camera about its target by 0.01 radian per render pixel, the wheel zooms.
"""

from __future__ import annotations

from typing import Any

from ..planning.camera import CameraState, camera_at, orbit

__all__ = ["Pointer"]


class Pointer:
    def __init__(self) -> None:
        self.mouse = [0.0, 0.0, 0.0, 0.0]
        self.pressed = False
        self.clicked = False  # pressed since the last frame: iMouse.w > 0 on that frame only
        self.camera_offset = (0.0, 0.0, 1.0)  # yaw, pitch (radians), distance factor
        self._drag_from: tuple[float, float] | None = None

    def press(self, x: float, y: float) -> None:
        self.pressed, self.clicked = True, True
        self.mouse = [x, y, x, y]
        self._drag_from = (x, y)

    def release(self) -> None:
        self.pressed = False
        self.mouse[2], self.mouse[3] = -abs(self.mouse[2]), -abs(self.mouse[3])
        self._drag_from = None

    def move(self, x: float, y: float) -> None:
        """The pointer moved to (x, y); only a held button moves iMouse and orbits."""
        if not self.pressed:
            return
        self.mouse[0], self.mouse[1] = x, y
        if self._drag_from is not None:
            dx, dy = x - self._drag_from[0], y - self._drag_from[1]
            yaw, pitch, zoom = self.camera_offset
            self.camera_offset = (yaw - dx * 0.01, pitch - dy * 0.01, zoom)
            self._drag_from = (x, y)

    def wheel(self, dy: float) -> None:
        """`dy` notches up (glfw's sign: positive moves the camera closer)."""
        yaw, pitch, zoom = self.camera_offset
        self.camera_offset = (yaw, pitch, zoom * (0.9**dy))

    def frame_mouse(self) -> tuple[float, float, float, float]:
        """iMouse for the next frame (ends the click: w turns negative after one frame)."""
        mouse = list(self.mouse)
        if self.pressed and not self.clicked:
            mouse[3] = -abs(mouse[3])
        self.clicked = False
        return (mouse[0], mouse[1], mouse[2], mouse[3])

    def camera(self, camera: Any, t: float) -> CameraState | None:
        """The scene's camera at time `t` turned by the drags so far (None: the scene has none)."""
        if camera is None:
            return None
        state = camera_at(camera, t)
        yaw, pitch, zoom = self.camera_offset
        if (yaw, pitch, zoom) != (0.0, 0.0, 1.0):
            state = orbit(state, yaw, pitch, zoom)
        return state
