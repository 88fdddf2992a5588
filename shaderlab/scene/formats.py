"""The registry of scene formats: each reader by name, and the file suffixes it reads.

The model (`Scene`) asks the registry for a reader by name instead of importing a format, so it
knows no file format. A reader is registered as a function (`register`) or as a function of a
module not yet imported (`register_lazy`), which is imported the first time its reader is asked
for: the package registers its own formats that way, so a render of one GLSL file never loads
the TOML or Shadertoy readers.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any, Callable

__all__ = ["register", "register_lazy", "reader", "suffix_reader", "reader_names"]

_READERS: dict[str, Callable[..., Any]] = {}
_LAZY: dict[str, tuple[str, str]] = {}  # reader name -> (module's full name, function in it)
_SUFFIXES: dict[str, str] = {}


def register(name: str, fn: Callable[..., Any], suffixes: tuple[str, ...] = ()) -> None:
    """Register `fn` as the reader called `name`; files with one of `suffixes` are read with it."""
    _READERS[name] = fn
    _LAZY.pop(name, None)
    _add_suffixes(name, suffixes)


def register_lazy(name: str, module: str, function: str, suffixes: tuple[str, ...] = ()) -> None:
    """Register `function` of `module` (a full module name) as the reader called `name`, importing
    the module only when that reader is first asked for."""
    _LAZY[name] = (module, function)
    _READERS.pop(name, None)
    _add_suffixes(name, suffixes)


def _add_suffixes(name: str, suffixes: tuple[str, ...]) -> None:
    for suffix in suffixes:
        _SUFFIXES[suffix.lower()] = name


def reader_names() -> list[str]:
    return sorted(set(_READERS) | set(_LAZY))


def reader(name: str) -> Callable[..., Any]:
    """The reader called `name` (its module imported now if it was registered lazily)."""
    fn = _READERS.get(name)
    if fn is None:
        if name not in _LAZY:
            raise KeyError(f"no scene reader called {name!r}; readers: {', '.join(reader_names())}")
        module, function = _LAZY.pop(name)
        fn = _READERS[name] = getattr(import_module(module), function)
    return fn


def suffix_reader(suffix: str) -> Callable[..., Any] | None:
    """The reader registered for files ending in `suffix` (lower case, with the dot), or None."""
    name = _SUFFIXES.get(suffix.lower())
    return None if name is None else reader(name)
