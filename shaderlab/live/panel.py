"""The live parameter panel: Dear ImGui (through imgui-bundle) drawn with moderngl over the scene.

`Panel` is an overlay of `LiveApp` (called after the scene each frame). It
builds its widgets from the scene's declared parameters (type, range, doc), so
any scene gets sliders, colour pickers and checkboxes without extra code.
Changing a widget writes `renderer.params`, which the next frame sends as
uniforms. Input goes to ImGui first; the window's own handlers (orbit, keys)
get an event only when ImGui does not want it. Tab shows or hides the panel.

`ImGuiRenderer` is the GL side only: it turns ImGui draw lists into moderngl
draw calls and keeps ImGui's textures (the font atlas) on the GPU.
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path
from typing import Any

from ..base.errors import SceneError, UsageError
from ..lab.controls import control_kind, control_value
from .probe import CHANNELS, format_probe

__all__ = ["Panel", "ImGuiRenderer", "require_imgui", "set_args", "control_kind", "control_value"]

PANEL_EXTRA_MESSAGE = (
    "the live parameter panel needs imgui-bundle: pip install 'shaderlab[live]' "
    "(the window runs without the panel meanwhile)"
)

_VERTEX = """#version 330 core
uniform mat4 projection;
in vec2 in_position;
in vec2 in_uv;
in vec4 in_color;
out vec2 uv;
out vec4 color;
void main() {
    uv = in_uv;
    color = in_color;
    gl_Position = projection * vec4(in_position, 0.0, 1.0);
}
"""

_FRAGMENT = """#version 330 core
uniform sampler2D atlas;
in vec2 uv;
in vec4 color;
out vec4 frag_color;
void main() { frag_color = color * texture(atlas, uv); }
"""


def require_imgui():
    """Return the imgui module, or raise UsageError naming the `live` extra."""
    try:
        from imgui_bundle import imgui
    except ImportError:
        raise UsageError(PANEL_EXTRA_MESSAGE) from None
    return imgui


def set_args(scene, params: dict[str, Any], preset: str | None = None) -> str:
    """The arguments that reproduce `params`: `--preset NAME` (if one is applied), then `--set NAME=VALUE`
    for each value that differs from the preset's (or the defaults), in the scene's declaration order."""
    base = scene.param_values(preset if preset in scene.presets else None)
    parts = [f"--preset {preset}"] if preset in scene.presets else []
    for name, p in scene.params.items():
        if name in params and p.format(params[name]) != p.format(base[name]):
            parts.append(f"--set {name}={p.format(params[name])}")
    return " ".join(parts)


class ImGuiRenderer:
    """Draws ImGui draw data with moderngl; owns the GL objects and the textures ImGui asks for."""

    def __init__(self, ctx):
        import moderngl

        imgui = require_imgui()
        self.imgui = imgui
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
        self.vbo = ctx.buffer(reserve=1 << 16, dynamic=True)
        self.ibo = ctx.buffer(reserve=1 << 16, dynamic=True)
        self._make_vao()
        self.textures: dict[int, Any] = {}
        self._moderngl = moderngl
        io = imgui.get_io()
        # ImGui 1.92 creates and grows its font atlas on demand; this backend uploads it (RendererHasTextures).
        io.backend_flags |= imgui.BackendFlags_.renderer_has_textures
        limit = ctx.info["GL_MAX_TEXTURE_SIZE"]
        imgui.get_platform_io().renderer_texture_max_width = limit
        imgui.get_platform_io().renderer_texture_max_height = limit

    def _make_vao(self):
        index_size = self.imgui.INDEX_SIZE
        self.vao = self.ctx.vertex_array(
            self.program,
            [(self.vbo, "2f 2f 4f1", "in_position", "in_uv", "in_color")],
            index_buffer=self.ibo,
            index_element_size=index_size,
        )

    def _upload(self, buffer_name: str, data: bytes) -> None:
        buffer = getattr(self, buffer_name)
        if len(data) > buffer.size:
            buffer.orphan(max(len(data), buffer.size * 2))
            self._make_vao()
        buffer.write(data)

    def _update_textures(self) -> None:
        imgui = self.imgui
        status = imgui.ImTextureStatus
        for tex in imgui.get_platform_io().textures:
            if tex.status == status.want_create or tex.status == status.want_updates:
                # A whole-texture upload is simpler than ImGui's per-rectangle updates and costs
                # nothing that matters for an atlas of a few hundred kilobytes.
                pixels = tex.get_pixels_array().tobytes()
                gl_tex = self.textures.get(tex.tex_id) if tex.status == status.want_updates else None
                if gl_tex is None or gl_tex.size != (tex.width, tex.height):
                    if gl_tex is not None:
                        self.textures.pop(gl_tex.glo).release()
                    gl_tex = self.ctx.texture((tex.width, tex.height), 4, pixels)
                    gl_tex.filter = (self._moderngl.LINEAR, self._moderngl.LINEAR)
                    gl_tex.repeat_x = gl_tex.repeat_y = False
                    self.textures[gl_tex.glo] = gl_tex
                    tex.set_tex_id(gl_tex.glo)
                else:
                    gl_tex.write(pixels)
                tex.status = status.ok
            elif tex.status == status.want_destroy:
                gl_tex = self.textures.pop(tex.tex_id, None)
                if gl_tex is not None:
                    gl_tex.release()
                tex.set_tex_id(0)
                tex.status = status.destroyed

    def render(self, draw_data, framebuffer_size: tuple[int, int]) -> None:
        imgui, ctx, mgl = self.imgui, self.ctx, self._moderngl
        self._update_textures()
        fb_w, fb_h = framebuffer_size
        if fb_w <= 0 or fb_h <= 0 or draw_data.display_size.x <= 0:
            return
        left, top = draw_data.display_pos.x, draw_data.display_pos.y
        right, bottom = left + draw_data.display_size.x, top + draw_data.display_size.y
        scale_x, scale_y = fb_w / draw_data.display_size.x, fb_h / draw_data.display_size.y
        projection = (
            2.0 / (right - left),
            0.0,
            0.0,
            0.0,
            0.0,
            2.0 / (top - bottom),
            0.0,
            0.0,
            0.0,
            0.0,
            -1.0,
            0.0,
            (right + left) / (left - right),
            (top + bottom) / (bottom - top),
            0.0,
            1.0,
        )
        self.program["projection"].value = projection
        self.program["atlas"].value = 0
        ctx.screen.use()
        ctx.viewport = (0, 0, fb_w, fb_h)
        ctx.enable_only(mgl.BLEND)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        ctx.blend_equation = mgl.FUNC_ADD
        try:
            for commands in draw_data.cmd_lists:
                self._upload(
                    "vbo",
                    ctypes.string_at(
                        commands.vtx_buffer.data_address(), commands.vtx_buffer.size() * imgui.VERTEX_SIZE
                    ),
                )
                self._upload(
                    "ibo",
                    ctypes.string_at(commands.idx_buffer.data_address(), commands.idx_buffer.size() * imgui.INDEX_SIZE),
                )
                for command in commands.cmd_buffer:
                    x0, y0, x1, y1 = command.clip_rect
                    x0, x1 = (x0 - left) * scale_x, (x1 - left) * scale_x
                    y0, y1 = (y0 - top) * scale_y, (y1 - top) * scale_y
                    if x1 <= x0 or y1 <= y0 or command.elem_count == 0:
                        continue
                    texture = self.textures.get(command.tex_ref.get_tex_id())
                    if texture is None:
                        continue
                    texture.use(location=0)
                    ctx.scissor = (int(x0), int(fb_h - y1), int(x1 - x0), int(y1 - y0))
                    self.vao.render(mgl.TRIANGLES, vertices=command.elem_count, first=command.idx_offset)
        finally:
            ctx.scissor = None
            ctx.disable(mgl.BLEND)

    def release(self) -> None:
        for tex in self.textures.values():
            tex.release()
        self.textures = {}
        for obj in (self.vao, self.vbo, self.ibo, self.program):
            obj.release()


def _key_map(glfw, imgui) -> dict[int, Any]:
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

    def __init__(self, app, visible: bool = True):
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
    def lab(self):
        return self.app.lab

    @property
    def scene(self):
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
        return io.want_capture_mouse if kind == "mouse" else io.want_capture_keyboard

    def _on_key(self, win, key, scancode, action, mods):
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

    def _on_char(self, win, codepoint):
        if self.visible:
            self.imgui.get_io().add_input_character(codepoint)

    def _on_button(self, win, button, action, mods):
        if self.visible and button < 5:
            self.imgui.get_io().add_mouse_button_event(button, action == self.glfw.PRESS)
        # A release always reaches the app, so a drag that ends over the panel does not stick.
        if not self._wants("mouse") or action == self.glfw.RELEASE:
            self.app._on_button(win, button, action, mods)

    def _on_cursor(self, win, x, y):
        self.imgui.get_io().add_mouse_pos_event(x, y)
        if not self._wants("mouse") or self.app.pressed:
            self.app._on_cursor(win, x, y)

    def _on_scroll(self, win, dx, dy):
        if self.visible:
            self.imgui.get_io().add_mouse_wheel_event(dx, dy)
        if not self._wants("mouse"):
            self.app._on_scroll(win, dx, dy)

    # ------------------------------------------------------------- drawing

    def __call__(self, app) -> None:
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

        def framebuffer_rect(pos, size) -> tuple[int, int, int, int]:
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

    def _draw_error(self, errors: list[str], win_w: int, win_h: int, framebuffer_rect):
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
            history = self.timings.get(p.index)
            if not history or p.index not in latest:
                continue
            import numpy as np

            name = ", ".join(Path(s).name for s in p.spec.sources)
            imgui.plot_lines(
                f"{p.index + 1}. {name}",
                np.array(history, "f4"),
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

    def _draw_param(self, name: str, param) -> None:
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
            changed, value = imgui.slider_int(name, int(value), int(lo), int(hi))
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
