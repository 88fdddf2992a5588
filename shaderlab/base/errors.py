"""Errors a user can cause, each with the exit code the CLI returns for it.

Anything that is not a `ShaderlabError` is a bug and keeps its traceback.
"""

from __future__ import annotations

from typing import Any, Iterable

__all__ = [
    "ShaderlabError",
    "SceneError",
    "UsageError",
    "CompileError",
    "RenderError",
    "closest",
    "error_prefixed",
]


class ShaderlabError(Exception):
    """Base class: `str(err)` is the complete message shown to the user."""

    exit_code = 1


class SceneError(ShaderlabError):
    """A scene file (or a file it names) is missing, malformed or invalid."""

    exit_code = 2


class UsageError(ShaderlabError):
    """A bad command line: an unknown option value, a bad --size, --set, ..."""

    exit_code = 2


class CompileError(ShaderlabError):
    """A GLSL program failed to preprocess, compile or link."""

    exit_code = 1

    def __init__(self, message: str, diagnostics: list[Any] | None = None):
        super().__init__(message)
        self.diagnostics = diagnostics or []


class RenderError(ShaderlabError):
    """Rendering or writing output failed."""

    exit_code = 1


def closest(word: str, choices: Iterable[str]) -> str:
    """Return ' (did you mean 'x'?)' for the closest choice, or ''.

    Case is ignored (`K` finds `k`, `mainimage` finds `mainImage`): a slip of the shift key is
    the commonest one and difflib alone scores a one-letter name against its capital as 0.
    """
    import difflib  # only a message with a suggestion needs it

    by_lower: dict[str, str] = {}
    for choice in choices:
        by_lower.setdefault(choice.lower(), choice)
    match = difflib.get_close_matches(word.lower(), list(by_lower), n=1, cutoff=0.6)
    return f" (did you mean '{by_lower[match[0]]}'?)" if match and by_lower[match[0]] != word else ""


def error_prefixed(text: str) -> str:
    """`text` as the command line shows a problem: starting `error: `, once. A driver log
    (`FILE:LINE: error: ...` lines) already says it on each line and is left as it is."""
    first = text.splitlines()[0] if text else ""
    if text.startswith("error:") or ": error: " in first:
        return text
    return f"error: {text}"
