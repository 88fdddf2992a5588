"""The planner: a `Scene`, an output size and the defines in, a `Plan` out. No GL.

A plan is everything the executor needs, as pure data: the targets with their resolved sizes
(and a digest of any file they load), and for each pass the assembled stage sources (version,
defines, the uniform prelude from the one registry in `_uniforms`, the `#line`-tagged body),
the cache key of its program, its texture bindings, how it clears, its work-group size, the
parameters it reads, and whether it runs once. Planning the same inputs twice gives equal plans,
so hot reload is "plan again, apply the new plan": whatever kept its key is reused as it is.

A pass whose sources cannot be read or assembled (a missing include, no `main`) gets an `error`
instead of stages; the executor decides whether that is fatal (headless) or keeps the last good
program (live). Compiling, linking and GL objects are the executor's job.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterable

from ..base.errors import CompileError, ShaderlabError, closest
from ..base.paths import display_path, search_path
from ..base.uniforms import declarations_for
from ..base.watch import content_digest
from ..scene.channels import channel_slots
from ..scene.model import (
    FORMATS,
    ComputePass,
    FullscreenPass,
    MeshPass,
    MeshSpec,
    Pass,
    Scene,
    Target,
    TargetKind,
    is_stateful,
)
from ..source.assemble import Expanded, assemble, expand
from .debug import DebugCall, instrument, probe_stage

__all__ = [
    "Plan",
    "PassPlan",
    "TargetSpec",
    "Stage",
    "Binding",
    "plan",
    "FULLSCREEN_VERTEX",
    "VIEW_VERTEX",
    "DEFAULT_CLEAR",
    "fullscreen_vertex",
    "view_vertex",
    "glsl_version",
    "COMPUTE_GL",
]

COMPUTE_GL = 430
"""OpenGL version of compute shaders and image load/store; older contexts run eligible kernels as fragment shaders."""

_VERTEX_BODY = """
out vec2 vUV;
out vec2 v_texcoord;  // glslViewer's name
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUV = p;
    v_texcoord = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""


def fullscreen_vertex(version: int = 430) -> str:
    """The built-in vertex stage (one triangle over the target), in GLSL `version`."""
    return f"#version {version} core" + _VERTEX_BODY


FULLSCREEN_VERTEX = fullscreen_vertex(430)


def view_vertex(version: int = 430) -> str:
    """The vertex stage of full-screen passes: the built-in one with vUV following the view (tiles,
    samples), in GLSL `version`."""
    return (
        fullscreen_vertex(version)
        .replace(
            "void main() {",
            "uniform vec4 uUVTransform;  // (1, 1, 0, 0) but in a poster tile or a sub-pixel sample\nvoid main() {",
        )
        .replace(
            "    vUV = p;\n    v_texcoord = p;",
            "    vUV = p * uUVTransform.xy + uUVTransform.zw;\n    v_texcoord = vUV;",
        )
    )


VIEW_VERTEX = view_vertex(430)
"""The vertex stage of full-screen passes: FULLSCREEN_VERTEX with vUV following the view (tiles, samples)."""
assert "uUVTransform.xy" in VIEW_VERTEX, "FULLSCREEN_VERTEX changed: update view_vertex"


def glsl_version(gl_version: int) -> int:
    """The GLSL version programs are emitted in on an OpenGL `gl_version` (e.g. 450) context: 430 from
    OpenGL 4.3 on (compute and image load/store), the context's own on 4.0-4.2, 330 on 3.3."""
    if gl_version >= COMPUTE_GL:
        return 430
    return gl_version if gl_version >= 400 else 330


def _gl_text(code: int) -> str:
    return f"{code // 100}.{code // 10 % 10}"


DEFAULT_CLEAR = (0.0, 0.0, 0.0, 1.0)
"""What a pass's target is cleared to the first time it is drawn in a frame, unless `clear` says otherwise."""

_LOCAL_SIZE = re.compile(r"layout\s*\(([^)]*local_size_[xyz][^)]*)\)\s*in\s*;")
_GLOBAL_OUT = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?out\s+\w+\s+\w+\s*;", re.M)
_GL_FRAGCOLOR = re.compile(r"\bgl_FragColor\b")
_GL_FRAGCOORD = re.compile(r"\bgl_FragCoord\b")
FRAGCOORD = "shaderlab_FragCoord"
"""What gl_FragCoord reads as in a fragment stage: the pixel in the whole picture (tile origin and
sub-pixel sample offset added), so supersampling and poster tiles need no change to a shader."""
_VARYING = re.compile(r"\bvarying\b")
_CUBE_MAIN = re.compile(r"\bvoid\s+mainCubemap\s*\(")
_FUNCTION = re.compile(r"\bvoid\s+(\w+)\s*\(")


def _entry_point_hint(code: str) -> str:
    """' (did you mean ...)' when a function of the file is a slip of mainImage or main (`mainimage`)."""
    for name in _FUNCTION.findall(code):
        hint = closest(name, ("mainImage", "main"))
        if hint:
            return f"; it defines {name}(){hint}"
    return ""


_CHANNEL_READ = re.compile(r"iChannel[0-3]")
_LEGACY_TEXTURE = re.compile(r"\btexture(?:2D|Cube)(?:Lod|Proj|LodEXT|GradEXT|ProjLodEXT)?\s*\(")
_LEGACY_NAMES = (
    ("texture2D", "texture"),
    ("textureCube", "texture"),
    ("texture2DLod", "textureLod"),
    ("textureCubeLod", "textureLod"),
    ("texture2DProj", "textureProj"),
    ("texture2DLodEXT", "textureLod"),
    ("textureCubeLodEXT", "textureLod"),
    ("texture2DGradEXT", "textureGrad"),
    ("texture2DProjLodEXT", "textureProjLod"),
)
SAMPLERS = {"2d": "sampler2D", "3d": "sampler3D", "cube": "samplerCube", "keyboard": "sampler2D"}
KEYBOARD_SIZE = (256, 3)  # Shadertoy's keyboard texture: key code x, rows down / pressed / toggled
_WORD = re.compile(r"\b[A-Za-z_]\w*\b")


@dataclass(frozen=True)
class TargetSpec:
    """A target as the executor makes it: the scene's description, a resolved size, the file's digest."""

    target: Target
    size: tuple[int, ...] | None  # None: the size of the file it loads
    digest: str | None = None  # content of `target.file`, so an edited texture is a new target

    @property
    def name(self) -> str:
        return self.target.name


@dataclass(frozen=True)
class Stage:
    name: str  # vertex | fragment | compute
    text: str  # the complete source handed to the driver
    expanded: Expanded | None  # None for the built-in full-screen vertex stage
    debug: tuple[DebugCall, ...] = ()  # its printf and assert calls (a program that includes shaderlab/debug.glsl)


@dataclass(frozen=True)
class Binding:
    """A target sampled by a pass through uniform `uniform` on texture unit `unit` (one unit per target)."""

    uniform: str
    target: str
    unit: int


@dataclass(frozen=True)
class PassPlan:
    spec: Pass
    stages: tuple[Stage, ...]
    key: tuple[Any, ...] | None  # program cache key (kind and stage texts); None when `error`
    identity: tuple[Any, ...]  # the pass "as a slot" (kind, index, sources): who may keep a last good program
    bindings: tuple[Binding, ...]
    channels: tuple[str | None, ...]  # the target on each of iChannel0..3, or None
    units: dict[str, int]  # texture unit of each target read
    black_channels: tuple[tuple[int, int], ...]  # (iChannel, unit) with nothing bound: a black texture
    clear: tuple[float, float, float, float] | None | bool  # a colour, False (never), None (on first use)
    local_size: tuple[int, int, int] = (1, 1, 1)
    params: frozenset[str] = frozenset()  # scene parameters the program's source mentions
    mesh: MeshSpec | None = None
    mesh_digest: str | None = None
    error: str | None = None
    dependencies: frozenset[Path] = frozenset()
    fallback: bool = False  # a compute kernel run as a fragment shader over its target (OpenGL < 4.3)
    debug: tuple[DebugCall, ...] = ()  # the printf and assert calls of its stages

    @property
    def index(self) -> int:
        return self.spec.index

    @property
    def once(self) -> bool:
        return self.spec.when == "once"


@dataclass(frozen=True)
class Plan:
    scene: Scene
    size: tuple[int, int]
    targets: dict[str, TargetSpec]
    passes: tuple[PassPlan, ...]
    stateful: bool
    defines: tuple[tuple[str, str], ...] = ()
    gl_version: int = 450  # the context's OpenGL version the sources were emitted for

    @property
    def dependencies(self) -> set[Path]:
        """Every file the plan read: the scene's files and every #include reached."""
        deps = {Path(f) for f in self.scene.files}
        for p in self.passes:
            deps |= p.dependencies
        return {d.resolve() for d in deps if d not in self.scene.sources}


def _digest(path: Path | None) -> str | None:
    # None for a missing file: the executor reports it when it loads it
    return None if path is None else content_digest(path)


def plan(
    scene: Scene,
    size: tuple[int, int] | None = None,
    *,
    defines: Iterable[tuple[str, str]] = (),
    include_dirs: Iterable[str] = (),
    gl_version: int = 450,
) -> Plan:
    """The plan of `scene` at `size` (default: the scene's) with extra `defines` for every program,
    for a context of OpenGL `gl_version` (450 = 4.5): it sets the GLSL version, and below 4.3
    compute passes become fragment passes where they can (`fragment_kernel`) or get an error."""
    out_size = (int((size or scene.size)[0]), int((size or scene.size)[1]))
    defines = tuple(defines)
    search = search_path(tuple(include_dirs))
    targets: dict[str, TargetSpec] = {"screen": TargetSpec(Target("screen"), out_size)}
    for name, t in scene.targets.items():
        resolved: tuple[int, ...] | None = t.resolved_size(out_size)
        if (t.file is not None or t.files is not None) and t.size is None:
            resolved = None
        if t.kind == "keyboard":  # always Shadertoy's 256x3 r8 texture, sampled texel by texel
            t = replace(t, format="r8", filter="nearest", wrap="clamp")
            resolved = KEYBOARD_SIZE
        files = (t.file,) if t.file is not None else tuple(t.files or ())
        digest = "+".join(d or "" for d in map(_digest, files)) if files else None
        targets[name] = TargetSpec(t, resolved, digest)
    passes = tuple(_plan_pass(scene, p, defines, search, gl_version) for p in scene.passes)
    return Plan(
        scene=scene,
        size=out_size,
        targets=targets,
        passes=passes,
        stateful=is_stateful(scene),
        defines=defines,
        gl_version=gl_version,
    )


def _target_kind(scene: Scene, name: str) -> TargetKind:
    return "2d" if name == "screen" else scene.targets[name].kind


def _declarations(scene: Scene, p: Pass, stage: str, code: str) -> list[tuple[str, str]]:
    decls = declarations_for(p.kind)
    for i, target in enumerate(channel_slots(p)):
        sampler = SAMPLERS[_target_kind(scene, target)] if target is not None else "sampler2D"
        decls.append((f"iChannel{i}", f"uniform {sampler} iChannel{i};"))
    words = set(_WORD.findall(code))
    for name, param in scene.params.items():
        if name in words:  # only what the program mentions: other parameters never change its source
            decls.append((name, f"uniform {param.glsl_type} {name};"))
    for uniform, target in p.reads:
        if not _CHANNEL_READ.fullmatch(uniform):  # iChannelN reads are declared above
            decls.append((uniform, f"uniform {SAMPLERS[_target_kind(scene, target)]} {uniform};"))
    if stage == "compute":
        for unit, w in enumerate(p.writes):
            t = scene.targets[w]
            decls.append((w, f"layout(binding = {unit}, {FORMATS[t.format][2]}) uniform image{t.kind.upper()} {w};"))
    if isinstance(p, MeshPass) and stage == "vertex":
        decls += [
            ("in_position", "in vec3 in_position;"),
            ("in_normal", "in vec3 in_normal;"),
            ("in_uv", "in vec2 in_uv;"),
        ]
    if isinstance(p, FullscreenPass) and stage == "fragment":
        decls.append(("vUV", "in vec2 vUV;"))
    return decls


def _stage(
    scene: Scene,
    p: Pass,
    stage: str,
    path: Path,
    defines: tuple[tuple[str, str], ...],
    search: list[Path],
    gl_version: int = 450,
) -> Stage:
    defines = defines + p.defines
    known = (("SHADERLAB", "1"), (f"SHADERLAB_{stage.upper()}", "1")) + defines
    if stage == "compute" and gl_version < COMPUTE_GL:
        known += (("SHADERLAB_FRAGMENT_KERNEL", "1"),)
    expanded = expand(path, search, known, scene.sources, version=glsl_version(gl_version))
    code = expanded.code
    _check_version(scene, p, path, expanded, gl_version)
    expanded.body = _drop_uniform_layouts(expanded.body, glsl_version(gl_version))
    expanded.body, debug_calls = instrument(expanded, stage, gl_version, _shown(scene, path), p.kind)
    if stage == "compute" and gl_version < COMPUTE_GL:
        return fragment_kernel(scene, p, path, expanded, defines, gl_version)
    decls = _declarations(scene, p, stage, expanded.text)  # a parameter may be used through a macro
    epilog = ""
    if _LEGACY_TEXTURE.search(code):
        defines += _LEGACY_NAMES
    if stage == "fragment":
        if _VARYING.search(code):
            defines += (("varying", "in"),)  # glslViewer / GLSL ES 1.0 fragment inputs
        if _GL_FRAGCOLOR.search(code):
            # glslViewer / Book of Shaders files write gl_FragColor, which core GLSL removed
            expanded.body = _GL_FRAGCOLOR.sub("fragColor", expanded.body)
        if not _GLOBAL_OUT.search(code):
            decls.append(("fragColor", "layout(location = 0) out vec4 fragColor;"))
        if _GL_FRAGCOORD.search(code) or not expanded.has_main:
            expanded.body = _GL_FRAGCOORD.sub(FRAGCOORD, expanded.body)
            decls.append((FRAGCOORD, f"#define {FRAGCOORD} (gl_FragCoord + vec4(uFragCoordOffset, 0.0, 0.0))"))
        if p.writes[0] != "screen" and _target_kind(scene, p.writes[0]) == "cube":
            if expanded.has_main or not _CUBE_MAIN.search(code):
                raise CompileError(
                    f"{_shown(scene, path)}: a pass that writes a cube target defines "
                    f"mainCubemap(out vec4, in vec2, in vec3, in vec3) and no main()"
                )
            from ..scene.cubemap import CUBE_EPILOG

            epilog = CUBE_EPILOG
        elif not expanded.has_main:
            if not expanded.has_main_image:
                raise CompileError(
                    f"{_shown(scene, path)}: defines neither main() nor mainImage(out vec4, in vec2)"
                    + _entry_point_hint(expanded.body)
                )
            epilog = f"void main() {{ mainImage(fragColor, {FRAGCOORD}.xy); }}"
            defines += _shadertoy_defines(expanded.body)
    elif not expanded.has_main:
        raise CompileError(f"{_shown(scene, path)}: a {stage} shader needs a main() function")
    text = probe_stage(assemble(expanded, stage, defines, decls, epilog), expanded, gl_version, _shown(scene, path))
    return Stage(stage, text, expanded, debug_calls)


def _shown(scene: Scene, path: Path) -> str:
    return f"<{path.name}>" if path in scene.sources else display_path(path)


def _plan_pass(
    scene: Scene, p: Pass, defines: tuple[tuple[str, str], ...], search: list[Path], gl_version: int = 450
) -> PassPlan:
    units: dict[str, int] = {}
    for _, target in p.reads:
        units.setdefault(target, len(units))
    bindings = tuple(Binding(uniform, target, units[target]) for uniform, target in p.reads)
    channels = tuple(channel_slots(p))
    free = [i for i, target in enumerate(channels) if target is None]
    black = tuple((i, len(units) + k) for k, i in enumerate(free))
    clear = None if isinstance(p, ComputePass) else p.clear
    mesh = p.mesh if isinstance(p, MeshPass) else None
    identity = (p.kind, p.index, p.sources)
    common: dict[str, Any] = dict(
        spec=p,
        identity=identity,
        bindings=bindings,
        channels=channels,
        units=units,
        black_channels=black,
        clear=clear,
        mesh=mesh,
        mesh_digest=_digest(mesh.file) if mesh else None,
    )
    if isinstance(p, MeshPass):
        sources = [("vertex", p.vertex), ("fragment", p.fragment)]
    else:
        sources = [("compute" if isinstance(p, ComputePass) else "fragment", p.program)]
    fallback = isinstance(p, ComputePass) and gl_version < COMPUTE_GL
    try:
        stages = [_stage(scene, p, stage, path, defines, search, gl_version) for stage, path in sources]
        if isinstance(p, FullscreenPass):
            stages.insert(0, Stage("vertex", view_vertex(glsl_version(gl_version)), None))
        elif fallback:  # a kernel as a fragment shader: gl_FragCoord is the texel, no view transform
            stages.insert(0, Stage("vertex", fullscreen_vertex(glsl_version(gl_version)), None))
    except ShaderlabError as err:
        return PassPlan(stages=(), key=None, error=str(err), **common)
    deps: set[Path] = set()
    words: set[str] = set()
    for s in stages:
        if s.expanded is not None:
            deps |= s.expanded.dependencies
            words |= set(_WORD.findall(s.expanded.text))
    compute = stages[-1].expanded
    local = _local_size(compute.code) if isinstance(p, ComputePass) and compute is not None else (1, 1, 1)
    # a mesh pass's program holds the vertex array of its mesh, so the mesh is part of what it is
    key = (p.kind,) + tuple((s.name, s.text) for s in stages) + ((mesh,) if mesh is not None else ())
    return PassPlan(
        stages=tuple(stages),
        key=key,
        local_size=local,
        params=frozenset(words & set(scene.params)),
        dependencies=frozenset(deps),
        fallback=fallback,
        debug=tuple(call for s in stages for call in s.debug),
        **common,
    )


def _local_size(code: str) -> tuple[int, int, int]:
    size = [1, 1, 1]
    m = _LOCAL_SIZE.search(code)
    if m:
        for axis, value in re.findall(r"local_size_([xyz])\s*=\s*(\d+)", m.group(1)):
            size["xyz".index(axis)] = int(value)
    return (size[0], size[1], size[2])


def _shadertoy_defines(code: str) -> tuple[tuple[str, str], ...]:
    """What Shadertoy's GLSL ES 3.00 prelude gives a mainImage file that desktop GLSL 4.30 does not.

    HW_PERFORMANCE as on Shadertoy; words that are keywords in GLSL 4.30 but plain names in
    GLSL ES 3.00 (a variable called `buffer`) renamed by the preprocessor.
    """
    out = []
    if not re.search(r"#\s*define\s+HW_PERFORMANCE\b", code):
        out.append(("HW_PERFORMANCE", "1"))
    for word in ("buffer", "shared", "precise"):
        if re.search(rf"\b{word}\b", code):
            out.append((word, f"shaderlab_{word}"))
    return tuple(out)


# ----------------------------------------------------------------------------- OpenGL < 4.3

_IMAGE_CALL = re.compile(r"\bimage(?:Load|Store|Size|Atomic\w*)\s*\(|\b[iu]?image(?:1D|2D|3D|Cube|2DRect)\w*\s+\w")
_NOT_PER_TEXEL = (
    (re.compile(r"\bshared\b"), "shared memory"),
    (re.compile(r"\b(?:barrier|memoryBarrier\w*|groupMemoryBarrier)\s*\("), "barriers"),
    (re.compile(r"\bimageLoad\s*\("), "imageLoad (it reads images)"),
    (re.compile(r"\b(?:imageAtomic\w*|atomic\w*)\s*\("), "atomic operations"),
    (re.compile(r"\bbuffer\b"), "storage buffers"),
)
_IMAGE_STORE = re.compile(r"\bimageStore\s*\(")
_IMAGE_SIZE = re.compile(r"\bimageSize\s*\(\s*\w+\s*\)")
_OWN_TEXEL = r"ivec[23]\s*\(\s*gl_GlobalInvocationID(?:\s*\.\s*(?:xy|xyz))?\s*\)"
_OWN_TEXEL_EXPR = re.compile(rf"^{_OWN_TEXEL}$")
_OWN_TEXEL_VAR = re.compile(rf"\b(\w+)\s*=\s*{_OWN_TEXEL}")
_LOCAL_LAYOUT = re.compile(r"layout\s*\([^)]*local_size_[xyz][^)]*\)\s*in\s*;")
# compute built-ins in terms of the fragment's invocation id
_COMPUTE_BUILTINS = (
    ("gl_GlobalInvocationID", "shaderlab_GlobalInvocationID"),
    ("gl_WorkGroupSize", "shaderlab_WorkGroupSize"),
    ("gl_LocalInvocationID", "(shaderlab_GlobalInvocationID % shaderlab_WorkGroupSize)"),
    ("gl_WorkGroupID", "(shaderlab_GlobalInvocationID / shaderlab_WorkGroupSize)"),
    ("gl_NumWorkGroups", "((uvec3(uImageSize) + shaderlab_WorkGroupSize - 1u) / shaderlab_WorkGroupSize)"),
)


def _check_version(scene: Scene, p: Pass, path: Path, expanded: Expanded, gl_version: int) -> None:
    """What a source needs beyond what the context offers, as one error naming the pass and the version."""
    where = f"{_shown(scene, path)}: {p.label}"
    if expanded.version > gl_version:
        raise CompileError(
            f"{where}: #version {expanded.version} needs OpenGL {_gl_text(expanded.version)}; "
            f"this context offers OpenGL {_gl_text(gl_version)}"
        )
    if not isinstance(p, ComputePass) and gl_version < COMPUTE_GL and _IMAGE_CALL.search(expanded.code):
        raise CompileError(
            f"{where}: image load/store needs OpenGL {_gl_text(COMPUTE_GL)}; "
            f"this context offers OpenGL {_gl_text(gl_version)}"
        )


_UNIFORM_LAYOUTS = (
    # (qualifier, the GLSL version that has it): uniforms are set by name and samplers get their units
    # by name, so below that version the qualifier is dropped rather than failing the compile
    (re.compile(r"layout\s*\(\s*location\s*=\s*\d+\s*\)\s*(?=uniform\b)"), 430),
    (re.compile(r"layout\s*\(\s*binding\s*=\s*\d+\s*\)\s*(?=uniform\s+[iu]?sampler)"), 420),
)


def _drop_uniform_layouts(body: str, version: int) -> str:
    """`layout(location = N) uniform` (GLSL 4.30) and `layout(binding = N) uniform sampler...` (4.20)
    as plain uniforms on older versions (a Mac's 4.1); line numbers are kept."""
    for pattern, needs in _UNIFORM_LAYOUTS:
        if version < needs:
            body = pattern.sub(lambda m: "\n" * m.group(0).count("\n"), body)
    return body


def _call_arguments(code: str, start: int) -> list[str]:
    """The top-level comma-separated arguments of the call whose '(' is at code[start - 1]."""
    depth = 0
    args: list[str] = []
    current: list[str] = []
    for ch in code[start:]:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            if depth == 0:
                args.append("".join(current).strip())
                return args
            depth -= 1
        elif ch == "," and depth == 0:
            args.append("".join(current).strip())
            current = []
            continue
        current.append(ch)
    return args


def per_texel_problem(code: str, writes: tuple[str, ...]) -> str | None:
    """Why a compute kernel cannot run as a fragment shader over its target, or None when it can.

    It can when each invocation writes (at most) its own texel, `gl_GlobalInvocationID`, of the one
    image it writes, and uses nothing that ties invocations together (shared memory, barriers,
    atomics, storage buffers) or reads images back."""
    if len(writes) != 1:
        return f"it writes {len(writes)} images; the fragment path writes one"
    for pattern, what in _NOT_PER_TEXEL:
        if pattern.search(code):
            return f"it uses {what}"
    own = set(_OWN_TEXEL_VAR.findall(code))
    for name in list(own):  # a texel variable assigned again may point elsewhere
        if len(re.findall(rf"\b{name}\s*(?:[-+*/]?=(?!=)|\+\+|--)|\b{name}\s*\.\s*\w+\s*[-+*/]?=(?!=)", code)) != 1:
            own.discard(name)
    for m in _IMAGE_STORE.finditer(code):
        args = _call_arguments(code, m.end())
        coord = args[1] if len(args) == 3 else ""
        if not (coord in own or _OWN_TEXEL_EXPR.match(coord)):
            return f"imageStore at '{coord}', not the invocation's own texel (ivecN(gl_GlobalInvocationID))"
    return None


def fragment_kernel(
    scene: Scene,
    p: Pass,
    path: Path,
    expanded: Expanded,
    defines: tuple[tuple[str, str], ...],
    gl_version: int,
) -> Stage:
    """A compute kernel as a fragment stage over its target, for contexts without compute shaders.

    Each fragment is one invocation: `gl_GlobalInvocationID` comes from `gl_FragCoord` (a 3D target is
    drawn as a stack of its z slices, `shaderlab_slice_base` the first one drawn); `imageStore` of the
    invocation's own texel becomes the fragment's colour, and a kernel that returns without storing
    discards the fragment, so the texel keeps its value as it would with compute. The kernel's `main`
    is renamed and called from a generated one. Kernels that need more than their own texel (see
    `per_texel_problem`) get an error naming the pass, the feature and the versions.
    """
    code = expanded.code
    problem = per_texel_problem(code, p.writes)
    if problem is not None:
        raise CompileError(
            f"{_shown(scene, path)}: {p.label}: compute shaders need OpenGL {_gl_text(COMPUTE_GL)}; this "
            f"context offers OpenGL {_gl_text(gl_version)}, and the kernel cannot run as a fragment shader "
            f"over its target: {problem}"
        )
    local = _local_size(code)
    kind = _target_kind(scene, p.writes[0])
    body = _LOCAL_LAYOUT.sub(lambda m: "\n" * m.group(0).count("\n"), expanded.body)
    for name, replacement in _COMPUTE_BUILTINS:
        body = re.sub(rf"\b{name}\b", replacement, body)
    body = _IMAGE_STORE.sub("shaderlab_store(", body)
    body = re.sub(r"\bshaderlab_store\(\s*\w+\s*,", "shaderlab_store(", body)  # the image: the one target
    size_expr = "uImageSize" if kind == "3d" else "uImageSize.xy"
    body = _IMAGE_SIZE.sub(size_expr, body)
    body = _MAIN_DEFINITION.sub("void shaderlab_kernel()", body)
    kernel = replace(expanded, body=body)
    decls = _declarations(scene, p, "kernel", expanded.text)
    decls.append(
        (
            "shaderlab_kernel",
            "\n".join(
                (
                    "uniform int shaderlab_slice_base;",
                    "layout(location = 0) out vec4 shaderlab_texel;",
                    f"const uvec3 shaderlab_WorkGroupSize = uvec3({local[0]}u, {local[1]}u, {local[2]}u);",
                    "uvec3 shaderlab_GlobalInvocationID;",
                    "bool shaderlab_stored = false;",
                    "vec4 shaderlab_value;",
                    "void shaderlab_store(ivec3 c, vec4 v) {",
                    "    if (all(equal(uvec3(c), shaderlab_GlobalInvocationID))) { shaderlab_value = v; "
                    "shaderlab_stored = true; }",
                    "}",
                    "void shaderlab_store(ivec2 c, vec4 v) { shaderlab_store(ivec3(c, 0), v); }",
                )
            ),
        )
    )
    epilog = "\n".join(
        (
            "void main() {",
            "    int row = int(gl_FragCoord.y);",
            "    shaderlab_GlobalInvocationID = uvec3(uint(gl_FragCoord.x), uint(row % uImageSize.y),",
            "                                         uint(shaderlab_slice_base + row / uImageSize.y));",
            "    shaderlab_kernel();",
            "    if (!shaderlab_stored) discard;",
            "    shaderlab_texel = shaderlab_value;",
            "}",
        )
    )
    defines = defines + (("SHADERLAB_FRAGMENT_KERNEL", "1"),)
    return Stage("fragment", assemble(kernel, "compute", defines, decls, epilog), kernel)


_MAIN_DEFINITION = re.compile(r"\bvoid\s+main\s*\(\s*(?:void\s*)?\)")
