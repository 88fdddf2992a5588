"""Where GL contexts come from: a headless backend or a glfw window. Nothing else makes one.

Headless backends are tried in the platform's order (Linux: EGL, then OSMesa where libOSMesa is
installed, then a hidden window; macOS: CGL, then a hidden window; Windows: WGL, then a hidden
window) and the first that gives an OpenGL 3.3+ core context wins. Each asks for the highest
version the driver offers; what a scene may use on that version is the planner's business
(`_plan.glsl_version`). `SHADERLAB_GL=egl|osmesa|cgl|wgl|window` forces one backend. When none
works, one error lists every backend tried and why it failed.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable

from ..base.errors import RenderError, UsageError

__all__ = ["headless_context", "Window", "BACKENDS", "backend_order", "GL_MINIMUM", "version_text"]

GL_MINIMUM = 330  # fullscreen and mesh passes run on OpenGL 3.3 core
BACKENDS = ("egl", "osmesa", "cgl", "wgl", "window")
ENV = "SHADERLAB_GL"


def version_text(code: int) -> str:
    """430 -> '4.3'."""
    return f"{code // 100}.{code // 10 % 10}"


def backend_order(platform: str | None = None, forced: str | None = None) -> tuple[str, ...]:
    """The headless backends to try, in order, on `platform` (sys.platform); `forced`: SHADERLAB_GL."""
    platform = sys.platform if platform is None else platform
    if forced is not None and forced.strip():
        name = forced.strip().lower()
        if name not in BACKENDS:
            raise UsageError(f"{ENV}={forced!r}: expected one of: {', '.join(BACKENDS)}")
        return (name,)
    if platform == "darwin":
        return ("cgl", "window")
    if platform.startswith(("win", "cygwin")):
        return ("wgl", "window")
    return ("egl", "osmesa", "window")


def headless_context(device_index: int | None = None, *, order: tuple[str, ...] | None = None) -> Any:
    """A standalone OpenGL 3.3+ core context at the highest version offered (no display needed).

    `device_index`: which EGL device (of eglQueryDevicesEXT's list) renders (a farm worker's GPU);
    only EGL is tried then. `order`: the backends to try (default: the platform's, or SHADERLAB_GL)."""
    if order is None:
        order = ("egl",) if device_index is not None else backend_order(forced=os.environ.get(ENV))
    failures = []
    for name in order:
        try:
            maker = _BACKEND_MAKERS[name]
            ctx = maker(device_index) if name == "egl" and device_index is not None else maker()
        except Exception as err:  # every backend fails its own way (ctypes, glcontext, glfw)
            failures.append(f"{name}: {_reason(err)}")
            continue
        if ctx.version_code < GL_MINIMUM:
            failures.append(f"{name}: OpenGL {version_text(ctx.version_code)}, shaderlab needs 3.3 core or later")
            ctx.release()
            continue
        ctx.extra = {"backend": name}
        return ctx
    tried = "; ".join(failures)
    forced = f" ({ENV} chose {order[0]})" if len(order) == 1 else f" (set {ENV} to choose one of {', '.join(BACKENDS)})"
    raise RenderError(f"cannot create a headless OpenGL 3.3+ context; tried {tried}{forced}")


def _reason(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text[:200]


# the sonames every Linux GL stack installs (glvnd's and Mesa's alike); what ctypes.util.find_library
# answers after running ldconfig or a compiler, which costs a one-image render about a tenth of its time
_EGL_LIBRARIES = {"libgl": "libGL.so.1", "libegl": "libEGL.so.1"}


def _egl(device_index: int | None = None) -> Any:
    import moderngl

    extra = {} if device_index is None else {"device_index": int(device_index)}
    if sys.platform.startswith("linux") and not any(k.startswith("GLCONTEXT_") for k in os.environ):
        from glcontext import egl

        try:
            loader = egl.create_context(glversion=GL_MINIMUM, mode="standalone", **_EGL_LIBRARIES, **extra)
        except Exception:  # libraries under other names: glcontext finds them below
            pass
        else:
            try:
                # moderngl's stub types each **settings value as a dict; glcontext takes a loader object here
                return moderngl.create_context(standalone=True, context=loader, require=GL_MINIMUM)  # type: ignore[arg-type]
            except Exception:
                loader.release()
                raise
    # moderngl's stub types each **settings value as a dict; glcontext takes strings and ints
    return moderngl.create_context(standalone=True, backend="egl", require=GL_MINIMUM, **extra)  # type: ignore[arg-type]


def _standalone() -> Any:
    """moderngl's platform context: CGL on macOS, WGL on Windows (glcontext picks by platform)."""
    import moderngl

    return moderngl.create_context(standalone=True, require=GL_MINIMUM)


def _cgl() -> Any:
    if sys.platform != "darwin":
        raise RuntimeError("CGL exists only on macOS")
    return _standalone()


def _wgl() -> Any:
    if not sys.platform.startswith(("win", "cygwin")):
        raise RuntimeError("WGL exists only on Windows")
    return _standalone()


# OSMesa's constants (GL/osmesa.h)
_OSMESA_FORMAT, _OSMESA_RGBA, _OSMESA_DEPTH_BITS = 0x22, 0x1908, 0x30
_OSMESA_PROFILE, _OSMESA_CORE_PROFILE = 0x33, 0x34
_OSMESA_MAJOR, _OSMESA_MINOR = 0x36, 0x37
_GL_UNSIGNED_BYTE = 0x1401
_CORE_VERSIONS = ((4, 6), (4, 5), (4, 3), (4, 2), (4, 1), (4, 0), (3, 3))


class _OSMesaLoader:
    """A core-profile OSMesa context made current on a 1x1 buffer, as moderngl's function loader
    (glcontext has no OSMesa backend). Everything draws into framebuffer objects."""

    def __init__(self) -> None:
        import ctypes
        from ctypes.util import find_library

        name = find_library("OSMesa")
        if name is None:
            raise RuntimeError("libOSMesa not found (Debian/Ubuntu: apt-get install libosmesa6)")
        lib = ctypes.CDLL(name)
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        self.lib = lib
        self.handle = None
        for major, minor in _CORE_VERSIONS:  # the first one the library accepts is its highest
            attrs = (ctypes.c_int * 11)(
                _OSMESA_FORMAT,
                _OSMESA_RGBA,
                _OSMESA_DEPTH_BITS,
                24,
                _OSMESA_PROFILE,
                _OSMESA_CORE_PROFILE,
                _OSMESA_MAJOR,
                major,
                _OSMESA_MINOR,
                minor,
                0,
            )
            self.handle = lib.OSMesaCreateContextAttribs(attrs, None)
            if self.handle:
                break
        if not self.handle:
            raise RuntimeError("OSMesaCreateContextAttribs gave no core-profile context (3.3 to 4.6 asked)")
        self.buffer = (ctypes.c_ubyte * 4)()
        if not lib.OSMesaMakeCurrent(self.handle, self.buffer, _GL_UNSIGNED_BYTE, 1, 1):
            self.release()
            raise RuntimeError("OSMesaMakeCurrent failed")

    def load_opengl_function(self, name: str) -> int:
        return self.lib.OSMesaGetProcAddress(name.encode()) or 0

    def release(self) -> None:
        if self.handle:
            self.lib.OSMesaDestroyContext(self.handle)
            self.handle = None


def _osmesa() -> Any:
    import moderngl

    loader = _OSMesaLoader()
    try:
        # moderngl's stub types each **settings value as a dict; glcontext takes a loader object here
        ctx = moderngl.create_context(standalone=True, context=loader, require=GL_MINIMUM)  # type: ignore[arg-type]
    except Exception:
        loader.release()
        raise
    _KEEP.append(loader)  # the context lives as long as the process's shared context
    return ctx


def _hidden_window() -> Any:
    import warnings

    with warnings.catch_warnings():  # glfw warns before failing; the failure itself is the message
        warnings.simplefilter("ignore")
        window = Window("shaderlab", (16, 16), visible=False)
    _KEEP.append(window)
    return window.ctx


_KEEP: list[Any] = []
_BACKEND_MAKERS: dict[str, Callable[..., Any]] = {  # egl's also takes a device index
    "egl": _egl,
    "osmesa": _osmesa,
    "cgl": _cgl,
    "wgl": _wgl,
    "window": _hidden_window,
}


def window_hints(platform: str | None = None) -> list[tuple[str, int | str]]:
    """glfw context hints (names of glfw constants): macOS offers at most 4.1 core, and only with
    forward compatibility; elsewhere a 3.3 core request gets the driver's highest core version."""
    platform = sys.platform if platform is None else platform
    major, minor = (4, 1) if platform == "darwin" else (3, 3)
    return [
        ("CONTEXT_VERSION_MAJOR", major),
        ("CONTEXT_VERSION_MINOR", minor),
        ("OPENGL_PROFILE", "OPENGL_CORE_PROFILE"),  # a str names another glfw constant
        ("OPENGL_FORWARD_COMPAT", 1),
        ("COCOA_RETINA_FRAMEBUFFER", 1),
    ]


class Window:
    """A glfw window with an OpenGL 3.3+ core context (4.1 on macOS), made current on this thread.

    `size` is in pixels: on a Retina display (content scale 2) the window is made half as large in
    screen units, so its framebuffer has `size` pixels and each rendered pixel is one screen pixel.
    """

    def __init__(self, title: str, size: tuple[int, int], visible: bool = True):
        import glfw
        import moderngl

        self.glfw = glfw
        if not glfw.init():
            raise RenderError(
                "cannot open a window: glfw failed to initialise (is there a display? "
                "use `xvfb-run -a shaderlab live ...` without one)"
            )
        for hint, value in window_hints():
            if hasattr(glfw, hint):  # COCOA_RETINA_FRAMEBUFFER is missing from old pyGLFW releases
                glfw.window_hint(getattr(glfw, hint), getattr(glfw, value) if isinstance(value, str) else value)
        glfw.window_hint(glfw.VISIBLE, visible)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, False)
        self.handle = glfw.create_window(size[0], size[1], title, None, None)
        if not self.handle:
            glfw.terminate()
            raise RenderError("cannot open a window with an OpenGL 3.3+ core context (4.1 on macOS)")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(0)
        fb_w, fb_h = glfw.get_framebuffer_size(self.handle)
        if (fb_w, fb_h) != tuple(size) and fb_w > 0 and fb_h > 0:  # Retina: screen units != pixels
            scaled = window_size_for(size, (fb_w, fb_h), glfw.get_window_size(self.handle))
            glfw.set_window_size(self.handle, *scaled)
        try:
            self.ctx = moderngl.create_context(require=GL_MINIMUM)
        except Exception as err:
            glfw.destroy_window(self.handle)
            glfw.terminate()
            raise RenderError(f"cannot use the window's OpenGL context: {_reason(err)}") from None

    @property
    def framebuffer_size(self) -> tuple[int, int]:
        """Pixels (on Retina, twice the window size in screen units)."""
        return self.glfw.get_framebuffer_size(self.handle)

    @property
    def content_scale(self) -> tuple[float, float]:
        """Framebuffer pixels per screen unit along x and y (2 on Retina, 1 elsewhere)."""
        w, h = self.glfw.get_window_size(self.handle)
        fb_w, fb_h = self.framebuffer_size
        return (fb_w / max(w, 1), fb_h / max(h, 1))

    def close(self) -> None:
        self.ctx.release()
        self.glfw.destroy_window(self.handle)
        self.glfw.terminate()


def window_size_for(pixels: tuple[int, int], framebuffer: tuple[int, int], window: tuple[int, int]) -> tuple[int, int]:
    """The window size in screen units whose framebuffer has `pixels`, given the present framebuffer
    and window sizes (their ratio is the content scale)."""
    sx = framebuffer[0] / max(window[0], 1)
    sy = framebuffer[1] / max(window[1], 1)
    return (max(1, round(pixels[0] / sx)), max(1, round(pixels[1] / sy)))


def cursor_to_pixels(
    cursor: tuple[float, float], window: tuple[int, int], render: tuple[int, int]
) -> tuple[float, float]:
    """A cursor position (screen units, y down, from glfw) as a pixel of the render (y up, iMouse).

    Dividing by the window size in the same screen units makes the content scale cancel: the same
    point of the picture gives the same pixel on a Retina and a standard display."""
    x, y = cursor
    w, h = window
    return x * render[0] / max(w, 1), (h - y) * render[1] / max(h, 1)
