"""shaderlab: a hot-reloading GLSL shader lab.

A scene (a TOML file, a single Shadertoy-style GLSL file, or a `Scene` made from text) names GLSL
programs and how they connect. From Python::

    import shaderlab
    image = shaderlab.render("feedback", size=(256, 144), frames=30)   # numpy (h, w, 4) uint8
    with shaderlab.open("volumetric_clouds", size=(320, 180)) as lab:
        lab.set(coverage=0.7)
        lab.step(4)
        lab.image().save("clouds.png")

Public names: `render`, `open`, `Lab`, `Scene`, `headless`, `FrameInputs`, `list_scenes`,
`load_scene`, `plan`, `compare` (PSNR/SSIM of two renders, a `Comparison`), the errors (`ShaderlabError` and its subclasses `SceneError`,
`UsageError`, `CompileError`, `RenderError`), `main` (the command line) and `__version__`.
`shaderlab.mesh` has the mesh readers and writers, `shaderlab.notebook` the live Jupyter view.
Names are imported on first use, so `import shaderlab` loads neither numpy nor GL. The API reference is docs/api.md.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__all__ = [
    "render",
    "open",
    "Lab",
    "Scene",
    "headless",
    "FrameInputs",
    "list_scenes",
    "load_scene",
    "plan",
    "compare",
    "Comparison",
    "ShaderlabError",
    "SceneError",
    "UsageError",
    "CompileError",
    "RenderError",
    "main",
    "__version__",
]
__version__ = "0.2.0"

_HOME = {
    "render": ("_lab", "render"),
    "open": ("_lab", "open_lab"),
    "Lab": ("_lab", "Lab"),
    "headless": ("_lab", "headless"),
    "Scene": ("_scene", "Scene"),
    "list_scenes": ("_scene", "list_scenes"),
    "load_scene": ("_scene", "load_scene"),
    "plan": ("_plan", "plan"),
    "compare": ("_compare", "compare"),
    "Comparison": ("_compare", "Comparison"),
    "FrameInputs": ("_uniforms", "FrameInputs"),
    "ShaderlabError": ("_errors", "ShaderlabError"),
    "SceneError": ("_errors", "SceneError"),
    "UsageError": ("_errors", "UsageError"),
    "CompileError": ("_errors", "CompileError"),
    "RenderError": ("_errors", "RenderError"),
}

if TYPE_CHECKING:  # for type checkers and IDEs; at run time the names load on first use
    from ._compare import Comparison, compare
    from ._errors import CompileError, RenderError, SceneError, ShaderlabError, UsageError
    from ._lab import Lab, headless, render
    from ._lab import open_lab as open
    from ._plan import plan
    from ._scene import Scene, list_scenes, load_scene
    from ._uniforms import FrameInputs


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
    from ._cli import main as _main

    return _main(argv)
