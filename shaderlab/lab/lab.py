"""The one frame loop: a `Lab` is a scene running on a GL context, frame by frame.

`shaderlab.open()` makes one, `shaderlab.render()` runs one for a few frames and reads a target.
Every command (render, watch, sweep, gallery, bench, live) and the notebook view drive frames
through a Lab, so the same options always give the same pixels, whoever asks.

A Lab loads the scene (name, path or `Scene`), applies textures, camera overrides, the preset and
parameter values (each checked against the scene: an unknown name or a wrong type is a
`SceneError` with a did-you-mean), plans it (`_plan`, no GL) and hands the plan to an executor
(`_executor`, GL). Time is fixed-step unless the caller draws with its own clock: frame i is at
`start + i / fps` with `iFrame = i` and the fixed offline `iDate`. `reload()` plans again from the
files on disk; whatever did not change is reused, and a broken save keeps the last good state.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

import numpy as np

from ..base.errors import CompileError, SceneError, ShaderlabError, UsageError, closest
from ..base.paths import display_path
from ..base.uniforms import FrameInputs
from ..base.watch import Watcher
from ..gl.executor import Executor
from ..planning.plan import Plan, plan
from ..scene.loaders import load_scene
from ..scene.model import Camera, Param, Scene, stateful_reason
from .inputs import offline_inputs

__all__ = [
    "Lab",
    "open_lab",
    "render",
    "headless",
    "camera_override",
    "CAMERA_KEYS",
]

CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far")
_shared_context: Any = None


def headless() -> Any:
    """The process's shared headless OpenGL context (EGL, OSMesa, CGL, ...: `_context`), made on first use."""
    global _shared_context
    if _shared_context is None:
        from ..gl.context import headless_context

        _shared_context = headless_context()
    return _shared_context


def _camera_value(key: str, value: Any) -> Any:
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
            changes[key] = _camera_value(key, value)
        except SceneError as err:
            raise SceneError(f"camera {key}: {err}") from None
    keyframes = () if {"position", "target"} & set(changes) else camera.keyframes
    return replace(camera, keyframes=keyframes, **changes)


def _check_size(size: Any) -> tuple[int, int] | None:
    if size is None:
        return None
    try:
        w, h = (int(v) for v in size)
        ok = w >= 1 and h >= 1 and (w, h) == tuple(size)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise UsageError(f"size: expected (width, height), both whole numbers of at least 1, found {size!r}")
    return (w, h)


class Lab:
    """A scene running on a GL context, one frame at a time. Use `shaderlab.open()` to make one.

    `strict=True`: a program that does not compile when the lab opens raises CompileError.
    `strict=False`: it draws magenta and the error is in `lab.errors` (live views). Either way,
    `reload()` never raises for a bad save: the last good state stays and `errors` says why.
    """

    def __init__(
        self,
        scene: str | Path | Scene,
        *,
        size: tuple[int, int] | None = None,
        time: float = 0.0,
        fps: float | None = None,
        params: Mapping[str, Any] | None = None,
        preset: str | None = None,
        defines: Mapping[str, Any] | list[tuple[str, str]] | None = None,
        textures: Mapping[str, str | Path] | None = None,
        camera: Mapping[str, Any] | None = None,
        mouse: tuple[float, ...] | None = None,
        keys: Any = None,
        alpha: bool | None = None,
        cubemaps: Mapping[str, Any] | None = None,
        include_dirs: list[str] | tuple[str, ...] = (),
        ctx: Any = None,
        strict: bool = True,
        log: Callable[[str], None] | None = None,
        watch: bool = True,
        ssaa: int = 1,
        shutter: float = 0.0,
        motion_samples: int | None = None,
        tile: tuple[int, int] | None = None,
        keyframes: Mapping[str, Any] | None = None,
        audio: Any = None,
        audio_channel: int | str = 0,
        play_audio: bool = False,
    ):
        self._source = scene
        self.audio = None  # the decoded track (a file)
        self._live_audio: Any = None  # a live source (the input device): anything with music_texture()
        self._audio_channel: int | str = audio_channel
        self._play_audio = play_audio
        self._player: Any = None
        self._music_name = ""  # the target that holds the music texture (set when the scene loads)
        if isinstance(audio, str) and audio == "mic":
            from .audio import LiveInput

            self._live_audio = LiveInput()
        elif audio is not None and callable(getattr(audio, "music_texture", None)):
            self._live_audio = audio
        elif audio is not None:
            from .audio import load_track

            self.audio = load_track(audio)
        self._size = _check_size(size)
        self.ssaa = _whole(ssaa, "ssaa", 1, 16)
        self.shutter = _shutter(shutter)
        self.motion_samples = _whole(
            motion_samples if motion_samples is not None else (8 if self.shutter > 0 else 1), "motion_samples", 1, 256
        )
        if self.motion_samples > 1 and self.shutter == 0:
            raise UsageError("motion_samples: motion blur needs a shutter greater than 0 (a fraction of a frame)")
        self._keyframes = dict(keyframes or {})
        self.include_dirs = tuple(str(d) for d in include_dirs)
        self.defines = _defines(defines)
        self._textures = dict(textures or {})
        self._camera = dict(camera or {})
        self._preset = preset
        self._overrides: dict[str, Any] = {}
        self._inputs = dict(mouse=None if mouse is None else _mouse(mouse), keys=_keys(keys), alpha=alpha)
        self._cubemaps = {
            k: [Path(f) for f in ([v] if isinstance(v, (str, Path)) else v)] for k, v in (cubemaps or {}).items()
        }
        self.start = float(time)
        self.frame = 0  # frames rendered so far; the next one is frame `frame`
        self.scene_error: str | None = None
        self.reloads = 0  # how many times reload() ran
        self.scene = self._load()
        for name, value in (params or {}).items():  # checked before any GL work
            self._overrides[name] = self.scene.check_param(name, value)
        self.params = self._values(self.scene)
        self.fps = float(fps) if fps is not None else self.scene.fps
        if not self.fps > 0:
            raise UsageError(f"fps: expected a number greater than 0, found {fps!r}")
        self.ctx = ctx if ctx is not None else headless()
        self._samples = _sample_pattern(self.ssaa, self.shutter / self.fps, self.motion_samples)
        self.averaged: set[str] = {"screen"}  # the targets a multi-sample frame averages (more on first read)
        self._resolved: dict[str, np.ndarray] = {}
        self._last_inputs: FrameInputs | None = None
        requested = self._size or self.scene.size
        self._full = (int(requested[0]), int(requested[1]))
        self.tile = self._tiling(tile)
        if self.tile is not None:
            self._size = self.tile
        self.executor = Executor(self.ctx)
        self.plan: Plan = self._plan(self.scene)
        try:
            self._check_stateless()
            self.executor.apply(self.plan, self.params)
            if strict and self.executor.errors:
                raise CompileError(self.errors[0])  # the first failing pass, in scene order
        except BaseException:
            self.executor.release()
            raise
        # The files as they are now, so the first poll() sees an edit made after open().
        self._watcher: Watcher | None = Watcher(self.dependencies) if watch else None
        self._missing: set[Path] = set()
        self.log = log if log is not None else _stderr
        self._reported = "\n".join(self.errors)

    # ---------------------------------------------------------------- loading

    def _load(self, again: bool = False) -> Scene:
        """The scene with this lab's textures, cube maps, camera and inputs; `again`: read its file anew."""
        source = self._source
        if isinstance(source, Scene):
            # A Scene read from a file is read again on reload; one made from text stays as it is.
            from_file = not source.sources and source.path.suffix == ".toml" and source.path.is_file()
            scene = load_scene(source.path, self.include_dirs) if from_file and again else source
            if again and source.shadertoy and not source.sources:  # a single file: its // @param lines anew
                from ..scene.single_file import single_file_params

                scene = replace(scene, params=single_file_params(scene, self.include_dirs))
        else:
            scene = load_scene(str(source), self.include_dirs)
        if self._textures:
            scene = scene.with_textures(self._textures)
        if self._cubemaps:
            from ..scene.channels import add_cube_channels

            scene = add_cube_channels(scene, self._cubemaps)
        if self._camera:
            scene = replace(scene, camera=camera_override(scene.camera, self._camera))
        if self._keyframes:
            scene = with_keyframes(scene, self._keyframes)
        if self.audio is not None or self._live_audio is not None:
            from .audio import with_audio

            scene, self._music_name = with_audio(scene, self._audio_channel)
        changes = {k: v for k, v in self._inputs.items() if v is not None}
        return replace(scene, **changes) if changes else scene

    def _values(self, scene: Scene) -> dict[str, Any]:
        values = scene.param_values(self._preset)
        for name, value in self._overrides.items():
            if name in scene.params and _fits(scene.params[name], value):  # a parameter may change type
                values[name] = value
        return values

    def _plan(self, scene: Scene) -> Plan:
        return plan(
            scene, self._size, defines=self.defines, include_dirs=self.include_dirs, gl_version=self.ctx.version_code
        )

    # ---------------------------------------------------------------- samples and tiles

    @property
    def multisample(self) -> bool:
        """True when a frame is several renders averaged (supersampling or motion blur)."""
        return len(self._samples) > 1

    def _tiling(self, tile: Any) -> tuple[int, int] | None:
        """The tile size of a poster: the given one, or automatic when the picture is larger than the
        driver's largest texture or POSTER_PIXELS (stateless scenes only; others render whole)."""
        w, h = self._full
        if tile is not None:
            tw, th = _check_size(tile) or (w, h)
            return (min(tw, w), min(th, h)) if tw < w or th < h else None
        limit = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE") or 16384)
        if (max(w, h) > limit or w * h > POSTER_PIXELS) and stateful_reason(self.scene) is None:
            return (min(w, POSTER_TILE), min(h, POSTER_TILE))
        return None

    def _check_stateless(self) -> None:
        what = [
            name
            for name, on in (
                (f"ssaa={self.ssaa}", self.ssaa > 1),
                ("motion blur (shutter)", self.motion_samples > 1 or self.shutter > 0),
                (f"a tiled render of {self._full[0]}x{self._full[1]}", self.tile is not None),
            )
            if on
        ]
        if not what:
            return
        reason = stateful_reason(self.scene)
        if reason is not None:
            raise UsageError(
                f"{' and '.join(what)}: scene '{self.scene.name}' keeps state from frame to frame ({reason}), "
                "and these render each frame several times; they need a stateless scene"
            )
        if self.tile is not None:
            for p in self.scene.passes:
                for w in p.writes:
                    t = self.scene.targets.get(w)
                    if p.when != "once" and t is not None and t.kind == "2d" and t.size is None and t.file is None:
                        raise UsageError(
                            f"{what[-1]}: target '{w}' takes its size from the screen, so the picture cannot "
                            "be cut into tiles (a pass reading it would see one tile's part); render it whole"
                        )

    def _music_target(self) -> str:
        return self._music_name

    def _apply_keys(self, time: float) -> None:
        """Keyed parameters at `time` (values set with `set()` win over keys); the music texture."""
        if self.audio is not None:
            from .audio import music_texture

            self.executor.write(self._music_target(), music_texture(self.audio, time, self.fps))
        elif self._live_audio is not None:
            self.executor.write(self._music_target(), self._live_audio.music_texture())
        changes = {}
        for name, param in self.scene.params.items():
            if param.keys and name not in self._overrides:
                value = param.value_at(time)
                if self.executor.params.get(name) != value:
                    changes[name] = value
        if changes:
            self.params.update(changes)
            self.executor.set_params(changes)

    def _draws(self, inputs: FrameInputs, origin: tuple[float, float]) -> Iterator[FrameInputs]:
        """The renders of one frame: each sample's time (motion blur) and sub-pixel offset."""
        for dt, (jx, jy) in self._samples:
            date = inputs.date[:3] + (inputs.date[3] + dt,)
            yield replace(
                inputs,
                time=inputs.time + dt,
                date=date,
                full_size=self._full,
                pixel_offset=(origin[0] + jx, origin[1] + jy),
            )

    def _resolve(self, inputs: FrameInputs, origin: tuple[float, float] = (0.0, 0.0)) -> None:
        """Render every sample of a frame and average the `averaged` 2D targets in linear light."""
        names = [n for n in sorted(self.averaged) if self._is_2d(n)]
        for k, draw in enumerate(self._draws(inputs, origin)):
            self._apply_keys(draw.time)
            self.executor.frame(draw)
            for name in names:  # summed on the GPU in a float target: one readback per frame
                self.executor.accumulate(name, first=k == 0)
        self._resolved = {name: self.executor.read_accumulated(name) for name in names}

    def _is_2d(self, name: str) -> bool:
        spec = self.plan.targets.get(name)
        return spec is not None and spec.target.kind == "2d"

    def _is_8bit(self, name: str) -> bool:
        from ..base.color import is_8bit

        return is_8bit(self.plan.targets[name].target.format)

    def _finish(self, name: str, linear: np.ndarray, kind: Any) -> np.ndarray:
        """An averaged target in the form `read()` gives: 8-bit targets encoded to sRGB again."""
        from ..base.color import encode_linear

        if self._is_8bit(name):
            encoded = encode_linear(linear)
            if kind == np.dtype("float32"):
                return encoded
            return np.clip(np.rint(encoded * 255.0), 0, 255).astype("u1")
        if kind == np.dtype("uint8"):
            return np.clip(np.rint(linear * 255.0), 0, 255).astype("u1")
        return np.array(linear, "f4")

    def _tile_image(self, origin: tuple[float, float], kind: Any, linear: bool) -> np.ndarray:
        """The screen of one tile of the current frame (origin: its lower-left pixel in the picture)."""
        inputs = self._last_inputs
        assert inputs is not None
        self._resolve(inputs, origin)
        image = self._resolved["screen"]
        return image if linear else self._finish("screen", image, kind)

    def bands(self, dtype: Any = None, linear: bool = False) -> Iterator[tuple[int, np.ndarray]]:
        """The screen of the current frame as horizontal bands, top first: (first row, rows).

        A poster never needs the whole picture in memory: each band is one row of tiles (or the
        whole screen when the lab is not tiled). `linear`: float32 linear light (for EXR).
        """
        kind = None if dtype is None else np.dtype(dtype)
        if self.tile is None:
            yield 0, self.read_linear("screen") if linear else self.read("screen", dtype)
            return
        if self._last_inputs is None:
            self.step()
        w, h = self._full
        tw, th = self.tile
        for top in range(0, h, th):
            rows = min(th, h - top)
            band: np.ndarray | None = None
            for left in range(0, w, tw):
                cols = min(tw, w - left)
                image = self._tile_image((float(left), float(h - top - th)), kind, linear)
                if band is None:
                    band = np.empty((rows, w, 4), image.dtype)
                band[:, left : left + cols] = image[:rows, :cols]
            assert band is not None
            yield top, band

    def read_linear(self, target: str = "screen") -> np.ndarray:
        """The target as float32 linear light: 8-bit targets decoded from sRGB, float targets as they are."""
        from ..base.color import decode_8bit

        self.read_check(target)
        if self.tile is not None:
            self._only_screen(target)
            return np.concatenate([band for _, band in self.bands(linear=True)])
        if self.multisample and self._is_2d(target):
            self._ensure(target)
            return np.array(self._resolved[target])
        image = self.read(target)
        return decode_8bit(image) if image.dtype == np.uint8 else image

    def _only_screen(self, target: str) -> None:
        if target != "screen":
            raise UsageError(
                f"target '{target}': a tiled render ({self._full[0]}x{self._full[1]} in "
                f"{self.tile[0]}x{self.tile[1]} tiles) reads only the screen"  # type: ignore[index]
            )

    def _ensure(self, target: str) -> None:
        """A multi-sample frame's average of `target` (rendering the frame's samples again if needed)."""
        if self._last_inputs is None:
            self.step()
        if target not in self._resolved:
            self.averaged.add(target)
            assert self._last_inputs is not None
            self._resolve(self._last_inputs)

    # ---------------------------------------------------------------- parameters

    def set(self, **values: Any) -> "Lab":
        """Set parameters for the next frame: `lab.set(coverage=0.7, sun_dir=(0, 0.6, 0.8))`.

        Each value is checked against the scene (type, number of components, range); a string is
        parsed like `--set`. Unknown names raise SceneError with the closest declared name.
        """
        checked = {name: self.scene.check_param(name, value) for name, value in values.items()}
        self._overrides.update(checked)
        self.params.update(checked)
        self.executor.set_params(checked)
        return self

    def apply_preset(self, name: str | None) -> "Lab":
        """Parameters from a preset of the scene (None: the defaults); values set with `set()` are dropped."""
        values = self.scene.param_values(name)
        self._preset, self._overrides = name, {}
        self.params = dict(values)
        self.executor.set_params(values)
        return self

    # ---------------------------------------------------------------- time and frames

    @property
    def size(self) -> tuple[int, int]:
        return self._full if self.tile is not None else self.plan.size

    @property
    def time(self) -> float:
        """Time of the frame `read()` shows (the last one rendered), or of the first frame before any."""
        return self.start + max(self.frame - 1, 0) / self.fps

    def goto(self, frame: int) -> "Lab":
        """Make `frame` the next frame to render (its time follows: start + frame / fps)."""
        if int(frame) != frame or frame < 0:
            raise UsageError(f"goto: expected a frame number of 0 or more, found {frame!r}")
        self.frame = int(frame)
        return self

    def reset(self) -> "Lab":
        """Start over: the next frame is frame 0 and the feedback buffers (every target a per-frame pass
        writes) are as before the first frame: zero, or their file's contents. `once` bakes are kept."""
        self.executor.reset_state()
        self.frame = 0
        return self

    def resize(self, size: tuple[int, int]) -> "Lab":
        """Render at a new size from the next frame on (the targets that follow the size are made anew)."""
        size = _check_size(size)
        if size != self.size:
            self._size = size
            new_plan = self._plan(self.scene)
            self.executor.apply(new_plan, self.params)
            self.plan = new_plan
        return self

    def target_size(self, target: str) -> tuple[int, ...]:
        """The size of a target as made: (w, h), or (w, h, d) for a 3D target."""
        self.read_check(target)
        return self.executor.target_size(target)

    def seek(self, time: float) -> "Lab":
        """Render the next frame at `time` (the frame counter goes on)."""
        self.start = float(time) - self.frame / self.fps
        return self

    def step(self, n: int = 1) -> "Lab":
        """Render `n` fixed-step frames."""
        if int(n) != n or n < 0:
            raise UsageError(f"step: expected a number of frames of 0 or more, found {n!r}")
        for _ in range(int(n)):
            self._frame(offline_inputs(self.start, self.fps, self.frame, self.scene.mouse))
        return self

    def draw(self, inputs: FrameInputs) -> "Lab":
        """Render one frame with inputs of the caller's own (a clock, a camera, the real date).

        With `play_audio`, the track plays in step with these frames' times (the live window)."""
        if self._play_audio and self.audio is not None:
            self._sync_player(inputs.time)
        self._frame(inputs)
        return self

    def _sync_player(self, time: float) -> None:
        if self._player is None:
            from .audio import Player

            try:
                self._player = Player(self.audio)
            except UsageError as err:
                self.log(f"note: {err}; the music texture follows the clock without sound")
                self._play_audio = False
                return
        self._player.sync(time)

    def _frame(self, inputs: FrameInputs) -> None:
        self._last_inputs = inputs
        self._resolved = {}
        if self.tile is not None:
            pass  # a tiled (stateless) frame renders tile by tile when it is read
        elif self.multisample:
            self._resolve(inputs)
        else:
            self._apply_keys(inputs.time)
            self.executor.frame(inputs)
        self.frame = inputs.frame + 1

    def _bake(self, frame: int | None = None, everything: bool = False) -> dict[str, bytes]:
        """Run the `once` bakes not yet run with the inputs of `frame` (default: the next), nothing
        else (the frame counter stays): those whose output does not depend on when they run, or
        `everything`. Returns the texels of the former (Executor.baked; nothing with `everything`): the render farm's caller
        bakes them once and ships them, so its workers skip those bakes; a worker then bakes the
        rest at the frame a local render would have baked them at."""
        at = self.frame if frame is None else frame
        inputs = offline_inputs(self.start, self.fps, at, self.scene.mouse)
        self.executor.frame(inputs, bakes="all" if everything else "shippable")
        return {} if everything else self.executor.baked()  # a worker needs no readback

    def _preload(self, texels: dict[str, bytes]) -> set[str]:
        """Take another lab's `_bake()` texels for the same targets (Executor.preload)."""
        return self.executor.preload(texels)

    def frames(self, n: int, target: str = "screen", dtype: Any = None) -> Iterator[np.ndarray]:
        """Render `n` frames, yielding `read(target, dtype)` after each."""
        self.read_check(target)
        self.averaged.add(target)  # a multi-sample frame averages it as it renders
        for _ in range(int(n)):
            self.step()
            yield self.read(target, dtype)

    # ---------------------------------------------------------------- reading

    def read_check(self, target: str) -> None:
        """Raise SceneError (with a did-you-mean) when the scene has no target `target`."""
        if target not in self.plan.targets:
            names = list(self.plan.targets)
            raise SceneError(f"no target '{target}'{closest(target, names)}; targets: {', '.join(names)}")

    def read(self, target: str = "screen", dtype: Any = None) -> np.ndarray:
        """The target's pixels, row 0 at the top: (h, w, 4), or (nz, ny, nx, c) for a 3D target.

        dtype None: uint8 for 8-bit targets, float32 for float ones; "float32": values in [0, 1] for
        8-bit targets; "uint8": float targets clipped to [0, 1] and rounded. Renders the first
        frame if none was rendered yet.
        """
        self.read_check(target)
        if self._last_inputs is None and self.executor.frame_count == 0:
            self.step()
        kind = None if dtype is None else np.dtype(dtype)
        if kind is not None and kind not in (np.dtype("uint8"), np.dtype("float32")):
            raise UsageError(f"read: dtype must be uint8 or float32, found {dtype!r}")
        if self.tile is not None:
            self._only_screen(target)
            return np.concatenate([band for _, band in self.bands(dtype)])
        if self.multisample and self._is_2d(target):
            self._ensure(target)
            return self._finish(target, self._resolved[target], kind)
        image = self.executor.read(target, as_float=kind == np.dtype("float32"))
        if kind == np.dtype("uint8") and image.dtype != np.uint8:
            image = np.clip(np.rint(image * 255.0), 0, 255).astype("u1")
        return image

    def image(self, target: str = "screen") -> Any:
        """The target as a PIL image (RGBA, 8 bits)."""
        from PIL import Image

        return Image.fromarray(self.read(target, "uint8"), "RGBA")

    def _repr_png_(self) -> bytes:
        import io

        buffer = io.BytesIO()
        self.image().save(buffer, format="PNG")
        return buffer.getvalue()

    def animate(self, seconds: float = 4.0, fps: float | None = None, format: str | None = None) -> Any:
        """`seconds` of fixed-step frames as an `Animation` that shows inline in Jupyter (MP4 through
        imageio-ffmpeg, GIF without it; `format` forces "mp4" or "gif"), with `save(path)`.

        Frame i is at the next frame's time plus i / fps (default fps: the lab's), iFrame counting on
        from the lab's frame; afterwards the lab goes on from the end of the clip.
        """
        from .offline import animate

        return animate(self, seconds, fps, format)

    # ---------------------------------------------------------------- reloading

    @property
    def errors(self) -> list[str]:
        """Current problems: a scene file that does not load, programs that do not compile, bad files."""
        out = [self.scene_error] if self.scene_error else []
        return out + [text for _, text in sorted(self.executor.errors.items(), key=lambda kv: (kv[0] < 0, kv[0]))]

    @property
    def dependencies(self) -> set[Path]:
        return self.plan.dependencies

    def reload(self) -> list[str]:
        """Plan again from the files on disk and apply what changed; never raises for a bad save.

        Returns `errors`. A scene file that does not load keeps the last good scene; a program that
        does not compile keeps its last good program; a texture or mesh that does not load keeps its
        last good contents.
        """
        self.reloads += 1
        scene = self.scene
        try:
            scene = self._load(again=True)
            self.scene_error = None
        except ShaderlabError as err:
            self.scene_error = str(err)
        params = self._values(scene)
        try:
            new_plan = self._plan(scene)
            self.executor.apply(new_plan, params)
        except ShaderlabError as err:  # a target of the new scene cannot be made: the old one stays
            self.scene_error = str(err)
            return self.errors
        self.scene, self.plan, self.params = scene, new_plan, params
        return self.errors

    def poll(self) -> set[Path]:
        """Check the files the lab read; reload when one changed. Returns the changed paths.

        New errors (and their end: "ok: all programs compiled") and missing files go to `log`.
        """
        if self._watcher is None:
            self._watcher = Watcher(self.dependencies)
        changed = self._watcher.poll()
        missing = set(self._watcher.missing)
        new_missing = missing - self._missing
        self._missing = missing
        for path in sorted(new_missing):
            self.log(f"warning: {display_path(path)} is missing; keeping the last good version")
        if changed:
            self.reload()
            self._watcher.watch(self.dependencies)
            text = "\n".join(self.errors)
            if text and text != self._reported:
                self.log(text)
            elif not text and self._reported:
                self.log("ok: all programs compiled")
            self._reported = text
        return changed

    # ---------------------------------------------------------------- description

    def info(self) -> dict[str, Any]:
        """What `shaderlab info` prints, as data, with this lab's size, parameter values, time and errors."""
        data = self.scene.info(self.size)
        data["values"] = dict(self.params)
        data.update(ssaa=self.ssaa, shutter=self.shutter, motion_samples=self.motion_samples, tile=self.tile)
        data.update(
            time=self.time,
            frame=self.frame,
            fps=self.fps,
            errors=self.errors,
            renderer=self.ctx.info.get("GL_RENDERER", ""),
        )
        return data

    def __repr__(self) -> str:
        return (
            f"<shaderlab.Lab '{self.scene.name}' {self.size[0]}x{self.size[1]} frame {self.frame} "
            f"t={self.time:g}s{' errors' if self.errors else ''}>"
        )

    # ---------------------------------------------------------------- lifetime

    def close(self) -> None:
        """Release every GL object of the lab (the context itself stays), and stop any sound."""
        for stream in (self._player, self._live_audio):
            if stream is not None and hasattr(stream, "close"):
                stream.close()
        self._player = None
        self.executor.release()

    def __enter__(self) -> "Lab":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


POSTER_PIXELS = 4096 * 4096
"""Above this many pixels (or the driver's GL_MAX_TEXTURE_SIZE) a stateless scene renders in tiles."""
POSTER_TILE = 1024


def _whole(value: Any, name: str, low: int, high: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or value != int(value)
        or not low <= value <= high
    ):
        raise UsageError(f"{name}: expected a whole number from {low} to {high}, found {value!r}")
    return int(value)


def _shutter(value: Any) -> float:
    try:
        shutter = float(value)
    except (TypeError, ValueError):
        shutter = -1.0
    if not (0.0 <= shutter < float("inf")):
        raise UsageError(
            f"shutter: expected a fraction of a frame of 0 or more (0.5 = a 180 degree shutter), found {value!r}"
        )
    return shutter


def sample_offsets(n: int) -> list[tuple[float, float]]:
    """The n x n sub-pixel sample positions, relative to the pixel centre, in [-0.5, 0.5).

    A rotated grid: sample (i, j) sits at ((n i + j + 0.5) / n^2, (n j + n - 1 - i + 0.5) / n^2) in
    the pixel, so every one of the n x n cells holds one sample and every one of the n^2 columns and
    rows too (n-rooks); n = 2 is the classic RGSS pattern.
    """
    return [
        ((n * i + j + 0.5) / (n * n) - 0.5, (n * j + (n - 1 - i) + 0.5) / (n * n) - 0.5)
        for j in range(n)
        for i in range(n)
    ]


def shutter_times(shutter_seconds: float, samples: int) -> list[float]:
    """Time offsets of the motion samples: the midpoints of `samples` equal parts of the open shutter."""
    return [shutter_seconds * (k + 0.5) / samples for k in range(samples)] if shutter_seconds > 0 else [0.0]


def _sample_pattern(ssaa: int, shutter_seconds: float, motion: int) -> list[tuple[float, tuple[float, float]]]:
    offsets = sample_offsets(ssaa) if ssaa > 1 else [(0.0, 0.0)]
    return [(dt, offset) for dt in shutter_times(shutter_seconds, motion) for offset in offsets]


def with_keyframes(scene: Scene, keyframes: Mapping[str, Any]) -> Scene:
    """The scene with parameters keyed in time: `{name: "0:0.3,4:0.8"}` or `{name: [(0, 0.3), (4, 0.8)]}`."""
    from ..scene.keys import keys_from_python, parse_keys_text

    params = dict(scene.params)
    for name, value in keyframes.items():
        param = params.get(name)
        if param is None:
            scene.check_param(name, 0)  # raises, with the did-you-mean
            continue
        where = f"keyframes '{name}'"
        if isinstance(value, str):
            try:
                mode = "step" if param.type == "bool" else "linear"
                keys = parse_keys_text(value, param.parse, param.components, where, mode)
            except UsageError as err:
                raise SceneError(str(err)) from None
        else:
            keys = keys_from_python(value, param.coerce, param.components, where)
        params[name] = replace(param, keys=keys)
    return replace(scene, params=params)


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


def _fits(param: Param, value: Any) -> bool:
    try:
        param.coerce(value, "")
        return True
    except SceneError:
        return False


def _mouse(mouse: Any) -> tuple[float, float, float, float]:
    if mouse is None:
        return (0.0, 0.0, 0.0, 0.0)
    try:
        values = [float(v) for v in mouse]
    except (TypeError, ValueError):
        values = []
    if len(values) not in (2, 4):
        raise UsageError(f"mouse: expected (x, y) or (x, y, click_x, click_y) in pixels, found {mouse!r}")
    if len(values) == 2:
        values += values
    return (values[0], values[1], values[2], values[3])


def _keys(keys: Any) -> tuple[int, ...] | None:
    if keys is None:
        return None
    from ..scene.keyboard import key_codes

    return key_codes([keys] if isinstance(keys, (str, int)) else list(keys), "keys")


def _defines(defines: Any) -> tuple[tuple[str, str], ...]:
    if not defines:
        return ()
    items = defines.items() if isinstance(defines, Mapping) else defines
    out = []
    for item in items:
        name, value = (item, "") if isinstance(item, str) else item
        if isinstance(value, bool):
            value = "1" if value else "0"
        out.append((str(name), str(value)))
    return tuple(out)


def open_lab(scene: str | Path | Scene, **options: Any) -> Lab:
    """`shaderlab.open`: a `Lab` for the scene (use it in a `with` block, or call `close()`)."""
    return Lab(scene, **options)


def render(
    scene: str | Path | Scene,
    *,
    size: tuple[int, int] | None = None,
    time: float = 0.0,
    frames: int | None = None,
    fps: float | None = None,
    params: Mapping[str, Any] | None = None,
    preset: str | None = None,
    defines: Any = None,
    textures: Mapping[str, str | Path] | None = None,
    camera: Mapping[str, Any] | None = None,
    target: str = "screen",
    mouse: tuple[float, ...] | None = None,
    keys: Any = None,
    alpha: bool | None = None,
    cubemaps: Mapping[str, Any] | None = None,
    dtype: Any = None,
    include_dirs: list[str] | tuple[str, ...] = (),
    ctx: Any = None,
    ssaa: int = 1,
    shutter: float = 0.0,
    motion_samples: int | None = None,
    tile: tuple[int, int] | None = None,
    keyframes: Mapping[str, Any] | None = None,
    audio: str | Path | None = None,
    audio_channel: int | str = 0,
) -> np.ndarray:
    """Render `frames` fixed-step frames (default: the scene's own count) and return `target`.

    The same pixels, bit for bit, as `shaderlab render` with the same options.
    """
    with Lab(
        scene,
        size=size,
        time=time,
        fps=fps,
        params=params,
        preset=preset,
        defines=defines,
        textures=textures,
        camera=camera,
        mouse=mouse,
        keys=keys,
        alpha=alpha,
        cubemaps=cubemaps,
        include_dirs=include_dirs,
        ctx=ctx,
        watch=False,
        ssaa=ssaa,
        shutter=shutter,
        motion_samples=motion_samples,
        tile=tile,
        keyframes=keyframes,
        audio=audio,
        audio_channel=audio_channel,
    ) as lab:
        lab.read_check(target)
        count = lab.scene.frames if frames is None else frames
        if int(count) != count or count < 1:
            raise UsageError(f"frames: expected a whole number of at least 1, found {frames!r}")
        lab.averaged = {target}
        lab.step(int(count))
        return lab.read(target, dtype)
