"""`shaderlab live`: the scene in a glfw window, with hot reload, mouse/keyboard control and views
into the frame.

Keys: Space pause, Left/Right step one frame while paused, R reset time and feedback buffers,
B reset the feedback buffers only, S screenshot PNG, Tab parameter panel, T / Shift+T show the next /
previous target, F front/back of a ping-pong target, C channel (rgb, r, g, b, a), +/- exposure,
[ and ] slice of a 3D target, N highlight NaN/Inf, I (held) pixel inspector, Esc quit.
The mouse drives iMouse (Shadertoy convention) and a left drag orbits the camera of scenes that
have one; the wheel zooms. The scene renders into its own `screen` target exactly as headless; the
window shows that texture (or another target), so a screenshot equals the headless frame.
Resizing the window renders at the new size. `--record FILE` writes what the user did as a session
that `shaderlab render --replay FILE` renders offline (`_session`).
"""

from __future__ import annotations

import datetime
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, cast

from ..base.errors import RenderError
from ..base.uniforms import FrameInputs
from ..gl.context import Window, cursor_to_pixels
from ..lab.lab import Lab
from ..lab.pointer import Pointer
from ..lab.session import Recorder, live_camera
from ..lab.timer import ClockTimer, FixedTimer
from ..outputs.files import write_png
from .probe import CHANNELS, format_probe

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np

if TYPE_CHECKING:
    from ..planning.camera import CameraState
    from ..scene.model import Scene
    from .panel import Panel

__all__ = ["run_live", "LiveApp", "FrameLimiter", "ViewState", "CHANNELS"]

_VIEW_VERTEX = """#version 330 core
out vec2 vUV;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUV = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""

# Nearest texels (texelFetch): at 1:1 the screen is copied exactly, and a NaN is never blended into its
# neighbours. A window shows no transparency: alpha is 1.
_VIEW_FRAGMENT = """#version 330 core
in vec2 vUV;
uniform sampler2D image;
uniform sampler3D volume;
uniform int volume_mode;  // 1: show the slice `depth` of the 3D target
uniform float depth;      // 3D: slice in [0, 1]
uniform float gain;       // 2^exposure
uniform int channel;      // -1: rgb, 0..3: that channel as grey
uniform int highlight;    // 1: NaN cyan, +-Inf yellow
out vec4 color;
void main() {
    vec4 v;
    if (volume_mode == 1) {
        ivec3 n = textureSize(volume, 0);
        ivec3 p = clamp(ivec3(vec3(vUV, depth) * vec3(n)), ivec3(0), n - 1);
        v = texelFetch(volume, p, 0);
    } else {
        ivec2 n = textureSize(image, 0);
        v = texelFetch(image, clamp(ivec2(vUV * vec2(n)), ivec2(0), n - 1), 0);
    }
    vec3 rgb = channel < 0 ? v.rgb : vec3(v[channel]);
    color = vec4(rgb * gain, 1.0);
    if (highlight == 1) {
        if (any(isnan(v))) color = vec4(0.0, 1.0, 1.0, 1.0);
        else if (any(isinf(v))) color = vec4(1.0, 1.0, 0.0, 1.0);
    }
}
"""

NAN_COLOUR = (0, 255, 255)
INF_COLOUR = (255, 255, 0)


class FrameLimiter:
    """Sleeps so that frames start at most `max_fps` times a second (None or 0: no limit)."""

    def __init__(
        self,
        max_fps: float | None,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.max_fps = max_fps
        self.clock, self.sleep = clock, sleep
        self._next: float | None = None

    def wait(self, max_fps: float | None = None) -> float:
        """Wait until the next frame may start; returns the seconds slept."""
        fps = max_fps or self.max_fps
        if not fps:
            self._next = None
            return 0.0
        now = self.clock()
        period = 1.0 / fps
        slept = 0.0
        if self._next is not None and now < self._next:
            slept = self._next - now
            self.sleep(slept)
            now = self._next
        # a late frame starts the schedule again instead of rushing to catch up
        self._next = (self._next + period) if self._next is not None and self._next >= now - period else now + period
        return slept


class ViewState:
    """What the window shows: a target (screen by default), which buffer, channel, exposure, slice."""

    def __init__(self) -> None:
        self.target = "screen"
        self.back = False  # ping-pong: the previous frame's buffer
        self.channel = -1  # index into CHANNELS minus one
        self.exposure = 0.0  # stops: the shown value is multiplied by 2^exposure
        self.depth = 0.5  # 3D targets: slice in [0, 1]
        self.highlight = False  # NaN/Inf in a contrasting colour
        self.inspecting = False  # I held, or inspector mode
        self.inspector_mode = False  # clicks inspect instead of orbiting

    @property
    def default(self) -> bool:
        return (self.target, self.back, self.channel, self.exposure, self.highlight) == (
            "screen",
            False,
            -1,
            0.0,
            False,
        )


class LiveApp:
    def __init__(
        self,
        options: dict[str, Any],
        fixed_fps: float | None = None,
        visible: bool = True,
        panel: bool = True,
        show_panel: bool = False,
        vsync: bool = True,
        max_fps: float | None = None,
        record: str | Path | None = None,
        quiet: bool = False,
    ):
        """`options`: the keyword arguments of `shaderlab.open` (scene, size, params, preset, ...).
        `quiet`: do not print what was written (screenshots, the session file)."""
        from ..scene.loaders import load_scene

        scene = options["scene"]
        if not hasattr(scene, "size"):
            scene = load_scene(scene, tuple(options.get("include_dirs", ())))
        size = options.get("size") or scene.size
        self.options = {**options, "size": size}
        self.window = _open_window(f"shaderlab - {scene.title}", size, visible)
        glfw = self.window.glfw
        self.glfw = glfw
        glfw.swap_interval(1 if vsync else 0)  # vsync: a live window never draws faster than the display
        ctx = self.window.ctx
        self.ctx = ctx
        self.lab = Lab(**self.options, ctx=ctx, strict=False)
        for text in self.lab.errors:
            print(text, file=sys.stderr)
        self.view_program = ctx.program(vertex_shader=_VIEW_VERTEX, fragment_shader=_VIEW_FRAGMENT)
        self.view_vao = ctx.vertex_array(self.view_program, [])
        self._empty_volume = ctx.texture3d((1, 1, 1), 4, bytes(4))
        self.view = ViewState()
        self.timer = FixedTimer(fixed_fps) if fixed_fps else ClockTimer()
        self.fixed = fixed_fps is not None
        self.limiter = FrameLimiter(max_fps)
        self.visible = visible
        self.quiet = quiet
        self.frame = 0
        self.pointer = Pointer()  # iMouse and the orbit, shared with the notebook view
        self.keys_down: set[int] = set()  # JavaScript key codes, for Shadertoy's keyboard texture
        self.last_poll = 0.0
        self.frame_ms = 0.0
        self.cursor = (0.0, 0.0)  # window coordinates, row 0 at the top
        self.probe: dict[str, Any] | None = None  # the inspected texel, while inspecting
        self._pending_reset = False
        self._fb_size = self.window.framebuffer_size
        # callables drawn after the scene (the parameter panel hooks in here)
        self.overlays: list[Callable[[LiveApp], None]] = []
        self.recorder: Recorder | None = None
        self.record_path = Path(record) if record else None
        self._record_start = time.perf_counter()
        if record:
            today = datetime.datetime.now()
            secs = today.hour * 3600 + today.minute * 60 + today.second + today.microsecond / 1e6
            self.recorder = Recorder(
                scene=_scene_argument(self.lab.scene),
                size=self.lab.size,
                fps=float(fixed_fps or self.lab.fps),
                date=(today.year, today.month - 1, today.day, secs),
            )
        glfw.set_key_callback(self.window.handle, self._on_key)
        glfw.set_mouse_button_callback(self.window.handle, self._on_button)
        glfw.set_cursor_pos_callback(self.window.handle, self._on_cursor)
        glfw.set_scroll_callback(self.window.handle, self._on_scroll)
        self.panel = self._attach_panel(show_panel) if panel else None

    def _attach_panel(self, show: bool) -> Panel | None:
        """The ImGui parameter panel (Tab toggles it); None, with a note, without the `live` extra."""
        from ..base.errors import UsageError
        from .panel import Panel

        try:
            return Panel(self, visible=show)
        except UsageError as err:
            print(f"note: {err}", file=sys.stderr)
            return None

    # ---------------------------------------------------------------- input

    def _on_key(self, win: Any, key: int, scancode: int, action: int, mods: int) -> None:
        glfw = self.glfw
        from ..scene.keyboard import glfw_to_js

        code = glfw_to_js(key)
        if code is not None:
            (self.keys_down.add if action in (glfw.PRESS, glfw.REPEAT) else self.keys_down.discard)(code)
        if key == glfw.KEY_I:  # the inspector shows while I is held
            self.view.inspecting = action != glfw.RELEASE or self.view.inspector_mode
            if action == glfw.RELEASE:
                self.probe = None if not self.view.inspector_mode else self.probe
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        timer = self.timer
        shift = bool(mods & glfw.MOD_SHIFT)
        view = self.view
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(win, True)
        elif key == glfw.KEY_SPACE and isinstance(timer, ClockTimer):
            timer.paused = not timer.paused
        elif key in (glfw.KEY_RIGHT, glfw.KEY_LEFT) and isinstance(timer, ClockTimer) and timer.paused:
            timer.step_frames(1 if key == glfw.KEY_RIGHT else -1)
        elif key == glfw.KEY_R:
            self.reset_time()
        elif key == glfw.KEY_B:
            self.reset_buffers()
        elif key == glfw.KEY_S:
            self.save_frame()
        elif key == glfw.KEY_T:
            self.cycle_target(-1 if shift else 1)
        elif key == glfw.KEY_F:
            view.back = not view.back
        elif key == glfw.KEY_C:
            view.channel = (view.channel + 2) % len(CHANNELS) - 1
        elif key in (glfw.KEY_EQUAL, glfw.KEY_KP_ADD):
            view.exposure += 0.5
        elif key in (glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT):
            view.exposure -= 0.5
        elif key == glfw.KEY_0:
            view.exposure = 0.0
        elif key in (glfw.KEY_LEFT_BRACKET, glfw.KEY_RIGHT_BRACKET):
            depth = self.target_depth()
            step = 1.0 / max(depth, 1)
            view.depth = min(max(view.depth + (step if key == glfw.KEY_RIGHT_BRACKET else -step), 0.0), 1.0)
        elif key == glfw.KEY_N:
            view.highlight = not view.highlight

    def _pixel(self) -> tuple[float, float]:
        # screen units over the window size in screen units: a Retina content scale cancels out
        return cursor_to_pixels(self.cursor, self.glfw.get_window_size(self.window.handle), self.lab.size)

    @property
    def pressed(self) -> bool:
        return self.pointer.pressed

    @property
    def mouse(self) -> list[float]:
        return self.pointer.mouse

    @property
    def camera_offset(self) -> tuple[float, float, float]:
        return self.pointer.camera_offset

    def _on_button(self, win: Any, button: int, action: int, mods: int) -> None:
        if button != self.glfw.MOUSE_BUTTON_LEFT:
            return
        if self.view.inspecting and action == self.glfw.PRESS:
            probe = self.inspect()
            if probe is not None:
                print(format_probe(probe), file=sys.stderr)
            return
        if action == self.glfw.PRESS:
            self.pointer.press(*self._pixel())
        else:
            self.pointer.release()

    def _on_cursor(self, win: Any, cx: float, cy: float) -> None:
        self.cursor = (cx, cy)
        self.pointer.move(*self._pixel())

    def _on_scroll(self, win: Any, dx: float, dy: float) -> None:
        self.pointer.wheel(dy)

    # ---------------------------------------------------------------- commands

    def reset_time(self) -> None:
        """R: time and frame back to 0, feedback buffers cleared (Shadertoy's rewind)."""
        if isinstance(self.timer, ClockTimer):
            self.timer.reset()
        self.frame = 0
        self.reset_buffers()

    def reset_buffers(self) -> None:
        """B: every target a per-frame pass writes back to its first-frame contents (time goes on)."""
        self.lab.executor.reset_state()
        self._pending_reset = True

    def save_frame(self) -> Path:
        """S: the scene's own frame at its render size, without the panel drawn over it."""
        path = Path(f"shaderlab-{self.lab.scene.name}-{self.frame:05d}.png")
        write_png(path, self.lab.read("screen", "uint8"))
        print(f"saved {path}", file=sys.stderr)
        return path

    def targets(self) -> list[dict[str, Any]]:
        """The targets a view can show (2D and 3D), with kind, size, format, ping-pong and bytes."""
        return [t for t in self.lab.executor.target_info() if t["kind"] in ("2d", "3d")]

    def show_target(self, name: str) -> None:
        self.lab.read_check(name)
        self.view.target = name
        if not any(t["name"] == name and t["ping_pong"] for t in self.targets()):
            self.view.back = False

    def cycle_target(self, step: int = 1) -> str:
        names = [t["name"] for t in self.targets()]
        current = names.index(self.view.target) if self.view.target in names else 0
        self.show_target(names[(current + step) % len(names)])
        return self.view.target

    def target_depth(self) -> int:
        info = next((t for t in self.targets() if t["name"] == self.view.target), None)
        return int(info["size"][2]) if info is not None and info["kind"] == "3d" else 1

    # ---------------------------------------------------------------- inspector

    def inspect(self) -> dict[str, Any] | None:
        """The texel of the shown target under the cursor: target, x, y (z), value (4 floats), the pass."""
        name = self.view.target if self.view.target in {t["name"] for t in self.targets()} else "screen"
        info = next(t for t in self.targets() if t["name"] == name)
        x, y = self.cursor
        w, h = self.glfw.get_window_size(self.window.handle)
        size = info["size"]
        tx = min(max(int(x * size[0] / max(w, 1)), 0), size[0] - 1)
        ty = min(max(int((h - y) * size[1] / max(h, 1)), 0), size[1] - 1)  # row 0 at the bottom, as gl_FragCoord
        tz = None
        if info["kind"] == "3d":
            tz = min(max(int(self.view.depth * size[2]), 0), size[2] - 1)
        value = self.lab.executor.read_texel(name, tx, ty, tz, back=self.view.back)
        writers = [
            f"pass {p.index + 1} ({', '.join(Path(s).name for s in p.spec.sources)})"
            for p in self.lab.plan.passes
            if name in p.spec.writes
        ]
        self.probe = dict(
            target=name,
            x=tx,
            y=ty,
            z=tz,
            value=value,
            format=info["format"],
            back=self.view.back,
            written_by=writers[-1] if writers else "(no pass writes it)",
        )
        return self.probe

    # ---------------------------------------------------------------- frames

    def _camera(self, t: float) -> CameraState | None:
        state: CameraState | None = live_camera(self.lab.scene.camera, t, self.camera_offset)
        return state

    def _clock(self) -> float:
        if isinstance(self.timer, FixedTimer):
            return max(self.timer.frame, 0) * self.timer.step
        return time.perf_counter() - self._record_start

    def _follow_window_size(self) -> None:
        """A resized window renders at its new size (not a stretched picture); minimised (0x0) waits."""
        fb = cast("tuple[int, int]", tuple(self.window.framebuffer_size))
        if fb == self._fb_size or fb[0] < 1 or fb[1] < 1:
            return
        self._fb_size = fb
        self.lab.resize((fb[0], fb[1]))
        if self.recorder is not None:
            self.recorder.set_size(self.lab.size)

    def step(self) -> None:
        self._follow_window_size()
        now = time.perf_counter()
        if now - self.last_poll > 0.1 or self.fixed:
            self.lab.poll()
            self.last_poll = now
        t, dt = self.timer.next_frame()
        paused = isinstance(self.timer, ClockTimer) and self.timer.paused and dt == 0.0
        mouse = self.pointer.frame_mouse()
        start = time.perf_counter()
        if not paused or self.frame == 0 or self._pending_reset:
            today = datetime.datetime.now()
            secs = today.hour * 3600 + today.minute * 60 + today.second + today.microsecond / 1e6
            inputs = FrameInputs(
                time=t,
                time_delta=dt if dt > 0 else 1 / 60,
                frame=self.frame,
                mouse=(mouse[0], mouse[1], mouse[2], mouse[3]),
                date=(today.year, today.month - 1, today.day, secs),
                camera=self._camera(t),
                keys=tuple(sorted(self.keys_down)),
            )
            if self.recorder is not None:
                self.recorder.frame(
                    self._clock(),
                    t,
                    mouse=inputs.mouse,
                    keys=inputs.keys or (),
                    camera=self.camera_offset,
                    params=self.lab.params,
                    preset=self.lab._preset,
                    reset=self._pending_reset,
                )
            self._pending_reset = False
            self.lab.draw(inputs)
            self.frame += 1
        if self.view.inspecting:
            self.inspect()
        self.present()
        self.frame_ms = (time.perf_counter() - start) * 1000.0
        self._title(dt)

    def present(self) -> None:
        """Draw the shown target and the overlays into the window's back buffer."""
        import moderngl

        ctx, view = self.ctx, self.view
        ctx.screen.use()
        w, h = self.window.framebuffer_size
        ctx.viewport = (0, 0, w, h)
        name = view.target if view.target in self.lab.plan.targets else "screen"
        texture = self.lab.executor.target_texture(name, back=view.back)
        prog: Any = self.view_program  # moderngl types a member as any of four kinds; these are uniforms
        volume = isinstance(texture, moderngl.Texture3D)
        if volume:
            self._placeholder_2d().use(location=0)
            texture.use(location=1)
        else:
            texture.use(location=0)
            self._empty_volume.use(location=1)
        prog["image"].value = 0
        prog["volume"].value = 1
        prog["volume_mode"].value = 1 if volume else 0
        prog["depth"].value = view.depth
        prog["gain"].value = 2.0**view.exposure
        prog["channel"].value = view.channel
        prog["highlight"].value = 1 if view.highlight else 0
        self.view_vao.render(vertices=3)
        for overlay in self.overlays:
            overlay(self)

    def _placeholder_2d(self) -> Any:
        return self.lab.executor.target_texture("screen")

    def _title(self, dt: float) -> None:
        if self.frame % 15:
            return
        scene = self.lab.scene
        fps = 1000.0 / self.frame_ms if self.frame_ms > 0 else 0.0
        title = f"shaderlab - {scene.title} - {fps:.0f} fps, {self.frame_ms:.1f} ms"
        if not self.view.default:
            title += f" - {self.view.target}{' (back)' if self.view.back else ''} {CHANNELS[self.view.channel + 1]}"
        errors = self.lab.errors
        if errors:
            title += " - error: " + errors[-1].splitlines()[0]
        self.glfw.set_window_title(self.window.handle, title)

    def screenshot(self, path: Path) -> None:
        """Save what the window shows (its framebuffer) as a PNG."""
        w, h = self.window.framebuffer_size
        data = np.frombuffer(self.ctx.screen.read(viewport=(0, 0, w, h), components=4), "u1")
        write_png(path, data.reshape(h, w, 4)[::-1])

    def _throttle(self) -> None:
        """--max-fps; a hidden or minimised window (no vsync to wait for) or a paused one: at most 30
        frames a second, so an idle window does not keep a core busy."""
        if self.fixed and not self.limiter.max_fps:
            return
        glfw, handle = self.glfw, self.window.handle
        hidden = not glfw.get_window_attrib(handle, glfw.VISIBLE) or glfw.get_window_attrib(handle, glfw.ICONIFIED)
        paused = isinstance(self.timer, ClockTimer) and self.timer.paused
        limit = self.limiter.max_fps
        if hidden or paused:
            limit = min(limit, 30.0) if limit else 30.0
        self.limiter.wait(limit)

    def run(self, frames: int | None = None, screenshot: str | None = None) -> int:
        glfw = self.glfw
        while True:
            glfw.poll_events()
            if glfw.window_should_close(self.window.handle):
                self.present()  # the last frame again, for the screenshot
                break
            self.step()
            if frames is not None and self.frame >= frames:
                break
            glfw.swap_buffers(self.window.handle)
            self._throttle()
        if screenshot:
            self.screenshot(Path(screenshot))
            if not self.quiet:
                print(f"wrote {screenshot} ({'x'.join(map(str, self.window.framebuffer_size))})", file=sys.stderr)
        if self.lab.errors:
            print(f"error: the session ended with {len(self.lab.errors)} error(s) (shown above)", file=sys.stderr)
            return 1
        return 0

    def close(self) -> None:
        if self.recorder is not None and self.record_path is not None:
            self.recorder.save(self.record_path)
            frames = len(self.recorder.clock)
            seconds = self.recorder.clock[-1] if frames else 0.0
            if not self.quiet:
                print(f"wrote {self.record_path} ({frames} frames, {seconds:.1f} s of session)", file=sys.stderr)
            self.recorder = None
        if self.panel is not None:
            self.panel.close()
        self.view_vao.release()
        self.view_program.release()
        self._empty_volume.release()
        self.lab.close()
        self.window.close()


def _scene_argument(scene: Scene) -> str:
    """How a session names its scene: the file, or the built-in scene's name."""
    from ..base.paths import scenes_dir

    path = Path(scene.path)
    try:
        if path.parent.resolve() == Path(scenes_dir()).resolve():
            return path.stem
    except OSError:
        pass
    return str(path)


def _open_window(title: str, size: tuple[int, int], visible: bool) -> Window:
    """The window, with glfw's own warnings held back: the friendly message says what failed."""
    import glfw

    previous = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        return Window(title, size, visible=visible)
    except RenderError as err:
        # glfw types the description as str; it is the C library's bytes
        code, description = cast(
            "tuple[int, bytes | None]", glfw.get_error() if hasattr(glfw, "get_error") else (0, None)
        )
        if description:
            raise RenderError(f"{err} (glfw: {description.decode(errors='replace').strip()})") from None
        raise
    finally:
        glfw.ERROR_REPORTING = previous


def run_live(
    options: dict[str, Any],
    frames: int | None = None,
    screenshot: str | None = None,
    fixed_fps: float | None = None,
    vsync: bool = True,
    max_fps: float | None = None,
    record: str | None = None,
    quiet: bool = False,
) -> int:
    app = LiveApp(options, fixed_fps, vsync=vsync, max_fps=max_fps, record=record, quiet=quiet)
    try:
        return app.run(frames, screenshot)
    except KeyboardInterrupt:
        return 0
    finally:
        app.close()
