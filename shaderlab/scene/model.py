"""Scene files: TOML in, validated pure data out. Nothing here touches GL.

Every error names the file and the key, what was expected and what was found,
and suggests the closest valid key for a typo. The renderer takes a `Scene`
and never has to re-check it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar, Literal, Mapping, Union, cast, get_args

from ..base.errors import SceneError, UsageError, closest
from ..base.paths import display_path
from . import formats

__all__ = [
    "Param",
    "Camera",
    "Keyframe",
    "Target",
    "MeshSpec",
    "Pass",
    "FullscreenPass",
    "ComputePass",
    "MeshPass",
    "Scene",
    "is_stateful",
    "stateful_reason",
    "FORMATS",
    "PASS_KINDS",
]

PassKind = Literal["compute", "fullscreen", "mesh"]
"""What a pass runs: a compute program, a fragment program over the target, or a mesh drawn with depth."""
TargetKind = Literal["2d", "3d", "cube", "keyboard"]
"""What a target is: a 2D texture, a 3D one, a cube map, or Shadertoy's keyboard texture."""
When = Literal["every-frame", "once"]
"""When a pass runs: every frame, or once (a bake, run again when what it reads changes)."""

FORMATS = {
    # name: (components, moderngl dtype, GLSL image format qualifier, bytes per texel)
    "rgba8": (4, "f1", "rgba8", 4),
    "r8": (1, "f1", "r8", 1),
    "rgba16f": (4, "f2", "rgba16f", 8),
    "rg16f": (2, "f2", "rg16f", 4),
    "r16f": (1, "f2", "r16f", 2),
    "rgba32f": (4, "f4", "rgba32f", 16),
    "rg32f": (2, "f4", "rg32f", 8),
    "r32f": (1, "f4", "r32f", 4),
}
PASS_KINDS: tuple[PassKind, ...] = get_args(PassKind)
TARGET_KINDS: tuple[TargetKind, ...] = get_args(TargetKind)
CHANNEL_NAME = re.compile(r"^iChannel[0-3]$")
PARAM_TYPES = ("float", "int", "bool", "vec2", "vec3", "vec4", "color", "color4")
MESH_GENERATORS = ("plane",)
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_CONSTRUCTOR = re.compile(r"(float|int|vec[234])\s*\(\s*(.*?)\s*\)")  # --set tint=vec3(1, 0.5, 0)


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Param:
    name: str
    type: str
    default: Any
    range: tuple[float, float] | None = None
    doc: str = ""
    keys: tuple[Any, ...] = ()  # keyframes (`_keys.Key`): the value follows them in time
    art: bool = False  # an art-directed term with a physical default (`art = true`)

    def value_at(self, time: float) -> Any:
        """The keyed value at `time` (the default when the parameter has no keys)."""
        if not self.keys:
            return self.default
        from .keys import evaluate

        values = evaluate(self.keys, time)
        if self.range is not None:  # a Catmull-Rom segment may overshoot its keys
            values = tuple(min(max(v, self.range[0]), self.range[1]) for v in values)
        if self.type == "bool":
            return values[0] >= 0.5
        if self.type == "int":
            return int(math.floor(values[0] + 0.5))
        return float(values[0]) if self.components == 1 else tuple(float(v) for v in values)

    @property
    def components(self) -> int:
        return {"vec2": 2, "vec3": 3, "vec4": 4, "color": 3, "color4": 4}.get(self.type, 1)

    @property
    def glsl_type(self) -> str:
        return {"color": "vec3", "color4": "vec4"}.get(self.type, self.type)

    def coerce(self, value: Any, where: str) -> Any:
        """Check a TOML or command-line value against this parameter; return it normalised."""
        n = self.components
        if self.type == "bool":
            if isinstance(value, bool):
                return value
            raise SceneError(f"{where}: expected true or false for bool parameter '{self.name}', found {value!r}")
        if n == 1:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SceneError(f"{where}: expected a number for {self.type} parameter '{self.name}', found {value!r}")
            if self.type == "int" and float(value) != int(value):
                raise SceneError(f"{where}: expected a whole number for int parameter '{self.name}', found {value!r}")
            values = [value]
        else:
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                value = [value] * n  # one number for every component, as vec3(0.5) is
            if (
                not isinstance(value, (list, tuple))
                or len(value) != n
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
            ):
                raise SceneError(
                    f"{where}: expected {n} numbers for {self.type} parameter '{self.name}', found {value!r}"
                )
            values = list(value)
        for v in values:
            if not math.isfinite(v):
                raise SceneError(f"{where}: parameter '{self.name}' must be finite, found {v!r}")
            if self.range is not None and not (self.range[0] <= v <= self.range[1]):
                raise SceneError(
                    f"{where}: parameter '{self.name}' = {v!r} is outside its range "
                    f"[{self.range[0]:g}, {self.range[1]:g}]"
                )
        if self.type == "int":
            return int(values[0])
        if n == 1:
            return float(values[0])
        return tuple(float(v) for v in values)

    def parse(self, text: str, where: str) -> Any:
        """Parse a `--set name=VALUE` string (vectors: comma-separated numbers)."""
        text = text.strip()
        if self.type == "bool":
            lowered = text.lower()
            if lowered in ("1", "true", "yes", "on"):
                return True
            if lowered in ("0", "false", "no", "off"):
                return False
            raise UsageError(f"{where}: expected true or false for '{self.name}', found '{text}'")
        constructor = _CONSTRUCTOR.fullmatch(text)
        body = constructor.group(2) if constructor else text
        if constructor and constructor.group(1) != self.glsl_type:
            raise UsageError(
                f"{where}: '{self.name}' is a {self.glsl_type}, found a {constructor.group(1)} constructor '{text}'"
            )
        try:
            numbers = [float(p) for p in body.split(",")]
        except ValueError:
            raise UsageError(f"{where}: expected {self._expected_form()} for '{self.name}', found '{text}'") from None
        if len(numbers) == 1 and self.components > 1:
            numbers = numbers * self.components  # one number for every component, as vec3(0.5) is
        if len(numbers) != self.components:
            raise UsageError(
                f"{where}: '{self.name}' is a {self.type} and takes {self._expected_form()}, "
                f"found {len(numbers)} value(s) '{text}'"
            )
        value = numbers[0] if self.components == 1 else numbers
        if self.type == "int":
            value = numbers[0] if numbers[0] != int(numbers[0]) else int(numbers[0])
        try:
            return self.coerce(value, where)
        except SceneError as err:
            raise UsageError(str(err)) from None

    def _expected_form(self) -> str:
        n = self.components
        if n == 1:
            return "a number"
        return f"one number, {n} comma-separated numbers or {self.glsl_type}(...)"

    def format(self, value: Any) -> str:
        if self.type == "bool":
            return "true" if value else "false"
        if isinstance(value, tuple):
            return ",".join(f"{v:g}" for v in value)
        return f"{value:g}" if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class Keyframe:
    time: float
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    interpolation: str = "catmull-rom"  # from this keyframe to the next (the curves of `_keys`)
    fov: float | None = None  # None: the camera's fov


@dataclass(frozen=True)
class Camera:
    position: tuple[float, float, float] = (0.0, 0.0, 3.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.1
    far: float = 1000.0
    keyframes: tuple[Keyframe, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """Plain lists and numbers (JSON's shapes); a keyframe without its own field of view has fov None."""
        return {
            "position": list(self.position),
            "target": list(self.target),
            "up": list(self.up),
            "fov": self.fov,
            "near": self.near,
            "far": self.far,
            "keyframes": [
                {
                    "time": k.time,
                    "position": list(k.position),
                    "target": list(k.target),
                    "interpolation": k.interpolation,
                    "fov": k.fov,
                }
                for k in self.keyframes
            ],
        }


@dataclass(frozen=True)
class Target:
    name: str
    kind: TargetKind = "2d"
    size: tuple[int, ...] | None = None
    scale: float | None = None
    format: str = "rgba8"
    filter: str = "linear"
    wrap: str = "repeat"
    ping_pong: bool = False
    file: Path | None = None
    files: tuple[Path, ...] | None = None  # a cube map's six faces: +x, -x, +y, -y, +z, -z
    vflip: bool = True  # image files: top row of the picture at v = 1

    def resolved_size(self, output: tuple[int, int]) -> tuple[int, ...]:
        if self.kind == "keyboard":
            return (256, 3)
        if self.size is not None:
            return self.size if self.kind != "cube" else (self.size[0], self.size[0])
        scale = 1.0 if self.scale is None else self.scale
        return (max(1, round(output[0] * scale)), max(1, round(output[1] * scale)))

    @property
    def components(self) -> int:
        return FORMATS[self.format][0]


@dataclass(frozen=True)
class MeshSpec:
    generator: str | None = None
    file: Path | None = None
    size: tuple[float, float] = (2.0, 2.0)
    segments: tuple[int, int] = (1, 1)


@dataclass(frozen=True, kw_only=True)
class _PassBase:
    """What every pass kind has: where it is in the scene, what it reads and writes, when it runs."""

    kind: ClassVar[PassKind]
    index: int
    name: str = ""
    reads: tuple[tuple[str, str], ...] = ()  # (uniform name, target name)
    writes: tuple[str, ...] = ("screen",)
    when: When = "every-frame"
    # `every = 8.0` (a `once` pass): it runs again once the frame time is that many seconds from the
    # time it last ran at (a bake that follows the clock, such as a cache of lighting in the clouds'
    # wind-blown frame); None: only when its program, target or parameters change.
    every: float | None = None
    # `camera_moved = 2.0` (a `once` pass): it runs again once the camera is that far (scene units)
    # from where it was when the pass last ran; None: the camera does not re-run it.
    camera_moved: float | None = None
    defines: tuple[tuple[str, str], ...] = ()
    # `only_if = { march_mode = 1 }`: the pass runs only while every named int or bool parameter
    # has one of the values given (a value or a list); () = always.
    only_if: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    @property
    def sources(self) -> tuple[Path, ...]:
        raise NotImplementedError

    def enabled(self, values: Mapping[str, Any]) -> bool:
        """Whether this pass runs with these parameter values (see `only_if`)."""
        return all(values.get(name) in allowed for name, allowed in self.only_if)

    @property
    def label(self) -> str:
        return f"[[passes]] #{self.index + 1}" + (f" ('{self.name}')" if self.name else "")


@dataclass(frozen=True, kw_only=True)
class FullscreenPass(_PassBase):
    """A fragment program drawn over the whole target (Shadertoy's image and buffer passes)."""

    kind: ClassVar[PassKind] = "fullscreen"
    program: Path
    clear: tuple[float, float, float, float] | None | bool = None

    @property
    def sources(self) -> tuple[Path, ...]:
        return (self.program,)


@dataclass(frozen=True, kw_only=True)
class ComputePass(_PassBase):
    """A compute program writing 2D or 3D images, one invocation per texel."""

    kind: ClassVar[PassKind] = "compute"
    program: Path

    @property
    def sources(self) -> tuple[Path, ...]:
        return (self.program,)


@dataclass(frozen=True, kw_only=True)
class MeshPass(_PassBase):
    """A vertex + fragment program drawing a mesh with a depth buffer."""

    kind: ClassVar[PassKind] = "mesh"
    vertex: Path
    fragment: Path
    mesh: MeshSpec
    clear: tuple[float, float, float, float] | None | bool = None
    depth: bool = True
    cull: bool = False

    @property
    def sources(self) -> tuple[Path, ...]:
        return (self.vertex, self.fragment)


Pass = Union[FullscreenPass, ComputePass, MeshPass]


@dataclass(frozen=True)
class Scene:
    path: Path
    name: str
    title: str
    description: str = ""
    size: tuple[int, int] = (640, 360)
    frames: int = 1
    fps: float = 60.0
    camera: Camera | None = None
    params: dict[str, Param] = field(default_factory=dict)
    presets: dict[str, dict[str, Any]] = field(default_factory=dict)
    targets: dict[str, Target] = field(default_factory=dict)
    passes: tuple[Pass, ...] = ()
    shadertoy: bool = False
    alpha: bool = True  # False: the screen is opaque (Shadertoy, glslViewer)
    mouse: tuple[float, float, float, float] | None = None  # offline iMouse (x, y, click x, click y)
    keys: tuple[int, ...] = ()  # offline keyboard: key codes held from the first frame
    sources: Mapping[Path, str] = field(default_factory=dict)  # in-memory files (Scene.from_glsl / from_toml)
    bases: tuple[Path, ...] = ()  # scene files this one extends, nearest first
    warmup: int | None = None  # stateful scenes: frames that rebuild the state exactly (None: not declared)
    presets_file: Path | None = None  # NAME.presets.toml beside the scene, when there is one

    @classmethod
    def from_toml(
        cls, text: str, *, base_dir: str | Path | None = None, name: str = "scene", include_dirs: tuple[str, ...] = ()
    ) -> "Scene":
        """A scene from TOML text (a notebook cell), validated exactly like a file.

        Relative program and texture paths resolve against `base_dir` (default: the working
        folder), then the GLSL search path; `extends` names work as in a file.
        """
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        path = (base / f"{name}.toml").resolve()
        scene: Scene = formats.reader("toml-text")(text, path, tuple(include_dirs))
        return scene

    @classmethod
    def from_glsl(
        cls, text: str, *, name: str = "shader", base_dir: str | Path | None = None, size: tuple[int, int] | None = None
    ) -> "Scene":
        """A one-pass scene from GLSL text with `mainImage` (Shadertoy) or its own `main`.

        `#include` resolves relative to `base_dir` (default: the working folder), then the search path.
        """
        if not isinstance(text, str) or not text.strip():
            raise SceneError(f"<{name}.glsl>: the shader text is empty")
        if not NAME.match(name.replace("-", "_")):
            raise SceneError(f"Scene.from_glsl: name '{name}' should be letters, digits, '_' or '-'")
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        path = (base / f"{name}.glsl").resolve()
        scene: Scene = formats.reader("glsl-text")(text, path, ())
        return replace(scene, size=cast("tuple[int, int]", tuple(size)) if size else scene.size)

    @property
    def files(self) -> list[Path]:
        """Files on disk the scene reads (not counting #includes): scene, bases, programs, textures, meshes."""
        out = [] if self.shadertoy else [self.path, *self.bases]
        if self.presets_file is not None:
            out.append(self.presets_file)
        for p in self.passes:
            out.extend(p.sources)
            if isinstance(p, MeshPass) and p.mesh.file is not None:
                out.append(p.mesh.file)
        out.extend(t.file for t in self.targets.values() if t.file is not None)
        out.extend(f for t in self.targets.values() for f in (t.files or ()))
        return [f for f in out if f not in self.sources]

    def check_param(self, name: str, value: Any) -> Any:
        """`value` checked and normalised for parameter `name` (a string is parsed like `--set`).

        Raises SceneError naming the parameter, with a did-you-mean for an unknown name.
        """
        param = self.params.get(name)
        if param is None:
            declared = ", ".join(self.params) or "(none)"
            raise SceneError(
                f"scene '{self.name}' declares no parameter '{name}'"
                f"{closest(name, self.params)}; it declares: {declared}"
            )
        if isinstance(value, str):
            try:
                return param.parse(value, f"scene '{self.name}'")
            except UsageError as err:
                raise SceneError(str(err)) from None
        if hasattr(value, "tolist"):  # numpy scalars and arrays
            value = value.tolist()
        return param.coerce(value, f"scene '{self.name}'")

    def info(self, size: tuple[int, int] | None = None) -> dict[str, Any]:
        """What `shaderlab info` prints, as data: title, passes, targets (with bytes), parameters, presets."""
        size = cast("tuple[int, int]", tuple(size or self.size))
        targets = [
            {
                "name": "screen",
                "kind": "2d",
                "size": list(size),
                "format": "rgba8",
                "filter": "linear",
                "wrap": "repeat",
                "ping_pong": False,
                "file": None,
                "bytes": size[0] * size[1] * 4,
            }
        ]
        for t in self.targets.values():
            tsize = t.resolved_size(size)
            nbytes = FORMATS[t.format][3] * (2 if t.ping_pong else 1)
            for n in tsize:
                nbytes *= n
            targets.append(
                {
                    "name": t.name,
                    "kind": t.kind,
                    "size": None if t.file and not t.size else list(tsize),
                    "format": t.format,
                    "filter": t.filter,
                    "wrap": t.wrap,
                    "ping_pong": t.ping_pong,
                    "file": str(t.file) if t.file else None,
                    "bytes": nbytes,
                }
            )
        camera = None if self.camera is None else self.camera.as_dict()
        return {
            "name": self.name,
            "title": self.title,
            "description": self.description.strip(),
            "path": str(self.path),
            "extends": [str(b) for b in self.bases],
            "size": list(size),
            "frames": self.frames,
            "fps": self.fps,
            "camera": camera,
            "targets": targets,
            "passes": [
                {
                    "index": p.index,
                    "name": p.name,
                    "kind": p.kind,
                    "sources": [str(s) for s in p.sources],
                    "reads": [list(r) for r in p.reads],
                    "writes": list(p.writes),
                    "when": p.when,
                    **({"every": p.every} if p.every is not None else {}),
                    **({"camera_moved": p.camera_moved} if p.camera_moved is not None else {}),
                    **({"only_if": {k: list(v) for k, v in p.only_if}} if p.only_if else {}),
                }
                for p in self.passes
            ],
            "params": [
                {
                    "name": q.name,
                    "type": q.type,
                    "default": q.default,
                    "range": list(q.range) if q.range else None,
                    "doc": q.doc,
                    "art": q.art,
                    "keys": [
                        [k.time, list(k.value) if q.components > 1 else k.value[0], k.interpolation] for k in q.keys
                    ],
                }
                for q in self.params.values()
            ],
            "presets": {k: dict(v) for k, v in self.presets.items()},
            "art_terms": [q.name for q in self.params.values() if q.art],
            "art_presets": self.art_presets(),
            "stateful": is_stateful(self),
        }

    def art_presets(self) -> dict[str, list[str]]:
        """Each preset that sets an art term away from its default, with those terms."""
        out = {}
        for preset, values in self.presets.items():
            params = [self.params[k] for k in values if k in self.params and self.params[k].art]
            moved = [q.name for q in params if q.format(values[q.name]) != q.format(q.default)]
            if moved:
                out[preset] = moved
        return out

    def param_values(self, preset: str | None = None, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        values = {name: p.default for name, p in self.params.items()}
        if preset is not None:
            if preset not in self.presets:
                names = ", ".join(sorted(self.presets)) or "(none)"
                raise SceneError(
                    f"scene '{self.name}' has no preset '{preset}'{closest(preset, self.presets)}; "
                    f"its presets are: {names}"
                )
            values.update(self.presets[preset])
        values.update(overrides or {})
        return values

    def with_textures(self, textures: Mapping[str, str | Path]) -> "Scene":
        """The scene with targets loaded from image or .npy files (each takes the file's size).

        A single-file shader gains the channel a name like iChannel0 or u_tex0 stands for."""
        paths = {name: Path(raw) for name, raw in textures.items()}
        scene = formats.reader("file-channels")(self, paths) if self.shadertoy else self
        targets = dict(scene.targets)
        for name, path in paths.items():
            if name not in targets:
                names = ", ".join(targets) or "(none)"
                # a single file also takes its channels by name (iChannel0..3, u_tex0..)
                known = [*targets, *([f"iChannel{i}" for i in range(4)] if self.shadertoy else [])]
                channels = "; a single file takes iChannel0..3 and u_tex0, u_tex1, ..." if self.shadertoy else ""
                raise SceneError(
                    f"scene '{self.name}' has no target '{name}'{closest(name, known)}; its targets are: {names}"
                    + channels
                )
            if not path.is_file():
                raise SceneError(f"texture '{name}': file {display_path(path)} not found")
            targets[name] = replace(targets[name], file=path.resolve(), size=None, scale=None)  # the file's size
        return replace(scene, targets=targets)


# --------------------------------------------------------------------------- checking helpers


def stateful_reason(scene: Scene) -> str | None:
    """Why a frame of the scene depends on the previous one (None when it does not)."""
    for t in scene.targets.values():
        if t.ping_pong:
            return f"ping-pong target '{t.name}'"
    written_by: dict[str, list[int]] = {}
    for p in scene.passes:
        if p.when != "once":
            for w in p.writes:
                written_by.setdefault(w, []).append(p.index)
    for p in scene.passes:
        for _, read in p.reads:
            if any(q >= p.index for q in written_by.get(read, ())):
                return f"{p.label} reads target '{read}' before it is written in the frame"
    return None


def is_stateful(scene: Scene) -> bool:
    """True when a frame depends on the previous one, so frames must be rendered in order."""
    if any(t.ping_pong for t in scene.targets.values()):
        return True
    written_by: dict[str, list[int]] = {}
    for p in scene.passes:
        if p.when != "once":
            for w in p.writes:
                written_by.setdefault(w, []).append(p.index)
    # A target read by a pass that runs before (or is) its every-frame writer carries last frame's pixels.
    return any(q >= p.index for p in scene.passes for _, t in p.reads for q in written_by.get(t, ()))
