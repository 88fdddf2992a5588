"""Where the shipped `glsl/` and `scenes/` folders are, for every kind of install.

A wheel carries them inside the package (`shaderlab/glsl`, `shaderlab/scenes`);
a source checkout or an editable install has them beside the package.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path, PurePath, PurePosixPath, PureWindowsPath

__all__ = [
    "display_path",
    "data_dir",
    "glsl_dir",
    "scenes_dir",
    "search_path",
    "file_name",
    "join_file",
    "looks_like_path",
    "lygia_candidates",
    "LYGIA_URL",
    "show_as",
    "display_line",
]

LYGIA_URL = "https://github.com/patriciogonzalezvivo/lygia"

_PACKAGE = Path(__file__).resolve().parent.parent  # shaderlab/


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


def lygia_candidates(name: str, including: Path, search: list[Path] | tuple[Path, ...] = ()) -> list[Path]:
    """Where `#include "lygia/..."` may be, as glslViewer looks: a `lygia` folder next to the including
    file or in any folder above it, then the checkout named by the LYGIA environment variable (the
    `lygia` folder itself or the folder holding it), then an -I folder that is the checkout itself.
    Empty for a name that does not start with `lygia/`."""
    parts = file_name(name).parts
    if not parts or parts[0] != "lygia":
        return []
    inside = PurePosixPath(*parts[1:]) if len(parts) > 1 else PurePosixPath()
    folder = Path(including).parent
    out = [Path(join_file(f, name)) for f in (folder, *folder.parents)]
    env = os.environ.get("LYGIA", "")
    if env:
        out += [Path(env) / inside, Path(env) / "lygia" / inside]
    out += [Path(d) / inside for d in search if Path(d).name == "lygia"]
    return out


def file_name(name: str, windows: bool | None = None) -> PurePath:
    """A file name written in a scene file, an `#include` or on the command line, as a path of this
    platform (`windows`: default, the running one). Windows takes both separators and drive letters;
    elsewhere a backslash in a relative name is taken for a Windows separator (a scene written on
    Windows), while a Windows absolute name (`C:\\...`) is left alone: it names nothing here."""
    windows = os.name == "nt" if windows is None else windows
    if windows:
        return PureWindowsPath(name)
    if PureWindowsPath(name).drive:
        return PurePosixPath(name)
    return PurePosixPath(name.replace("\\", "/"))


def join_file(base: PurePath, name: str) -> PurePath:
    """`name` relative to the folder `base`, in `base`'s flavour (an absolute name or a drive wins)."""
    return base / file_name(name, windows=isinstance(base, PureWindowsPath))


def looks_like_path(arg: str, windows: bool | None = None) -> bool:
    """Whether a scene argument is a file path rather than a scene name: it has a folder in it (either
    separator), a drive letter, or a scene file's suffix."""
    windows = os.name == "nt" if windows is None else windows
    if "/" in arg or "\\" in arg or (windows and PureWindowsPath(arg).drive):
        return True
    return PurePosixPath(arg).suffix.lower() in (".toml", ".glsl", ".frag", ".fs", ".json")


_SHOWN: dict[Path, tuple[str, int]] = {}  # files made for the user's own (see show_as)


def show_as(path: Path | str, shown: str, line_offset: int = 0) -> None:
    """Call a file this process wrote for one of the user's by the user's name in every message:
    a Shadertoy JSON's pass `x.json [Buffer A]` for its temporary .glsl file, whose first
    `line_offset` lines the JSON does not have (an #include of the Common pass)."""
    _SHOWN[Path(path).resolve()] = (shown, line_offset)


def display_path(path: Path | str) -> str:
    """A path as the user would type it: relative to the working folder when inside it (a file
    made for one of the user's: that one's name, see `show_as`)."""
    try:
        cwd = os.getcwd()
    except OSError:
        return str(path)
    return _display(str(path), cwd, len(_SHOWN))


@lru_cache(maxsize=4096)
def _display(path: str, cwd: str, shown_count: int) -> str:
    """display_path's answer for one path, working folder and state of `_SHOWN` (resolving a path
    costs a system call per folder in it, and a render shows the same few paths many times)."""
    try:
        resolved = Path(path).resolve()
    except OSError:
        return path
    if resolved in _SHOWN:
        return _SHOWN[resolved][0]
    try:
        return str(resolved.relative_to(Path(cwd).resolve()))
    except (ValueError, OSError):
        return path


def display_line(path: Path | str, line: int) -> str:
    """`FILE:LINE` as the user would find it (see `display_path`, `show_as`)."""
    shown, offset = _SHOWN.get(Path(path).resolve(), (None, 0))
    if shown is None:
        return f"{display_path(path)}:{line}"
    return f"{shown}:{line - offset}" if line > offset else shown
