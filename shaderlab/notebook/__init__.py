"""shaderlab in Jupyter: `view(scene, **open_options)`, a live view that renders in the kernel.

    import shaderlab.notebook
    v = shaderlab.notebook.view("sdf_primitives", size=(480, 270))
    v                                  # the last expression of a cell shows it

The view keeps rendering (play/pause, step, a time slider), streams its frames to the browser
(never more than one frame in flight; JPEG or PNG, whichever is smaller), turns a drag on the
picture into iMouse and a camera orbit exactly as `shaderlab live` does, shows a control for each
parameter (slider, checkbox, colour picker or one control per vector component, from the
parameter's type, range and doc) and a preset drop-down, and reloads when a file of the scene is
saved: a broken save keeps the last good frame and shows the error, with its file and line, under
the picture. It needs the `notebook` extra: pip install 'shaderlab[notebook]'.

`Lab.animate(seconds, fps)` (an inline MP4 or GIF) and `Lab._repr_png_` need nothing extra, nor
does `web_view(scene)`: the scene's self-contained WebGL2 page in an iframe, which runs in the
browser alone (a notebook exported to HTML, a viewer without a kernel).
"""

from __future__ import annotations

from typing import Any

__all__ = ["view", "web_view", "WebView", "NOTEBOOK_EXTRA_MESSAGE"]

NOTEBOOK_EXTRA_MESSAGE = "the notebook view needs jupyter_rfb and ipywidgets: pip install 'shaderlab[notebook]'"


def view(scene: Any, *, playing: bool = True, scale: int | None = None, quality: int = 80, **open_options: Any) -> Any:
    """A live view of `scene` (a name, a path, a `Scene` or an open `Lab`) for a notebook.

    `open_options` are `shaderlab.open`'s (size, params, preset, camera, defines, ...); the lab is
    opened with strict=False, so a shader that does not compile shows its error instead of raising.
    `playing=False` starts paused on the first frame; `scale` is the picture's size in browser pixels
    per render pixel (default: fit about 480x360); `quality` is the JPEG quality of moving frames.
    Returns a `View` (an ipywidgets box): show it, and call `close()` when done.
    """
    try:
        from .viewer import View
    except ImportError:
        from ..base.errors import UsageError

        raise UsageError(NOTEBOOK_EXTRA_MESSAGE) from None
    from ..lab.lab import Lab

    if isinstance(scene, Lab):
        if open_options:
            from ..base.errors import UsageError

            raise UsageError(f"view: options {', '.join(sorted(open_options))} need a scene, not an open Lab")
        return View(scene, owns_lab=False, playing=playing, scale=scale, quality=quality)
    open_options.setdefault("strict", False)
    lab = Lab(scene, **open_options)
    try:
        return View(lab, owns_lab=True, playing=playing, scale=scale, quality=quality)
    except BaseException:
        lab.close()
        raise


class WebView:
    """A scene's WebGL2 page shown inline as an iframe (`srcdoc`): it needs no kernel to run."""

    def __init__(self, page: str, width: int, height: int):
        self.page = page
        self.width, self.height = width, height

    def _repr_html_(self) -> str:
        import html

        return (
            f'<iframe srcdoc="{html.escape(self.page, quote=True)}" width="{self.width}" height="{self.height}" '
            'style="border: 0" sandbox="allow-scripts"></iframe>'
        )


def web_view(scene: Any, **options: Any) -> WebView:
    """`scene`'s self-contained WebGL2 page (see `shaderlab.export_html` for the options: size,
    params, preset, defines, include_dirs, title) to show in a notebook cell."""
    from ..apps.web import html_of, page_data

    data = page_data(scene, **options)
    page = html_of(data)
    width, height = data["size"]
    shown = max(width, min(2 * width, 720))
    return WebView(page, shown + 40, round(height * shown / width) + 260)
