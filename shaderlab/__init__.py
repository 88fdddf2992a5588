"""shaderlab: a hot-reloading GLSL shader lab.

A scene (a TOML file, a single Shadertoy-style GLSL file, or a `Scene` made from text) names GLSL
programs and how they connect. From Python::

    import shaderlab
    image = shaderlab.render("feedback", size=(256, 144), frames=30)   # numpy (h, w, 4) uint8
    with shaderlab.open("volumetric_clouds", size=(320, 180)) as lab:
        lab.set(coverage=0.7)
        lab.step(4)
        lab.image().save("clouds.png")

Public names: `render`, `open`, `Lab`, `RenderOptions` (every option of a render, checked once), `Scene`, `headless`, `FrameInputs`, `list_scenes`,
`load_scene`, `plan`, `export_html` (a self-contained WebGL2 page), `compare` (PSNR/SSIM of two renders, a `Comparison`), `save_snapshot` and
`load_snapshot` (a `Lab.snapshot()` in an .npz file), `encode_png` and `png_encoders` (the PNG writer of
every render, on raw pixel bytes), the errors (`ShaderlabError` and its subclasses `SceneError`,
`UsageError`, `CompileError`, `RenderError`), `main` (the command line) and `__version__`.
`shaderlab.mesh` has the mesh readers and writers, `shaderlab.notebook` the live Jupyter view.
Names are imported on first use, so `import shaderlab` loads neither numpy nor GL. The API reference is the docs site's API page.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from .base.version import __version__

__all__ = [
    "render",
    "open",
    "Lab",
    "Scene",
    "RenderOptions",
    "headless",
    "FrameInputs",
    "list_scenes",
    "load_scene",
    "plan",
    "export_html",
    "compare",
    "Comparison",
    "save_snapshot",
    "load_snapshot",
    "encode_png",
    "png_encoders",
    "ShaderlabError",
    "SceneError",
    "UsageError",
    "CompileError",
    "RenderError",
    "main",
    "__version__",
]

_HOME = {
    "render": ("lab.lab", "render"),
    "open": ("lab.lab", "open_lab"),
    "Lab": ("lab.lab", "Lab"),
    "headless": ("lab.lab", "headless"),
    "RenderOptions": ("lab.options", "RenderOptions"),
    "Scene": ("scene.model", "Scene"),
    "list_scenes": ("scene.loaders", "list_scenes"),
    "load_scene": ("scene.loaders", "load_scene"),
    "plan": ("planning.plan", "plan"),
    "export_html": ("apps.web", "export_html"),
    "compare": ("apps.compare", "compare"),
    "Comparison": ("apps.compare", "Comparison"),
    "save_snapshot": ("lab.snapshot", "save_snapshot"),
    "load_snapshot": ("lab.snapshot", "load_snapshot"),
    "FrameInputs": ("base.uniforms", "FrameInputs"),
    "encode_png": ("outputs.png", "encode_png"),
    "png_encoders": ("outputs.png", "available_encoders"),
    "ShaderlabError": ("base.errors", "ShaderlabError"),
    "SceneError": ("base.errors", "SceneError"),
    "UsageError": ("base.errors", "UsageError"),
    "CompileError": ("base.errors", "CompileError"),
    "RenderError": ("base.errors", "RenderError"),
}

if TYPE_CHECKING:  # for type checkers and IDEs; at run time the names load on first use
    from .apps.compare import Comparison, compare
    from .apps.web import export_html
    from .base.errors import CompileError, RenderError, SceneError, ShaderlabError, UsageError
    from .base.uniforms import FrameInputs
    from .lab.lab import Lab, headless, render
    from .lab.lab import open_lab as open
    from .lab.options import RenderOptions
    from .lab.snapshot import load_snapshot, save_snapshot
    from .outputs.png import available_encoders as png_encoders
    from .outputs.png import encode_png
    from .planning.plan import plan
    from .scene.loaders import list_scenes, load_scene
    from .scene.model import Scene


def __getattr__(name: str) -> Any:
    if name in _HOME:
        module, attr = _HOME[name]
        value = getattr(import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    if name in ("mesh", "notebook", "session"):
        return import_module(f".{name}", __name__)
    raise AttributeError(f"module 'shaderlab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(__all__) | {"mesh", "notebook", "session"} | set(globals()))


def main(argv: list[str] | None = None) -> int:
    """The `shaderlab` command line; returns its exit code."""
    from .cli import main as _main

    return _main(argv)
