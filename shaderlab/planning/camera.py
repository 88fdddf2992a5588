"""Camera matrices (built with pyrr), keyframe paths and the live orbit control.

Conventions: right-handed world, y up; `uView` maps world to eye space, the eye
looking down -z; `uProjection` is OpenGL's clip space (z in [-1, 1]). Matrices
are handed to GL column-major, the way pyrr stores them (row vectors).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from ..scene.model import Camera, Keyframe

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["CameraState", "camera_at", "catmull_rom", "orbit"]


@dataclass(frozen=True)
class CameraState:
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float
    near: float
    far: float

    def matrices(self, aspect: float) -> dict[str, np.ndarray | np.float32]:
        from pyrr import Matrix44  # imported here: scenes without a camera never need it

        view = Matrix44.look_at(
            np.array(self.position, "f4"), np.array(self.target, "f4"), np.array(self.up, "f4"), dtype="f4"
        )
        projection = Matrix44.perspective_projection(self.fov, aspect, self.near, self.far, dtype="f4")
        # pyrr multiplies row vectors: clip = p * view * projection.
        view_projection = np.asarray(view, "f8") @ np.asarray(projection, "f8")
        return {
            "uView": np.asarray(view, "f4"),
            "uProjection": np.asarray(projection, "f4"),
            "uInvViewProjection": np.linalg.inv(view_projection).astype("f4"),
            "uCameraPos": np.array(self.position, "f4"),
            "uCameraFov": np.float32(self.fov),
        }


def catmull_rom(keys: tuple[Keyframe, ...], time: float, attr: str) -> tuple[float, float, float]:
    """The keyframes' `attr` (position, target) at `time`, on the curves of `_keys` (each keyframe's
    interpolation, Catmull-Rom by default: through every keyframe, held at the ends)."""
    from ..scene.keys import Key, evaluate

    curve = [Key(k.time, tuple(getattr(k, attr)), k.interpolation) for k in keys]
    x, y, z = (float(v) for v in evaluate(curve, time))
    return (x, y, z)


def camera_at(camera: Camera, time: float) -> CameraState:
    position, target, fov = camera.position, camera.target, camera.fov
    if camera.keyframes:
        position = catmull_rom(camera.keyframes, time, "position")
        target = catmull_rom(camera.keyframes, time, "target")
        if any(k.fov is not None for k in camera.keyframes):
            from ..scene.keys import Key, evaluate

            fovs = [
                Key(k.time, (k.fov if k.fov is not None else camera.fov,), k.interpolation) for k in camera.keyframes
            ]
            fov = min(max(evaluate(fovs, time)[0], 1e-3), 179.0)
    return CameraState(position, target, camera.up, fov, camera.near, camera.far)


def orbit(state: CameraState, d_yaw: float, d_pitch: float, zoom: float = 1.0) -> CameraState:
    """Turn the camera about its target (radians) and scale its distance."""
    offset = np.array(state.position) - np.array(state.target)
    radius = float(np.linalg.norm(offset)) * zoom
    yaw = math.atan2(offset[0], offset[2]) + d_yaw
    pitch = math.asin(max(-1.0, min(1.0, offset[1] / max(np.linalg.norm(offset), 1e-9)))) + d_pitch
    pitch = max(-1.5, min(1.5, pitch))
    new = np.array(state.target) + radius * np.array(
        [math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)]
    )
    return replace(state, position=(float(new[0]), float(new[1]), float(new[2])))
