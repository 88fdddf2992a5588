"""Scene files: TOML in, validated pure data out. Nothing here touches GL.

Every error names the file and the key, what was expected and what was found,
and suggests the closest valid key for a typo. The renderer takes a `Scene`
and never has to re-check it.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar, Mapping, Union

from ._errors import SceneError, UsageError, closest
from ._paths import file_name, join_file, looks_like_path, scenes_dir, search_path
from ._uniforms import is_reserved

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
    "load_scene",
    "find_scene",
    "list_scenes",
    "shadertoy_scene",
    "single_file_params",
    "display_path",
    "is_stateful",
    "stateful_reason",
    "FORMATS",
    "PASS_KINDS",
    "presets_path",
    "save_preset",
]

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
PASS_KINDS = ("compute", "fullscreen", "mesh")
TARGET_KINDS = ("2d", "3d", "cube", "keyboard")
_CHANNEL = re.compile(r"^iChannel[0-3]$")
PARAM_TYPES = ("float", "int", "bool", "vec2", "vec3", "vec4", "color", "color4")
MESH_GENERATORS = ("plane",)
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def display_path(path: Path | str) -> str:
    """A path as the user would type it: relative to the working folder when inside it."""
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return str(path)


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Param:
    name: str
    type: str
    default: Any
    range: tuple[float, float] | None = None
    doc: str = ""
    keys: tuple[Any, ...] = ()  # keyframes (`_keys.Key`): the value follows them in time

    def value_at(self, time: float) -> Any:
        """The keyed value at `time` (the default when the parameter has no keys)."""
        if not self.keys:
            return self.default
        from ._keys import evaluate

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
        parts = [p for p in text.split(",")]
        try:
            numbers = [float(p) for p in parts]
        except ValueError:
            raise UsageError(f"{where}: expected {self._expected_form()} for '{self.name}', found '{text}'") from None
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
        return "a number" if n == 1 else f"{n} comma-separated numbers"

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


@dataclass(frozen=True)
class Target:
    name: str
    kind: str = "2d"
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

    kind: ClassVar[str] = ""
    index: int
    name: str = ""
    reads: tuple[tuple[str, str], ...] = ()  # (uniform name, target name)
    writes: tuple[str, ...] = ("screen",)
    when: str = "every-frame"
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

    kind: ClassVar[str] = "fullscreen"
    program: Path
    clear: tuple[float, float, float, float] | None | bool = None

    @property
    def sources(self) -> tuple[Path, ...]:
        return (self.program,)


@dataclass(frozen=True, kw_only=True)
class ComputePass(_PassBase):
    """A compute program writing 2D or 3D images, one invocation per texel."""

    kind: ClassVar[str] = "compute"
    program: Path

    @property
    def sources(self) -> tuple[Path, ...]:
        return (self.program,)


@dataclass(frozen=True, kw_only=True)
class MeshPass(_PassBase):
    """A vertex + fragment program drawing a mesh with a depth buffer."""

    kind: ClassVar[str] = "mesh"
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
        doc, bases = _document(text, path, f"<{name}.toml>", include_dirs, ())
        scene = _parse(doc, path, f"<{name}.toml>", tuple(include_dirs))
        return replace(scene, sources={path: text}, bases=bases)

    @classmethod
    def from_glsl(
        cls, text: str, *, name: str = "shader", base_dir: str | Path | None = None, size: tuple[int, int] | None = None
    ) -> "Scene":
        """A one-pass scene from GLSL text with `mainImage` (Shadertoy) or its own `main`.

        `#include` resolves relative to `base_dir` (default: the working folder), then the search path.
        """
        if not isinstance(text, str) or not text.strip():
            raise SceneError(f"<{name}.glsl>: the shader text is empty")
        if not _NAME.match(name.replace("-", "_")):
            raise SceneError(f"Scene.from_glsl: name '{name}' should be letters, digits, '_' or '-'")
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        path = (base / f"{name}.glsl").resolve()
        scene = _single_file_scene(path, f"<{name}.glsl>", text)
        return replace(scene, sources={path: text}, size=tuple(size) if size else scene.size)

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
                return param.parse(value, f"parameter '{name}'")
            except UsageError as err:
                raise SceneError(str(err)) from None
        if hasattr(value, "tolist"):  # numpy scalars and arrays
            value = value.tolist()
        return param.coerce(value, f"parameter '{name}'")

    def info(self, size: tuple[int, int] | None = None) -> dict[str, Any]:
        """What `shaderlab info` prints, as data: title, passes, targets (with bytes), parameters, presets."""
        size = tuple(size or self.size)  # type: ignore[assignment]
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
        camera = None
        if self.camera is not None:
            c = self.camera
            camera = {
                "position": list(c.position),
                "target": list(c.target),
                "up": list(c.up),
                "fov": c.fov,
                "near": c.near,
                "far": c.far,
                "keyframes": len(c.keyframes),
                "keys": [
                    {
                        "time": k.time,
                        "position": list(k.position),
                        "target": list(k.target),
                        "interpolation": k.interpolation,
                        **({"fov": k.fov} if k.fov is not None else {}),
                    }
                    for k in c.keyframes
                ],
            }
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
                    "keys": [
                        [k.time, list(k.value) if q.components > 1 else k.value[0], k.interpolation] for k in q.keys
                    ],
                }
                for q in self.params.values()
            ],
            "presets": {k: dict(v) for k, v in self.presets.items()},
            "stateful": is_stateful(self),
        }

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
        from ._channels import add_file_channels

        paths = {name: Path(raw) for name, raw in textures.items()}
        scene = add_file_channels(self, paths) if self.shadertoy else self
        targets = dict(scene.targets)
        for name, path in paths.items():
            if name not in targets:
                names = ", ".join(targets) or "(none)"
                raise SceneError(
                    f"scene '{self.name}' has no target '{name}'{closest(name, targets)}; its targets are: {names}"
                )
            if not path.is_file():
                raise SceneError(f"texture '{name}': file {display_path(path)} not found")
            targets[name] = replace(targets[name], file=path.resolve(), size=None, scale=None)  # the file's size
        return replace(scene, targets=targets)


# --------------------------------------------------------------------------- checking helpers


class _Table:
    """A TOML table plus where it came from, for messages."""

    def __init__(self, data: Any, where: str, allowed: tuple[str, ...] | None):
        self.where = where
        if not isinstance(data, dict):
            raise SceneError(f"{where}: expected a table, found {_kind(data)}")
        self.data = data
        if allowed is not None:
            for key in data:
                if key not in allowed:
                    raise SceneError(
                        f"{where}: unknown key '{key}'{closest(key, allowed)}; expected one of: {', '.join(allowed)}"
                    )

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, kind: type | tuple, default: Any = None, *, required: bool = False) -> Any:
        if key not in self.data:
            if required:
                raise SceneError(f"{self.where}: missing required key '{key}'")
            return default
        value = self.data[key]
        kinds = kind if isinstance(kind, tuple) else (kind,)
        ok = isinstance(value, kinds) and not (isinstance(value, bool) and bool not in kinds)
        if not ok:
            expected = " or ".join(_type_name(k) for k in kinds)
            raise SceneError(f"{self.where}: key '{key}' expected {expected}, found {_kind(value)} {value!r}")
        return value

    def number(self, key: str, default: float, *, positive: bool = False, whole: bool = False) -> float:
        value = self.get(key, (int, float), default)
        if isinstance(value, float) and not math.isfinite(value):
            raise SceneError(f"{self.where}: key '{key}' must be finite, found {value!r}")
        if whole and float(value) != int(value):
            raise SceneError(f"{self.where}: key '{key}' expected a whole number, found {value!r}")
        if positive and value <= 0:
            raise SceneError(f"{self.where}: key '{key}' must be greater than 0, found {value!r}")
        return int(value) if whole else float(value)

    def choice(self, key: str, choices: tuple[str, ...], default: str) -> str:
        value = self.get(key, str, default)
        if value not in choices:
            raise SceneError(
                f"{self.where}: {key} '{value}' is not valid{closest(value, choices)}; expected one of: {', '.join(choices)}"
            )
        return value

    def vector(
        self,
        key: str,
        n: int,
        default: Any = None,
        *,
        whole: bool = False,
        positive: bool = False,
        lengths: tuple[int, ...] | None = None,
    ) -> tuple | None:
        value = self.get(key, list, None)
        if value is None:
            return default
        lengths = lengths or (n,)
        if len(value) not in lengths or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            want = " or ".join(str(k) for k in lengths)
            raise SceneError(f"{self.where}: key '{key}' expected a list of {want} numbers, found {value!r}")
        for v in value:
            if not math.isfinite(v):
                raise SceneError(f"{self.where}: key '{key}' must be finite, found {value!r}")
            if whole and float(v) != int(v):
                raise SceneError(f"{self.where}: key '{key}' expected whole numbers, found {value!r}")
            if positive and v <= 0:
                raise SceneError(f"{self.where}: key '{key}' expected numbers greater than 0, found {value!r}")
        return tuple(int(v) for v in value) if whole else tuple(float(v) for v in value)


def _type_name(kind: type) -> str:
    return {
        str: "a string",
        int: "an integer",
        float: "a number",
        bool: "true or false",
        list: "a list",
        dict: "a table",
    }.get(kind, kind.__name__)


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    return {str: "a string", int: "an integer", float: "a number", list: "a list", dict: "a table"}.get(
        type(value), type(value).__name__
    )


def _identifier(name: str, where: str, what: str) -> str:
    if not _NAME.match(name):
        raise SceneError(f"{where}: {what} '{name}' is not a valid GLSL identifier (letters, digits, _)")
    if is_reserved(name):
        raise SceneError(
            f"{where}: {what} '{name}' clashes with a built-in name (see docs/scene-format.md, 'Uniforms'); rename it"
        )
    return name


# --------------------------------------------------------------------------- loading

_TOP_KEYS = (
    "title",
    "description",
    "size",
    "frames",
    "fps",
    "camera",
    "params",
    "presets",
    "targets",
    "passes",
    "alpha",
    "mouse",
    "keys",
    "warmup",
)
_CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far", "keyframes")
_KEYFRAME_KEYS = ("time", "position", "target", "interpolation", "fov")
_PARAM_KEYS = ("default", "range", "doc", "type", "keys", "interpolation")
_TARGET_KEYS = ("name", "kind", "size", "scale", "format", "filter", "wrap", "ping_pong", "file", "files", "vflip")
_PASS_KEYS = (
    "name",
    "kind",
    "program",
    "vertex",
    "fragment",
    "reads",
    "writes",
    "when",
    "every",
    "camera_moved",
    "defines",
    "only_if",
    "mesh",
    "clear",
    "depth",
    "cull",
)
_MESH_KEYS = ("generator", "file", "size", "segments")


def find_scene(arg: str) -> Path:
    """A scene name from `shaderlab list`, a path to a .toml or .glsl file, or a scene folder."""
    path = Path(file_name(arg))
    if path.is_dir():  # a scene folder (`shaderlab new`, `shaderlab import`): FOLDER/FOLDER.toml or scene.toml
        inside = [path / f"{path.resolve().name}.toml", path / "scene.toml"]
        found = next((c for c in inside if c.is_file()), None)
        candidate = scenes_dir() / f"{arg}.toml"
        if found is not None and not (candidate.is_file() and not looks_like_path(arg)):
            return found
    if looks_like_path(arg):
        if not path.is_file():
            raise SceneError(f"{arg}: file not found")
        return path
    candidate = scenes_dir() / f"{arg}.toml"
    if candidate.is_file():
        return candidate
    if path.is_file():
        return path
    names = [p.stem for p in list_scenes()]
    raise SceneError(f"no scene named '{arg}'{closest(arg, names)}; `shaderlab list` shows the scenes")


def list_scenes() -> list[Path]:
    return sorted(scenes_dir().glob("*.toml"))


def _resolve_file(
    name: str, base: Path, include_dirs: tuple[str, ...], where: str, what: str, *, search: bool = True
) -> Path:
    candidates = [Path(join_file(base, name))]
    if search:
        candidates += [Path(join_file(d, name)) for d in search_path(include_dirs)]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise SceneError(
        f"{where}: {what} '{name}' not found (looked in {', '.join(display_path(c.parent) for c in candidates)})"
    )


def load_scene(path: Path | str, include_dirs: tuple[str, ...] = (), media: str | None = None) -> Scene:
    """Read and validate a scene: a name from `shaderlab list`, a .toml file, a Shadertoy export (.json)
    or a single .glsl file."""
    path = find_scene(str(path)) if not Path(path).is_file() else Path(path)
    if path.suffix.lower() == ".json":
        from ._shadertoy import scene_from_json

        return scene_from_json(path, media=media)
    if path.suffix != ".toml":
        return shadertoy_scene(path, tuple(include_dirs))
    shown = display_path(path)
    doc, bases = _document(_read_scene_text(path, shown), path.resolve(), shown, tuple(include_dirs), ())
    return _with_saved_presets(replace(_parse(doc, path.resolve(), shown, tuple(include_dirs)), bases=bases))


def presets_path(scene_path: Path) -> Path:
    """Where `live`'s "save as preset" writes: `NAME.presets.toml` beside the scene file."""
    return Path(scene_path).with_suffix(".presets.toml")


def save_preset(scene: Scene, name: str, values: Mapping[str, Any]) -> Path:
    """Write preset `name` (the values that differ from the defaults) into the scene's presets file,
    keeping the other presets there; never touches the scene file. Returns the file's path."""
    from ._output import atomic_write

    if not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise SceneError(f"preset name '{name}': use letters, digits, '_' and '-'")
    path = presets_path(scene.path)
    existing: dict[str, Any] = {}
    if path.is_file():
        try:
            existing = dict(tomllib.loads(path.read_text()).get("presets", {}))
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise SceneError(f"{display_path(path)}: cannot read the presets file ({err})") from None
    defaults = scene.param_values()
    existing[name] = {
        k: values[k] for k, p in scene.params.items() if k in values and p.format(values[k]) != p.format(defaults[k])
    }
    lines = [f"# Presets of {scene.path.name} saved by `shaderlab live` (loaded beside the scene's own)."]
    for pname, table in existing.items():
        lines += ["", f"[presets.{pname}]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    text = "\n".join(lines) + "\n"
    try:
        atomic_write(path, lambda tmp: tmp.write_text(text))
    except OSError as err:
        raise SceneError(f"cannot write {display_path(path)}: {err.strerror or err}") from None
    return path


def _toml_value(value: Any) -> str:
    if hasattr(value, "item"):  # a numpy scalar
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _with_saved_presets(scene: Scene) -> Scene:
    """The scene with the presets of its presets file added (a saved preset wins over one of the same
    name in the scene); the file is one of the scene's files, so an edit of it is hot-reloaded."""
    path = presets_path(scene.path)
    if not path.is_file():
        return scene
    shown = display_path(path)
    doc = _toml(_read_scene_text(path, shown), shown)
    top = _Table(doc, shown, ("presets",))
    presets = dict(scene.presets)
    for pname, body in _Table(top.get("presets", dict, {}), f"{shown} [presets]", None).data.items():
        where = f"{shown} [presets.{pname}]"
        table = _Table(body, where, tuple(scene.params))
        presets[pname] = {k: scene.params[k].coerce(v, f"{where} {k}") for k, v in table.data.items()}
    return replace(scene, presets=presets, presets_file=path)


def _read_scene_text(path: Path, shown: str) -> str:
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise SceneError(f"{shown}: cannot read scene file: {err.strerror}") from None
    try:
        return raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is not part of the text
    except UnicodeDecodeError:
        raise SceneError(f"{shown}: scene file is not UTF-8 text") from None


def _toml(text: str, shown: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            raise SceneError(
                f"{shown}:{m.group(1)}: invalid TOML: {msg[: m.start()].strip()} (column {m.group(2)})"
            ) from None
        raise SceneError(f"{shown}: invalid TOML: {msg}") from None


# --------------------------------------------------------------------------- extends

_FILE_KEYS = {"passes": ("program", "vertex", "fragment"), "targets": ("file",)}
_MERGE_KEYS = ("remove", "replaces")


def _document(
    text: str, path: Path, shown: str, include_dirs: tuple[str, ...], chain: tuple[Path, ...]
) -> tuple[dict[str, Any], tuple[Path, ...]]:
    """The TOML document of a scene with its `extends` chain merged in; and the base files, nearest first."""
    doc = _toml(text, shown)
    if "extends" not in doc:
        return doc, ()
    ref = doc["extends"]
    if not isinstance(ref, str) or not ref.strip():
        raise SceneError(f"{shown}: key 'extends' expected a scene name or a path, found {ref!r}")
    candidate = Path(join_file(path.parent, ref)) if looks_like_path(ref) else scenes_dir() / f"{ref}.toml"
    if not candidate.is_file():
        names = [p.stem for p in list_scenes()]
        raise SceneError(
            f"{shown}: extends '{ref}': no such scene{closest(ref, names)} "
            f"(a name from `shaderlab list` or a .toml path relative to this file)"
        )
    base_path = candidate.resolve()
    if base_path in chain + (path,):
        cycle = " -> ".join(display_path(p) for p in chain + (path, base_path))
        raise SceneError(f"{shown}: extends cycle: {cycle}")
    base_shown = display_path(base_path)
    base_doc, base_bases = _document(
        _read_scene_text(base_path, base_shown), base_path, base_shown, include_dirs, chain + (path,)
    )
    _anchor_files(base_doc, base_path.parent)
    return _merge(base_doc, doc, shown), (base_path, *base_bases)


def _anchor_files(doc: dict[str, Any], base_dir: Path) -> None:
    """Make the base scene's relative file names absolute, so they mean the same from the child."""
    for section, keys in _FILE_KEYS.items():
        for entry in doc.get(section, []) if isinstance(doc.get(section), list) else []:
            if not isinstance(entry, dict):
                continue
            for key in keys:
                value = entry.get(key)
                if isinstance(value, str) and Path(join_file(base_dir, value)).is_file():
                    entry[key] = str(Path(join_file(base_dir, value)).resolve())
            mesh = entry.get("mesh")
            if isinstance(mesh, dict) and isinstance(mesh.get("file"), str):
                mesh_path = Path(join_file(base_dir, mesh["file"]))
                if mesh_path.is_file():
                    mesh["file"] = str(mesh_path.resolve())


def _merge(base: dict[str, Any], child: dict[str, Any], shown: str) -> dict[str, Any]:
    """The child document over its base (the rules are in docs/scene-format.md, 'extends')."""
    out = dict(base)
    for key, value in child.items():
        if key == "extends":
            continue
        old = base.get(key)
        if key in ("camera",) and isinstance(value, dict) and isinstance(old, dict):
            out[key] = {**old, **value}
        elif key == "params" and isinstance(value, dict) and isinstance(old, dict):
            merged = dict(old)
            for name, body in value.items():
                prev = old.get(name)
                merged[name] = {**prev, **body} if isinstance(prev, dict) and isinstance(body, dict) else body
            out[key] = merged
        elif key == "presets" and isinstance(value, dict) and isinstance(old, dict):
            out[key] = {**old, **value}
        elif key in ("targets", "passes") and isinstance(value, list) and isinstance(old, list):
            out[key] = _merge_list(old, value, key, shown)
        else:
            out[key] = value
    return out


def _merge_list(base: list[Any], child: list[Any], key: str, shown: str) -> list[Any]:
    """Entries matched by `name`: same name merges keys in place, `replaces = NAME` takes that entry's
    place, `remove = true` drops it; any other entry is appended."""
    out = list(base)

    def position(name: Any, i: int, what: str) -> int:
        names = [e.get("name") for e in out if isinstance(e, dict)]
        for k, e in enumerate(out):
            if isinstance(e, dict) and e.get("name") == name:
                return k
        raise SceneError(
            f"{shown} [[{key}]] #{i + 1}: {what} '{name}', but the base scene has no such entry"
            f"{closest(str(name), [str(n) for n in names if n])}; its entries: "
            f"{', '.join(str(n) for n in names if n) or '(none named)'}"
        )

    for i, entry in enumerate(child):
        if not isinstance(entry, dict):
            out.append(entry)
            continue
        if entry.get("remove") is True:
            del out[position(entry.get("name"), i, "remove = true names")]
        elif "replaces" in entry:
            at = position(entry["replaces"], i, "replaces")
            out[at] = {k: v for k, v in entry.items() if k != "replaces"}
        elif any(isinstance(e, dict) and e.get("name") == entry.get("name") for e in out) and "name" in entry:
            at = position(entry["name"], i, "name")
            out[at] = {**out[at], **entry}
        else:
            out.append(entry)
    for entry in out:
        if isinstance(entry, dict) and entry.get("remove") is False:
            entry.pop("remove")
    return out


def _parse(doc: dict, path: Path, shown: str, include_dirs: tuple[str, ...]) -> Scene:
    top = _Table(doc, shown, _TOP_KEYS)
    base = path.parent
    title = top.get("title", str, path.stem)
    description = top.get("description", str, "")
    size = top.vector("size", 2, (640, 360), whole=True, positive=True)
    frames = top.number("frames", 1, positive=True, whole=True)
    fps = top.number("fps", 60.0, positive=True)
    alpha = top.get("alpha", bool, True)
    mouse = top.vector("mouse", 4, None, lengths=(2, 4))
    if mouse is not None and len(mouse) == 2:
        mouse = mouse + mouse
    from ._keyboard import key_codes

    keys = key_codes(top.get("keys", list, []), f"{shown} keys")
    warmup = _warmup(top, frames)

    camera = None
    if top.has("camera"):
        camera = _parse_camera(_Table(top.data["camera"], f"{shown} [camera]", _CAMERA_KEYS))

    params: dict[str, Param] = {}
    for name, body in _Table(top.get("params", dict, {}), f"{shown} [params]", None).data.items():
        where = f"{shown} [params.{name}]"
        _identifier(name, where, "parameter")
        params[name] = _parse_param(name, _Table(body, where, _PARAM_KEYS))

    targets: dict[str, Target] = {}
    for i, body in enumerate(top.get("targets", list, [])):
        where = f"{shown} [[targets]] #{i + 1}"
        t = _parse_target(_Table(body, where, _TARGET_KEYS), where, base, include_dirs)
        if t.name in targets or t.name == "screen":
            raise SceneError(f"{where}: target name '{t.name}' is used twice (or is the reserved 'screen')")
        targets[t.name] = t

    raw_passes = top.get("passes", list, None)
    if not raw_passes:
        raise SceneError(f"{shown}: a scene needs at least one [[passes]] entry")
    passes = tuple(
        _parse_pass(i, _Table(body, f"{shown} [[passes]] #{i + 1}", _PASS_KEYS), base, include_dirs, targets, params)
        for i, body in enumerate(raw_passes)
    )
    # Parameters annotated in the programs (`uniform float k; // @param ...`); the scene file's win.
    for name, param in _program_params(passes, include_dirs, {}).items():
        params.setdefault(name, param)
    for p in passes:
        _check_only_if(p, f"{shown} {p.label}", params)
    presets: dict[str, dict[str, Any]] = {}
    for pname, body in _Table(top.get("presets", dict, {}), f"{shown} [presets]", None).data.items():
        where = f"{shown} [presets.{pname}]"
        table = _Table(body, where, tuple(params))
        presets[pname] = {k: params[k].coerce(v, f"{where} {k}") for k, v in table.data.items()}
    return Scene(
        path=path,
        name=path.stem,
        title=title,
        description=description,
        size=size,
        frames=frames,
        fps=fps,
        camera=camera,
        params=params,
        presets=presets,
        targets=targets,
        passes=passes,
        alpha=alpha,
        mouse=mouse,
        keys=keys,
        warmup=warmup,
    )


def _warmup(top: "_Table", frames: int) -> int | None:
    """`warmup = N` (frames that rebuild a stateful scene's state from nothing), `true` (the scene's
    `frames`) or `false` (chunks are not valid: the default)."""
    value = top.get("warmup", (bool, int), False)
    if isinstance(value, bool):
        return frames if value else None
    if value < 0:
        raise SceneError(f"{top.where}: key 'warmup' expected a whole number of 0 or more, found {value!r}")
    return int(value)


def _parse_camera(t: _Table) -> Camera:
    keyframes = []
    for i, body in enumerate(t.get("keyframes", list, [])):
        k = _Table(body, f"{t.where.rstrip(']')}.keyframes] #{i + 1}", _KEYFRAME_KEYS)
        for key in _KEYFRAME_KEYS[:3]:
            if not k.has(key):
                raise SceneError(f"{k.where}: missing required key '{key}'")
        from ._keys import INTERPOLATIONS

        fov = k.number("fov", 45.0, positive=True) if k.has("fov") else None
        if fov is not None and fov >= 180:
            raise SceneError(f"{k.where}: key 'fov' must be below 180 degrees, found {fov}")
        keyframes.append(
            Keyframe(
                time=k.number("time", 0.0),
                position=k.vector("position", 3),
                target=k.vector("target", 3),
                interpolation=k.choice("interpolation", INTERPOLATIONS, "catmull-rom"),
                fov=fov,
            )
        )
    times = [k.time for k in keyframes]
    if times != sorted(times) or len(set(times)) != len(times):
        raise SceneError(f"{t.where}: keyframes must have strictly increasing times, found {times}")
    fov = t.number("fov", 45.0, positive=True)
    if fov >= 180:
        raise SceneError(f"{t.where}: key 'fov' must be below 180 degrees, found {fov}")
    near = t.number("near", 0.1, positive=True)
    far = t.number("far", 1000.0, positive=True)
    if far <= near:
        raise SceneError(f"{t.where}: 'far' ({far}) must be greater than 'near' ({near})")
    cam = Camera(
        position=t.vector("position", 3, (0.0, 0.0, 3.0)),
        target=t.vector("target", 3, (0.0, 0.0, 0.0)),
        up=t.vector("up", 3, (0.0, 1.0, 0.0)),
        fov=fov,
        near=near,
        far=far,
        keyframes=tuple(keyframes),
    )
    if not keyframes and cam.position == cam.target:
        raise SceneError(f"{t.where}: 'position' and 'target' must differ, both are {list(cam.position)}")
    return cam


def _parse_param(name: str, t: _Table) -> Param:
    if not t.has("default"):
        raise SceneError(f"{t.where}: missing required key 'default'")
    default = t.data["default"]
    declared = t.choice("type", PARAM_TYPES, "") if t.has("type") else None
    if declared is None:
        if isinstance(default, bool):
            declared = "bool"
        elif isinstance(default, (int, float)):
            declared = "float"
        elif isinstance(default, list) and 2 <= len(default) <= 4:
            declared = f"vec{len(default)}"
        else:
            raise SceneError(
                f"{t.where}: key 'default' expected a number, true/false or a list of 2-4 numbers, "
                f"found {_kind(default)} {default!r}"
            )
    rng = t.vector("range", 2)
    if rng is not None and rng[0] > rng[1]:
        raise SceneError(f"{t.where}: key 'range' must be [low, high] with low <= high, found {list(rng)}")
    if rng is not None and declared == "bool":
        raise SceneError(f"{t.where}: a bool parameter takes no 'range'")
    param = Param(name=name, type=declared, default=None, range=rng, doc=t.get("doc", str, ""))
    param = replace(param, default=param.coerce(default, f"{t.where} default"))
    if t.has("keys"):
        from ._keys import INTERPOLATIONS, keys_from_toml

        mode = t.choice("interpolation", INTERPOLATIONS, "step" if declared == "bool" else "linear")
        keys = keys_from_toml(t.data["keys"], mode, param.coerce, t.where, param.components)
        param = replace(param, keys=keys)
    elif t.has("interpolation"):
        raise SceneError(f"{t.where}: 'interpolation' is for keyed parameters; give 'keys' = [[time, value], ...]")
    return param


def _parse_target(t: _Table, where: str, base: Path, include_dirs: tuple[str, ...]) -> Target:
    name = _identifier(t.get("name", str, required=True), where, "target")
    kind = t.choice("kind", TARGET_KINDS, "2d")
    fmt = t.choice("format", tuple(FORMATS), "rgba8")
    dims = 3 if kind == "3d" else 2
    size = t.vector("size", dims, None, whole=True, positive=True, lengths=(1, 2) if kind == "cube" else None)
    if kind == "cube" and size is not None and len(size) == 2 and size[0] != size[1]:
        raise SceneError(f"{where}: a cube target's faces are square; found size {list(size)}")
    scale = t.number("scale", 1.0, positive=True) if t.has("scale") else None
    if size is not None and scale is not None:
        raise SceneError(f"{where}: give either 'size' or 'scale', not both")
    file = None
    if t.has("file"):
        file = _resolve_file(t.get("file", str), base, include_dirs, where, "texture file", search=False)
    files = None
    if t.has("files"):
        names = t.get("files", list)
        if kind != "cube" or len(names) != 6 or not all(isinstance(n, str) for n in names):
            raise SceneError(
                f"{where}: 'files' takes six image files (+x, -x, +y, -y, +z, -z) of a kind = \"cube\" target"
            )
        files = tuple(_resolve_file(n, base, include_dirs, where, "cube face file", search=False) for n in names)
        if file is not None:
            raise SceneError(f"{where}: give either 'file' (a cross layout) or 'files' (six faces), not both")
    if kind == "keyboard" and (size is not None or file is not None or scale is not None):
        raise SceneError(f"{where}: a keyboard target is always 256x3 and takes no size, scale or file")
    if kind == "cube" and scale is not None:
        raise SceneError(f"{where}: a cube target takes 'size' = [n] (or 'file'/'files'), not 'scale'")
    if kind == "cube" and size is None and file is None and files is None:
        raise SceneError(f"{where}: a cube target needs 'size' = [n] (a buffer), 'file' (a cross) or 'files'")
    if kind == "3d" and size is None and file is None:
        raise SceneError(f"{where}: a 3d target needs 'size' = [x, y, z] (or a 'file')")
    if kind == "3d" and scale is not None:
        raise SceneError(f"{where}: 'scale' is for 2d targets; give a 3d target a 'size'")
    return Target(
        name=name,
        kind=kind,
        size=size,
        scale=scale,
        format=fmt,
        filter=t.choice("filter", ("linear", "nearest", "mipmap"), "linear"),
        wrap=t.choice("wrap", ("repeat", "clamp"), "repeat"),
        ping_pong=t.get("ping_pong", bool, False),
        file=file,
        files=files,
        vflip=t.get("vflip", bool, True),
    )


def _check_only_if(p: Pass, where: str, params: Mapping[str, Param]) -> None:
    """Every `only_if` key names an int or bool parameter, and every value is one it can take."""
    for name, allowed in p.only_if:
        param = params.get(name)
        if param is None:
            raise SceneError(f"{where} only_if: unknown parameter '{name}'{closest(name, list(params))}")
        if param.type not in ("int", "bool"):
            raise SceneError(
                f"{where} only_if: '{name}' is a {param.type} parameter; only int and bool ones can switch a pass"
            )
        if not allowed:
            raise SceneError(f"{where} only_if: '{name}' needs at least one value")
        for value in allowed:
            if param.type == "bool" and not isinstance(value, bool):
                raise SceneError(f"{where} only_if: '{name}' is a bool parameter, got {value!r}")
            if param.type == "int" and (isinstance(value, bool) or not isinstance(value, int)):
                raise SceneError(f"{where} only_if: '{name}' is an int parameter, got {value!r}")


def _parse_pass(
    i: int, t: _Table, base: Path, include_dirs: tuple[str, ...], targets: dict[str, Target], params: dict[str, Param]
) -> Pass:
    where = t.where
    kind = t.choice("kind", PASS_KINDS, "fullscreen") if t.has("kind") else None
    if kind is None:
        raise SceneError(f"{where}: missing required key 'kind'; expected one of: {', '.join(PASS_KINDS)}")
    name = t.get("name", str, "")
    where = f"{where} ('{name}')" if name else where

    def source(key: str) -> Path:
        return _resolve_file(t.get(key, str, required=True), base, include_dirs, where, key)

    program = vertex = fragment = None
    if kind == "mesh":
        for bad in ("program",):
            if t.has(bad):
                raise SceneError(f"{where}: a mesh pass takes 'vertex' and 'fragment', not '{bad}'")
        vertex, fragment = source("vertex"), source("fragment")
    else:
        for bad in ("vertex", "fragment", "mesh"):
            if t.has(bad):
                raise SceneError(f"{where}: key '{bad}' is only for mesh passes (this pass is {kind})")
        program = source("program")

    valid_targets = ["screen", *targets]

    def target_ref(name: str, key: str) -> str:
        if name not in targets and not (name == "screen" and key == "writes"):
            raise SceneError(
                f"{where}: {key} names unknown target '{name}'{closest(name, valid_targets)}; "
                f"declared targets: {', '.join(targets) or '(none)'}"
            )
        return name

    raw_reads = t.get("reads", (list, dict), [])
    reads: list[tuple[str, str]] = []
    if isinstance(raw_reads, dict):
        for uniform, tname in raw_reads.items():
            if not isinstance(tname, str):
                raise SceneError(f"{where}: reads.{uniform} expected a target name, found {tname!r}")
            read_name = uniform if _CHANNEL.match(uniform) else _identifier(uniform, where, "read uniform")
            reads.append((read_name, target_ref(tname, "reads")))
    else:
        for tname in raw_reads:
            if not isinstance(tname, str):
                raise SceneError(f"{where}: reads expected target names, found {tname!r}")
            reads.append((tname, target_ref(tname, "reads")))
    for uniform, _ in reads:
        if uniform in params:
            raise SceneError(f"{where}: read '{uniform}' has the name of a parameter; rename one of them")

    raw_writes = t.get("writes", (str, list), "screen" if kind != "compute" else None)
    if raw_writes is None:
        raise SceneError(f"{where}: a compute pass needs 'writes' (the target it writes)")
    writes = (raw_writes,) if isinstance(raw_writes, str) else tuple(raw_writes)
    if not writes or any(not isinstance(w, str) for w in writes):
        raise SceneError(f"{where}: writes expected a target name or a list of them, found {raw_writes!r}")
    for w in writes:
        target_ref(w, "writes")
    if kind == "compute":
        if "screen" in writes:
            raise SceneError(f"{where}: a compute pass writes images; 'screen' is not one (write a target)")
        if any(targets[w].kind not in ("2d", "3d") for w in writes):
            raise SceneError(f"{where}: a compute pass writes 2d or 3d images, not cube or keyboard targets")
        if len({targets[w].kind for w in writes}) > 1:
            raise SceneError(f"{where}: a compute pass's writes must all be 2d or all 3d")
    else:
        if len(writes) != 1:
            raise SceneError(f"{where}: a {kind} pass writes one target, found {list(writes)}")
        wkind = "2d" if writes[0] == "screen" else targets[writes[0]].kind
        if wkind != "2d" and not (wkind == "cube" and kind == "fullscreen"):
            raise SceneError(
                f"{where}: a {kind} pass can only write a 2d target"
                f"{' (or a fullscreen pass a cube)' if kind == 'fullscreen' else ''}; "
                f"'{writes[0]}' is {wkind}"
            )
    for _, r in reads:
        if r in writes and not targets[r].ping_pong:
            raise SceneError(
                f"{where}: reads and writes target '{r}'; set ping_pong = true on it to read "
                f"the previous frame while writing the next"
            )
    for w in writes:
        if w != "screen" and targets[w].kind == "keyboard":
            raise SceneError(f"{where}: target '{w}' is the keyboard and cannot be written")
        if w != "screen" and (targets[w].file is not None or targets[w].files is not None):
            raise SceneError(f"{where}: target '{w}' is loaded from a file and cannot be written")

    defines = []
    for k, v in _Table(t.get("defines", dict, {}), f"{where} defines", None).data.items():
        if not _NAME.match(k) or isinstance(v, (dict, list)):
            raise SceneError(f"{where}: defines.{k} expected NAME = number, string or bool, found {v!r}")
        defines.append((k, ("1" if v else "0") if isinstance(v, bool) else str(v)))

    mesh = None
    if kind == "mesh":
        mt = _Table(t.get("mesh", dict, required=True), f"{where} mesh", _MESH_KEYS)
        if mt.has("file") == mt.has("generator"):
            raise SceneError(f"{mt.where}: give exactly one of 'generator' ({', '.join(MESH_GENERATORS)}) or 'file'")
        if mt.has("file"):
            mfile = _resolve_file(mt.get("file", str), base, include_dirs, mt.where, "mesh file")
            if mfile.suffix.lower() not in (".obj", ".ply"):
                raise SceneError(f"{mt.where}: mesh file '{mfile.name}' must be .obj or .ply")
            mesh = MeshSpec(file=mfile)
        else:
            mesh = MeshSpec(
                generator=mt.choice("generator", MESH_GENERATORS, "plane"),
                size=mt.vector("size", 2, (2.0, 2.0), positive=True),
                segments=mt.vector("segments", 2, (1, 1), whole=True, positive=True),
            )

    clear: Any = None
    if t.has("clear"):
        raw = t.get("clear", (bool, list))
        clear = raw if isinstance(raw, bool) else t.vector("clear", 4)
        if clear is True:
            clear = (0.0, 0.0, 0.0, 1.0)

    when = t.choice("when", ("once", "every-frame"), "every-frame")
    again: dict[str, float | None] = {}
    for key, unit in (("every", "seconds"), ("camera_moved", "scene units")):
        again[key] = None
        if t.has(key):
            raw = t.get(key, (int, float))
            if isinstance(raw, bool) or not raw > 0 or not math.isfinite(raw):
                raise SceneError(f"{where}: {key} expected a positive number of {unit}, found {raw!r}")
            if when != "once":
                raise SceneError(f'{where}: {key} = {raw} needs when = "once" (an every-frame pass runs each frame)')
            again[key] = float(raw)
    common: dict[str, Any] = dict(
        index=i,
        name=name,
        reads=tuple(reads),
        writes=writes,
        when=when,
        every=again["every"],
        camera_moved=again["camera_moved"],
        defines=tuple(defines),
        only_if=tuple(
            (k, tuple(v) if isinstance(v, list) else (v,))
            for k, v in _Table(t.get("only_if", dict, {}), f"{where} only_if", None).data.items()
        ),
    )
    if kind == "mesh":
        assert vertex is not None and fragment is not None and mesh is not None
        return MeshPass(
            vertex=vertex,
            fragment=fragment,
            mesh=mesh,
            clear=clear,
            depth=t.get("depth", bool, True),
            cull=t.get("cull", bool, False),
            **common,
        )
    assert program is not None
    for bad in ("depth", "cull"):
        if t.has(bad):
            raise SceneError(f"{where}: key '{bad}' is only for mesh passes (this pass is {kind})")
    if kind == "compute":
        if t.has("clear"):
            raise SceneError(f"{where}: key 'clear' is for fullscreen and mesh passes (this pass is compute)")
        return ComputePass(program=program, **common)
    return FullscreenPass(program=program, clear=clear, **common)


def shadertoy_scene(path: Path, include_dirs: tuple[str, ...] = ()) -> Scene:
    """A one-pass scene for a single GLSL file with `mainImage` (or its own `main`)."""
    shown = display_path(path)
    if not path.is_file():
        raise SceneError(f"{shown}: file not found")
    return _single_file_scene(path.resolve(), shown, include_dirs=include_dirs)


def _program_params(
    passes: tuple[Pass, ...], include_dirs: tuple[str, ...], memory: Mapping[Path, str]
) -> dict[str, Param]:
    """The `// @param` annotations of the passes' programs and the files they include."""
    from ._annotations import annotated_params, program_files

    sources = [(path, p.defines) for p in passes for path in p.sources]
    return annotated_params(program_files(sources, include_dirs, memory))


def single_file_params(scene: Scene, include_dirs: tuple[str, ...] = ()) -> dict[str, Param]:
    """The parameters a single-file scene's shader declares (`// @param`), read from its files now."""
    return _program_params(scene.passes[-1:], include_dirs, scene.sources)


def _single_file_scene(path: Path, shown: str, text: str | None = None, include_dirs: tuple[str, ...] = ()) -> Scene:
    scene = Scene(
        path=path,
        name=path.stem,
        title=path.stem,
        description=f"single-file shader {shown}",
        passes=(FullscreenPass(index=0, program=path),),
        shadertoy=True,
        alpha=False,
    )
    from ._channels import glslviewer_buffers

    memory = {path: text} if text is not None else {}
    if text is None:
        try:
            text = path.read_text("utf-8-sig")
        except (OSError, UnicodeDecodeError):
            return scene  # the compile step reports it
    scene = glslviewer_buffers(scene, text)
    return replace(scene, params=_program_params(scene.passes[-1:], include_dirs, memory))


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
        for _, t in p.reads:
            if any(q >= p.index for q in written_by.get(t, ())):
                return f"{p.label} reads target '{t}' before it is written in the frame"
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
