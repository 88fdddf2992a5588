"""The registry of scene formats: each format module registers its readers here, by name.

The model (`Scene`) asks the registry for a reader instead of importing a format, so it knows
no file format, and a new format is one module that registers itself.
"""

from __future__ import annotations

from typing import Any, Callable

__all__ = ["register", "reader", "suffix_reader"]

_READERS: dict[str, Callable[..., Any]] = {}
_SUFFIXES: dict[str, str] = {}


def register(name: str, fn: Callable[..., Any], suffixes: tuple[str, ...] = ()) -> None:
    """Register `fn` as the reader called `name`; files with one of `suffixes` are read with it."""
    _READERS[name] = fn
    for suffix in suffixes:
        _SUFFIXES[suffix] = name


def reader(name: str) -> Callable[..., Any]:
    return _READERS[name]


def suffix_reader(suffix: str) -> Callable[..., Any] | None:
    """The reader registered for files ending in `suffix` (lower case, with the dot), or None."""
    name = _SUFFIXES.get(suffix.lower())
    return None if name is None else _READERS[name]
