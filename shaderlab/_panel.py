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
from typing import Any

from ._errors import SceneError, UsageError

__all__ = ["Panel", "ImGuiRenderer", "require_imgui", "set_args", "control_kind", "control_value"]

PANEL_EXTRA_MESSAGE = (
    "the live parameter panel needs imgui-bundle: pip install 'shaderlab[panel]' "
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
    """Return the imgui module, or raise UsageError naming the `panel` extra."""
    try:
        from imgui_bundle import imgui
    except ImportError:
        raise UsageError(PANEL_EXTRA_MESSAGE) from None
    return imgui


def set_args(scene, params: dict[str, Any]) -> str:
    """The values as `--set NAME=VALUE` arguments, in the scene's declaration order."""
    return " ".join(f"--set {name}={p.format(params[name])}" for name, p in scene.params.items() if name in params)


def control_kind(param) -> str:
    """The control a parameter gets from its type and range, in the live panel and the notebook view alike.

    checkbox (bool), color (a colour picker), int_slider / int_field (int with / without a range),
    slider / field (float), vector_slider / vector_field (vec2-4, one control per component).
    """
    ranged = param.range is not None
    if param.type == "bool":
        return "checkbox"
    if param.type == "color":
        return "color"
    if param.type == "int":
        return "int_slider" if ranged else "int_field"
    if param.components == 1:
        return "slider" if ranged else "field"
    return "vector_slider" if ranged else "vector_field"


def control_value(param, value: Any) -> Any:
    """A value from a control, as the parameter takes it: clamped to the range, ints rounded, checked.

    Raises UsageError (naming the parameter) for a value of the wrong kind.
    """
    if param.range is not None and param.type not in ("bool",):
        lo, hi = param.range
        value = (
            [min(max(float(v), lo), hi) for v in value] if isinstance(value, (list, tuple)) else min(max(value, lo), hi)
        )
    if param.type == "int":
        value = int(round(value))
    try:
        return param.coerce(value, "panel")
    except SceneError as err:
        raise UsageError(str(err)) from None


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

    width = 340  # initial panel width in window pixels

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
        return set_args(self.scene, self.lab.params)

    def copy_as_set(self) -> str:
        """Put the current values on the clipboard as --set arguments and print them."""
        text = self.set_args()
        self.glfw.set_clipboard_string(None, text)
        print(text, file=sys.stderr)
        self.last_copied = text
        return text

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
        if not self.visible:
            self.rect = None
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
        imgui.set_next_window_pos(imgui.ImVec2(8, 8), imgui.Cond_.first_use_ever)
        # Height 0: ImGui fits the height to the contents on first use.
        imgui.set_next_window_size(imgui.ImVec2(min(self.width, max(win_w - 16, 64)), 0), imgui.Cond_.first_use_ever)
        imgui.set_next_window_bg_alpha(0.85)
        imgui.begin(f"{self.scene.title}###shaderlab-panel")
        self._draw_contents()
        pos, size = imgui.get_window_pos(), imgui.get_window_size()
        imgui.end()
        imgui.render()
        sx, sy = fb_w / max(win_w, 1), fb_h / max(win_h, 1)
        x0, y0 = max(int(pos.x * sx), 0), max(int(pos.y * sy), 0)
        x1, y1 = min(int((pos.x + size.x) * sx + 1), fb_w), min(int((pos.y + size.y) * sy + 1), fb_h)
        self.rect = (x0, y0, x1 - x0, y1 - y0)
        self.gl.render(imgui.get_draw_data(), (fb_w, fb_h))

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
            if imgui.button("copy as --set"):
                self.copy_as_set()
            imgui.set_item_tooltip("put the current values on the clipboard as --set arguments (and print them)")
            imgui.same_line()
            if imgui.button("defaults"):
                self.apply_preset(None)
        errors = self.app.lab.errors
        self.shown_error = errors[-1] if errors else None
        if errors:
            imgui.separator()
            imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.45, 1.0), "last error:")
            imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.7, 0.7, 1.0))
            imgui.text_wrapped(errors[-1])
            imgui.pop_style_color()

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
        from ._timer import ClockTimer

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
