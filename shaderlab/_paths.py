"""Where the shipped `glsl/` and `scenes/` folders are, for every kind of install.

A wheel carries them inside the package (`shaderlab/glsl`, `shaderlab/scenes`);
a source checkout or an editable install has them beside the package.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

__all__ = ["data_dir", "glsl_dir", "scenes_dir", "search_path"]

_PACKAGE = Path(__file__).resolve().parent


@lru_cache(maxsize=None)
def data_dir(name: str) -> Path:
    for candidate in (_PACKAGE / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"shaderlab's '{name}' folder is missing from this install")


def glsl_dir() -> Path:
    return data_dir("glsl")


def scenes_dir() -> Path:
    return data_dir("scenes")


def search_path(extra: list[str] | tuple[str, ...] = ()) -> list[Path]:
    """The GLSL include search path: glsl/, then -I folders, then SHADERLAB_PATH."""
    paths = [glsl_dir()] + [Path(p) for p in extra]
    env = os.environ.get("SHADERLAB_PATH", "")
    paths += [Path(p) for p in env.split(os.pathsep) if p]
    return paths
