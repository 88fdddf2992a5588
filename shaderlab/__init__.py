"""shaderlab: a hot-reloading GLSL shader lab.

Scene files (TOML) describe programs, targets and passes; `Renderer` runs them
on any moderngl context; `shaderlab.main` is the command line.
"""
from ._errors import CompileError, RenderError, SceneError, ShaderlabError, UsageError
from ._scene import Scene, find_scene, list_scenes, load_scene
from ._renderer import FrameInputs, Renderer

__all__ = [
    "Scene", "load_scene", "find_scene", "list_scenes", "Renderer", "FrameInputs",
    "ShaderlabError", "SceneError", "UsageError", "CompileError", "RenderError", "main",
]
__version__ = "0.1.0"


def main(argv=None) -> int:
    from ._cli import main as _main

    return _main(argv)
