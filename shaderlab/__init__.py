"""shaderlab: a hot-reloading GLSL shader lab.

Scene files (TOML) describe programs, targets and passes; `Renderer` runs them
on any moderngl context; `shaderlab.main` is the command line. Names are
imported on first use, so `shaderlab render` starts without loading what it
does not need.
"""
from importlib import import_module

__all__ = [
    "Scene", "load_scene", "find_scene", "list_scenes", "Renderer", "FrameInputs",
    "ShaderlabError", "SceneError", "UsageError", "CompileError", "RenderError", "main",
]
__version__ = "0.1.0"

_HOME = {
    "Scene": "_scene", "load_scene": "_scene", "find_scene": "_scene", "list_scenes": "_scene",
    "Renderer": "_renderer", "FrameInputs": "_renderer",
    "ShaderlabError": "_errors", "SceneError": "_errors", "UsageError": "_errors",
    "CompileError": "_errors", "RenderError": "_errors",
}


def __getattr__(name):
    if name in _HOME:
        return getattr(import_module(f".{_HOME[name]}", __name__), name)
    raise AttributeError(f"module 'shaderlab' has no attribute {name!r}")


def main(argv=None) -> int:
    from ._cli import main as _main

    return _main(argv)
