"""Conditional compilation as the GLSL preprocessor sees it, for deciding what a file defines.

`Conditionals` walks source lines in order (across #include, as the compiler
would) and says which lines are compiled with the known defines: `#if`,
`#ifdef`, `#ifndef`, `#elif`, `#else`, `#endif`, with `#define` / `#undef`
in active regions updating the table. It never rewrites the source: the
driver's own preprocessor still compiles it. What it answers is used to
decide whether a file has its own `main`, which `#include` lines to resolve
and which names it declares.

An `#if` expression it cannot evaluate counts as true for both of its
branches, the same as looking at the text without a preprocessor.
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["Conditionals", "strip_comments", "evaluate"]

_DIRECTIVE = re.compile(r"^\s*#\s*(\w+)\s*(.*)$")
_TOKEN = re.compile(r"\s*(0[xX][0-9a-fA-F]+[uU]?|\d+[uU]?|[A-Za-z_]\w*|&&|\|\||==|!=|<=|>=|<<|>>|[-+*/%()<>!~&|^])")
_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)


def strip_comments(text: str) -> str:
    """Comments replaced by spaces, keeping every newline (so line numbers stay)."""
    return _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") or " ", text)


class _Unknown(Exception):
    pass


def evaluate(expr: str, defines: dict[str, str], depth: int = 0) -> int:
    """The value of a `#if` expression; raise ValueError when it is not a constant expression we know."""
    try:
        return int(_evaluate(expr, defines, depth))
    except (_Unknown, SyntaxError, TypeError, ZeroDivisionError, RecursionError):
        raise ValueError(expr) from None


def _evaluate(expr: str, defines: dict[str, str], depth: int) -> Any:
    if depth > 16:
        raise _Unknown
    tokens: list[str] = []
    pos, text = 0, expr.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            if text[pos:].strip() == "":
                break
            raise _Unknown
        tokens.append(m.group(1))
        pos = m.end()
    out: list[str] = []
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if tok == "defined":
            if i + 1 < len(tokens) and tokens[i + 1] == "(":
                if i + 3 >= len(tokens) or tokens[i + 3] != ")":
                    raise _Unknown
                name, i = tokens[i + 2], i + 4
            elif i + 1 < len(tokens):
                name, i = tokens[i + 1], i + 2
            else:
                raise _Unknown
            out.append("1" if name in defines else "0")
            continue
        if tok[0].isalpha() or tok[0] == "_":
            if i + 1 < len(tokens) and tokens[i + 1] == "(":
                raise _Unknown  # a function-like macro
            if tok in defines:
                value = defines[tok].strip() or "0"
                out.append(f"({int(_evaluate(value, defines, depth + 1))})")
            else:
                out.append("0")  # an undefined name in #if is 0
        elif tok[0].isdigit():
            out.append(str(int(tok.rstrip("uU"), 0)))
        else:
            out.append({"&&": " and ", "||": " or ", "!": " not ", "/": "//"}.get(tok, tok))
        i += 1
    if not out:
        raise _Unknown
    return eval("".join(out), {"__builtins__": {}}, {})  # only numbers and operators remain


class Conditionals:
    """Feed lines in compile order; `line()` tells whether each is compiled code."""

    def __init__(self, defines: dict[str, str] | None = None):
        self.defines = dict(defines or {})
        # one entry per open #if: (this branch active, some branch taken or unknown, parent active)
        self._stack: list[tuple[bool, bool, bool]] = []

    @property
    def active(self) -> bool:
        return not self._stack or self._stack[-1][0]

    def _condition(self, kind: str, rest: str) -> bool | None:
        name = rest.split()[0] if rest.split() else ""
        if kind == "ifdef":
            return name in self.defines
        if kind == "ifndef":
            return name not in self.defines
        try:
            return bool(evaluate(rest, self.defines))
        except ValueError:
            return None

    @staticmethod
    def _branch(cond: bool | None, parent: bool) -> tuple[bool, bool, bool]:
        if not parent:
            return (False, True, parent)
        if cond is None:  # unknown: this branch and the next both count as compiled
            return (True, False, parent)
        return (cond, cond, parent)

    def line(self, text: str) -> bool:
        """Process one (comment-free) line; True when it is active code (directives are not)."""
        m = _DIRECTIVE.match(text)
        if not m:
            return self.active
        kind, rest = m.group(1), m.group(2).strip()
        if kind in ("if", "ifdef", "ifndef"):
            parent = self.active
            self._stack.append(self._branch(self._condition(kind, rest) if parent else False, parent))
        elif kind in ("elif", "else") and self._stack:
            _, taken, parent = self._stack[-1]
            if taken or not parent:
                self._stack[-1] = (False, True, parent)
            else:
                self._stack[-1] = self._branch(True if kind == "else" else self._condition("if", rest), parent)
        elif kind == "endif" and self._stack:
            self._stack.pop()
        elif self.active and kind == "define":
            dm = re.match(r"([A-Za-z_]\w*)(\([^)]*\))?\s*(.*)$", rest)
            if dm:
                self.defines[dm.group(1)] = dm.group(3).strip() if not dm.group(2) else "1"
        elif self.active and kind == "undef":
            self.defines.pop(rest.split()[0] if rest.split() else "", None)
        return False
