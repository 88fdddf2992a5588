"""Parameters declared in GLSL: `uniform float k; // @param 0.0..1.0 = 0.3 "blend radius"`.

Pure data, no GL. A uniform line whose `//` comment starts with `@param` (or `@color`, a colour
picker on a vec3/vec4) becomes a scene parameter of the uniform's name and type, so a single
.glsl file gets `--set`, `shaderlab info` and the live panel's sliders without a scene file.

The form after the tag, each part optional, in this order:

    @param [LOW..HIGH] [= DEFAULT] ["doc"]

LOW, HIGH and the values are numbers as GLSL or Python write them (`-2`, `.5`, `1e-3`); DEFAULT is
one number (a vector takes it for every component, as `vec3(0.5)` does), comma-separated numbers
(`= 1, 0, 0`, or `= vec3(1, 0, 0)`), or `true`/`false`. Without a default the uniform's own
initializer (`uniform float k = 0.5;`) is used, else zero moved into the range. A line that
looks like an annotation but does not read is a SceneError naming the file and line; `@param`
in other comments (a doc comment over a function) is left alone.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import replace
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..base.errors import SceneError, closest
from ..base.uniforms import is_reserved

__all__ = ["parse_annotations", "annotated_params", "program_files", "drop_declarations", "TAGS"]

TAGS = ("param", "color")
_TYPES = ("float", "int", "bool", "vec2", "vec3", "vec4")
_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_UNIFORM = re.compile(
    r"^\s*(?:layout\s*\([^)]*\)\s*)?uniform\s+(?:(?:lowp|mediump|highp)\s+)?"
    r"(?P<type>\w+)\s+(?P<names>[^;=]*?)\s*(?:=\s*(?P<init>[^;]*?)\s*)?;"
    r"\s*//\s*@(?P<tag>\w+)(?P<rest>.*)$"
)
_RANGE = re.compile(rf"\s*(?P<low>{_NUMBER})\s*\.\.\s*(?P<high>{_NUMBER})")
_DEFAULT = re.compile(
    rf"\s*=\s*(?P<value>true|false|(?:vec[234]\s*\(\s*)?{_NUMBER}(?:\s*,\s*{_NUMBER})*(?:\s*\))?)(?=\s|$|\")"
)
_DOC = re.compile(r"\s*(?:\"(?P<dq>[^\"]*)\"|'(?P<sq>[^']*)')")
_FORM = '@param [LOW..HIGH] [= DEFAULT] ["doc"]'


def parse_annotations(text: str, shown: str) -> list[tuple[Any, int]]:
    """The parameters annotated in one file's text, with their line numbers (1-based)."""
    from .model import Param

    out: list[tuple[Any, int]] = []
    for number, line in enumerate(text.splitlines(), 1):
        if "@" not in line or "uniform" not in line:
            continue
        m = _UNIFORM.match(line)
        if m is None:
            continue
        where = f"{shown}:{number}"
        tag = m.group("tag")
        if tag not in TAGS:
            hint = closest(tag, TAGS)
            if hint:  # a misspelt tag; other tags (@brief, @see) are someone else's
                raise SceneError(f"{where}: unknown annotation '@{tag}'{hint}; expected @param or @color")
            continue
        param = _param(m, tag, where, Param)
        out.append((param, number))
    return out


def _param(m: re.Match[str], tag: str, where: str, Param: Any) -> Any:
    gl_type, names = m.group("type"), m.group("names").strip()
    if not re.fullmatch(r"[A-Za-z_]\w*", names):
        if "," in names:
            raise SceneError(f"{where}: an @{tag} annotation takes one uniform per line, found '{names}'")
        raise SceneError(f"{where}: @{tag} needs a plain uniform name (no arrays), found '{names}'")
    name = names
    if is_reserved(name):
        raise SceneError(f"{where}: '{name}' is a built-in uniform and cannot be a parameter")
    if gl_type not in _TYPES:
        raise SceneError(
            f"{where}: @{tag} on a uniform of type '{gl_type}'; parameters are {', '.join(_TYPES)} (@color: vec3, vec4)"
        )
    kind = gl_type
    if tag == "color":
        if gl_type not in ("vec3", "vec4"):
            raise SceneError(f"{where}: @color is for vec3 and vec4 uniforms, '{name}' is a {gl_type}")
        kind = "color" if gl_type == "vec3" else "color4"
    rest = m.group("rest")
    pos = 0
    rng = None
    doc = ""
    default_text = None
    r = _RANGE.match(rest, pos)
    if r:
        rng = (_number(r.group("low")), _number(r.group("high")))
        pos = r.end()
        if not all(math.isfinite(v) for v in rng):
            raise SceneError(f"{where}: the range of '{name}' must be finite, found {r.group(0).strip()}")
    d = _DEFAULT.match(rest, pos)
    if d:
        default_text = d.group("value")
        pos = d.end()
    q = _DOC.match(rest, pos)
    if q:
        doc = q.group("dq") if q.group("dq") is not None else q.group("sq")
        pos = q.end()
    if rest[pos:].strip():
        raise SceneError(
            f"{where}: cannot read the @{tag} annotation of '{name}' at '{rest[pos:].strip()}'; expected {_FORM}, "
            f'for example @param 0.0..1.0 = 0.3 "blend radius"'
        )
    if rng is not None:
        if kind == "bool":
            raise SceneError(f"{where}: a bool parameter takes no range ('{name}')")
        if rng[0] > rng[1]:
            raise SceneError(f"{where}: the range of '{name}' must be LOW..HIGH with LOW <= HIGH, found {rest.strip()}")
    param = Param(name=name, type=kind, default=None, range=rng, doc=doc.strip())
    if default_text is None and m.group("init"):
        default_text = m.group("init")
        value = _value(default_text, param, where, initializer=True)
    else:
        value = _value(default_text, param, where) if default_text is not None else _zero(param)
    return replace(param, default=param.coerce(value, f"{where}: default"))


def _number(text: str) -> float:
    return float(text)


def _value(text: str, param: Any, where: str, initializer: bool = False) -> Any:
    text = text.strip()
    n = param.components
    if param.type == "bool":
        if text in ("true", "false"):
            return text == "true"
        raise SceneError(f"{where}: bool parameter '{param.name}' takes = true or = false, found '{text}'")
    m = re.fullmatch(r"(?:(?:vec[234]|float|int)\s*\(\s*)?(.*?)(?:\s*\))?", text)
    body = m.group(1) if m else text
    try:
        numbers = [_number(p.strip()) for p in body.split(",")]
    except ValueError:
        if initializer:  # an expression the annotation cannot evaluate: start from zero
            return _zero(param)
        raise SceneError(f"{where}: cannot read the default '{text}' of '{param.name}'") from None
    if len(numbers) == 1 and n > 1:
        numbers = numbers * n  # vec3(0.5)
    if len(numbers) != n:
        raise SceneError(
            f"{where}: '{param.name}' is a {param.glsl_type} and takes {n} value(s) as its default, "
            f"found {len(numbers)} ('{text}')"
        )
    if param.type == "int" and any(v != int(v) for v in numbers):
        raise SceneError(f"{where}: int parameter '{param.name}' needs a whole default, found '{text}'")
    return numbers[0] if n == 1 else numbers


def _zero(param: Any) -> Any:
    if param.type == "bool":
        return False
    low, high = param.range if param.range is not None else (0, 0)
    zero = min(max(0, low), high) if param.range is not None else 0
    if not math.isfinite(zero):
        zero = 0
    return zero if param.components == 1 else [zero] * param.components


def annotated_params(files: Iterable[tuple[str, str]]) -> dict[str, Any]:
    """Parameters annotated across files (shown name, text), in order; the same name annotated
    differently in two places is a SceneError naming both."""
    found: dict[str, tuple[Any, str]] = {}
    for shown, text in files:
        for param, line in parse_annotations(text, shown):
            where = f"{shown}:{line}"
            if param.name in found and found[param.name][0] != param:
                raise SceneError(
                    f"{where}: parameter '{param.name}' is annotated differently at {found[param.name][1]}; "
                    "keep one annotation"
                )
            found.setdefault(param.name, (param, where))
    return {name: p for name, (p, _) in found.items()}


_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]+["<]([^">]+)[">]', re.M)


def program_files(
    sources: Iterable[tuple[Path, tuple[tuple[str, str], ...]]],
    include_dirs: tuple[str, ...],
    memory: Mapping[Path, str],
) -> list[tuple[str, str]]:
    """(shown name, text) of each program and the files it includes, each once, root files first.

    Includes resolve as the compiler's do (next to the including file, then the search path), but
    without evaluating `#if`: a file that cannot be read is skipped here, compiling reports it."""
    from ..base.paths import display_path, lygia_candidates, search_path

    search: list[Path] | None = None
    seen: set[Path] = set()
    out: list[tuple[str, str]] = []
    pending = [Path(path).resolve() for path, _ in sources]
    while pending:
        path = pending.pop(0)
        if path in seen:
            continue
        seen.add(path)
        if path in memory:
            shown, text = f"<{path.name}>", memory[path]
        else:
            try:
                text = path.read_text("utf-8")
            except (OSError, UnicodeDecodeError):
                continue
            shown = display_path(path) if "@" in text else str(path)  # only messages use it
        out.append((shown, text))
        for name in _INCLUDE.findall(text):
            if search is None:
                search = search_path(include_dirs)
            places = [Path(os.path.normpath(folder / name)) for folder in (path.parent, *search)]
            places += [Path(os.path.normpath(c)) for c in lygia_candidates(name, path, search)]
            for candidate in places:
                if candidate in memory or candidate.is_file():
                    pending.append(candidate)
                    break
    return out


def drop_declarations(code: str, names: Iterable[str]) -> str:
    """`code` without the `uniform` declarations of `names` (their annotation comments stay), for
    an export that declares the parameters itself (Shadertoy: as constants)."""
    for name in names:
        code = re.sub(
            rf"^([ \t]*)(?:layout\s*\([^)]*\)\s*)?uniform\s+(?:(?:lowp|mediump|highp)\s+)?\w+\s+{re.escape(name)}"
            rf"\s*(?:=[^;]*)?;",
            r"\1",
            code,
            flags=re.M,
        )
    return code
