"""Channels of single-file shaders: textures on iChannel0..3 / u_tex0..N, and glslViewer buffers.

Pure data: these functions turn a one-pass `Scene` for a .glsl file into one
with more targets and reads. A scene file says all this itself; a single
file gets it from the command line (`--texture iChannel0=noise.png`,
positional images) and from glslViewer's conventions in its text:
`#ifdef BUFFER_0` ... with `u_buffer0` (one pass per buffer, before the main
pass; each buffer's previous frame is visible to itself) and
`DOUBLE_BUFFER_0` / `u_doubleBuffer0` (a feedback pass reading its own last frame).
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path
from typing import cast

from ..source.preprocess import strip_comments
from .model import FullscreenPass, Pass, Scene, Target

__all__ = [
    "channel_slots",
    "add_file_channels",
    "image_textures",
    "glslviewer_buffers",
    "add_cube_channels",
    "add_cube_channel",
    "cube_lookups",
    "add_inferred_cubes",
    "is_inferred_cube",
]

_CHANNEL = re.compile(r"^iChannel([0-3])$")
_TEX = re.compile(r"^u_tex(\d+)$")
_LOOKUP = re.compile(r"\btexture\w*\s*\(\s*iChannel([0-3])\s*,")
_DECLARATION = re.compile(r"\b(float|int|bool|[biu]?vec[234]|mat[234])\s+(\w+)\b(\s*\()?")
_CONSTRUCTOR = re.compile(r"\s*[biu]?vec([234])\s*\(")
_SWIZZLE = re.compile(r"\s*\.\s*([xyzwrgbastpq]{1,4})\b")
_OPERAND = re.compile(r"[A-Za-z_]\w*|\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?")
_WIDTHS = {"float": 1, "int": 1, "bool": 1}
_BUILT_INS = {"iResolution": 3, "iTime": 1, "iTimeDelta": 1, "iFrame": 1, "iMouse": 4, "iDate": 4, "gl_FragCoord": 4}
_BUFFER_DEFINE = re.compile(r"^\s*#\s*(?:if|ifdef|ifndef|elif)\b.*?\b(DOUBLE_BUFFER|BUFFER)_(\d+)\b", re.M)


def channel_slots(p: Pass) -> list[str | None]:
    """The target bound to each of iChannel0..3: a read named iChannelN takes slot N, others go in order."""
    slots: list[str | None] = [None] * 4
    explicit = set()
    for uniform, target in p.reads:
        m = _CHANNEL.match(uniform)
        if m:
            slots[int(m.group(1))] = target
            explicit.add(int(m.group(1)))
    for i, (uniform, target) in enumerate(p.reads[:4]):
        if i not in explicit and not _CHANNEL.match(uniform) and slots[i] is None:
            slots[i] = target
    return slots


def image_textures(images: list[str]) -> dict[str, Path]:
    """Positional image arguments (glslViewer style): the i-th is u_tex{i}, and iChannel{i} for i < 4."""
    return {f"u_tex{i}": Path(image) for i, image in enumerate(images)}


def add_file_channels(scene: Scene, textures: dict[str, Path]) -> Scene:
    """Give a single-file scene a target and a read for each texture named iChannelN or u_texN."""
    targets = dict(scene.targets)
    reads = list(scene.passes[-1].reads)
    for name in textures:
        if not (_CHANNEL.match(name) or _TEX.match(name)):
            continue
        if name in targets and not is_inferred_cube(targets[name]):
            continue
        inferred = name in targets
        targets[name] = Target(name=name, kind="2d", filter="linear", wrap="repeat")
        if not inferred:
            reads.append((name, name))
        m = _TEX.match(name)
        channel = f"iChannel{m.group(1)}" if m else ""
        if m and int(m.group(1)) < 4 and channel not in textures:
            if channel in targets and is_inferred_cube(targets[channel]):
                del targets[channel]
                reads = [r for r in reads if r != (channel, channel)]
            reads.append((channel, name))  # u_tex0 is also iChannel0
    passes = tuple(replace(p, reads=tuple(reads)) if p.writes == ("screen",) else p for p in scene.passes)
    return replace(scene, targets=targets, passes=passes)


def glslviewer_buffers(scene: Scene, text: str) -> Scene:
    """Split a glslViewer file with BUFFER_n / DOUBLE_BUFFER_n blocks into one pass per buffer."""
    found = {(kind, int(n)) for kind, n in _BUFFER_DEFINE.findall(strip_comments(text))}
    if not found:
        return scene
    program = cast(FullscreenPass, scene.passes[0]).program
    targets = dict(scene.targets)
    passes: list[Pass] = []
    buffers = sorted(n for kind, n in found if kind == "BUFFER")
    doubles = sorted(n for kind, n in found if kind == "DOUBLE_BUFFER")
    names = [f"u_buffer{n}" for n in buffers] + [f"u_doubleBuffer{n}" for n in doubles]
    for name in names:
        # float buffers as in glslViewer; ping-pong so that a buffer sees its own previous frame
        targets[name] = Target(name=name, format="rgba16f", ping_pong=True, wrap="clamp")
    reads = tuple((n, n) for n in names)
    for kind, numbers in (("BUFFER", buffers), ("DOUBLE_BUFFER", doubles)):
        for n in numbers:
            write = f"u_buffer{n}" if kind == "BUFFER" else f"u_doubleBuffer{n}"
            passes.append(
                FullscreenPass(
                    index=len(passes),
                    name=f"{kind}_{n}",
                    program=program,
                    reads=reads,
                    writes=(write,),
                    defines=((f"{kind}_{n}", "1"),),
                    clear=False,
                )
            )
    main = replace(scene.passes[0], index=len(passes), reads=reads + scene.passes[0].reads)
    return replace(scene, targets=targets, passes=tuple(passes) + (main,))


def add_cube_channels(scene: Scene, cubes: dict[str, list[Path]]) -> Scene:
    """Cube maps by name: `NAME=CROSS` or `NAME=PX,NX,PY,NY,PZ,NZ` (a cube target's files, or a new
    cube channel of a single file). A bad one is a SceneError naming it."""
    from ..base.errors import SceneError

    for name, files in cubes.items():
        try:
            scene = add_cube_channel(scene, name, files)
        except SceneError as err:
            raise SceneError(f"cubemap {name}: {err}") from None
    return scene


def add_cube_channel(scene: Scene, name: str, files: list[Path]) -> Scene:
    """One cube map (see `add_cube_channels`); the message of a SceneError does not repeat the name."""
    from ..base.errors import SceneError, closest

    for f in files:
        if not f.is_file():
            raise SceneError(f"file {f} not found")
    if len(files) not in (1, 6):
        raise SceneError(f"give one cross-layout image or six faces (+x,-x,+y,-y,+z,-z), found {len(files)} files")
    spec = (
        dict(file=files[0].resolve(), files=None)
        if len(files) == 1
        else dict(file=None, files=tuple(f.resolve() for f in files))
    )
    targets = dict(scene.targets)
    passes = scene.passes
    if name in targets:
        if targets[name].kind != "cube":
            raise SceneError(f"target '{name}' is {targets[name].kind}, not a cube")
        targets[name] = replace(targets[name], size=None, **spec)
    elif scene.shadertoy and _CHANNEL.match(name):
        targets[name] = Target(name=name, kind="cube", **spec)
        passes = tuple(replace(p, reads=p.reads + ((name, name),)) if p.writes == ("screen",) else p for p in passes)
    else:
        cubes_there = [t for t, v in targets.items() if v.kind == "cube"]
        raise SceneError(
            f"scene '{scene.name}' has no cube target '{name}'"
            f"{closest(name, cubes_there)}; its cube targets are: {', '.join(cubes_there) or '(none)'}"
            + ("; a single file takes iChannel0..3" if scene.shadertoy else "")
        )
    return replace(scene, targets=targets, passes=passes)


def _width_of_type(gl_type: str) -> int:
    return _WIDTHS.get(gl_type) or int(gl_type[-1])


def _argument(code: str, start: int) -> tuple[str, int]:
    """The text of the call argument starting at `start`, up to its comma or closing parenthesis."""
    depth = 0
    for i in range(start, len(code)):
        c = code[i]
        if c in "([":
            depth += 1
        elif c in ")]":
            if depth == 0:
                return code[start:i], i
            depth -= 1
        elif c == "," and depth == 0:
            return code[start:i], i
    return code[start:], len(code)


def _closing(code: str, start: int) -> int:
    """The index of the parenthesis that closes a call whose arguments start at `start`."""
    end = start - 1
    while end < len(code) and (end < start or code[end] == ","):
        end = _argument(code, end + 1)[1]
    return end


class _Widths:
    """How many components a GLSL expression has, from the declarations before it (nearest wins).

    Enough to tell a cube lookup (vec3) from a 2D one (vec2): an operand is a constructor, a swizzle,
    a declared name or a call (a user function's return type; a built-in takes its first argument's)."""

    def __init__(self, code: str):
        self.code = code
        self.names: dict[str, list[tuple[int, int]]] = {name: [(-1, w)] for name, w in _BUILT_INS.items()}
        self.functions: dict[str, int] = {}
        for m in _DECLARATION.finditer(code):
            width = _width_of_type(m.group(1))
            if m.group(3):
                self.functions[m.group(2)] = width
            else:
                self.names.setdefault(m.group(2), []).append((m.start(), width))

    def of(self, text: str, at: int) -> int | None:
        """The widest operand's component count in `text` (at offset `at` of the code), or None
        when an operand's is unknown."""
        widths: list[int] = []
        i = 0
        while i < len(text):
            width: int | None = None
            constructor = _CONSTRUCTOR.match(text, i)
            m = None if constructor else _OPERAND.match(text, i)
            if constructor:
                width = int(constructor.group(1))
                i = _closing(text, constructor.end()) + 1
            elif m is None:
                if text[i] == "(":  # a parenthesised sub-expression
                    inner, end = _argument(text, i + 1)
                    width, i = self.of(inner, at) or 0, end + 1
                else:
                    i += 1
                    continue
            elif m.group(0)[0].isdigit() or m.group(0)[0] == ".":
                width, i = 1, m.end()
                widths.append(width)
                continue
            else:
                word, i = m.group(0), m.end()
                call = re.match(r"\s*\(", text[i:])
                if call:
                    first, _ = _argument(text, i + call.end())
                    end = _closing(text, i + call.end())
                    width, i = self.functions.get(word) or self.of(first, at) or 0, end + 1
                elif word in self.names:
                    before = [w for pos, w in self.names[word] if pos < at] or [self.names[word][0][1]]
                    width = before[-1]
            swizzle = _SWIZZLE.match(text, i)
            if swizzle:  # .xy of anything, a name of unknown type included
                width, i = len(swizzle.group(1)), swizzle.end()
            if width is not None:
                widths.append(width)
        return max(widths) if widths and all(widths) else None


def cube_lookups(text: str) -> set[int]:
    """The iChannels a shader samples with a three-component coordinate (`texture(iChannel2, dir)`)."""
    code = strip_comments(text)
    widths = _Widths(code)
    found = set()
    for m in _LOOKUP.finditer(code):
        argument, _ = _argument(code, m.end())
        if widths.of(argument, m.start()) == 3:
            found.add(int(m.group(1)))
    return found


def is_inferred_cube(target: Target) -> bool:
    """A black cube channel a single file got from its lookups (no file given yet)."""
    return target.kind == "cube" and target.file is None and target.files is None and bool(_CHANNEL.match(target.name))


def add_inferred_cubes(scene: Scene, text: str) -> Scene:
    """A black cube map on each free iChannel the main pass samples with a vec3, so that it compiles
    (`--cubemap iChannelN=FILE` gives it a picture), as a Shadertoy import does for missing media."""
    main = scene.passes[-1]
    slots = channel_slots(main)
    cubes = [n for n in sorted(cube_lookups(text)) if slots[n] is None]
    if not cubes:
        return scene
    targets = dict(scene.targets)
    reads = list(main.reads)
    for n in cubes:
        name = f"iChannel{n}"
        targets[name] = Target(name=name, kind="cube", size=(1,))
        reads.append((name, name))
    passes = scene.passes[:-1] + (replace(main, reads=tuple(reads)),)
    return replace(scene, targets=targets, passes=passes)
