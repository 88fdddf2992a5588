"""The live parameter panel: Dear ImGui (through imgui-bundle) drawn with moderngl over the scene.

`Panel` is an overlay of `LiveApp` (called after the scene each frame). It
builds its widgets from the scene's declared parameters (type, range, doc), so
any scene gets sliders, colour pickers and checkboxes without extra code.
Changing a widget writes `renderer.params`, which the next frame sends as
uniforms. Input goes to ImGui first; the window's own handlers (orbit, keys)
get an event only when ImGui does not want it. Tab shows or hides the panel.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, cast

from ..base.errors import SceneError, UsageError
from ..lab.controls import control_kind, control_value
from .imgui_renderer import ImGuiRenderer, require_imgui
from .probe import CHANNELS, format_probe

if TYPE_CHECKING:
    from ..lab.lab import Lab
    from ..scene.model import Param, Scene

__all__ = ["Panel", "require_imgui", "set_args"]


def set_args(scene: Scene, params: dict[str, Any], preset: str | None = None) -> str:
    """The arguments that reproduce `params`: `--preset NAME` (if one is applied), then `--set NAME=VALUE`
    for each value that differs from the preset's (or the defaults), in the scene's declaration order."""
    base = scene.param_values(preset if preset in scene.presets else None)
    parts = [f"--preset {preset}"] if preset in scene.presets else []
    for name, p in scene.params.items():
        if name in params and p.format(params[name]) != p.format(base[name]):
            parts.append(f"--set {name}={p.format(params[name])}")
    return " ".join(parts)


def _key_map(glfw: Any, imgui: Any) -> dict[int, Any]:
    keys = {
        glfw.KEY_TAB: imgui.Key.tab,
        glfw.KEY_LEFT: imgui.Key.left_arrow,
        glfw.KEY_RIGHT: imgui.Key.right_arrow,
        glfw.KEY_UP: imgui.Key.up_arrow,
        glfw.KEY_DOWN: imgui.Key.down_arrow,
        glfw.KEY_HOME: imgui.Key.home,
        glfw.KEY_END: imgui.Key.end,
        glfw.KEY_DELETE: imgui.Key.delete,
        glfw.KEY_BACKSPACE: imgui.Key.backspace,
        glfw.KEY_ENTER: imgui.Key.enter,
        glfw.KEY_KP_ENTER: imgui.Key.keypad_enter,
        glfw.KEY_ESCAPE: imgui.Key.escape,
        glfw.KEY_SPACE: imgui.Key.space,
        glfw.KEY_LEFT_CONTROL: imgui.Key.left_ctrl,
        glfw.KEY_RIGHT_CONTROL: imgui.Key.right_ctrl,
        glfw.KEY_LEFT_SHIFT: imgui.Key.left_shift,
        glfw.KEY_RIGHT_SHIFT: imgui.Key.right_shift,
        glfw.KEY_LEFT_ALT: imgui.Key.left_alt,
        glfw.KEY_RIGHT_ALT: imgui.Key.right_alt,
        glfw.KEY_MINUS: imgui.Key.minus,
        glfw.KEY_PERIOD: imgui.Key.period,
        glfw.KEY_COMMA: imgui.Key.comma,
    }
    for letter in "ACVXYZ":
        keys[getattr(glfw, f"KEY_{letter}")] = getattr(imgui.Key, letter.lower())
    return keys


class Panel:
    """The parameter panel of one LiveApp; install with `Panel(app)`, which adds it to `app.overlays`."""

    item_width = 190  # widgets' width in window pixels; the panel grows to fit the longest label beside it

    # `app`: the LiveWindow, which imports this module (so it is Any here)
    def __init__(self, app: Any, visible: bool = True) -> None:
        imgui = require_imgui()
        self.imgui = imgui
        self.app = app
        self.glfw = app.glfw
        self.visible = visible
        self.preset: str | None = app.options.get("preset")
        self.rect: tuple[int, int, int, int] | None = None  # last drawn panel, framebuffer pixels, row 0 at top
        self.last_copied: str | None = None
        self.shown_error: str | None = None  # the error the panel shows (file:line: message), if any
        self.error_rect: tuple[int, int, int, int] | None = None  # the on-screen error box, framebuffer pixels
        self.probe_text: str | None = None  # the inspector's tooltip, while it shows
        self.widest_item = 0.0  # right edge of the widest widget (label included) drawn, window pixels
        self.preset_name = "preset1"  # the name field of "save as preset"
        self.last_saved: str | None = None
        self.timings_open = False
        self.open_timings = False  # open the "Pass timings" section on the next frame
        self.timings: dict[int, list[float]] = {}  # recent GPU ms per pass, for the plots
        self.context = imgui.create_context()
        imgui.set_current_context(self.context)
        io = imgui.get_io()
        io.set_ini_filename("")  # no imgui.ini next to the user's files
        handle = app.window.handle
        glfw = self.glfw
        platform = imgui.get_platform_io()
        platform.platform_get_clipboard_text_fn = lambda _ctx: (glfw.get_clipboard_string(None) or b"").decode()
        platform.platform_set_clipboard_text_fn = lambda _ctx, text: glfw.set_clipboard_string(None, text)
        self.gl = ImGuiRenderer(app.ctx)
        self.keys = _key_map(glfw, imgui)
        glfw.set_key_callback(handle, self._on_key)
        glfw.set_char_callback(handle, self._on_char)
        glfw.set_mouse_button_callback(handle, self._on_button)
        glfw.set_cursor_pos_callback(handle, self._on_cursor)
        glfw.set_scroll_callback(handle, self._on_scroll)
        app.overlays.append(self)

    # ------------------------------------------------------------- values

    @property
    def lab(self) -> Lab:
        lab: Lab = self.app.lab
        return lab

    @property
    def scene(self) -> Scene:
        return self.lab.scene

    def set_value(self, name: str, value: Any) -> Any:
        """Set a parameter as its widget does (clamped to the range, checked); the next frame uses it."""
        param = self.scene.params.get(name)
        if param is None:
            raise UsageError(f"scene '{self.scene.name}' declares no parameter '{name}'")
        value = control_value(param, value)
        self.lab.set(**{name: value})
        return value

    def apply_preset(self, name: str | None) -> None:
        """Reset every parameter to the scene's defaults, then the named preset's values (None: defaults)."""
        self.lab.apply_preset(name)
        self.preset = name

    def set_args(self) -> str:
        return set_args(self.scene, self.lab.params, self.preset)

    def copy_as_set(self) -> str:
        """Put the changed values on the clipboard as --preset/--set arguments and print them."""
        text = self.set_args()
        self.glfw.set_clipboard_string(None, text)
        print(text, file=sys.stderr)
        self.last_copied = text
        return text

    def save_preset(self, name: str) -> str:
        """Save the current values as preset `name` in the scene's presets file (NAME.presets.toml beside
        the scene; the scene file itself is never written) and select it. Returns the file's path."""
        from ..scene.presets import save_preset

        try:
            path = save_preset(self.scene, name, self.lab.params)
        except SceneError as err:
            raise UsageError(str(err)) from None
        self.lab.reload()
        if name in self.scene.presets:
            self.apply_preset(name)
        self.last_saved = f"saved preset '{name}' in {path}"
        print(self.last_saved, file=sys.stderr)
        return str(path)

    def toggle(self) -> None:
        self.visible = not self.visible

    # ------------------------------------------------------------- input

    def _wants(self, kind: str) -> bool:
        if not self.visible:
            return False
        io = self.imgui.get_io()
        wanted: bool = io.want_capture_mouse if kind == "mouse" else io.want_capture_keyboard
        return wanted

    def _on_key(self, win: Any, key: int, scancode: int, action: int, mods: int) -> None:
        glfw, imgui = self.glfw, self.imgui
        io = imgui.get_io()
        if key == glfw.KEY_TAB and action == glfw.PRESS and not (self.visible and io.want_text_input):
            self.toggle()
            return
        if self.visible:
            io.add_key_event(imgui.Key.mod_ctrl, bool(mods & glfw.MOD_CONTROL))
            io.add_key_event(imgui.Key.mod_shift, bool(mods & glfw.MOD_SHIFT))
            io.add_key_event(imgui.Key.mod_alt, bool(mods & glfw.MOD_ALT))
            if key in self.keys and action in (glfw.PRESS, glfw.RELEASE):
                io.add_key_event(self.keys[key], action == glfw.PRESS)
        if not self._wants("keyboard"):
            self.app._on_key(win, key, scancode, action, mods)

    def _on_char(self, win: Any, codepoint: int) -> None:
        if self.visible:
            self.imgui.get_io().add_input_character(codepoint)

    def _on_button(self, win: Any, button: int, action: int, mods: int) -> None:
        if self.visible and button < 5:
            self.imgui.get_io().add_mouse_button_event(button, action == self.glfw.PRESS)
        # A release always reaches the app, so a drag that ends over the panel does not stick.
        if not self._wants("mouse") or action == self.glfw.RELEASE:
            self.app._on_button(win, button, action, mods)

    def _on_cursor(self, win: Any, x: float, y: float) -> None:
        self.imgui.get_io().add_mouse_pos_event(x, y)
        if not self._wants("mouse") or self.app.pressed:
            self.app._on_cursor(win, x, y)

    def _on_scroll(self, win: Any, dx: float, dy: float) -> None:
        if self.visible:
            self.imgui.get_io().add_mouse_wheel_event(dx, dy)
        if not self._wants("mouse"):
            self.app._on_scroll(win, dx, dy)

    # ------------------------------------------------------------- drawing

    def __call__(self, app: Any) -> None:
        errors = app.lab.errors
        probe = app.probe if app.view.inspecting else None
        if not self.visible:
            self.rect = None
        if not self.visible and not errors and probe is None:
            self.error_rect = None
            self.probe_text = None
            return
        imgui, glfw = self.imgui, self.glfw
        imgui.set_current_context(self.context)
        io = imgui.get_io()
        win_w, win_h = glfw.get_window_size(app.window.handle)
        fb_w, fb_h = app.window.framebuffer_size
        io.display_size = imgui.ImVec2(max(win_w, 1), max(win_h, 1))
        io.display_framebuffer_scale = imgui.ImVec2(fb_w / max(win_w, 1), fb_h / max(win_h, 1))
        io.delta_time = max(app.frame_ms / 1000.0, 1.0 / 240.0) if app.frame_ms else 1.0 / 60.0
        imgui.new_frame()
        sx, sy = fb_w / max(win_w, 1), fb_h / max(win_h, 1)

        def framebuffer_rect(pos: Any, size: Any) -> tuple[int, int, int, int]:
            x0, y0 = max(int(pos.x * sx), 0), max(int(pos.y * sy), 0)
            x1, y1 = min(int((pos.x + size.x) * sx + 1), fb_w), min(int((pos.y + size.y) * sy + 1), fb_h)
            return (x0, y0, x1 - x0, y1 - y0)

        if self.visible:
            imgui.set_next_window_pos(imgui.ImVec2(8, 8), imgui.Cond_.first_use_ever)
            imgui.set_next_window_bg_alpha(0.85)
            # The panel fits its contents, so no label is cut; it scrolls when the window is short.
            imgui.set_next_window_size_constraints(imgui.ImVec2(0, 0), imgui.ImVec2(1e6, max(win_h - 16, 64)))
            imgui.begin(f"{self.scene.title}###shaderlab-panel", None, imgui.WindowFlags_.always_auto_resize)
            imgui.push_item_width(self.item_width)
            self.widest_item = 0.0
            self._draw_contents()
            imgui.pop_item_width()
            self.rect = framebuffer_rect(imgui.get_window_pos(), imgui.get_window_size())
            imgui.end()
        self.error_rect = self._draw_error(errors, win_w, win_h, framebuffer_rect) if errors else None
        self.probe_text = self._draw_probe(probe) if probe is not None else None
        imgui.render()
        self.gl.render(imgui.get_draw_data(), (fb_w, fb_h))

    def _draw_error(
        self,
        errors: list[str],
        win_w: int,
        win_h: int,
        framebuffer_rect: Callable[[Any, Any], tuple[int, int, int, int]],
    ) -> tuple[int, int, int, int]:
        """The last error (file:line: message) over the bottom of the last good frame."""
        imgui = self.imgui
        flags = (
            imgui.WindowFlags_.no_decoration
            | imgui.WindowFlags_.always_auto_resize
            | imgui.WindowFlags_.no_inputs
            | imgui.WindowFlags_.no_focus_on_appearing
            | imgui.WindowFlags_.no_nav
        )
        imgui.set_next_window_pos(imgui.ImVec2(8, win_h - 8), imgui.Cond_.always, imgui.ImVec2(0.0, 1.0))
        imgui.set_next_window_bg_alpha(0.8)
        imgui.begin("###shaderlab-error", None, flags)
        imgui.push_text_wrap_pos(max(win_w - 32, 64))
        imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.45, 1.0), errors[-1].strip())
        imgui.pop_text_wrap_pos()
        rect = framebuffer_rect(imgui.get_window_pos(), imgui.get_window_size())
        imgui.end()
        return rect

    def _draw_probe(self, probe: dict[str, Any]) -> str:
        text = format_probe(probe)
        imgui = self.imgui
        imgui.begin_tooltip()
        imgui.text(text.replace(": (", ":\n(").replace(", written", "\nwritten"))
        imgui.end_tooltip()
        return text

    def _draw_contents(self) -> None:
        imgui = self.imgui
        scene = self.scene
        if scene.description:
            imgui.text_wrapped(scene.description.strip().splitlines()[0])
        self._draw_presets()
        if imgui.collapsing_header("Time", imgui.TreeNodeFlags_.default_open):
            self._draw_time()
        if imgui.collapsing_header("Parameters", imgui.TreeNodeFlags_.default_open):
            if not scene.params:
                imgui.text_disabled("(this scene declares no parameters)")
            for name, param in scene.params.items():
                self._draw_param(name, param)
                self.widest_item = max(self.widest_item, imgui.get_item_rect_max().x)
            if imgui.button("copy as --set"):
                self.copy_as_set()
            imgui.set_item_tooltip(
                "put the changed values on the clipboard as --preset/--set arguments (and print them)"
            )
            imgui.same_line()
            if imgui.button("defaults"):
                self.apply_preset(None)
            if scene.params:
                _, self.preset_name = imgui.input_text("##preset-name", self.preset_name)
                imgui.same_line()
                if imgui.button("save as preset"):
                    try:
                        self.save_preset(self.preset_name.strip())
                    except UsageError as err:
                        self.last_saved = f"error: {err}"
                imgui.set_item_tooltip("write the changed values into SCENE.presets.toml beside the scene")
                if self.last_saved:
                    imgui.text_disabled(self.last_saved)
        if imgui.collapsing_header("Targets"):
            self._draw_targets()
        if self.open_timings:
            imgui.set_next_item_open(True)
            self.open_timings = False
        self.timings_open = imgui.collapsing_header("Pass timings")
        self.app.lab.executor.time_passes = self.timings_open
        if self.timings_open:
            self._draw_timings()
        errors = self.app.lab.errors
        self.shown_error = errors[-1] if errors else None
        if errors:
            imgui.separator()
            imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.45, 1.0), "last error:")
            imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.7, 0.7, 1.0))
            imgui.text_wrapped(errors[-1])
            imgui.pop_style_color()

    def _draw_targets(self) -> None:
        """Every 2D and 3D target with its format and memory; click one to show it instead of the screen."""
        imgui, app = self.imgui, self.app
        view = app.view
        shown = None
        for t in app.targets():
            size = "x".join(str(n) for n in t["size"])
            label = f"{t['name']}  {t['kind']} {size} {t['format']}{' ping-pong' if t['ping_pong'] else ''}"
            label += f"  {t['bytes'] / 2**20:.2f} MiB"
            clicked, _ = imgui.selectable(label, view.target == t["name"])
            if clicked:
                app.show_target(t["name"])
            if view.target == t["name"]:
                shown = t
        if shown is not None and shown["ping_pong"]:
            _, view.back = imgui.checkbox("back buffer (the previous frame)", view.back)
        if imgui.begin_combo("channel", CHANNELS[view.channel + 1]):
            for i, name in enumerate(CHANNELS):
                if imgui.selectable(name, view.channel == i - 1)[0]:
                    view.channel = i - 1
            imgui.end_combo()
        _, view.exposure = imgui.slider_float("exposure", view.exposure, -10.0, 10.0, "%+.1f stops")
        if shown is not None and shown["kind"] == "3d":
            _, view.depth = imgui.slider_float("slice", view.depth, 0.0, 1.0, "%.3f")
        _, view.highlight = imgui.checkbox("NaN / Inf highlight", view.highlight)
        imgui.set_item_tooltip("NaN cyan, +-Inf yellow (key N)")
        changed, view.inspector_mode = imgui.checkbox("inspector mode", view.inspector_mode)
        imgui.set_item_tooltip("clicks read the texel under the cursor instead of orbiting (or hold I)")
        if changed:
            view.inspecting = view.inspector_mode

    def _draw_timings(self) -> None:
        """GPU ms of each pass (timer queries), last 120 frames, with its share of the frame."""
        imgui, lab = self.imgui, self.app.lab
        latest = lab.executor.pass_ms
        for index, ms in latest.items():
            history = self.timings.setdefault(index, [])
            history.append(ms)
            del history[:-120]
        total = sum(latest.values()) or 1.0
        for p in lab.plan.passes:
            shown = self.timings.get(p.index)
            if not shown or p.index not in latest:
                continue
            import numpy as np

            name = ", ".join(Path(s).name for s in p.spec.sources)
            imgui.plot_lines(
                f"{p.index + 1}. {name}",
                np.array(shown, "f4"),
                overlay_text=f"{latest[p.index]:.2f} ms, {100 * latest[p.index] / total:.0f}%",
                scale_min=0.0,
                graph_size=imgui.ImVec2(self.item_width, 36),
            )

    def _draw_presets(self) -> None:
        imgui = self.imgui
        presets = self.scene.presets
        if not presets:
            return
        if imgui.begin_combo("preset", self.preset or "(defaults)"):
            for name in [None, *presets]:
                clicked, _ = imgui.selectable(name or "(defaults)", name == self.preset)
                if clicked:
                    self.apply_preset(name)
            imgui.end_combo()

    def _draw_time(self) -> None:
        from ..lab.timer import ClockTimer

        imgui = self.imgui
        timer = self.app.timer
        if not isinstance(timer, ClockTimer):
            imgui.text(f"fixed step {timer.step * 1000:.2f} ms, frame {self.app.frame}")
            return
        _, timer.paused = imgui.checkbox("pause", timer.paused)
        imgui.same_line()
        if imgui.button("<"):
            timer.paused = True
            timer.step_frames(-1)
        imgui.same_line()
        if imgui.button(">"):
            timer.paused = True
            timer.step_frames(1)
        imgui.same_line()
        if imgui.button("reset"):
            timer.reset()
            self.app.frame = 0
        changed, t = imgui.drag_float("time", timer.time, 0.01, 0.0, 1e6, "%.2f s")
        if changed:
            timer.time = max(0.0, t)
        imgui.set_item_tooltip("drag to scrub; ctrl-click to type a time")
        _, timer.speed = imgui.slider_float("speed", timer.speed, 0.0, 4.0, "%.2fx")
        imgui.text(f"frame {self.app.frame}, {self.app.frame_ms:.1f} ms")

    def _draw_param(self, name: str, param: Param) -> None:
        imgui = self.imgui
        value = self.lab.params.get(name, param.default)
        lo, hi = param.range if param.range else (None, None)
        n = param.components
        kind = control_kind(param)
        if kind == "checkbox":
            changed, value = imgui.checkbox(name, bool(value))
        elif kind == "color":
            changed, value = getattr(imgui, f"color_edit{n}")(name, list(value), imgui.ColorEditFlags_.float)
        elif kind == "int_slider":
            # control_kind picks a slider only for a parameter with a range
            changed, value = imgui.slider_int(name, int(value), int(cast(float, lo)), int(cast(float, hi)))
        elif kind == "int_field":
            changed, value = imgui.drag_int(name, int(value))
        elif kind == "slider":
            changed, value = imgui.slider_float(name, float(value), lo, hi, "%.4g")
        elif kind == "field":
            changed, value = imgui.drag_float(name, float(value), 0.01, 0.0, 0.0, "%.4g")
        elif kind == "vector_slider":
            changed, value = getattr(imgui, f"slider_float{n}")(name, list(value), lo, hi, "%.3g")
        else:
            changed, value = getattr(imgui, f"drag_float{n}")(name, list(value), 0.01, 0.0, 0.0, "%.3g")
        if param.doc:
            imgui.set_item_tooltip(param.doc)
        if changed:
            self.set_value(name, value)

    def close(self) -> None:
        if self in self.app.overlays:
            self.app.overlays.remove(self)
        self.imgui.set_current_context(self.context)
        self.gl.release()
        self.imgui.destroy_context(self.context)
