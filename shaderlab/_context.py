"""Where GL contexts come from: EGL headless or a glfw window. Nothing else makes one."""

from __future__ import annotations

from ._errors import RenderError

__all__ = ["headless_context", "Window"]

GL_REQUIRE = 430


def headless_context(device_index: int | None = None):
    """A standalone OpenGL 4.3+ core context through EGL (no display needed); `device_index`: which
    EGL device (of eglQueryDevicesEXT's list) renders, default the driver's first."""
    import moderngl

    extra = {} if device_index is None else {"device_index": int(device_index)}
    try:
        return moderngl.create_context(standalone=True, backend="egl", require=GL_REQUIRE, **extra)
    except Exception as err:
        raise RenderError(
            f"cannot create a headless OpenGL {GL_REQUIRE // 100}.{GL_REQUIRE // 10 % 10} context through EGL: {err}"
        ) from None


class Window:
    """A glfw window with an OpenGL 4.3+ core context, made current on this thread."""

    def __init__(self, title: str, size: tuple[int, int], visible: bool = True):
        import glfw
        import moderngl

        self.glfw = glfw
        if not glfw.init():
            raise RenderError(
                "cannot open a window: glfw failed to initialise (is there a display? "
                "use `xvfb-run -a shaderlab live ...` without one)"
            )
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.VISIBLE, visible)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, False)
        self.handle = glfw.create_window(size[0], size[1], title, None, None)
        if not self.handle:
            glfw.terminate()
            raise RenderError("cannot open a window with an OpenGL 4.3 core context")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(0)
        self.ctx = moderngl.create_context(require=GL_REQUIRE)

    @property
    def framebuffer_size(self) -> tuple[int, int]:
        return self.glfw.get_framebuffer_size(self.handle)

    def close(self) -> None:
        self.ctx.release()
        self.glfw.destroy_window(self.handle)
        self.glfw.terminate()
