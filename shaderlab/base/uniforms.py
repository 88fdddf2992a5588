"""The one table of built-in uniforms: name, GLSL declaration, which pass kinds see it, and how
its value is computed.

Everything that declares, reserves or sets a built-in uniform reads this table: the planner's
declaration prelude, the scene loader's reserved names, and the executor's per-frame values.
Frame values depend only on `FrameInputs` (and the camera matrices made from them), never on a
clock, so a frame is a pure function of its inputs. Pass values (resolution of the target being
written, channel bindings) are filled in by the executor for each pass; their `value` is None here.
Nothing here touches GL.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

__all__ = [
    "BuiltinUniform",
    "FrameInputs",
    "BUILTINS",
    "RESERVED_NAMES",
    "RESERVED_PREFIXES",
    "declarations_for",
    "frame_values",
    "is_reserved",
    "FIXED_DATE",
]

FIXED_DATE = (2026.0, 0.0, 1.0)
"""iDate of offline renders: 1 January 2026 (year, month - 1, day); seconds are the frame time."""

PASS_KINDS = ("fullscreen", "compute", "mesh")


@dataclass(frozen=True)
class FrameInputs:
    """Everything a frame depends on besides the scene and its parameters; the executor reads no clock."""

    time: float = 0.0
    time_delta: float = 1.0 / 60.0
    frame: int = 0
    mouse: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    date: tuple[float, float, float, float] = FIXED_DATE + (0.0,)
    camera: Any = None  # a CameraState, or None: the scene's camera at `time`
    keys: tuple[int, ...] | None = None  # JavaScript key codes held down; None: the scene's offline `keys`
    # Where this draw sits in the whole picture (supersampling, motion blur and poster tiles): the
    # picture's size in screen pixels (None: the screen's own), and the offset in screen pixels added
    # to gl_FragCoord (tile origin plus sub-pixel sample position).
    full_size: tuple[int, int] | None = None
    pixel_offset: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class BuiltinUniform:
    name: str
    glsl_type: str
    kinds: tuple[str, ...] = PASS_KINDS
    array: int = 0
    value: Callable[[FrameInputs, dict[str, Any]], Any] | None = None  # None: set per pass
    declare: bool = True  # False: set when a file declares it (glslViewer names), never declared for it
    doc: str = ""

    @property
    def declaration(self) -> str:
        suffix = f"[{self.array}]" if self.array else ""
        return f"uniform {self.glsl_type} {self.name}{suffix};"


def _frame_rate(f: FrameInputs, _cam: dict[str, Any]) -> float:
    return 1.0 / f.time_delta if f.time_delta > 0 else 0.0


def _channel_time(f: FrameInputs, _cam: dict[str, Any]) -> Any:
    import numpy as np

    return np.full(4, f.time, "f4")


def _camera(name: str) -> Callable[[FrameInputs, dict[str, Any]], Any]:
    return lambda _f, cam: cam.get(name)


_B = BuiltinUniform
BUILTINS: tuple[BuiltinUniform, ...] = (
    # Shadertoy's names and meanings
    _B("iResolution", "vec3", doc="size of the target being written, in pixels (z: depth of 3D, else 1)"),
    _B("iTime", "float", value=lambda f, _c: f.time, doc="seconds"),
    _B("iGlobalTime", "float", value=lambda f, _c: f.time, doc="iTime's old name (early Shadertoy shaders)"),
    _B("iTimeDelta", "float", value=lambda f, _c: f.time_delta, doc="seconds since the previous frame"),
    _B("iFrame", "int", value=lambda f, _c: f.frame, doc="frame number, from 0"),
    _B("iFrameRate", "float", value=_frame_rate, doc="1 / iTimeDelta"),
    _B("iMouse", "vec4", value=lambda f, _c: f.mouse, doc="xy: position while pressed; zw: click (sign = pressed)"),
    _B("iDate", "vec4", value=lambda f, _c: f.date, doc="year, month - 1, day, seconds"),
    _B("iChannelResolution", "vec3", array=4, doc="size of each bound iChannel"),
    _B("iChannelTime", "float", array=4, value=_channel_time, doc="time of each channel (= iTime)"),
    _B("iSampleRate", "float", value=lambda _f, _c: 44100.0, doc="audio sample rate"),
    # camera (built with pyrr; only for scenes that have a camera)
    _B("uCameraPos", "vec3", value=_camera("uCameraPos"), doc="camera position, world space"),
    _B("uView", "mat4", value=_camera("uView"), doc="world to view"),
    _B("uProjection", "mat4", value=_camera("uProjection"), doc="view to clip"),
    _B("uInvViewProjection", "mat4", value=_camera("uInvViewProjection"), doc="clip to world"),
    _B("uCameraFov", "float", value=_camera("uCameraFov"), doc="vertical field of view, degrees"),
    # per pass kind
    _B("uImageSize", "ivec3", kinds=("compute",), doc="size of the images a compute pass writes"),
    _B("uModel", "mat4", kinds=("mesh",), doc="model to world (identity)"),
    # where a draw sits in the whole picture: gl_FragCoord in every fragment stage reads as
    # gl_FragCoord + uFragCoordOffset (a poster tile's origin plus the sub-pixel sample offset)
    _B("uFragCoordOffset", "vec2", kinds=("fullscreen", "mesh"), doc="pixels added to gl_FragCoord.xy"),
    _B("uUVTransform", "vec4", kinds=(), declare=False, doc="full-screen vUV = p * xy + zw (vertex stage)"),
    # glslViewer / Book of Shaders names: those files declare them themselves
    _B("u_resolution", "vec2", declare=False, doc="iResolution.xy"),
    _B("u_time", "float", value=lambda f, _c: f.time, declare=False),
    _B("u_delta", "float", value=lambda f, _c: f.time_delta, declare=False),
    _B("u_frame", "int", value=lambda f, _c: f.frame, declare=False),
    _B("u_date", "vec4", value=lambda f, _c: f.date, declare=False),
    _B("u_mouse", "vec2", value=lambda f, _c: (f.mouse[0], f.mouse[1]), declare=False),
)
BY_NAME: dict[str, BuiltinUniform] = {u.name: u for u in BUILTINS}

# Stage inputs and outputs the planner adds, and the channel samplers: names a scene cannot take either.
STAGE_NAMES = ("fragColor", "vUV", "in_position", "in_normal", "in_uv")
RESERVED_NAMES: frozenset[str] = (
    frozenset(BY_NAME) | frozenset(STAGE_NAMES) | frozenset(f"iChannel{i}" for i in range(4))
)
RESERVED_PREFIXES = ("gl_", "iChannel", "SHADERLAB")


def is_reserved(name: str) -> bool:
    return name in RESERVED_NAMES or name.startswith(RESERVED_PREFIXES)


def declarations_for(kind: str) -> list[tuple[str, str]]:
    """(name, declaration) of the built-in uniforms a pass of `kind` sees, in table order."""
    return [(u.name, u.declaration) for u in BUILTINS if kind in u.kinds and u.declare]


_FRAME_UNIFORMS = tuple(u for u in BUILTINS if u.value is not None)


def frame_values(
    inputs: FrameInputs, camera_matrices: dict[str, Any], wanted: frozenset[str] | None = None
) -> dict[str, Any]:
    """The per-frame built-in values (camera ones only when there is a camera); with `wanted`, only
    those names (the uniforms the compiled programs kept), so a frame computes nothing it never sends."""
    out: dict[str, Any] = {}
    for u in _FRAME_UNIFORMS:
        if wanted is not None and u.name not in wanted:
            continue
        value = u.value(inputs, camera_matrices)  # type: ignore[misc]
        if value is not None:
            out[u.name] = value
    return out
