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

from ._camera import camera_at, orbit
from ._context import Window, cursor_to_pixels
from ._lab import Lab
from ._output import write_png
from ._plan import fullscreen_vertex
from ._timer import ClockTimer, FixedTimer
from ._uniforms import FrameInputs

__all__ = ["run_live", "LiveApp"]

_BLIT_FRAGMENT = """#version 330 core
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
        self.blit = ctx.program(vertex_shader=fullscreen_vertex(330), fragment_shader=_BLIT_FRAGMENT)
        self.blit_vao = ctx.vertex_array(self.blit, [])
        self.timer = FixedTimer(fixed_fps) if fixed_fps else ClockTimer()
        self.fixed = fixed_fps is not None
        self.frame = 0
        self.mouse = [0.0, 0.0, 0.0, 0.0]
        self.keys_down: set[int] = set()  # JavaScript key codes, for Shadertoy's keyboard texture
        self.pressed = False
        self.clicked = False
        self.camera_offset = (0.0, 0.0, 1.0)
        self.last_poll = 0.0
        self.frame_ms = 0.0
        self.overlays: list = []  # callables drawn after the scene (the parameter panel hooks in here)
        glfw.set_key_callback(self.window.handle, self._on_key)
        glfw.set_mouse_button_callback(self.window.handle, self._on_button)
        glfw.set_cursor_pos_callback(self.window.handle, self._on_cursor)
        glfw.set_scroll_callback(self.window.handle, self._on_scroll)
        self._drag_from = None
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
        cursor = self.glfw.get_cursor_pos(self.window.handle)  # screen units: Retina's scale cancels out
        return cursor_to_pixels(cursor, self.glfw.get_window_size(self.window.handle), self.lab.size)

    def _on_button(self, win, button, action, mods):
        if button != self.glfw.MOUSE_BUTTON_LEFT:
            return
        x, y = self._pixel()
        if action == self.glfw.PRESS:
            self.pressed, self.clicked = True, True
            self.mouse = [x, y, x, y]
            self._drag_from = (x, y)
        else:
            self.pressed = False
            self.mouse[2], self.mouse[3] = -abs(self.mouse[2]), -abs(self.mouse[3])
            self._drag_from = None

    def _on_cursor(self, win, cx, cy):
        if not self.pressed:
            return
        x, y = self._pixel()
        self.mouse[0], self.mouse[1] = x, y
        if self._drag_from is not None:
            dx, dy = x - self._drag_from[0], y - self._drag_from[1]
            yaw, pitch, zoom = self.camera_offset
            self.camera_offset = (yaw - dx * 0.01, pitch - dy * 0.01, zoom)
            self._drag_from = (x, y)

    def _on_scroll(self, win, dx, dy):
        yaw, pitch, zoom = self.camera_offset
        self.camera_offset = (yaw, pitch, zoom * (0.9**dy))

    # ---------------------------------------------------------------- frames

    def _camera(self, t):
        scene = self.lab.scene
        if scene.camera is None:
            return None
        state = camera_at(scene.camera, t)
        yaw, pitch, zoom = self.camera_offset
        if (yaw, pitch, zoom) != (0.0, 0.0, 1.0):
            state = orbit(state, yaw, pitch, zoom)
        return state

    def step(self) -> None:
        now = time.perf_counter()
        if now - self.last_poll > 0.1 or self.fixed:
            self.lab.poll()
            self.last_poll = now
        t, dt = self.timer.next_frame()
        paused = isinstance(self.timer, ClockTimer) and self.timer.paused and dt == 0.0
        mouse = list(self.mouse)
        if self.pressed and not self.clicked:
            mouse[3] = -abs(mouse[3])
        self.clicked = False
        start = time.perf_counter()
        if not paused or self.frame == 0:
            today = datetime.datetime.now()
            secs = today.hour * 3600 + today.minute * 60 + today.second + today.microsecond / 1e6
            self.lab.draw(
                FrameInputs(
                    time=t,
                    time_delta=dt if dt > 0 else 1 / 60,
                    frame=self.frame,
                    mouse=tuple(mouse),
                    date=(today.year, today.month - 1, today.day, secs),
                    camera=self._camera(t),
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
