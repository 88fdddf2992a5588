"""`RenderOptions`: every option of a render in one frozen value, checked once when it is made.

`shaderlab.render`, `shaderlab.open` and `Lab` take one (or the same names as keywords, which build
one). It is hashable and picklable, so worker processes and render-farm workers receive it whole; the
farm moves the file paths inside it with `dataclasses.replace`. What it can check without the scene
it checks here (a bad value is a `UsageError` naming the option and the form it expects); what needs
the scene (a parameter's name and type, a preset's name, a keyframe's parameter) the Lab checks when
it loads the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Iterator, Mapping

from ..base.errors import SceneError, UsageError, closest
from ..scene.model import Camera

__all__ = [
    "RenderOptions",
    "FrozenMap",
    "CAMERA_KEYS",
    "camera_value",
    "camera_override",
    "check_size",
    "split_keywords",
]

CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far")


class FrozenMap(Mapping[str, Any]):
    """A read-only, hashable mapping (a dict's values frozen: lists become tuples)."""

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, Any] | None = None):
        self._items: dict[str, Any] = {str(k): _frozen(v) for k, v in (items or {}).items()}

    def __getitem__(self, key: str) -> Any:
        return self._items[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(frozenset(self._items.items()))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mapping) and dict(self._items) == dict(other)

    def __repr__(self) -> str:
        return f"FrozenMap({self._items!r})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenMap, (self._items,))


def _frozen(value: Any) -> Any:
    """A hashable equal of a value: lists, tuples and arrays as tuples, mappings as FrozenMap."""
    if isinstance(value, Mapping):
        return FrozenMap(value)
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # a numpy array or scalar
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    return value


def camera_value(key: str, value: Any) -> Any:
    """One camera override checked; the message names no flag (callers add `camera:` or `--camera ...:`)."""
    if key not in CAMERA_KEYS:
        raise SceneError(f"unknown key '{key}'{closest(key, CAMERA_KEYS)}; expected one of: {', '.join(CAMERA_KEYS)}")
    if isinstance(value, str):
        try:
            value = [float(v) for v in value.split(",")]
        except ValueError:
            raise SceneError(f"expected numbers, found '{value}'") from None
    numbers = [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else value
    try:
        numbers = [float(v) for v in numbers]
    except (TypeError, ValueError):
        raise SceneError(f"'{key}' expected numbers, found {value!r}") from None
    want = 1 if key in ("fov", "near", "far") else 3
    if len(numbers) != want:
        raise SceneError(f"'{key}' takes {want} number(s), found {len(numbers)}")
    if not all(math.isfinite(v) for v in numbers):
        raise SceneError(f"'{key}' expected finite numbers, found {value!r}")
    if key == "fov" and not 0 < numbers[0] < 180:
        raise SceneError("expected a value between 0 and 180 degrees")
    return numbers[0] if want == 1 else tuple(numbers)


def camera_override(camera: Camera | None, values: Mapping[str, Any]) -> Camera | None:
    """The scene's camera with some keys replaced; setting position or target drops the keyframes."""
    if not values:
        return camera
    camera = camera or Camera()
    changes: dict[str, Any] = {}
    for key, value in values.items():
        try:
            changes[key] = camera_value(key, value)
        except SceneError as err:
            raise SceneError(f"camera {key}: {err}") from None
    keyframes = () if {"position", "target"} & set(changes) else camera.keyframes
    return replace(camera, keyframes=keyframes, **changes)


def check_size(size: Any, name: str = "size") -> tuple[int, int] | None:
    """(width, height) as whole numbers of at least 1, or None; a UsageError naming `name` otherwise."""
    if size is None:
        return None
    try:
        w, h = (int(v) for v in size)
        ok = w >= 1 and h >= 1 and (w, h) == tuple(size) and not any(isinstance(v, bool) for v in size)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise UsageError(f"{name}: expected (width, height), both whole numbers of at least 1, found {size!r}")
    return (w, h)


def _number(value: Any, name: str, form: str, low: float | None = None) -> float:
    """A finite float (greater than `low` when given), or a UsageError naming the option and its form."""
    try:
        number = float(value)
        ok = not isinstance(value, (bool, str)) and math.isfinite(number) and (low is None or number > low)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise UsageError(f"{name}: expected {form}, found {value!r}")
    return number


def _whole(value: Any, name: str, low: int, high: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or value != value
        or value in (float("inf"), float("-inf"))
        or value != int(value)
        or not low <= value <= high
    ):
        raise UsageError(f"{name}: expected a whole number from {low} to {high}, found {value!r}")
    return int(value)


def _mapping(value: Any, name: str, form: str) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise UsageError(f"{name}: expected a mapping of {form}, found {value!r}")
    return value


def _mouse(mouse: Any) -> tuple[float, float, float, float] | None:
    if mouse is None:
        return None
    try:
        values = [float(v) for v in mouse]
    except (TypeError, ValueError):
        values = []
    if len(values) not in (2, 4) or not all(math.isfinite(v) for v in values):
        raise UsageError(f"mouse: expected (x, y) or (x, y, click_x, click_y) in pixels, found {mouse!r}")
    if len(values) == 2:
        values += values
    return (values[0], values[1], values[2], values[3])


def _keys(keys: Any) -> tuple[int, ...] | None:
    if keys is None:
        return None
    from ..scene.keyboard import key_codes

    try:
        return key_codes([keys] if isinstance(keys, (str, int)) else list(keys), "keys")
    except SceneError as err:
        raise UsageError(str(err)) from None
    except TypeError:
        raise UsageError(f"keys: expected key names or codes 0-255, found {keys!r}") from None


def _defines(defines: Any) -> tuple[tuple[str, str], ...]:
    if not defines:
        return ()
    items = defines.items() if isinstance(defines, Mapping) else defines
    out = []
    try:
        for item in items:
            name, value = (item, "") if isinstance(item, str) else item
            if isinstance(value, bool):
                value = "1" if value else "0"
            out.append((str(name), str(value)))
    except (TypeError, ValueError):
        raise UsageError(
            f"defines: expected NAME or (NAME, VALUE) items, or a mapping of NAME to VALUE, found {defines!r}"
        ) from None
    return tuple(out)


def _camera(camera: Any) -> FrozenMap:
    values = _mapping(camera, "camera", "keys to numbers")
    checked = {}
    for key, value in values.items():
        try:
            checked[key] = camera_value(key, value)
        except SceneError as err:
            raise UsageError(f"camera {key}: {err}") from None
    return FrozenMap(checked)


def _cubemaps(cubemaps: Any) -> FrozenMap:
    values = _mapping(cubemaps, "cubemaps", "names to a cross image or six face images")
    out = {}
    for name, files in values.items():
        listed = [files] if isinstance(files, (str, Path)) else list(files)
        if len(listed) not in (1, 6) or not all(isinstance(f, (str, Path)) for f in listed):
            raise UsageError(f"cubemaps {name}: expected one cross image or six face files, found {files!r}")
        out[name] = tuple(str(f) for f in listed)
    return FrozenMap(out)


@dataclass(frozen=True)
class RenderOptions:
    """Every option of a render (the keywords of `shaderlab.render`, `shaderlab.open` and `Lab`).

    size: (width, height) in pixels (None: the scene's). time: the first frame's time in seconds.
    frames: how many frames `render()` runs (None: the scene's). fps: frames per second (None: the
    scene's). params: parameter values by name; preset: a preset of the scene. defines: (NAME,
    VALUE) pairs or a mapping. textures: texture file by name. camera: camera keys (position,
    target, up, fov, near, far). mouse: (x, y) or (x, y, click_x, click_y) in pixels. keys: key
    names or codes held down. alpha: keep the screen's alpha. cubemaps: a cross image or six face
    files by name. include_dirs: folders searched for #include. ssaa: N x N samples per pixel.
    shutter: the open shutter as a fraction of a frame (motion blur); motion_samples: renders per
    frame across it. tile: the tile size of a tiled poster. keyframes: parameter keys in time by
    name. audio: a music file (or "mic", the input device, live only); audio_channel: the channel
    (number or name) that shows its spectrum and waveform.
    """

    size: tuple[int, int] | None = None
    time: float = 0.0
    frames: int | None = None
    fps: float | None = None
    params: Mapping[str, Any] = field(default_factory=FrozenMap)
    preset: str | None = None
    defines: tuple[tuple[str, str], ...] = ()
    textures: Mapping[str, str] = field(default_factory=FrozenMap)
    camera: Mapping[str, Any] = field(default_factory=FrozenMap)
    mouse: tuple[float, float, float, float] | None = None
    keys: tuple[int, ...] | None = None
    alpha: bool | None = None
    cubemaps: Mapping[str, tuple[str, ...]] = field(default_factory=FrozenMap)
    include_dirs: tuple[str, ...] = ()
    ssaa: int = 1
    shutter: float = 0.0
    motion_samples: int | None = None
    tile: tuple[int, int] | None = None
    keyframes: Mapping[str, Any] = field(default_factory=FrozenMap)
    audio: str | None = None
    audio_channel: int | str = 0

    def __post_init__(self) -> None:
        checked: dict[str, Any] = dict(
            size=check_size(self.size),
            time=_number(self.time, "time", "a finite number of seconds"),
            frames=None if self.frames is None else _whole(self.frames, "frames", 1, 10**9),
            fps=None if self.fps is None else _number(self.fps, "fps", "a finite number greater than 0", 0.0),
            params=FrozenMap(_mapping(self.params, "params", "parameter names to values")),
            preset=self._text_or_none(self.preset, "preset", "a preset name"),
            defines=_defines(self.defines),
            textures=FrozenMap(
                {k: str(v) for k, v in _mapping(self.textures, "textures", "names to image files").items()}
            ),
            camera=_camera(self.camera),
            mouse=_mouse(self.mouse),
            keys=_keys(self.keys),
            alpha=None if self.alpha is None else bool(self.alpha),
            cubemaps=_cubemaps(self.cubemaps),
            include_dirs=self._folders(self.include_dirs),
            ssaa=_whole(self.ssaa, "ssaa", 1, 16),
            shutter=_number(
                self.shutter, "shutter", "a fraction of a frame of 0 or more (0.5 = a 180 degree shutter)", None
            ),
            tile=check_size(self.tile, "tile"),
            keyframes=FrozenMap(_mapping(self.keyframes, "keyframes", "parameter names to keys")),
            audio=self._text_or_none(self.audio, "audio", "a music file or 'mic'", paths=True),
            audio_channel=self._channel(self.audio_channel),
        )
        if checked["shutter"] < 0:
            raise UsageError(
                f"shutter: expected a fraction of a frame of 0 or more (0.5 = a 180 degree shutter), found {self.shutter!r}"
            )
        if self.motion_samples is not None:
            checked["motion_samples"] = _whole(self.motion_samples, "motion_samples", 1, 256)
            if checked["motion_samples"] > 1 and checked["shutter"] == 0:
                raise UsageError("motion_samples: motion blur needs a shutter greater than 0 (a fraction of a frame)")
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @staticmethod
    def _text_or_none(value: Any, name: str, form: str, paths: bool = False) -> str | None:
        if value is None:
            return None
        if isinstance(value, str) or (paths and isinstance(value, Path)):
            return str(value)
        raise UsageError(f"{name}: expected {form}, found {value!r}")

    @staticmethod
    def _folders(value: Any) -> tuple[str, ...]:
        if isinstance(value, (str, Path)):
            return (str(value),)
        try:
            return tuple(str(d) for d in value or ())
        except TypeError:
            raise UsageError(f"include_dirs: expected a list of folders, found {value!r}") from None

    @staticmethod
    def _channel(value: Any) -> int | str:
        if isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 3):
            return value
        raise UsageError(f"audio_channel: expected a channel number 0-3 or a channel name, found {value!r}")

    @property
    def renders_per_frame(self) -> int:
        """The motion samples of a frame: as given, else 8 with an open shutter and 1 without."""
        if self.motion_samples is not None:
            return self.motion_samples
        return 8 if self.shutter > 0 else 1

    def replace(self, **changes: Any) -> "RenderOptions":
        """A copy with some options changed (checked again)."""
        return replace(self, **changes)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


LAB_KEYWORDS = ("ctx", "strict", "log", "watch", "play_audio")
"""The keywords of `Lab` that are how a lab runs, not what it renders (no RenderOptions field)."""


def split_keywords(keywords: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Keywords of `shaderlab.open` cut into RenderOptions fields and the rest; an unknown one is a
    UsageError listing the valid names."""
    names = RenderOptions.names()
    options, rest = {}, {}
    for key, value in keywords.items():
        if key in names:
            options[key] = value
        else:
            rest[key] = value
    return options, rest


def scene_and_options(value: Any, scene: Any = None) -> tuple[Any, RenderOptions]:
    """(scene, RenderOptions) from what a runner is handed: a RenderOptions (with `scene`), or the
    keywords of `shaderlab.open` as a mapping holding "scene" (the command line's form)."""
    if isinstance(value, RenderOptions):
        return scene, value
    if not isinstance(value, Mapping):
        raise UsageError(f"options: expected a shaderlab.RenderOptions, found {type(value).__name__}")
    fields, rest = split_keywords({k: v for k, v in value.items() if k != "scene"})
    if rest:
        names = ", ".join(sorted(rest))
        raise UsageError(f"options: {names} cannot travel to workers; options: {', '.join(RenderOptions.names())}")
    return value.get("scene", scene), RenderOptions(**fields)


def portable_scene(scene: Any) -> Any:
    """The scene as a worker process should get it: its file's path when it came from a file (the
    worker loads it itself), else the scene as it is."""
    from ..scene.model import Scene

    if isinstance(scene, Scene) and not scene.sources:
        return str(scene.path)
    return scene
