"""printf and assert in GLSL, the text side: rewriting the calls and reading their records. No GL.

A program that includes `shaderlab/debug.glsl` has each `printf("fmt", args...)` and `assert(cond)`
call rewritten before compiling (`instrument`): the format string is parsed here and kept in a
`DebugCall` (call id, file and line of the call from the `#line` tags, the conversions), and the call
becomes a call of a generated GLSL function that writes the arguments' bits into the pass's debug
storage buffer (`floatBitsToUint`, `uint`). After a frame, `decode` turns the buffer's words back
into lines such as `clouds.frag.glsl:212: (12, 7) t=3.1 steps=48`, and `failures` into assert counts.
Programs without the include are left exactly as they are. The buffer layout is the one written in
the library file; the constants below mirror it. Below OpenGL 4.3 there are no storage buffers:
a full-screen pass's stage is made ready for a probe draw (`probe_stage`) whose words `probe_rows`
reads, and assert is refused.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..base.errors import CompileError
from ..base.paths import glsl_dir
from ..source.assemble import LINE_STRIDE, Expanded

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = [
    "DebugCall",
    "PrintRecord",
    "AssertFailure",
    "LIBRARY",
    "instrument",
    "includes_library",
    "decode",
    "failures",
    "BINDING",
    "COUNTERS",
    "ASSERTS",
    "ASSERT_CAPACITY",
    "PRINTS",
    "PRINT_CAPACITY",
    "SLOT",
    "TOTAL_WORDS",
    "DEBUG_GL",
    "probe_stage",
    "PROBE_TEXELS",
    "probe_rows",
]

LIBRARY = "shaderlab/debug.glsl"
DEBUG_GL = 430  # storage buffers and atomic operations on them
BINDING = 7  # the storage buffer binding point of the debug buffer
COUNTERS = 4  # word of call id 0's failure counter
MAX_CALLS = 512  # call ids per program (vertex stage 0-255, fragment and compute 256-511)
ASSERTS = COUNTERS + MAX_CALLS
ASSERT_CAPACITY = 1024
PRINTS = ASSERTS + 4 * ASSERT_CAPACITY
PRINT_CAPACITY = 256
SLOT = 36  # words per printf record: call, value words, x, y, z and up to 31 values
MAX_VALUES = SLOT - 5
TOTAL_WORDS = PRINTS + PRINT_CAPACITY * SLOT
_STAGE_BASE = {"vertex": 0, "fragment": 256, "compute": 256, "kernel": 256}
_MARKER = re.compile(r"^\s*SHADERLAB_DEBUG_CALLS\s*$", re.M)
_CALL = re.compile(r"(?<![\w.])(printf|assert)\s*\(")
_COMMENT_OR_STRING = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:[^"\\\n]|\\.)*"', re.S)
_LINE_TAG = re.compile(r"^\s*#\s*line\s+(\d+)(?:\s+(\d+))?\s*$")
_CONVERSION = re.compile(r"%(?:(%)|([-+ #0]*)(\d*)(?:\.(\d+))?(v[234])?([fegdiuxb]))")
# scalar GLSL type and how a value of it becomes a uint word, per conversion letter
_SCALARS = {
    "f": ("float", "floatBitsToUint({})"),
    "e": ("float", "floatBitsToUint({})"),
    "g": ("float", "floatBitsToUint({})"),
    "d": ("int", "uint({})"),
    "i": ("int", "uint({})"),
    "u": ("uint", "{}"),
    "x": ("uint", "{}"),
    "b": ("bool", "uint({})"),
}
_VECTOR_TYPES = {"float": "vec", "int": "ivec", "uint": "uvec"}
CONVERSIONS = "%f %e %g %d %i %u %x %b %v2f %v3f %v4f %v2d %v3d %v4d %v2u %v3u %v4u %%"


@dataclass(frozen=True)
class Conversion:
    letter: str  # f e g d i u x b
    count: int  # 1 for a scalar, 2-4 for a vector
    spec: str  # the Python format spec of one component ("", ".3f")

    @property
    def glsl_type(self) -> str:
        scalar = _SCALARS[self.letter][0]
        if self.count == 1:
            return scalar
        if scalar == "bool":
            return f"bvec{self.count}"
        return f"{_VECTOR_TYPES[scalar]}{self.count}"


@dataclass(frozen=True)
class DebugCall:
    """One printf or assert call site of a program."""

    id: int
    kind: str  # printf | assert
    file: str  # the name of the file the call is in
    line: int
    pieces: tuple[str, ...] = ()  # printf: the literal text around the conversions (len(conversions) + 1)
    conversions: tuple[Conversion, ...] = ()
    condition: str = ""  # assert: the condition as written

    @property
    def words(self) -> int:
        return sum(c.count for c in self.conversions)

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class PrintRecord:
    """One printf call as it ran: the call, the invocation's coordinates, the values."""

    call: DebugCall
    coord: tuple[int, int, int]
    values: tuple[float | int | bool | tuple[float | int | bool, ...], ...]

    def text(self, stage: str = "fragment") -> str:
        out = [self.call.pieces[0]]
        for conversion, value, piece in zip(self.call.conversions, self.values, self.call.pieces[1:], strict=True):
            items = value if isinstance(value, tuple) else (value,)
            shown = [_format(conversion, v) for v in items]
            out.append(shown[0] if len(shown) == 1 else "(" + ", ".join(shown) + ")")
            out.append(piece)
        x, y, z = self.coord
        where = f"({x}, {y})" if stage == "fragment" else f"({x}, {y}, {z})"
        return f"{self.call.where}: {where} {''.join(out)}"


@dataclass(frozen=True)
class AssertFailure:
    """The invocations that failed one assert call (summed over the frames)."""

    call: DebugCall
    count: int
    first: tuple[tuple[int, int, int], ...]  # the first coordinates recorded, in raster order (z, y, x)

    def text(self, label: str = "", stage: str = "fragment") -> str:
        coords = ", ".join(f"({x}, {y})" if stage == "fragment" else f"({x}, {y}, {z})" for x, y, z in self.first)
        more = ", ..." if self.count > len(self.first) else ""
        pass_text = f" ({label})" if label else ""
        return (
            f"{self.call.where}: assert({self.call.condition}) failed in {self.count} invocation(s){pass_text}: "
            f"first at {coords}{more}"
        )


def _format(conversion: Conversion, value: float | int | bool) -> str:
    if conversion.letter == "b":
        return "true" if value else "false"
    if conversion.spec:
        return format(value, conversion.spec)
    if conversion.letter in "fg":
        return format(value, ".6g")
    if conversion.letter == "e":
        return format(value, "e")
    if conversion.letter == "x":
        return format(value, "x")
    return str(value)


def includes_library(expanded: Expanded) -> bool:
    library = (glsl_dir() / LIBRARY).resolve()
    return any(Path(f).resolve() == library for f in expanded.files)


def _gl_text(code: int) -> str:
    return f"{code // 100}.{code // 10 % 10}"


def instrument(
    expanded: Expanded, stage: str, gl_version: int, shown: str, kind: str = "fullscreen"
) -> tuple[str, tuple[DebugCall, ...]]:
    """The body of `expanded` with its printf and assert calls rewritten, and the calls; the body as it
    is and no calls when the program does not include the library. `shown` names the program in errors,
    `kind` is the pass's kind: below OpenGL 4.3 only a full-screen pass's printf works (`probe_stage`)."""
    if not includes_library(expanded):
        return expanded.body, ()
    if gl_version < DEBUG_GL and (kind != "fullscreen" or stage != "fragment"):
        raise CompileError(
            f"{shown}: printf and assert ({LIBRARY}) in a {kind} pass need storage buffers, OpenGL "
            f"{_gl_text(DEBUG_GL)}; this context offers OpenGL {_gl_text(gl_version)} (there, printf works "
            f"in full-screen passes only)"
        )
    body = expanded.body
    masked = _mask(body, strings=True)
    code = _mask(body, strings=False)  # the arguments without comments, so a call fits on one line
    marker = _MARKER.search(masked)
    if marker is None:
        raise CompileError(f"{shown}: {LIBRARY} is not the shipped library (its SHADERLAB_DEBUG_CALLS line is missing)")
    places = _line_table(body, expanded)
    calls: list[DebugCall] = []
    out: list[str] = []
    done = 0
    for m in _CALL.finditer(masked):
        if m.start() < done:
            continue
        if masked[masked.rfind("\n", 0, m.start()) + 1 : m.start()].lstrip().startswith("#"):
            continue  # a preprocessor line (a macro's body): left to the driver
        file, line = places[body.count("\n", 0, m.start())]
        if m.start() < marker.start():
            raise CompileError(f'{file}:{line}: {m.group(1)} before #include "{LIBRARY}": include it first')
        if len(calls) >= MAX_CALLS // 2:
            raise CompileError(f"{file}:{line}: more than {MAX_CALLS // 2} printf and assert calls in one stage")
        end, args = _arguments(code, m.end())
        if end < 0:
            raise CompileError(f"{file}:{line}: {m.group(1)}: no closing parenthesis")
        if m.group(1) == "assert" and gl_version < DEBUG_GL:
            raise CompileError(
                f"{file}:{line}: assert needs storage buffers, OpenGL {_gl_text(DEBUG_GL)}; this context "
                f"offers OpenGL {_gl_text(gl_version)} (printf at a chosen pixel works there)"
            )
        call, replacement = _rewrite(m.group(1), _STAGE_BASE[stage] + len(calls), file, line, args)
        calls.append(call)
        out.append(body[done : m.start()])
        out.append(replacement + "\n" * body[m.start() : end].count("\n"))  # the call's lines stay
        done = end
    out.append(body[done:])
    text = "".join(out)
    functions = [_printf_function(call) for call in calls if call.kind == "printf"]
    marker = _MARKER.search(text)  # the text before it is unchanged: the same place
    assert marker is not None
    text = text[: marker.start()] + " ".join(functions) + text[marker.end() :]
    return text, tuple(calls)


_FRAGCOORD_DEFINE = re.compile(r"^#define shaderlab_FragCoord \((.*)\)$", re.M)
_MAIN = re.compile(r"\bvoid\s+main\s*\(\s*(?:void\s*)?\)")
_OUTPUT = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?out\s+vec4\s+(\w+)\s*;", re.M)
PROBE_TEXELS = 128  # the probe target's width: two words a texel, 16 bits a channel


def probe_stage(text: str, expanded: Expanded, gl_version: int, shown: str) -> str:
    """A full-screen fragment stage below OpenGL 4.3 that includes the library, made ready for the
    probe draw: its `main` is called from one that, with `shaderlab_probe` set, writes the printf
    words into the output; `shaderlab_FragCoord` is the chosen pixel in that draw (and vUV follows
    from the view transform the probe sets). Any other text is returned as it is."""
    if gl_version >= DEBUG_GL or not includes_library(expanded):
        return text
    text = _FRAGCOORD_DEFINE.sub(
        lambda m: (
            "#define shaderlab_FragCoord (shaderlab_probe ? vec4(vec2(shaderlab_debug_at.xy) + 0.5, "
            f"gl_FragCoord.zw) : {m.group(1)})"
        ),
        text,
    )
    masked = _mask(text, strings=True)
    outputs = _OUTPUT.findall(masked)
    mains = list(_MAIN.finditer(masked))
    if len(outputs) != 1 or not mains:
        raise CompileError(
            f"{shown}: printf on OpenGL {_gl_text(gl_version)} draws the pass once more at the chosen pixel "
            f"and needs one vec4 output; the program has {len(outputs)}"
        )
    last = mains[-1]
    epilog = (
        "void main() {\n    shaderlab_debug_main();\n"
        f"    if (shaderlab_probe) {outputs[0]} = shaderlab_probe_texel(int(gl_FragCoord.x));\n}}\n"
    )
    return text[: last.start()] + "void shaderlab_debug_main()" + text[last.end() :] + epilog


def _rewrite(name: str, call_id: int, file: str, line: int, args: list[str]) -> tuple[DebugCall, str]:
    """The table entry of a printf or assert call and the GLSL that replaces it (one line)."""
    if name == "assert":
        if len(args) != 1 or not args[0]:
            raise CompileError(f"{file}:{line}: assert takes one condition, found {len(args)} argument(s)")
        condition = " ".join(args[0].split())
        return DebugCall(
            call_id, "assert", file, line, condition=condition
        ), f"shaderlab_assert(bool({condition}), {call_id}u)"
    call = _printf_call(call_id, file, line, args)
    values = " ".join(", ".join(args[1:]).split())
    return call, f"shaderlab_printf_{call_id}({values})"


def _mask(body: str, strings: bool) -> str:
    """`body` with its comments (and `strings`: its string literals) as spaces of the same length,
    newlines kept, so positions stay."""

    def blank(m: re.Match[str]) -> str:
        text = m.group(0)
        return re.sub(r"[^\n]", " ", text) if strings or not text.startswith('"') else text

    return _COMMENT_OR_STRING.sub(blank, body)


def _line_table(body: str, expanded: Expanded) -> list[tuple[str, int]]:
    """(file name, line) of every line of `body`, from its `#line` tags."""
    table: list[tuple[str, int]] = []
    file, line = expanded.root.name, 1
    for text in body.split("\n"):
        m = _LINE_TAG.match(text)
        if m:
            number = int(m.group(1))
            sid = number // LINE_STRIDE if number >= LINE_STRIDE else int(m.group(2) or 0)
            if 1 <= sid <= len(expanded.files):
                file = Path(expanded.files[sid - 1]).name
            line = number % LINE_STRIDE
            table.append((file, 0))
            continue
        table.append((file, line))
        line += 1
    return table


def _arguments(body: str, start: int) -> tuple[int, list[str]]:
    """The end (after ')') of the call whose '(' is just before `start`, and its top-level arguments."""
    depth = 0
    args: list[str] = []
    current: list[str] = []
    i = start
    while i < len(body):
        ch = body[i]
        if ch == '"':
            close = i + 1
            while close < len(body) and body[close] != '"':
                close += 2 if body[close] == "\\" else 1
            current.append(body[i : close + 1])
            i = close + 1
            continue
        if ch in "([":
            depth += 1
        elif ch in ")]":
            if depth == 0:
                args.append("".join(current).strip())
                return i + 1, ([] if args == [""] else args)
            depth -= 1
        elif ch == "," and depth == 0:
            args.append("".join(current).strip())
            current = []
            i += 1
            continue
        current.append(ch)
        i += 1
    return -1, args


def _printf_call(call_id: int, file: str, line: int, args: list[str]) -> DebugCall:
    where = f"{file}:{line}"
    if not args or not (args[0].startswith('"') and args[0].endswith('"') and len(args[0]) >= 2):
        raise CompileError(f"{where}: printf: the first argument is the format, a string in double quotes")
    fmt = re.sub(r"\\(.)", lambda e: {"n": "\n", "t": "\t"}.get(e.group(1), e.group(1)), args[0][1:-1])
    pieces: list[str] = []
    conversions: list[Conversion] = []
    literal: list[str] = []
    pos = 0
    for m in re.finditer(r"%", fmt):
        if m.start() < pos:
            continue
        c = _CONVERSION.match(fmt, m.start())
        if c is None:
            bad = fmt[m.start() : m.start() + 4]
            raise CompileError(f"{where}: printf: unknown conversion '{bad}'; valid: {CONVERSIONS}")
        literal.append(fmt[pos : m.start()])
        pos = c.end()
        if c.group(1):
            literal.append("%")
            continue
        flags, width, precision, vector, letter = c.group(2, 3, 4, 5, 6)
        if letter == "b" and (flags or width or precision):
            raise CompileError(f"{where}: printf: %b takes no width or precision")
        spec = f"{flags}{width}{'.' + precision if precision else ''}"
        if spec:
            spec += {"i": "d", "u": "d", "b": ""}.get(letter, letter)
        pieces.append("".join(literal))
        literal = []
        conversions.append(Conversion(letter, int(vector[1]) if vector else 1, spec))
    literal.append(fmt[pos:])
    pieces.append("".join(literal))
    values = args[1:]
    if len(values) != len(conversions):
        raise CompileError(
            f"{where}: printf: the format has {len(conversions)} conversion(s) and the call gives "
            f"{len(values)} value(s)"
        )
    call = DebugCall(call_id, "printf", file, line, tuple(pieces), tuple(conversions))
    if call.words > MAX_VALUES:
        raise CompileError(f"{where}: printf: {call.words} value words; a record holds at most {MAX_VALUES}")
    return call


def _printf_function(call: DebugCall) -> str:
    params = ", ".join(f"{c.glsl_type} a{i}" for i, c in enumerate(call.conversions))
    lines = [f"void shaderlab_printf_{call.id}({params}) {{"]
    lines.append(f"uint o = shaderlab_printf_begin({call.id}u, {call.words}u); if (o == SHADERLAB_DEBUG_NONE) return;")
    word = 0
    for i, c in enumerate(call.conversions):
        cast = _SCALARS[c.letter][1]
        components = [f"a{i}"] if c.count == 1 else [f"a{i}[{k}]" for k in range(c.count)]
        for component in components:
            lines.append(f"shaderlab_debug_words[o + {word}u] = {cast.format(component)};")
            word += 1
    lines.append("}")
    return " ".join(lines)


def _value(letter: str, word: int) -> float | int | bool:
    if letter in "feg":
        as_float: float = struct.unpack("<f", struct.pack("<I", word))[0]
        return as_float
    if letter in "di":
        return word - (1 << 32) if word >= 1 << 31 else word
    if letter == "b":
        return bool(word)
    return word


def decode(calls: tuple[DebugCall, ...], count: int, records: np.ndarray) -> list[PrintRecord]:
    """The printf records of a pass's buffer: `count` written (some may not have fit), `records` the
    stored slots (n, SLOT) uint32; in invocation order (z, y, x), then call order within one."""
    by_id = {c.id: c for c in calls}
    out: list[PrintRecord] = []
    for row in np.asarray(records, dtype=np.uint32)[: min(count, PRINT_CAPACITY)]:
        call = by_id.get(int(row[0]))
        if call is None or call.kind != "printf":
            continue
        words = [int(w) for w in row[5 : 5 + call.words]]
        values: list[float | int | bool | tuple[float | int | bool, ...]] = []
        for c in call.conversions:
            items = tuple(_value(c.letter, w) for w in words[: c.count])
            words = words[c.count :]
            values.append(items[0] if c.count == 1 else items)
        coord = tuple(int(v) - (1 << 32) if v >= 1 << 31 else int(v) for v in row[2:5])
        out.append(PrintRecord(call, coord, tuple(values)))  # type: ignore[arg-type]
    return out


def sort_records(records: list[PrintRecord]) -> list[PrintRecord]:
    """Records by invocation (z, y, x); the calls of one invocation keep the order they ran in."""
    return sorted(records, key=lambda r: (r.coord[2], r.coord[1], r.coord[0]))


def failures(
    calls: tuple[DebugCall, ...], counters: np.ndarray, count: int, records: np.ndarray, first: int = 8
) -> list[AssertFailure]:
    """Each assert call that failed: its count (from `counters`, one word per call id from COUNTERS)
    and its `first` distinct failing coordinates in raster order among the `count` recorded ones."""
    rows = np.asarray(records, dtype=np.uint32)[: min(count, ASSERT_CAPACITY)]
    out = []
    for call in calls:
        if call.kind != "assert":
            continue
        failed = int(counters[call.id])
        if not failed:
            continue
        mine = rows[rows[:, 0] == call.id][:, 1:].astype(np.int64) if len(rows) else np.zeros((0, 3), np.int64)
        mine = np.unique(mine, axis=0)  # an invocation that failed in several frames, once
        order = np.lexsort((mine[:, 0], mine[:, 1], mine[:, 2]))
        coords = tuple(tuple(int(v) for v in mine[i]) for i in order[:first])
        out.append(AssertFailure(call, failed, coords))  # type: ignore[arg-type]
    return out


def probe_rows(words: np.ndarray, pixel: tuple[int, int]) -> tuple[np.ndarray, int]:
    """The probe draw's words ([records, dropped, then records of [call, value words, values...]]) as
    printf slots (n, SLOT) at `pixel`, and the number of records that did not fit."""
    count, dropped = int(words[0]), int(words[1])
    rows = np.zeros((count, SLOT), np.uint32)
    at = 2
    for k in range(count):
        call, n = int(words[at]), int(words[at + 1])
        rows[k, :5] = (call, n, pixel[0], pixel[1], 0)
        rows[k, 5 : 5 + n] = words[at + 2 : at + 2 + n]
        at += 2 + n
    return rows, dropped
