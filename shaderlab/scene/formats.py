"""The registry of scene formats: which reader, of which format module, reads a scene.

The model (`Scene`) asks the registry for a reader by name instead of importing a format, so it
knows no file format. Each reader is named here with the module of this package that defines it,
and that module is imported the first time its reader is asked for: a render of one GLSL file
never loads the TOML or Shadertoy readers. A new format is one module and its lines below.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any, Callable

__all__ = ["register", "reader", "suffix_reader", "reader_names"]

# reader name -> (module of this package, function in it)
_HOMES: dict[str, tuple[str, str]] = {
    "toml-text": ("toml", "scene_from_toml_text"),
    "toml-file": ("toml", "load_toml_file"),
    "glsl-text": ("single_file", "scene_from_glsl_text"),
    "glsl-file": ("single_file", "load_glsl_file"),
    "file-channels": ("channels", "add_file_channels"),
    "shadertoy-json": ("shadertoy", "load_shadertoy_file"),
}
_SUFFIXES: dict[str, str] = {".toml": "toml-file", ".json": "shadertoy-json"}
_READERS: dict[str, Callable[..., Any]] = {}


def register(name: str, fn: Callable[..., Any], suffixes: tuple[str, ...] = ()) -> None:
    """Register `fn` as the reader called `name` (in place of any named above); files with one of
    `suffixes` are read with it."""
    _READERS[name] = fn
    for suffix in suffixes:
        _SUFFIXES[suffix] = name


def reader_names() -> list[str]:
    return sorted(set(_HOMES) | set(_READERS))


def reader(name: str) -> Callable[..., Any]:
    """The reader called `name`, its module imported on first use."""
    fn = _READERS.get(name)
    if fn is None:
        if name not in _HOMES:
            raise KeyError(f"no scene reader called {name!r}; readers: {', '.join(reader_names())}")
        module, function = _HOMES[name]
        fn = _READERS[name] = getattr(import_module(f"{__package__}.{module}"), function)
    return fn


def suffix_reader(suffix: str) -> Callable[..., Any] | None:
    """The reader registered for files ending in `suffix` (lower case, with the dot), or None."""
    name = _SUFFIXES.get(suffix.lower())
    return None if name is None else reader(name)
