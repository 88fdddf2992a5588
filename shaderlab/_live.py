"""`shaderlab live`: the scene in a glfw window, with hot reload and mouse/keyboard control.

Keys: Space pause, Left/Right step one frame while paused, R reset time,
S screenshot PNG, Tab parameter panel, Esc quit. The mouse drives iMouse (Shadertoy convention) and
a left drag orbits the camera of scenes that have one; the wheel zooms.
The scene renders into its own `screen` target exactly as headless; the
window shows that texture, so a screenshot equals the headless frame.
"""

from __future__ import annotations

import datetime
import sys
import time
from pathlib import Path

import numpy as np

from ._context import Window
from ._lab import Lab
from ._output import write_png
from ._plan import FULLSCREEN_VERTEX
from ._pointer import Pointer
from ._timer import ClockTimer, FixedTimer
from ._uniforms import FrameInputs

__all__ = ["run_live", "LiveApp"]

_BLIT_FRAGMENT = """#version 430 core
in vec2 vUV;
uniform sampler2D image;
out vec4 color;
void main() { color = vec4(texture(image, vUV).rgb, 1.0); }  // a window shows no transparency
"""


class LiveApp:
    def __init__(
        self,
        options: dict,
        fixed_fps: float | None = None,
        visible: bool = True,
        panel: bool = True,
        show_panel: bool = False,
    ):
        """`options`: the keyword arguments of `shaderlab.open` (scene, size, params, preset, ...)."""
        from ._scene import load_scene

        scene = options["scene"]
        if not hasattr(scene, "size"):
            scene = load_scene(scene, tuple(options.get("include_dirs", ())))
        size = options.get("size") or scene.size
        self.options = {**options, "size": size}
        # With the panel shown, a small scene gets a window scaled up by a whole factor, so the panel
        # leaves room to see the picture (the render keeps its size; the blit scales it).
        scale = max(1, min(720 // max(size), 1600 // size[0])) if show_panel else 1
        self.window = Window(f"shaderlab - {scene.title}", (size[0] * scale, size[1] * scale), visible=visible)
        glfw = self.window.glfw
        self.glfw = glfw
        ctx = self.window.ctx
        self.ctx = ctx
        self.lab = Lab(**self.options, ctx=ctx, strict=False)
        for text in self.lab.errors:
            print(text, file=sys.stderr)
        self.blit = ctx.program(vertex_shader=FULLSCREEN_VERTEX, fragment_shader=_BLIT_FRAGMENT)
        self.blit_vao = ctx.vertex_array(self.blit, [])
        self.timer = FixedTimer(fixed_fps) if fixed_fps else ClockTimer()
        self.fixed = fixed_fps is not None
        self.frame = 0
        self.pointer = Pointer()  # iMouse and the orbit, shared with the notebook view
        self.keys_down: set[int] = set()  # JavaScript key codes, for Shadertoy's keyboard texture
        self.last_poll = 0.0
        self.frame_ms = 0.0
        self.overlays: list = []  # callables drawn after the scene (the parameter panel hooks in here)
        glfw.set_key_callback(self.window.handle, self._on_key)
        glfw.set_mouse_button_callback(self.window.handle, self._on_button)
        glfw.set_cursor_pos_callback(self.window.handle, self._on_cursor)
        glfw.set_scroll_callback(self.window.handle, self._on_scroll)
        self.panel = self._attach_panel(show_panel) if panel else None

    def _attach_panel(self, show: bool):
        """The ImGui parameter panel (Tab toggles it); None, with a note, without the `panel` extra."""
        from ._errors import UsageError
        from ._panel import Panel

        try:
            return Panel(self, visible=show)
        except UsageError as err:
            print(f"note: {err}", file=sys.stderr)
            return None

    # ---------------------------------------------------------------- input

    def _on_key(self, win, key, scancode, action, mods):
        glfw = self.glfw
        from ._keyboard import glfw_to_js

        code = glfw_to_js(key)
        if code is not None:
            (self.keys_down.add if action in (glfw.PRESS, glfw.REPEAT) else self.keys_down.discard)(code)
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        timer = self.timer
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(win, True)
        elif key == glfw.KEY_SPACE and isinstance(timer, ClockTimer):
            timer.paused = not timer.paused
        elif key in (glfw.KEY_RIGHT, glfw.KEY_LEFT) and isinstance(timer, ClockTimer) and timer.paused:
            timer.step_frames(1 if key == glfw.KEY_RIGHT else -1)
        elif key == glfw.KEY_R:
            if isinstance(timer, ClockTimer):
                timer.reset()
            self.frame = 0
        elif key == glfw.KEY_S:
            # the scene's own frame at its render size, without the panel drawn over it
            name = f"shaderlab-{self.lab.scene.name}-{self.frame:05d}.png"
            write_png(Path(name), self.lab.read("screen", "uint8"))
            print(f"saved {name}", file=sys.stderr)

    def _pixel(self):
        x, y = self.glfw.get_cursor_pos(self.window.handle)
        w, h = self.glfw.get_window_size(self.window.handle)
        rw, rh = self.lab.size
        return x * rw / max(w, 1), (h - y) * rh / max(h, 1)

    @property
    def pressed(self) -> bool:
        return self.pointer.pressed

    @property
    def mouse(self) -> list[float]:
        return self.pointer.mouse

    @property
    def camera_offset(self) -> tuple[float, float, float]:
        return self.pointer.camera_offset

    def _on_button(self, win, button, action, mods):
        if button != self.glfw.MOUSE_BUTTON_LEFT:
            return
        if action == self.glfw.PRESS:
            self.pointer.press(*self._pixel())
        else:
            self.pointer.release()

    def _on_cursor(self, win, cx, cy):
        self.pointer.move(*self._pixel())

    def _on_scroll(self, win, dx, dy):
        self.pointer.wheel(dy)

    # ---------------------------------------------------------------- frames

    def step(self) -> None:
        now = time.perf_counter()
        if now - self.last_poll > 0.1 or self.fixed:
            self.lab.poll()
            self.last_poll = now
        t, dt = self.timer.next_frame()
        paused = isinstance(self.timer, ClockTimer) and self.timer.paused and dt == 0.0
        mouse = self.pointer.frame_mouse()
        start = time.perf_counter()
        if not paused or self.frame == 0:
            today = datetime.datetime.now()
            secs = today.hour * 3600 + today.minute * 60 + today.second + today.microsecond / 1e6
            self.lab.draw(
                FrameInputs(
                    time=t,
                    time_delta=dt if dt > 0 else 1 / 60,
                    frame=self.frame,
                    mouse=mouse,
                    date=(today.year, today.month - 1, today.day, secs),
                    camera=self.pointer.camera(self.lab.scene.camera, t),
                    keys=tuple(sorted(self.keys_down)),
                )
            )
            self.frame += 1
        self.ctx.screen.use()
        w, h = self.window.framebuffer_size
        self.ctx.viewport = (0, 0, w, h)
        self.lab.executor.screen_texture().use(location=0)
        self.blit["image"].value = 0
        self.blit_vao.render(vertices=3)
        for overlay in self.overlays:
            overlay(self)
        self.frame_ms = (time.perf_counter() - start) * 1000.0
        self._title(dt)

    def _title(self, dt):
        if self.frame % 15:
            return
        scene = self.lab.scene
        fps = 1000.0 / self.frame_ms if self.frame_ms > 0 else 0.0
        title = f"shaderlab - {scene.title} - {fps:.0f} fps, {self.frame_ms:.1f} ms"
        errors = self.lab.errors
        if errors:
            title += " - error: " + errors[-1].splitlines()[0]
        self.glfw.set_window_title(self.window.handle, title)

    def screenshot(self, path: Path) -> None:
        """Save what the window shows (its framebuffer) as a PNG."""
        w, h = self.window.framebuffer_size
        data = np.frombuffer(self.ctx.screen.read(viewport=(0, 0, w, h), components=4), "u1")
        write_png(path, data.reshape(h, w, 4)[::-1])

    def run(self, frames: int | None = None, screenshot: str | None = None) -> int:
        glfw = self.glfw
        while not glfw.window_should_close(self.window.handle):
            glfw.poll_events()
            self.step()
            if frames is not None and self.frame >= frames:
                if screenshot:
                    self.screenshot(Path(screenshot))
                break
            glfw.swap_buffers(self.window.handle)
        return 0

    def close(self) -> None:
        if self.panel is not None:
            self.panel.close()
        self.lab.close()
        self.window.close()


def run_live(options: dict, frames=None, screenshot=None, fixed_fps=None) -> int:
    app = LiveApp(options, fixed_fps, show_panel=frames is None)
    try:
        return app.run(frames, screenshot)
    except KeyboardInterrupt:
        return 0
    finally:
        app.close()
