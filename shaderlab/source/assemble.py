"""GLSL sources: #include expansion, program assembly and driver-log mapping.

`expand()` reads a root file and its includes (relative to the including file,
then the search path; each file once; a cycle is an error with the chain) and
tags every chunk with `#line`. `assemble()` adds `#version`, defines and the
prelude of declarations. `diagnostics()` maps a driver's log back to
`file:line` with the offending source line. Compiling is left to the renderer.

Line tags: Mesa ignores the source-string number of `#line` in its messages, so
the tag also encodes the file in the line number: file id `s`, line `n` is
`#line s*100000+n s`. Messages are decoded from either field.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from ..base.errors import CompileError, closest
from ..base.paths import LYGIA_URL, display_line, display_path, join_file, lygia_candidates
from .preprocess import Conditionals, strip_comments

__all__ = ["Expanded", "Diagnostic", "expand", "assemble", "diagnostics", "format_diagnostics", "LINE_STRIDE"]

LINE_STRIDE = 100000
_INCLUDE = re.compile(r'^\s*#\s*include\s+["<]([^">]+)[">]\s*(?://.*)?$')
_VERSION = re.compile(r"^\s*#\s*version\s+(\d+)")
_PRAGMA_ONCE = re.compile(r"^\s*#\s*pragma\s+once\b")
_DECLARED = re.compile(
    r"(?:layout\s*\([^)]*\)\s*)?(?:\b(?:uniform|in|out|flat|smooth|noperspective|highp|mediump|lowp|"
    r"readonly|writeonly|restrict|coherent|volatile)\s+)+(?:\w+)\s+(\w+)\s*(?:\[[^\]]*\]\s*)?[;=]"
)
_MAIN = re.compile(r"\bvoid\s+main\s*\(\s*(?:void\s*)?\)")
_MAIN_IMAGE = re.compile(r"\bvoid\s+mainImage\s*\(")
_COMMENTS = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)

# One pattern per driver log format.
_LOG_FORMATS = (
    # Mesa:    0:28(16): error: `x' undeclared
    re.compile(r"^(?P<src>\d+):(?P<line>\d+)\((?P<col>\d+)\): (?P<sev>error|warning): (?P<msg>.*)$"),
    # NVIDIA:  0(7) : error C1008: undefined variable "x"
    re.compile(r"^(?P<src>\d+)\((?P<line>\d+)\) : (?P<sev>error|warning) \w+: (?P<msg>.*)$"),
    # Others (AMD, ANGLE, Apple):  ERROR: 0:7: 'x' : undeclared identifier
    re.compile(r"^(?P<sev>ERROR|WARNING): (?P<src>\d+):(?P<line>\d+): (?P<msg>.*)$"),
)


@dataclass
class Expanded:
    """A root file with its includes expanded; `files[i]` is source id i + 1."""

    root: Path
    body: str
    files: list[Path]
    version: int = 430
    lines: dict[Path, list[str]] = field(default_factory=dict)
    active: str | None = None  # comment-free text of the lines compiled with the known defines
    macros: frozenset[str] = frozenset()  # names #defined once the compiled lines are read

    @property
    def dependencies(self) -> frozenset[Path]:
        return frozenset(self.files)

    @property
    def text(self) -> str:
        """Every line without comments, disabled #if blocks and #define bodies included."""
        return _COMMENTS.sub(" ", self.body)

    @property
    def code(self) -> str:
        """The compiled lines without comments, for looking at declarations and `main`."""
        return self.active if self.active is not None else _COMMENTS.sub(" ", self.body)

    def declared(self) -> set[str]:
        return set(_DECLARED.findall(self.code))

    @property
    def has_main(self) -> bool:
        return bool(_MAIN.search(self.code))

    @property
    def has_main_image(self) -> bool:
        """A `mainImage` function, or a `mainImage(O, u)` macro that the generated `main()` expands
        in place, as Shadertoy's does (code-golf entries)."""
        return bool(_MAIN_IMAGE.search(self.code)) or "mainImage" in self.macros


@dataclass(frozen=True)
class Diagnostic:
    path: Path | None
    line: int
    severity: str
    message: str
    source_line: str = ""
    candidates: list[str] = field(default_factory=list, compare=False)

    def format(self) -> str:
        where = display_line(self.path, self.line) if self.path else f"<generated>:{self.line}"
        head = f"{where}: {self.severity}: {self.message}"
        return f"{head}\n    {self.source_line.strip()}" if self.source_line.strip() else head


def _read_text(path: Path, shown: str, memory: Mapping[Path, str] | None = None) -> str:
    if memory and path in memory:
        return memory[path]
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CompileError(f"{shown}: cannot read shader: {err.strerror}") from None
    if b"\0" in raw:
        raise CompileError(f"{shown}: not a text file (binary data in a GLSL source)")
    try:
        return raw.decode("utf-8-sig")  # a byte-order mark (Windows editors) is not GLSL
    except UnicodeDecodeError:
        raise CompileError(f"{shown}: shader is not UTF-8 text") from None


def expand(
    root: Path,
    search_path: Sequence[Path],
    defines: Iterable[tuple[str, str]] = (),
    memory: Mapping[Path, str] | None = None,
    version: int = 430,
) -> Expanded:
    """Expand #include in `root`; raise CompileError for a missing include or a cycle.

    `version` is the GLSL version emitted unless a file asks for a higher one with `#version`.

    `defines` are the ones the program is compiled with: an #include in a
    disabled #if block is not resolved, and `code` holds only compiled lines.
    `memory` holds in-memory files (a shader given as text) by their resolved path; they win over disk.
    """
    root = Path(root).resolve()
    files: list[Path] = []
    texts: dict[Path, list[str]] = {}
    out: list[str] = []
    active: list[str] = []
    conditionals = Conditionals({"GL_core_profile": "1", **{k: v for k, v in defines}})
    stack: list[Path] = []

    def visit(path: Path) -> None:
        nonlocal version
        stack.append(path)
        files.append(path)
        sid = len(files)
        shown = f"<{path.name}>" if memory and path in memory else display_path(path)
        lines = _read_text(path, shown, memory).splitlines()
        if path == root and not "".join(lines).strip():
            raise CompileError(f"{shown}: shader file is empty")
        texts[path] = lines
        clean = strip_comments("\n".join(lines)).split("\n")
        out.append(f"#line {sid * LINE_STRIDE + 1} {sid}")
        for number, line in enumerate(lines, start=1):
            code = clean[number - 1] if number <= len(clean) else ""
            compiled = conditionals.line(code)
            if compiled:
                active.append(code)
            m = _INCLUDE.match(code)
            if m and not conditionals.active:
                out.append("")  # in a disabled #if block: not resolved
                continue
            if m:
                target = _resolve_include(m.group(1), path, search_path, number)
                if target in stack:
                    chain = " -> ".join(display_path(p) for p in stack + [target])
                    raise CompileError(f"{display_line(path, number)}: include cycle: {chain}")
                out.append("")
                if target not in files:
                    visit(target)
                out.append(f"#line {sid * LINE_STRIDE + number + 1} {sid}")
                continue
            v = _VERSION.match(line)
            if v or _PRAGMA_ONCE.match(line):
                if v:
                    version = max(version, int(v.group(1)))
                    conditionals.defines["__VERSION__"] = str(version)
                out.append("")
                continue
            out.append(line)
        stack.pop()

    conditionals.defines["__VERSION__"] = str(version)
    visit(root)
    return Expanded(
        root=root,
        body="\n".join(out) + "\n",
        files=files,
        version=version,
        lines=texts,
        active="\n".join(active) + "\n",
        macros=frozenset(conditionals.defines),
    )


def _resolve_include(name: str, including: Path, search_path: Sequence[Path], line: int) -> Path:
    candidates = [Path(join_file(including.parent, name))] + [Path(join_file(Path(d), name)) for d in search_path]
    lygia = lygia_candidates(name, including, tuple(search_path))
    for c in candidates + lygia:
        if c.is_file():
            return c.resolve()
    where = display_line(including, line)
    if lygia:
        depth = len(Path(name).parts) - 1  # from a candidate file up to its checkout's folder
        checkouts = [c.parents[depth - 1] for c in lygia if depth >= 1 and c.parents[depth - 1].is_dir()]
        if checkouts:
            raise CompileError(
                f'{where}: cannot find include "{name}": the lygia checkout {display_path(checkouts[0])} '
                "has no such file"
            )
        raise CompileError(
            f'{where}: cannot find include "{name}": no lygia checkout next to the shader or in a folder above it, '
            f"and no LYGIA environment variable; get it with `git clone {LYGIA_URL}` in "
            f"{display_path(including.parent)} (or set LYGIA to a checkout, or give -I FOLDER_WITH_LYGIA)"
        )
    looked = ", ".join(dict.fromkeys(display_path(c.parent) for c in candidates))
    raise CompileError(f'{where}: cannot find include "{name}" (looked in {looked})')


def assemble(
    expanded: Expanded,
    stage: str,
    defines: Iterable[tuple[str, str]],
    declarations: Iterable[tuple[str, str]],
    epilog: str = "",
) -> str:
    """The full program text: #version, defines, prelude (minus names the file declares), body."""
    declared = expanded.declared()
    head = [f"#version {expanded.version} core", "#define SHADERLAB 1", f"#define SHADERLAB_{stage.upper()} 1"]
    head += [f"#define {name} {value}".rstrip() for name, value in defines]
    head.append("#line 1 0")
    head += [text for name, text in declarations if name not in declared]
    text = "\n".join(head) + "\n" + expanded.body
    if epilog:
        text += "#line 1 0\n" + epilog + "\n"
    return text


def diagnostics(log: str, expanded: Expanded) -> list[Diagnostic]:
    """Map a driver log to diagnostics in the original files; unknown lines are kept as-is."""
    out: list[Diagnostic] = []
    seen: set[tuple[object, ...]] = set()
    for raw in log.splitlines():
        raw = raw.strip()
        if not raw or set(raw) <= {"="} or raw in ("GLSL Compiler failed", "GLSL Linker failed"):
            continue
        for pattern in _LOG_FORMATS:
            m = pattern.match(raw)
            if m:
                break
        else:
            if raw.endswith("_shader") or raw in ("vertex_shader", "fragment_shader", "compute_shader"):
                continue
            d = Diagnostic(None, 0, "error", raw)
            if (None, raw) not in seen:
                seen.add((None, raw))
                out.append(d)
            continue
        line, src = int(m.group("line")), int(m.group("src"))
        sid = line // LINE_STRIDE if line >= LINE_STRIDE else src
        line = line % LINE_STRIDE if line >= LINE_STRIDE else line
        path = expanded.files[sid - 1] if 1 <= sid <= len(expanded.files) else None
        lines = expanded.lines.get(path, []) if path else []
        source_line = lines[line - 1] if 0 < line <= len(lines) else ""
        d = Diagnostic(path, line, m.group("sev").lower(), m.group("msg").strip(), source_line)
        key = (d.path, d.line, d.message)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return _fold_candidates(out)


_CANDIDATE = re.compile(r"^\s*\w+\s+\w+\s*\(.*\)\s*$")
_NO_MATCH = re.compile(r"no matching function for call to `(\w+)\(([^)]*)\)'")


def _fold_candidates(diags: list[Diagnostic]) -> list[Diagnostic]:
    """A driver's list of overload candidates (one message each on Mesa) folded into one line with a hint."""
    out: list[Diagnostic] = []
    for d in diags:
        head = out[-1] if out else None
        if (
            head is not None
            and head.message.endswith("candidates are:")
            and d.path == head.path
            and d.line == head.line
            and _CANDIDATE.match(d.message)
        ):
            head.candidates.append(d.message.strip())
            continue
        out.append(Diagnostic(d.path, d.line, d.severity, d.message, d.source_line))
    folded = []
    for d in out:
        hint = _undeclared_hint(d.message)
        if hint:
            d = Diagnostic(d.path, d.line, d.severity, d.message + hint, d.source_line)
        if d.candidates:
            message = d.message.removesuffix("candidates are:").rstrip("; ")
            message += f" ({len(d.candidates)} candidates)"
            m = _NO_MATCH.search(d.message)
            if m:
                args = [a.strip() for a in m.group(2).split(",")]
                if m.group(1).startswith("texture") and args and args[0] == "sampler2D" and "vec3" in args[1:2]:
                    message += (
                        "; hint: a vec3 lookup needs a cube map: bind a cube target to this channel "
                        '(kind = "cube", or a Cubemap pass; a single file: --cubemap iChannelN=FILE); '
                        "a 2D channel takes vec2"
                    )
                elif m.group(1).startswith("texture") and args and args[0] == "samplerCube" and "vec2" in args[1:2]:
                    message += "; hint: this channel is a cube map and takes a vec3 direction"
                else:
                    message += "; hint: check the argument types"
            d = Diagnostic(d.path, d.line, d.severity, message, d.source_line)
        folded.append(d)
    return folded


# "`name' undeclared" (Mesa), "'name' : undeclared identifier" (NVIDIA, AMD, ANGLE)
_UNDECLARED = re.compile(r"[`'](\w+)' (?:: )?undeclared")
_CHANNEL_NUMBER = re.compile(r"^i?channel(\d+)$", re.IGNORECASE)


def _undeclared_hint(message: str) -> str:
    """For an undeclared name: the channels a single file has, or the built-in uniform it is a slip of."""
    m = _UNDECLARED.search(message)
    if not m:
        return ""
    name = m.group(1)
    channel = _CHANNEL_NUMBER.match(name)
    if channel and int(channel.group(1)) > 3:
        return f"; hint: a single file has four channels, iChannel0..3 ('{name}' is not one)"
    from ..base.uniforms import BUILTINS

    known = [u.name for u in BUILTINS] + [f"iChannel{i}" for i in range(4)]
    return closest(name, known)


def format_diagnostics(diags: list[Diagnostic]) -> str:
    errors = [d for d in diags if d.severity == "error"] or diags
    return "\n".join(d.format() for d in errors)
