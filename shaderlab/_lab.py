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

from ._errors import CompileError, SceneError, ShaderlabError, UsageError, closest
from ._executor import Executor
from ._plan import Plan, plan
from ._scene import Camera, Param, Scene, display_path, load_scene
from ._uniforms import FIXED_DATE, FrameInputs
from ._watch import Watcher

__all__ = ["Lab", "open_lab", "render", "headless", "camera_override", "CAMERA_KEYS", "offline_inputs"]

CAMERA_KEYS = ("position", "target", "up", "fov", "near", "far")
_shared_context: Any = None


def headless() -> Any:
    """The process's shared headless OpenGL context (EGL), made on first use."""
    global _shared_context
    if _shared_context is None:
        from ._context import headless_context

        _shared_context = headless_context()
    return _shared_context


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
    ):
        self._source = scene
        self._size = _check_size(size)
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
        self.executor = Executor(self.ctx)
        self.plan: Plan = self._plan(self.scene)
        try:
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
                from ._scene import single_file_params

                scene = replace(scene, params=single_file_params(scene, self.include_dirs))
        else:
            scene = load_scene(str(source), self.include_dirs)
        if self._textures:
            scene = scene.with_textures(self._textures)
        if self._cubemaps:
            from ._channels import add_cube_channels

            scene = add_cube_channels(scene, self._cubemaps)
        if self._camera:
            scene = replace(scene, camera=camera_override(scene.camera, self._camera))
        changes = {k: v for k, v in self._inputs.items() if v is not None}
        return replace(scene, **changes) if changes else scene

    def _values(self, scene: Scene) -> dict[str, Any]:
        values = scene.param_values(self._preset)
        for name, value in self._overrides.items():
            if name in scene.params and _fits(scene.params[name], value):  # a parameter may change type
                values[name] = value
        return values

    def _plan(self, scene: Scene) -> Plan:
        return plan(scene, self._size, defines=self.defines, include_dirs=self.include_dirs)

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
        return self.plan.size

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
        """Render one frame with inputs of the caller's own (a clock, a camera, the real date)."""
        self._frame(inputs)
        return self

    def _frame(self, inputs: FrameInputs) -> None:
        self.executor.frame(inputs)
        self.frame = inputs.frame + 1

    def frames(self, n: int, target: str = "screen", dtype: Any = None) -> Iterator[np.ndarray]:
        """Render `n` frames, yielding `read(target, dtype)` after each."""
        self.read_check(target)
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
        if self.frame == 0 and self.executor.frame_count == 0:
            self.step()
        kind = None if dtype is None else np.dtype(dtype)
        if kind is not None and kind not in (np.dtype("uint8"), np.dtype("float32")):
            raise UsageError(f"read: dtype must be uint8 or float32, found {dtype!r}")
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
        from ._video import animate

        return animate(self, seconds, fps, format)

    def view(self, **options: Any) -> Any:
        """A live notebook view of this lab (`shaderlab.notebook.view`); needs the `notebook` extra."""
        from .notebook import view

        return view(self, **options)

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
        """Release every GL object of the lab (the context itself stays)."""
        self.executor.release()

    def __enter__(self) -> "Lab":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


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
    from ._keyboard import key_codes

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
    ) as lab:
        lab.read_check(target)
        count = lab.scene.frames if frames is None else frames
        if int(count) != count or count < 1:
            raise UsageError(f"frames: expected a whole number of at least 1, found {frames!r}")
        lab.step(int(count))
        return lab.read(target, dtype)
