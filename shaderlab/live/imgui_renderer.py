"""`ImGuiRenderer`: the panel's GL side only. It turns ImGui draw lists into moderngl draw calls and
keeps ImGui's textures (the font atlas) on the GPU."""

from __future__ import annotations

import ctypes
from typing import Any

from ..base.errors import UsageError

__all__ = ["ImGuiRenderer", "require_imgui", "PANEL_EXTRA_MESSAGE"]

PANEL_EXTRA_MESSAGE = (
    "the live parameter panel needs imgui-bundle: pip install 'shaderlab[live]' "
    "(the window runs without the panel meanwhile)"
)


def require_imgui() -> Any:
    """Return the imgui module, or raise UsageError naming the `live` extra."""
    try:
        from imgui_bundle import imgui
    except ImportError:
        raise UsageError(PANEL_EXTRA_MESSAGE) from None
    return imgui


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


class ImGuiRenderer:
    """Draws ImGui draw data with moderngl; owns the GL objects and the textures ImGui asks for."""

    def __init__(self, ctx: Any) -> None:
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

    def _make_vao(self) -> None:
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

    def render(self, draw_data: Any, framebuffer_size: tuple[int, int]) -> None:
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
