"""The one frame loop: a `Lab` is a scene running on a GL context, frame by frame.

`shaderlab.open()` makes one, `shaderlab.render()` runs one for a few frames and reads a target.
Every command (render, watch, sweep, gallery, bench, live) and the notebook view drive frames
through a Lab, so the same options always give the same pixels, whoever asks.

A Lab takes its options as one `RenderOptions` (or its fields as keywords), loads the scene (name,
path or `Scene`), applies textures, camera overrides, the preset and parameter values (each
checked against the scene: an unknown name or a wrong type is a `SceneError` with a
did-you-mean), plans it (`_plan`, no GL) and hands the plan to its `executor` (GL). Time is
fixed-step unless the caller draws with its own clock: frame i is at `start + i / fps` with
`iFrame = i` and the fixed offline `iDate`. `reload()` plans again from the files on disk;
whatever did not change is reused, and a broken save keeps the last good state.

This module is the frame loop; loading and reloading are in reload.py, reading back in
reading.py, supersampling, motion blur and tiles in multisample.py.
"""

from __future__ import annotations

import builtins
import math
import sys
import weakref
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping

from ..base.errors import CompileError, UsageError, closest
from ..base.uniforms import FrameInputs
from ..base.watch import Watcher
from ..gl.executor import Executor
from ..planning.plan import Plan
from ..scene.model import Scene
from .debugging import Debugging
from .inputs import offline_inputs
from .multisample import _sample_pattern, sample_offsets, shutter_times
from .options import CAMERA_KEYS, LAB_KEYWORDS, RenderOptions, camera_override, camera_value, check_size, split_keywords
from .reading import Reading
from .reload import Reloading, with_keyframes
from .snapshot import Snapshots

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


_camera_value = camera_value  # the command line checks --camera with it

__all__ = [
    "Lab",
    "open_lab",
    "render",
    "headless",
    "camera_override",
    "CAMERA_KEYS",
    "RenderOptions",
    "with_keyframes",
    "sample_offsets",
    "shutter_times",
]

_shared_context: Any = None


def headless() -> Any:
    """The process's shared headless OpenGL context (EGL, OSMesa, CGL, ...: `_context`), made on first use."""
    global _shared_context
    if _shared_context is None:
        from ..gl.context import headless_context

        _shared_context = headless_context()
    return _shared_context


class Lab(Reloading, Reading, Debugging, Snapshots):
    """A scene running on a GL context, one frame at a time. Use `shaderlab.open()` to make one.

    `strict=True`: a program that does not compile when the lab opens raises CompileError.
    `strict=False`: it draws magenta and the error is in `lab.errors` (live views). Either way,
    `reload()` never raises for a bad save: the last good state stays and `errors` says why.
    """

    def __init__(
        self,
        scene: str | Path | Scene,
        options: RenderOptions | None = None,
        *,
        ctx: Any = None,
        strict: bool = True,
        log: Callable[[str], None] | None = None,
        watch: bool = True,
        play_audio: bool = False,
        executor: Executor | None = None,
        **keywords: Any,
    ):
        """`options` (a RenderOptions), or its fields as keywords (keywords given with `options`
        replace those fields); `ctx` the GL context (default: the shared headless one)."""
        audio = keywords.get("audio")
        self._live_audio: Any = None  # a live source (the input device): anything with music_texture()
        if audio is not None and callable(getattr(audio, "music_texture", None)):
            self._live_audio = keywords.pop("audio")
        self.options = _options(options, keywords)
        options = self.options
        self._source = scene
        self.audio = None  # the decoded track (a file)
        self._audio_channel: int | str = options.audio_channel
        self._play_audio = play_audio
        self._player: Any = None
        self._music_name = ""  # the target that holds the music texture (set when the scene loads)
        if options.audio == "mic":
            from .audio import LiveInput

            self._live_audio = LiveInput()
        elif options.audio is not None:
            from .audio import load_track

            self.audio = load_track(options.audio)
        self._size = options.size
        self.ssaa = options.ssaa
        self.shutter = options.shutter
        self.motion_samples = options.renders_per_frame
        self._keyframes = dict(options.keyframes)
        self.include_dirs = options.include_dirs
        self.defines = options.defines
        self._textures = dict(options.textures)
        self._camera = dict(options.camera)
        self._preset = options.preset
        self._overrides: dict[str, Any] = {}
        self._inputs = dict(mouse=options.mouse, keys=options.keys, alpha=options.alpha)
        self._cubemaps = {k: [Path(f) for f in v] for k, v in options.cubemaps.items()}
        self.start = options.time
        self._sought: float | None = None  # the time seek() gave, until the next frame renders
        self.frame = 0  # frames rendered so far; the next one is frame `frame`
        self.scene_error: str | None = None
        self.reloads = 0  # how many times reload() ran
        self.log = log if log is not None else _stderr
        self.scene = self._load()
        for name, value in options.params.items():  # checked before any GL work
            self._overrides[name] = self.scene.check_param(name, value)
        self.params = self._values(self.scene)
        self.fps = options.fps if options.fps is not None else self.scene.fps
        if not self.fps > 0:
            raise UsageError(f"fps: expected a number greater than 0, found {self.fps!r}")
        self.ctx = ctx if ctx is not None else headless()
        self._samples = _sample_pattern(self.ssaa, self.shutter / self.fps, self.motion_samples)
        self.averaged: set[str] = {"screen"}  # the targets a multi-sample frame averages (more on first read)
        self._resolved: dict[str, np.ndarray] = {}
        self._last_inputs: FrameInputs | None = None
        requested = self._size or self.scene.size
        self._full = (int(requested[0]), int(requested[1]))
        self.tile = self._tiling(options.tile)
        if self.tile is not None:
            self._size = self.tile
        self.executor = executor if executor is not None else Executor(self.ctx)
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
        self._reported = "\n".join(self.errors)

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
        """Time of the frame `read()` shows (the last one rendered), or of the first frame before any;
        right after `seek(t)`, t (the next frame's time)."""
        if self._sought is not None:
            return self._sought
        return self.start + max(self.frame - 1, 0) / self.fps

    def goto(self, frame: int) -> "Lab":
        """Make `frame` the next frame to render (its time follows: start + frame / fps)."""
        if int(frame) != frame or frame < 0:
            raise UsageError(f"goto: expected a frame number of 0 or more, found {frame!r}")
        self.frame = int(frame)
        self._sought = None
        return self

    def reset(self) -> "Lab":
        """Start over: the next frame is frame 0 and the feedback buffers (every target a per-frame pass
        writes) are as before the first frame: zero, or their file's contents. `once` bakes are kept.
        Frame 0 is at the lab's start time (`options.time`) again, whatever `seek()` moved."""
        self.executor.reset_state()
        self.frame = 0
        self.start = self.options.time
        self._sought = None
        return self

    def resize(self, size: tuple[int, int]) -> "Lab":
        """Render at a new size from the next frame on (the targets that follow the size are made anew)."""
        checked = check_size(size)
        if checked != self.size:
            self._size = checked
            new_plan = self._plan(self.scene)
            self.executor.apply(new_plan, self.params)
            self.plan = new_plan
        return self

    def seek(self, time: float) -> "Lab":
        """Render the next frame at `time` (the frame counter goes on); `reset()` goes back to the start."""
        try:
            sought = float(time)
        except (TypeError, ValueError):
            sought = math.nan
        if isinstance(time, (bool, str)) or not math.isfinite(sought):
            raise UsageError(f"seek: expected a finite number of seconds, found {time!r}")
        self.start = sought - self.frame / self.fps
        self._sought = sought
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
        self._sought = None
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

    def _preload(self, texels: dict[str, bytes]) -> builtins.set[str]:
        """Take another lab's `_bake()` texels for the same targets (Executor.preload)."""
        return self.executor.preload(texels)

    # ---------------------------------------------------------------- reading

    def animate(self, seconds: float = 4.0, fps: float | None = None, format: str | None = None) -> Any:
        """`seconds` of fixed-step frames as an `Animation` that shows inline in Jupyter (MP4 through
        imageio-ffmpeg, GIF without it; `format` forces "mp4" or "gif"), with `save(path)`.

        Frame i is at the next frame's time plus i / fps (default fps: the lab's), iFrame counting on
        from the lab's frame; afterwards the lab goes on from the end of the clip.
        """
        from .offline import animate

        return animate(self, seconds, fps, format)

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
        self.__class__ = ClosedLab  # every public member now says the lab is closed

    def __enter__(self) -> "Lab":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class ClosedLab(Lab):
    """What a Lab becomes on `close()`: its GL objects are gone, so every public member raises one
    UsageError saying so (closing again does nothing)."""

    def __getattribute__(self, name: str) -> Any:
        if name.startswith("_") or name == "close":
            return object.__getattribute__(self, name)
        scene = object.__getattribute__(self, "__dict__").get("scene")
        which = f" of scene '{scene.name}'" if scene is not None else ""
        raise UsageError(f"the lab{which} is closed (close() released it); open a new one: shaderlab.open(...)")

    def close(self) -> None:
        """Nothing: the lab is closed already."""

    def __repr__(self) -> str:
        scene = object.__getattribute__(self, "__dict__").get("scene")
        return f"<shaderlab.Lab '{scene.name if scene is not None else '?'}' closed>"


def _stderr(message: str) -> None:
    print(message, file=sys.stderr)


def _options(options: RenderOptions | None, keywords: Mapping[str, Any]) -> RenderOptions:
    """`options` with `keywords` (RenderOptions fields) replacing its fields; an unknown keyword is a UsageError."""
    fields, unknown = split_keywords(keywords)
    if unknown:
        name = next(iter(unknown))
        valid = (*RenderOptions.names(), *LAB_KEYWORDS)
        raise UsageError(f"unknown option '{name}'{closest(name, valid)}; options: {', '.join(valid)}")
    if options is None:
        return RenderOptions(**fields)
    if not isinstance(options, RenderOptions):
        raise UsageError(f"options: expected a shaderlab.RenderOptions, found {type(options).__name__}")
    return options.replace(**fields) if fields else options


def open_lab(scene: str | Path | Scene, options: RenderOptions | None = None, **keywords: Any) -> Lab:
    """`shaderlab.open`: a `Lab` for the scene (use it in a `with` block, or call `close()`).

    `options` a RenderOptions, or its fields as keywords; also `ctx`, `strict`, `log`, `watch`."""
    return Lab(scene, options, **keywords)


def render(
    scene: str | Path | Scene,
    options: RenderOptions | None = None,
    *,
    target: str = "screen",
    dtype: Any = None,
    ctx: Any = None,
    **keywords: Any,
) -> np.ndarray:
    """Render `options.frames` fixed-step frames (default: the scene's own count) and return `target`.

    `options` a RenderOptions, or its fields as keywords (`size`, `time`, `frames`, `params`, ...).
    The same pixels, bit for bit, as `shaderlab render` with the same options.
    """
    ctx = ctx if ctx is not None else headless()
    lab = Lab(scene, options, ctx=ctx, watch=False, executor=_warm_executor(ctx), **keywords)
    kept = False
    try:
        lab.read_check(target)
        count = lab.scene.frames if lab.options.frames is None else lab.options.frames
        lab.averaged = {target}
        lab.step(int(count))
        image = lab.read(target, dtype)
        _WARM[ctx] = lab.executor  # the next call on this context starts from its programs and targets
        kept = True
        return image
    finally:
        if kept:
            lab.executor = Executor(ctx)  # an empty one for close() to release
        lab.close()


_WARM: weakref.WeakKeyDictionary[Any, Executor] = weakref.WeakKeyDictionary()
"""Per context, the executor the last `render()` call left: its compiled programs and its targets
are what the next call on that context most likely wants again. It goes with its context."""


def _warm_executor(ctx: Any) -> Executor | None:
    executor = _WARM.pop(ctx, None)
    if executor is not None:
        executor.fresh()
    return executor
