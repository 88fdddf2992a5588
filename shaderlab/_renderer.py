"""The renderer: GL objects for a `Scene` and the per-frame pass loop.

One renderer serves headless and live runs; it is handed a moderngl context
and never asks where it came from. It owns every GL object it creates. A
rebuild compiles the new program first and swaps it in only when it compiled
and linked; a pass with no good program yet draws magenta. Programs and
targets are cached by what defines them, so a scene edit rebuilds only what
changed (and a `once` bake is not re-run for an unchanged program and target).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ._camera import CameraState, camera_at
from ._channels import channel_slots
from ._errors import CompileError, RenderError, SceneError, ShaderlabError
from ._glsl import Expanded, assemble, diagnostics, expand, format_diagnostics
from ._mesh import mesh_for
from ._paths import search_path
from ._scene import FORMATS, Pass, Scene, Target, display_path
from ._textures import load_texture

__all__ = ["Renderer", "FrameInputs", "FULLSCREEN_VERTEX"]

FULLSCREEN_VERTEX = """#version 430 core
out vec2 vUV;
out vec2 v_texcoord;  // glslViewer's name
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUV = p;
    v_texcoord = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
MAGENTA = (1.0, 0.0, 1.0, 1.0)
_LOCAL_SIZE = re.compile(r"layout\s*\(([^)]*local_size_[xyz][^)]*)\)\s*in\s*;")
_GLOBAL_OUT = re.compile(r"^\s*(?:layout\s*\([^)]*\)\s*)?out\s+\w+\s+\w+\s*;", re.M)
_GL_FRAGCOLOR = re.compile(r"\bgl_FragColor\b")
_VARYING = re.compile(r"\bvarying\b")
_LEGACY_TEXTURE = re.compile(r"\btexture(?:2D|Cube)(?:Lod|Proj|LodEXT|GradEXT|ProjLodEXT)?\s*\(")
_LEGACY_NAMES = (("texture2D", "texture"), ("textureCube", "texture"), ("texture2DLod", "textureLod"),
                 ("textureCubeLod", "textureLod"), ("texture2DProj", "textureProj"),
                 ("texture2DLodEXT", "textureLod"), ("textureCubeLodEXT", "textureLod"),
                 ("texture2DGradEXT", "textureGrad"), ("texture2DProjLodEXT", "textureProjLod"))
_STAGE_HEADER = re.compile(r"^(vertex_shader|fragment_shader|compute_shader|geometry_shader)\s*\n=+\s*$", re.M)


@dataclass
class FrameInputs:
    """Everything a frame depends on besides the scene: the renderer reads no clock."""

    time: float = 0.0
    time_delta: float = 1.0 / 60.0
    frame: int = 0
    mouse: tuple[float, float, float, float] | None = None  # None: the scene's offline mouse (--mouse)
    date: tuple[float, float, float, float] = (2026.0, 0.0, 1.0, 0.0)
    camera: CameraState | None = None
    keys: tuple[int, ...] | None = None  # key codes down; None: the scene's offline keys (--keys)


_SAMPLERS = {"2d": "sampler2D", "3d": "sampler3D", "cube": "samplerCube", "keyboard": "sampler2D"}


class _TargetGL:
    """One or two textures (ping-pong) plus framebuffers for 2D targets."""

    def __init__(self, ctx, target: Target, size: tuple[int, ...], data: np.ndarray | None):
        self.target, self.size = target, size
        comps, dtype, _, _ = FORMATS[target.format]
        count = 2 if target.ping_pong else 1
        make = {"3d": ctx.texture3d, "cube": ctx.texture_cube}.get(target.kind, ctx.texture)
        raw = data.tobytes() if data is not None and target.kind != "cube" else None
        if target.kind == "cube":  # zeros until written, like a 2D buffer
            raw = b"".join(face.tobytes() for face in data) if data is not None else \
                bytes(6 * size[0] * size[1] * FORMATS[target.format][3])
        try:
            self.textures = [make(size, comps, raw, dtype=dtype) for _ in range(count)]
        except Exception as err:  # moderngl raises its own Error for out-of-memory/oversize
            raise RenderError(f"target '{target.name}': cannot create a {target.kind} texture of size "
                              f"{list(size)} ({target.format}): {err}") from None
        import moderngl

        filt = moderngl.NEAREST if target.filter == "nearest" else moderngl.LINEAR
        self.mipmaps = target.filter == "mipmap"
        for t in self.textures:
            t.filter = (moderngl.LINEAR_MIPMAP_LINEAR if self.mipmaps else filt, filt)
            if self.mipmaps:
                t.build_mipmaps()
            if target.kind == "cube":
                continue  # cube maps are sampled seamlessly, without wrap modes
            repeat = target.wrap == "repeat"
            t.repeat_x = t.repeat_y = repeat
            if target.kind == "3d":
                t.repeat_z = repeat
        self.framebuffers = []
        self.depth = None
        self.depth_framebuffers: list = []
        self.depth_only = None
        self.face_texture = None
        if target.kind == "2d":
            self.framebuffers = [ctx.framebuffer(color_attachments=[t]) for t in self.textures]
            if data is None:
                for fb in self.framebuffers:  # a buffer starts at zero (Shadertoy's do), not undefined
                    fb.clear(0.0, 0.0, 0.0, 0.0)
        elif target.kind == "cube":
            # a cube buffer pass draws its six faces stacked into one image, then copies them in
            self.face_texture = ctx.texture((size[0], 6 * size[0]), comps, dtype=dtype)
            self.framebuffers = [ctx.framebuffer(color_attachments=[self.face_texture])] * count
        self.front_index = 0
        self.read_buffer: bytearray | None = None

    def with_depth(self, ctx):
        """Framebuffers that also have a depth buffer (made on first use by a mesh pass)."""
        if self.depth is None:
            self.depth = ctx.depth_renderbuffer(self.size)
            self.depth_framebuffers = [ctx.framebuffer(color_attachments=[t], depth_attachment=self.depth)
                                       for t in self.textures]
            self.depth_only = ctx.framebuffer(depth_attachment=self.depth)
        return self.depth_framebuffers

    @property
    def front(self):
        return self.textures[self.front_index]

    @property
    def back_index(self) -> int:
        return 1 - self.front_index if self.target.ping_pong else 0

    def swap(self):
        if self.target.ping_pong:
            self.front_index = 1 - self.front_index

    def after_write(self) -> None:
        """Finish a write into the back texture: copy a cube buffer's faces in, rebuild mipmaps."""
        back = self.textures[self.back_index]
        if self.target.kind == "cube":
            comps, dtype, _, _ = FORMATS[self.target.format]
            data = self.framebuffers[0].read(components=comps, dtype=dtype)
            face_bytes = len(data) // 6
            for face in range(6):
                back.write(face, data[face * face_bytes:(face + 1) * face_bytes])
        if self.mipmaps:
            back.build_mipmaps()

    def release(self):
        for fb in dict.fromkeys(self.framebuffers + self.depth_framebuffers
                                + ([self.depth_only] if self.depth_only else [])):
            fb.release()
        if self.face_texture is not None:
            self.face_texture.release()
        for t in self.textures:
            t.release()
        if self.depth is not None:
            self.depth.release()


@dataclass
class _Program:
    key: tuple
    program: Any
    expanded: dict[str, Expanded]
    vao: Any = None
    local_size: tuple[int, int, int] = (1, 1, 1)
    mesh: Any = None
    uniforms: dict[str, Any] = field(default_factory=dict)
    last_values: dict[str, Any] = field(default_factory=dict)

    @property
    def dependencies(self) -> frozenset[Path]:
        deps: set[Path] = set()
        for e in self.expanded.values():
            deps |= e.dependencies
        return frozenset(deps)

    def release(self):
        if self.vao is not None:
            self.vao.release()
        self.program.release()


class Renderer:
    """Builds and runs a scene on a moderngl context.

    strict=True (headless render): a compile error raises CompileError.
    strict=False (live, watch, check): errors are kept in `self.errors` and the
    frame goes on with the last good program, or magenta where there is none.
    """

    def __init__(self, ctx, scene: Scene, size: tuple[int, int] | None = None, *,
                 include_dirs: Iterable[str] = (), defines: Iterable[tuple[str, str]] = (),
                 params: dict[str, Any] | None = None, strict: bool = True):
        self.ctx = ctx
        self.include_dirs = tuple(include_dirs)
        self.defines = tuple(defines)
        self.strict = strict
        self.size = tuple(size or scene.size)
        self.scene = scene
        self.params = dict(params) if params is not None else scene.param_values()
        self.errors: dict[int, str] = {}
        self._targets: dict[str, _TargetGL] = {}
        self._programs: dict[int, _Program | None] = {}
        self._program_cache: dict[tuple, _Program] = {}
        self._meshes: dict[Any, tuple] = {}
        self._once_done: set[tuple] = set()
        self._black = ctx.texture((1, 1), 4, bytes(4))  # what an unused iChannel samples
        from ._keyboard import KeyboardState

        self.keyboard = KeyboardState()
        self.frame_count = 0
        self._camera_cache: tuple = (None, None)
        self._build()

    # ------------------------------------------------------------------ building

    def _build(self) -> None:
        scene = self.scene
        wanted: dict[str, tuple] = {"screen": (Target("screen"), self.size)}
        for name, t in scene.targets.items():
            size = t.resolved_size(self.size)
            if (t.file is not None or t.files is not None) and t.size is None:
                size = None  # taken from the file
            wanted[name] = (t, size)
        new_targets: dict[str, _TargetGL] = {}
        try:
            for name, (t, size) in wanted.items():
                old = self._targets.get(name)
                if old is not None and old.target == t and (size is None or old.size == size):
                    new_targets[name] = old
                    continue
                new_targets[name] = self._make_target(t, size)
        except ShaderlabError:
            for name, tgl in new_targets.items():  # nothing half-built survives a failed target
                if self._targets.get(name) is not tgl:
                    tgl.release()
            raise
        for name, old in self._targets.items():
            if new_targets.get(name) is not old:
                old.release()
        self._targets = new_targets

        before = self._live_programs()
        new_programs: dict[int, _Program | None] = {}
        used_keys: set[tuple] = set()
        self.errors = {}
        for p in scene.passes:
            key = self._program_key(p)
            prog = self._program_cache.get(key)
            if prog is None:
                try:
                    prog = self._compile(p, key)
                    self._program_cache[key] = prog
                except ShaderlabError as err:  # a compile error, or a mesh file that does not load
                    if self.strict:
                        raise
                    self.errors[p.index] = str(err)
                    # keep the last good program of this pass running (not cached: its sources are stale)
                    prog = self._programs.get(p.index)
                    if prog is not None and prog.key[:2] != key[:2]:
                        prog = None
            if prog is not None:
                used_keys.add(prog.key)
            new_programs[p.index] = prog
        for key in list(self._program_cache):
            if key not in used_keys:
                del self._program_cache[key]
        self._programs = new_programs
        after = self._live_programs()
        for ident, prog in before.items():
            if ident not in after:
                prog.release()

    def _live_programs(self) -> dict[int, _Program]:
        progs = list(self._program_cache.values()) + [p for p in self._programs.values() if p is not None]
        return {id(p): p for p in progs}

    def _make_target(self, t: Target, size) -> _TargetGL:
        if t.kind == "keyboard":
            t = replace(t, format="r8", filter="nearest", wrap="clamp")
            size = (256, 3)
        if t.kind == "cube":
            from ._cubemap import load_cube_faces

            data = load_cube_faces(t) if t.file is not None or t.files is not None else None
            size = (data[0].shape[1], data[0].shape[0]) if data is not None else tuple(size)
            self._check_size(t, size)
            return _TargetGL(self.ctx, t, size, data)
        data = load_texture(t.file, t) if t.file is not None else None
        if data is not None:
            size = tuple(reversed(data.shape[:-1]))
        self._check_size(t, size)
        return _TargetGL(self.ctx, t, size, data)

    def _check_size(self, t: Target, size) -> None:
        limit = self.ctx.info.get("GL_MAX_3D_TEXTURE_SIZE" if t.kind == "3d" else "GL_MAX_TEXTURE_SIZE")
        if limit and max(size) > limit:
            raise SceneError(f"target '{t.name}': size {list(size)} exceeds this driver's maximum "
                             f"{t.kind} texture size {limit}")
        nbytes = int(np.prod([float(n) for n in size])) * FORMATS[t.format][3] * (2 if t.ping_pong else 1)
        budget = _memory_budget()
        if nbytes > budget:
            raise SceneError(f"target '{t.name}': size {list(size)} ({t.format}) needs "
                             f"{nbytes / 2**30:.1f} GiB, more than half of this machine's memory "
                             f"({2 * budget / 2**30:.1f} GiB)")

    def _sampler(self, name: str) -> str:
        return _SAMPLERS[self._target_kind(name)]

    def _target_kind(self, name: str) -> str:
        return "2d" if name == "screen" else self.scene.targets[name].kind

    def _declarations(self, p: Pass, stage: str) -> list[tuple[str, str]]:
        d: list[tuple[str, str]] = [
            ("iResolution", "uniform vec3 iResolution;"), ("iTime", "uniform float iTime;"),
            ("iTimeDelta", "uniform float iTimeDelta;"), ("iFrame", "uniform int iFrame;"),
            ("iFrameRate", "uniform float iFrameRate;"), ("iMouse", "uniform vec4 iMouse;"),
            ("iDate", "uniform vec4 iDate;"), ("iChannelResolution", "uniform vec3 iChannelResolution[4];"),
            ("uCameraPos", "uniform vec3 uCameraPos;"), ("uView", "uniform mat4 uView;"),
            ("uProjection", "uniform mat4 uProjection;"), ("uInvViewProjection", "uniform mat4 uInvViewProjection;"),
            ("uCameraFov", "uniform float uCameraFov;"),
            ("iChannelTime", "uniform float iChannelTime[4];"), ("iSampleRate", "uniform float iSampleRate;"),
            ("iGlobalTime", "uniform float iGlobalTime;"),
        ]
        for i, target in enumerate(channel_slots(p)):
            sampler = self._sampler(target) if target is not None else "sampler2D"
            d.append((f"iChannel{i}", f"uniform {sampler} iChannel{i};"))
        for name, param in self.scene.params.items():
            d.append((name, f"uniform {param.glsl_type} {name};"))
        for uniform, target in p.reads:
            if not re.fullmatch(r"iChannel[0-3]", uniform):
                d.append((uniform, f"uniform {self._sampler(target)} {uniform};"))
        if stage == "compute":
            for unit, w in enumerate(p.writes):
                t = self.scene.targets[w]
                d.append((w, f"layout(binding = {unit}, {FORMATS[t.format][2]}) uniform image{t.kind.upper()} {w};"))
            d.append(("uImageSize", "uniform ivec3 uImageSize;"))
        if p.kind == "mesh":
            d.append(("uModel", "uniform mat4 uModel;"))
        if stage == "vertex" and p.kind == "mesh":
            d += [("in_position", "in vec3 in_position;"), ("in_normal", "in vec3 in_normal;"),
                  ("in_uv", "in vec2 in_uv;")]
        if stage == "fragment" and p.kind == "fullscreen":
            d.append(("vUV", "in vec2 vUV;"))
        return d

    def _program_key(self, p: Pass) -> tuple:
        stages = {"compute": ("compute",), "fullscreen": ("fragment",), "mesh": ("vertex", "fragment")}[p.kind]
        decls = tuple((s, tuple(self._declarations(p, s))) for s in stages)
        return (p.kind, p.sources, self.defines + p.defines, decls)

    def _stage_text(self, p: Pass, stage: str, path: Path) -> tuple[str, Expanded]:
        defines = self.defines + p.defines
        known = (("SHADERLAB", "1"), (f"SHADERLAB_{stage.upper()}", "1")) + defines
        expanded = expand(path, search_path(self.include_dirs), known)
        decls = self._declarations(p, stage)
        epilog = ""
        if _LEGACY_TEXTURE.search(expanded.code):
            defines += _LEGACY_NAMES
        if stage == "fragment":
            if _VARYING.search(expanded.code):
                defines += (("varying", "in"),)  # glslViewer / GLSL ES 1.0 fragment inputs
            if _GL_FRAGCOLOR.search(expanded.code):
                # glslViewer / Book of Shaders files write gl_FragColor, which core GLSL removed
                expanded.body = _GL_FRAGCOLOR.sub("fragColor", expanded.body)
            if not _GLOBAL_OUT.search(expanded.code):
                decls.append(("fragColor", "layout(location = 0) out vec4 fragColor;"))
            if p.writes[0] != "screen" and self._target_kind(p.writes[0]) == "cube":
                if expanded.has_main or not re.search(r"\bvoid\s+mainCubemap\s*\(", expanded.code):
                    raise CompileError(f"{display_path(path)}: a pass that writes a cube target defines "
                                       f"mainCubemap(out vec4, in vec2, in vec3, in vec3) and no main()")
                from ._cubemap import CUBE_EPILOG

                epilog = CUBE_EPILOG
            elif not expanded.has_main:
                if not expanded.has_main_image:
                    raise CompileError(f"{display_path(path)}: defines neither main() nor "
                                       f"mainImage(out vec4, in vec2)")
                epilog = "void main() { mainImage(fragColor, gl_FragCoord.xy); }"
                defines += _shadertoy_defines(expanded.body)
        elif not expanded.has_main:
            raise CompileError(f"{display_path(path)}: a {stage} shader needs a main() function")
        return assemble(expanded, stage, defines, decls, epilog), expanded

    def _compile(self, p: Pass, key: tuple) -> _Program:
        import moderngl

        ctx = self.ctx
        texts: dict[str, str] = {}
        expanded: dict[str, Expanded] = {}
        if p.kind == "compute":
            texts["compute"], expanded["compute"] = self._stage_text(p, "compute", p.program)
        elif p.kind == "fullscreen":
            texts["fragment"], expanded["fragment"] = self._stage_text(p, "fragment", p.program)
            texts["vertex"] = FULLSCREEN_VERTEX
        else:
            texts["vertex"], expanded["vertex"] = self._stage_text(p, "vertex", p.vertex)
            texts["fragment"], expanded["fragment"] = self._stage_text(p, "fragment", p.fragment)
        try:
            if p.kind == "compute":
                program = ctx.compute_shader(texts["compute"])
            else:
                program = ctx.program(vertex_shader=texts["vertex"], fragment_shader=texts["fragment"])
        except moderngl.Error as err:
            raise self._compile_error(str(err), expanded, p) from None
        prog = _Program(key=key, program=program, expanded=expanded)
        prog.uniforms = {name: program[name] for name in program if isinstance(program[name], moderngl.Uniform)}
        if p.kind == "compute":
            prog.local_size = _local_size(expanded["compute"].code)
        elif p.kind == "fullscreen":
            prog.vao = ctx.vertex_array(program, [])
        else:
            prog.vao = self._mesh_vao(p, program)
            prog.mesh = p.mesh
        return prog

    def _compile_error(self, log: str, expanded: dict[str, Expanded], p: Pass) -> CompileError:
        if log.lstrip().startswith("GLSL Linker failed"):
            lines = [line.strip() for line in log.splitlines()[1:]]
            messages = [re.sub(r"^(error|warning):\s*", "", line) for line in lines
                        if line and line != "Program" and set(line) != {"="}]
            where = ", ".join(display_path(e.root) for e in expanded.values())
            return CompileError(f"{where}: link error: " + "; ".join(messages))
        sections = _STAGE_HEADER.split(log)
        diags = []
        if len(sections) > 1:
            for stage_name, body in zip(sections[1::2], sections[2::2]):
                stage = stage_name.split("_")[0]
                if stage in expanded:
                    diags += diagnostics(body, expanded[stage])
        else:
            first = next(iter(expanded.values()))
            diags = diagnostics(log, first)
        if not diags:
            where = display_path(next(iter(expanded.values())).root)
            return CompileError(f"{where}: {log.strip()}")
        text = format_diagnostics(diags)
        if all(d.path is None for d in diags):
            where = ", ".join(display_path(e.root) for e in expanded.values())
            text = f"{where}: link error: " + text
        return CompileError(text, diags)

    def _mesh_vao(self, p: Pass, program):
        key = p.mesh
        if key not in self._meshes:
            verts, tris = mesh_for(p.mesh)
            self._meshes[key] = (self.ctx.buffer(verts.astype("f4").tobytes()),
                                 self.ctx.buffer(tris.astype("u4").tobytes()), len(tris))
        vbo, ibo, _ = self._meshes[key]
        parts, names = [], []
        for name, count in (("in_position", 3), ("in_normal", 3), ("in_uv", 2)):
            if name in program:
                parts.append(f"{count}f")
                names.append(name)
            else:
                parts.append(f"{count * 4}x")
        return self.ctx.vertex_array(program, [(vbo, " ".join(parts), *names)], index_buffer=ibo,
                                     index_element_size=4)

    # ------------------------------------------------------------------ reloading

    @property
    def dependencies(self) -> set[Path]:
        """Every file this renderer read: the scene's files and every #include reached."""
        deps = set(self.scene.files)
        for prog in self._programs.values():
            if prog is not None:
                deps |= prog.dependencies
        return {Path(d).resolve() for d in deps}

    def set_scene(self, scene: Scene, params: dict[str, Any] | None = None) -> None:
        """Switch to an edited scene, reusing every program and target that did not change.

        If a target of the new scene cannot be made (a missing or bad texture, too
        large), the old scene stays in place and the error is raised.
        """
        previous = (self.scene, self.params)
        self.scene = scene
        if params is not None:
            self.params = dict(params)
        else:
            kept = {k: v for k, v in self.params.items() if k in scene.params and _fits(scene.params[k], v)}
            self.params = {**scene.param_values(), **kept}
        try:
            self._build()
        except ShaderlabError:
            self.scene, self.params = previous
            raise

    def set_params(self, values: dict[str, Any]) -> None:
        """Change parameter values for the next frame.

        A `when = "once"` pass whose program reads a changed parameter runs
        again (a noise bake, a terrain), since its output depends on it.
        """
        changed = {k for k, v in values.items() if self.params.get(k) != v}
        self.params.update(values)
        stale = {prog.key for p in self.scene.passes if p.when == "once"
                 for prog in [self._programs.get(p.index)] if prog is not None and changed & set(prog.uniforms)}
        if stale:
            self._once_done = {done for done in self._once_done if done[0] not in stale}

    def reload(self, changed: Iterable[Path]) -> list[str]:
        """Rebuild the programs, textures and meshes that read a changed file; return new errors."""
        changed = {Path(c).resolve() for c in changed}
        file_errors: list[str] = []
        for name, tgl in list(self._targets.items()):
            files = {f.resolve() for f in (tgl.target.files or ())} | (
                {tgl.target.file.resolve()} if tgl.target.file is not None else set())
            if files & changed:
                try:
                    new = self._make_target(tgl.target, None)
                except (SceneError, RenderError) as err:
                    file_errors.append(str(err))
                    continue
                tgl.release()
                self._targets[name] = new
        for key in [k for k in self._meshes if k.file is not None and k.file.resolve() in changed]:
            try:
                verts, tris = mesh_for(key)
            except ShaderlabError as err:
                file_errors.append(str(err))  # the last good mesh stays
                continue
            vbo, ibo, _ = self._meshes[key]
            # New storage in the same buffers: every vertex array on them stays valid.
            vbo.orphan(verts.nbytes)
            vbo.write(verts.astype("f4").tobytes())
            ibo.orphan(tris.nbytes)
            ibo.write(tris.astype("u4").tobytes())
            self._meshes[key] = (vbo, ibo, len(tris))
            for prog in self._live_programs().values():
                if prog.mesh == key:
                    prog.vao.vertices = len(tris) * 3
        for key in [k for k, prog in self._program_cache.items() if prog.dependencies & changed]:
            del self._program_cache[key]  # recompiled by _build; the old one stays in use if that fails
            self._once_done = {d for d in self._once_done if d[0] != key}
        self._build()
        for i, text in enumerate(file_errors):
            self.errors[-1 - i] = text  # a texture that failed to load keeps its last good contents
        return list(self.errors.values())

    # ------------------------------------------------------------------ frames

    def render(self, inputs: FrameInputs) -> None:
        cam = inputs.camera
        if cam is None and self.scene.camera is not None:
            cam = camera_at(self.scene.camera, inputs.time)
        aspect = self.size[0] / self.size[1]
        mouse = inputs.mouse
        if mouse is None:
            mouse = _offline_mouse(self.scene.mouse, inputs.frame)
        keyboard = self.keyboard.update(self.scene.keys if inputs.keys is None else inputs.keys)
        for tgl in self._targets.values():
            if tgl.target.kind == "keyboard":
                tgl.front.write(keyboard.tobytes())
        common: dict[str, Any] = {
            "iTime": inputs.time, "iTimeDelta": inputs.time_delta, "iFrame": inputs.frame,
            "iFrameRate": 1.0 / inputs.time_delta if inputs.time_delta > 0 else 0.0,
            "iMouse": mouse, "iDate": inputs.date, "iSampleRate": 44100.0,
            "iChannelTime": np.full(4, inputs.time, "f4"), "iGlobalTime": inputs.time,
            # glslViewer's names, so its shaders run too (they declare these themselves)
            "u_time": inputs.time, "u_delta": inputs.time_delta, "u_frame": inputs.frame, "u_date": inputs.date,
            "u_mouse": (mouse[0], mouse[1]),
        }
        if cam is not None:
            if self._camera_cache[0] != (cam, aspect):
                self._camera_cache = ((cam, aspect), cam.matrices(aspect))
            common.update(self._camera_cache[1])
        common.update(self.params)
        cleared: set[tuple[str, int]] = set()
        depth_cleared: set[tuple[str, int]] = set()
        for p in self.scene.passes:
            prog = self._programs.get(p.index)
            once = p.when == "once"
            if once:
                once_key = (prog.key if prog else None, tuple(id(self._targets[w]) for w in p.writes))
                if once_key in self._once_done:
                    continue
            if prog is None:
                self._draw_magenta(p)
                continue
            self._run_pass(p, prog, common, cleared, depth_cleared)
            if once:
                self._once_done.add(once_key)
            for w in p.writes:
                self._targets[w].swap()
        self.frame_count += 1

    def _draw_magenta(self, p: Pass) -> None:
        for w in p.writes:
            tgl = self._targets[w]
            if tgl.target.kind == "2d":
                fb = tgl.framebuffers[tgl.back_index]
                fb.use()
                fb.clear(*MAGENTA)
                tgl.swap()

    def _run_pass(self, p: Pass, prog: _Program, common: dict[str, Any], cleared: set,
                  depth_cleared: set) -> None:
        ctx = self.ctx
        first = self._targets[p.writes[0]]
        size = first.size
        used = prog.uniforms
        values: dict[str, Any] = {}  # this pass's own values; only what the program kept is computed
        values["iResolution"] = (float(size[0]), float(size[1]), float(size[2]) if len(size) > 2 else 1.0)
        values["u_resolution"] = values["iResolution"][:2]
        unit = 0
        units: dict[str, int] = {}
        for uniform, target in p.reads:
            if target not in units:
                self._targets[target].front.use(location=unit)
                units[target] = unit
                unit += 1
            values[uniform] = units[target]
            values[f"{uniform}Resolution"] = tuple(float(n) for n in self._targets[target].size[:2])  # glslViewer
        slots = channel_slots(p)
        for i, target in enumerate(slots):
            if target is not None:
                values[f"iChannel{i}"] = units[target]
            elif f"iChannel{i}" in used:
                self._black.use(location=unit)
                values[f"iChannel{i}"] = unit
                unit += 1
        if "iChannelResolution" in used:
            resolutions = np.zeros((4, 3), "f4")
            for i, target in enumerate(slots):
                if target is not None:
                    resolutions[i] = (self._targets[target].size + (1,))[:3]
            values["iChannelResolution"] = resolutions
        if p.kind == "mesh":
            values["uModel"] = _IDENTITY
        if p.kind == "compute":
            values["uImageSize"] = tuple(size) + (1,) * (3 - len(size))
        _set_uniforms(prog, common, values)

        if p.kind == "compute":
            for i, w in enumerate(p.writes):
                tgl = self._targets[w]
                tgl.textures[tgl.back_index].bind_to_image(i, read=True, write=True)
            groups = [-(-int(n) // int(l)) for n, l in zip(tuple(size) + (1,) * (3 - len(size)), prog.local_size)]
            prog.program.run(*groups)
            ctx.memory_barrier()
            return

        tgl = first
        back = tgl.back_index
        fb = tgl.with_depth(ctx)[back] if p.kind == "mesh" else tgl.framebuffers[back]
        if p.writes[0] == "screen":
            # Shadertoy and glslViewer show the screen opaque whatever alpha the shader writes
            fb.color_mask = (True, True, True, True)
            if not self.scene.alpha:
                fb.color_mask, fb.depth_mask = (False, False, False, True), False  # alpha only
                fb.clear(0.0, 0.0, 0.0, 1.0)
                fb.color_mask, fb.depth_mask = (True, True, True, False), True
        fb.use()
        key = (p.writes[0], back)
        clear = p.clear
        if clear is None:
            clear = (0.0, 0.0, 0.0, 1.0) if key not in cleared else False
        if clear is not False:
            fb.clear(*clear, depth=1.0)
            if p.kind == "mesh":
                depth_cleared.add(key)
        if p.kind == "mesh" and key not in depth_cleared:
            tgl.depth_only.clear(depth=1.0)
            fb.use()
            depth_cleared.add(key)
        cleared.add(key)
        if p.kind == "mesh":
            import moderngl

            flags = moderngl.DEPTH_TEST if p.depth else 0
            if p.cull:
                flags |= moderngl.CULL_FACE
            ctx.enable_only(flags)
            prog.vao.render(moderngl.TRIANGLES)
            ctx.enable_only(0)  # fullscreen passes rely on depth test and culling being off
        else:
            prog.vao.render(4, vertices=3)  # 4 = GL_TRIANGLES
        tgl.after_write()

    # ------------------------------------------------------------------ reading

    def screen_texture(self):
        return self._targets["screen"].front

    def read(self, name: str = "screen", *, as_float: bool = False) -> np.ndarray:
        """Target contents with row 0 at the top: uint8 (h, w, 4), or float32 for float targets/as_float."""
        if name not in self._targets:
            names = ", ".join(self._targets)
            from ._errors import UsageError, closest
            raise UsageError(f"--target: no target '{name}'{closest(name, self._targets)}; targets: {names}")
        tgl = self._targets[name]
        if tgl.target.kind == "3d":
            return self.read_3d(name)
        if tgl.target.kind in ("cube", "keyboard"):
            from ._errors import UsageError
            raise UsageError(f"--target {name}: a {tgl.target.kind} target cannot be written to an image; "
                             f"show it through a fullscreen pass")
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        raw = self._read_front(tgl)
        w, h = tgl.size
        data = np.frombuffer(raw, {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype]).reshape(h, w, comps)[::-1]
        if dtype == "f1" and not as_float:
            if comps != 4:
                data = np.concatenate([data, np.zeros((h, w, 4 - comps), "u1")], axis=-1)
                data[..., 3] = 255
            return np.ascontiguousarray(data)
        data = data.astype("f4") / (255.0 if dtype == "f1" else 1.0)
        if comps != 4:
            pad = np.zeros((h, w, 4 - comps), "f4")
            pad[..., -1] = 1.0
            data = np.concatenate([data, pad], axis=-1)
        return np.ascontiguousarray(data)

    @staticmethod
    def _read_front(tgl: "_TargetGL", into: bytearray | None = None):
        """Texels of a 2D target through its framebuffer (glReadPixels).

        Not texture.read(): on llvmpipe glGetTexImage of a float texture can
        return texels from before the last draw (seen in the tests); ReadPixels
        waits for the draw.
        """
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        fb = tgl.framebuffers[tgl.front_index]
        if into is not None:
            fb.read_into(into, components=comps, dtype=dtype)
            return into
        return fb.read(components=comps, dtype=dtype)

    def read_raw(self, name: str = "screen") -> bytes:
        """The target's texels as bytes in GL order (bottom row first): the cheapest readback."""
        tgl = self._targets[name]
        if tgl.read_buffer is None:
            tgl.read_buffer = bytearray(len(self._read_front(tgl)))
        return self._read_front(tgl, tgl.read_buffer)

    def read_3d(self, name: str) -> np.ndarray:
        """A 3D target as float32 (nz, ny, nx, c)."""
        tgl = self._targets[name]
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        nx, ny, nz = tgl.size
        self.ctx.finish()  # glGetTexImage may not wait for the compute writes on every driver
        data = np.frombuffer(tgl.front.read(), {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype])
        data = data.reshape(nz, ny, nx, comps).astype("f4")
        return data / 255.0 if dtype == "f1" else data

    def release(self) -> None:
        for t in self._targets.values():
            t.release()
        for prog in self._live_programs().values():
            prog.release()
        for vbo, ibo, _ in self._meshes.values():
            vbo.release(), ibo.release()
        self._black.release()
        self._targets, self._program_cache, self._programs, self._meshes = {}, {}, {}, {}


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


def _offline_mouse(mouse, frame: int) -> tuple[float, float, float, float]:
    """iMouse of an offline render: the button held at (x, y) since a click at (cx, cy) on frame 0.

    Shadertoy's signs: z > 0 while the button is down, w > 0 only on the frame of the click.
    """
    if mouse is None:
        return (0.0, 0.0, 0.0, 0.0)
    x, y, cx, cy = mouse
    return (x, y, abs(cx), abs(cy) if frame == 0 else -abs(cy))


def _memory_budget() -> int:
    """Half the physical memory: the most one target may take (llvmpipe textures live in RAM)."""
    import os

    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def _fits(param, value) -> bool:
    try:
        param.coerce(value, "")
        return True
    except SceneError:
        return False


def _local_size(code: str) -> tuple[int, int, int]:
    size = [1, 1, 1]
    m = _LOCAL_SIZE.search(code)
    if m:
        for axis, value in re.findall(r"local_size_([xyz])\s*=\s*(\d+)", m.group(1)):
            size["xyz".index(axis)] = int(value)
    return tuple(size)


def _set_uniforms(prog: _Program, common: dict[str, Any], local: dict[str, Any]) -> None:
    """Set every uniform the program kept (pass values first, then frame values).

    Names the compiler dropped or the program never declared are skipped; a
    value equal to the one set last frame is not sent again.
    """
    last = prog.last_values
    for name, uniform in prog.uniforms.items():
        value = local.get(name)
        if value is None:
            value = common.get(name)
            if value is None:
                continue
        if isinstance(value, np.ndarray) and value.ndim > 0:
            data = np.ascontiguousarray(value, "f4").tobytes()[: uniform.array_length * uniform.dimension * 4]
            if last.get(name) != data:
                uniform.write(data)
                last[name] = data
        else:
            if isinstance(value, np.generic):
                value = value.item()
            if last.get(name, _UNSET) != value:
                uniform.value = value
                last[name] = value


_UNSET = object()
_IDENTITY = np.eye(4, dtype="f4")
