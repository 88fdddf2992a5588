"""The executor: GL objects for a `Plan` and the per-frame pass loop.

It is handed a moderngl context and never asks where it came from, and it owns every GL object it
creates. `apply(plan)` builds what the plan needs, reusing every target and program whose key did
not change; a new program is compiled and linked before it replaces the old one, so a failed
rebuild keeps the last good program of that pass running (or magenta where there is none) and its
error in `errors`; whether an error is fatal is the caller's choice (`Lab(strict=...)`).
`frame(inputs)` runs the passes once.
Everything about *what* to draw was decided by the planner; this module only does it.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ..base.errors import CompileError, RenderError, SceneError, ShaderlabError, closest
from ..base.paths import display_path
from ..base.uniforms import BUILTINS, FrameInputs, frame_values
from ..planning.camera import camera_at
from ..planning.plan import DEFAULT_CLEAR, PassPlan, Plan, TargetSpec
from ..scene.mesh import mesh_for
from ..scene.model import FORMATS, Target
from ..scene.textures import load_texture
from ..source.assemble import Expanded, diagnostics, format_diagnostics

__all__ = ["Executor"]

MAGENTA = (1.0, 0.0, 1.0, 1.0)
_ACCUMULATE_FRAGMENT = """#version 330 core
// Adds one sample of a target to its float accumulation (additive blending), in linear light.
uniform sampler2D source;
uniform int decode;  // 1: an 8-bit target, which holds sRGB-encoded values (IEC 61966-2-1)
uniform int opaque;  // 1: the screen of a scene shown opaque
out vec4 sum;
void main() {
    vec4 c = texelFetch(source, ivec2(gl_FragCoord.xy), 0);
    if (decode == 1) {
        c.rgb = mix(c.rgb / 12.92, pow((c.rgb + 0.055) / 1.055, vec3(2.4)), greaterThan(c.rgb, vec3(0.04045)));
    }
    if (opaque == 1) c.a = 1.0;
    sum = c;
}
"""
_ACCUMULATE_VERTEX = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
_STAGE_HEADER = re.compile(r"^(vertex_shader|fragment_shader|compute_shader|geometry_shader)\s*\n=+\s*$", re.M)


class _TargetGL:
    """One or two textures (ping-pong) plus framebuffers for 2D targets."""

    def __init__(self, ctx, spec: TargetSpec, size: tuple[int, ...], data: np.ndarray | None):
        self.spec = spec
        target = spec.target
        self.target, self.size = target, size
        comps, dtype, _, _ = FORMATS[target.format]
        count = 2 if target.ping_pong else 1
        make = {"3d": ctx.texture3d, "cube": ctx.texture_cube}.get(target.kind, ctx.texture)
        raw = data.tobytes() if data is not None and target.kind != "cube" else None
        if target.kind == "cube":  # zeros until written, like a 2D buffer
            raw = (
                b"".join(face.tobytes() for face in data)
                if data is not None
                else bytes(6 * size[0] * size[1] * FORMATS[target.format][3])
            )
        try:
            self.textures = [make(size, comps, raw, dtype=dtype) for _ in range(count)]
        except Exception as err:  # moderngl raises its own Error for out-of-memory/oversize
            raise RenderError(
                f"target '{target.name}': cannot create a {target.kind} texture of size "
                f"{list(size)} ({target.format}): {err}"
            ) from None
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
            self.depth_framebuffers = [
                ctx.framebuffer(color_attachments=[t], depth_attachment=self.depth) for t in self.textures
            ]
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
                back.write(face, data[face * face_bytes : (face + 1) * face_bytes])
        if self.mipmaps:
            back.build_mipmaps()

    def release(self):
        for fb in dict.fromkeys(
            self.framebuffers + self.depth_framebuffers + ([self.depth_only] if self.depth_only else [])
        ):
            fb.release()
        if self.face_texture is not None:
            self.face_texture.release()
        for t in self.textures:
            t.release()
        if self.depth is not None:
            self.depth.release()


class _Slab:
    """A 2D texture holding `depth` z slices of a 3D target stacked along y (as many as the driver's
    texture size allows), its framebuffer, and pixel buffers for the copies in and out (on the GPU)."""

    def __init__(self, ctx, tgl: _TargetGL, max_size: int):
        nx, ny, nz = tgl.size
        comps, dtype, _, texel_bytes = FORMATS[tgl.target.format]
        self.depth = max(1, min(nz, max_size // max(ny, 1)))
        self.texture = ctx.texture((nx, ny * self.depth), comps, dtype=dtype)
        self.texture.filter = (0x2600, 0x2600)  # GL_NEAREST: only ever written and read back
        self.framebuffer = ctx.framebuffer(color_attachments=[self.texture])
        self.pixels = ctx.buffer(reserve=nx * ny * self.depth * texel_bytes)
        self.volume = ctx.buffer(reserve=nx * ny * nz * texel_bytes)

    def release(self) -> None:
        self.framebuffer.release()
        self.texture.release()
        self.pixels.release()
        self.volume.release()


class _Program:
    """A compiled and linked program, with what a frame needs to run it."""

    def __init__(self, plan: PassPlan, program: Any, vao: Any = None):
        import moderngl

        self.key = plan.key
        self.identity = plan.identity
        self.program = program
        self.expanded = {s.name: s.expanded for s in plan.stages if s.expanded is not None}
        self.vao = vao
        self.local_size = plan.local_size
        self.mesh = plan.mesh
        self.uniforms = {name: program[name] for name in program if isinstance(program[name], moderngl.Uniform)}
        self.last_values: dict[str, Any] = {}

    def release(self) -> None:
        if self.vao is not None:
            self.vao.release()
        self.program.release()


class Executor:
    """Runs plans on a moderngl context.

    A program that does not compile is kept in `self.errors` (pass index: message) and the frame goes
    on with that pass's last good program, or magenta where there is none.
    """

    def __init__(self, ctx: Any):
        self.ctx = ctx
        self.plan: Plan | None = None
        self.params: dict[str, Any] = {}
        self.errors: dict[int, str] = {}
        self.file_errors: list[str] = []
        self._targets: dict[str, _TargetGL] = {}
        self._keyboards: list[_TargetGL] = []  # Shadertoy keyboard textures, written each frame
        self._wanted: frozenset[str] = frozenset()  # every uniform name a program in use kept
        self._pass_values: dict[int, tuple[dict[str, Any], tuple[int, ...], bool]] = {}  # each pass's static values
        self._programs: dict[int, _Program | None] = {}
        self._program_cache: dict[tuple, _Program] = {}
        self._meshes: dict[Any, tuple] = {}
        self._slabs: dict[tuple, _Slab] = {}  # 2D stand-ins for 3D targets of fragment kernels
        self._once_done: set[tuple] = set()
        self._once_time: dict[tuple, float] = {}  # the frame time each `once` pass last ran at
        self._once_camera: dict[tuple, tuple[float, ...]] = {}  # and the camera's position then
        self._black = ctx.texture((1, 1), 4, bytes(4))  # what an unused iChannel samples
        from ..scene.keyboard import KeyboardState

        self.keyboard = KeyboardState()
        self.frame_count = 0
        self._camera_cache: tuple = (None, None)
        self._accumulators: dict[str, tuple[Any, Any, Any, int]] = {}  # name: (texture, framebuffer, target, samples)
        self._accumulate: tuple[Any, Any] | None = None  # the program and its vertex array
        # Optional instrumentation: GPU time of each pass from timer queries (GL_TIME_ELAPSED), in ms,
        # for the last frame. Reading a query waits for its pass, so this is off unless asked for.
        self.time_passes = False
        self.pass_ms: dict[int, float] = {}
        self._queries: dict[int, Any] = {}

    @property
    def scene(self):
        assert self.plan is not None
        return self.plan.scene

    # ------------------------------------------------------------------ building

    def apply(self, plan: Plan, params: dict[str, Any] | None = None) -> None:
        """Make the GL objects of `plan`, reusing what did not change; swap in what compiled.

        A target that cannot be made (too large, a texture file that does not load) raises and
        leaves the previous plan in place, except when the file of a target that exists already goes
        bad (an edit mid-session): that target keeps its last good contents.
        """
        self.file_errors = []
        new_targets: dict[str, _TargetGL] = {}
        try:
            for name, spec in plan.targets.items():
                old = self._targets.get(name)
                if old is not None and old.spec == spec:
                    new_targets[name] = old
                    continue
                try:
                    new_targets[name] = self._make_target(spec)
                except (SceneError, RenderError) as err:
                    if (
                        old is None
                        or spec.target.file is None
                        or old.target.name != name
                        or old.spec.target.kind != spec.target.kind
                    ):
                        raise
                    self.file_errors.append(str(err))
                    new_targets[name] = old
        except ShaderlabError:
            for name, tgl in new_targets.items():  # nothing half-built survives a failed target
                if self._targets.get(name) is not tgl:
                    tgl.release()
            raise
        stale = [old for old in self._targets.values() if old not in new_targets.values()]
        if stale:
            self._unbind()
        if stale:
            self._release_accumulators()
        for old in stale:
            old.release()
        self._targets = new_targets
        self._keyboards = [t for t in new_targets.values() if t.target.kind == "keyboard"]
        shapes = {(t.target.format, tuple(t.size)) for t in new_targets.values() if t.target.kind == "3d"}
        for key in [key for key in self._slabs if key not in shapes]:  # a resized or removed 3D target
            self._slabs.pop(key).release()
        self.plan = plan
        if params is not None:
            self.params = dict(params)
        self._refill_meshes(plan)

        before = self._live_programs()
        new_programs: dict[int, _Program | None] = {}
        used_keys: set[tuple] = set()
        self.errors = {}
        for p in plan.passes:
            prog = self._program_cache.get(p.key) if p.key is not None else None
            if prog is None:
                try:
                    if p.error is not None:
                        raise CompileError(p.error)
                    prog = self._compile(p)
                    self._program_cache[p.key] = prog
                except ShaderlabError as err:  # a compile error, or a mesh file that does not load
                    self.errors[p.index] = str(err)
                    # keep the last good program of this pass running (not cached: its sources are stale)
                    prog = self._programs.get(p.index)
                    if prog is not None and prog.identity != p.identity:
                        prog = None
            if prog is not None:
                used_keys.add(prog.key)
            new_programs[p.index] = prog
        for key in list(self._program_cache):
            if key not in used_keys:
                del self._program_cache[key]
        self._programs = new_programs
        self._pass_values = {}
        self._wanted = frozenset(name for prog in new_programs.values() if prog is not None for name in prog.uniforms)
        after = self._live_programs()
        for ident, prog in before.items():
            if ident not in after:
                prog.release()
        for i, text in enumerate(self.file_errors):
            self.errors[-1 - i] = text

    def _unbind(self) -> None:
        """Bind the default framebuffer before releasing targets: moderngl re-binds "the framebuffer in
        use" after making a new one, and binding a deleted one is GL_INVALID_OPERATION."""
        screen = self.ctx.screen if self.ctx.screen is not None else self.ctx.detect_framebuffer(0)
        screen.use()

    def _live_programs(self) -> dict[int, _Program]:
        progs = list(self._program_cache.values()) + [p for p in self._programs.values() if p is not None]
        return {id(p): p for p in progs}

    def _make_target(self, spec: TargetSpec) -> _TargetGL:
        t, size = spec.target, spec.size
        if t.kind == "cube":
            from ..scene.cubemap import load_cube_faces

            faces = load_cube_faces(t) if t.file is not None or t.files is not None else None
            size = (faces[0].shape[1], faces[0].shape[0]) if faces is not None else size
            assert size is not None
            self._check_size(t, size)
            return _TargetGL(self.ctx, spec, size, faces)
        data = load_texture(t.file, t) if t.file is not None else None
        if data is not None:
            size = tuple(reversed(data.shape[:-1]))
        assert size is not None
        self._check_size(t, size)
        return _TargetGL(self.ctx, spec, size, data)

    def _check_size(self, t: Target, size) -> None:
        limit = self.ctx.info.get("GL_MAX_3D_TEXTURE_SIZE" if t.kind == "3d" else "GL_MAX_TEXTURE_SIZE")
        if limit and max(size) > limit:
            raise SceneError(
                f"target '{t.name}': size {list(size)} exceeds this driver's maximum {t.kind} texture size {limit}"
            )
        nbytes = int(np.prod([float(n) for n in size])) * FORMATS[t.format][3] * (2 if t.ping_pong else 1)
        budget = _memory_budget()
        if nbytes > budget:
            raise SceneError(
                f"target '{t.name}': size {list(size)} ({t.format}) needs "
                f"{nbytes / 2**30:.1f} GiB, more than half of this machine's memory "
                f"({2 * budget / 2**30:.1f} GiB)"
            )

    def _compile(self, p: PassPlan) -> _Program:
        import moderngl

        ctx = self.ctx
        texts = {s.name: s.text for s in p.stages}
        expanded = {s.name: s.expanded for s in p.stages if s.expanded is not None}
        try:
            if "compute" in texts:
                program = ctx.compute_shader(texts["compute"])
            else:
                program = ctx.program(vertex_shader=texts["vertex"], fragment_shader=texts["fragment"])
        except moderngl.Error as err:
            raise self._compile_error(str(err), expanded) from None
        try:
            vao = None
            if p.spec.kind == "fullscreen" or p.fallback:
                vao = ctx.vertex_array(program, [])
            elif p.spec.kind == "mesh":
                vao = self._mesh_vao(p, program)
        except ShaderlabError:
            program.release()
            raise
        return _Program(p, program, vao)

    def _compile_error(self, log: str, expanded: dict[str, Expanded]) -> CompileError:
        if log.lstrip().startswith("GLSL Linker failed"):
            lines = [line.strip() for line in log.splitlines()[1:]]
            messages = [
                re.sub(r"^(error|warning):\s*", "", line)
                for line in lines
                if line and line != "Program" and set(line) != {"="}
            ]
            where = ", ".join(display_path(e.root) for e in expanded.values())
            return CompileError(f"{where}: link error: " + "; ".join(messages))
        sections = _STAGE_HEADER.split(log)
        diags = []
        if len(sections) > 1:
            for stage_name, body in zip(sections[1::2], sections[2::2], strict=False):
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

    def _mesh_vao(self, p: PassPlan, program):
        key = p.mesh
        if key not in self._meshes:
            verts, tris = mesh_for(key)
            self._meshes[key] = [
                self.ctx.buffer(verts.astype("f4").tobytes()),
                self.ctx.buffer(tris.astype("u4").tobytes()),
                len(tris),
                p.mesh_digest,
            ]
        vbo, ibo, _, _ = self._meshes[key]
        parts, names = [], []
        for name, count in (("in_position", 3), ("in_normal", 3), ("in_uv", 2)):
            if name in program:
                parts.append(f"{count}f")
                names.append(name)
            else:
                parts.append(f"{count * 4}x")
        return self.ctx.vertex_array(program, [(vbo, " ".join(parts), *names)], index_buffer=ibo, index_element_size=4)

    def _refill_meshes(self, plan: Plan) -> None:
        """A mesh file whose content changed is read again into the same buffers (every vertex array on
        them stays valid); one that no longer loads keeps the last good mesh."""
        for p in plan.passes:
            entry = self._meshes.get(p.mesh)
            if entry is None or entry[3] == p.mesh_digest:
                continue
            try:
                verts, tris = mesh_for(p.mesh)
            except ShaderlabError as err:
                self.file_errors.append(str(err))
                continue
            vbo, ibo = entry[0], entry[1]
            vbo.orphan(verts.nbytes)
            vbo.write(verts.astype("f4").tobytes())
            ibo.orphan(tris.nbytes)
            ibo.write(tris.astype("u4").tobytes())
            self._meshes[p.mesh] = [vbo, ibo, len(tris), p.mesh_digest]
            for prog in self._live_programs().values():
                if prog.mesh == p.mesh:
                    prog.vao.vertices = len(tris) * 3

    # ------------------------------------------------------------------ parameters

    def set_params(self, values: dict[str, Any]) -> None:
        """Change parameter values for the next frame.

        A `when = "once"` pass whose program reads a changed parameter runs
        again (a noise bake, a terrain), since its output depends on it.
        """
        changed = {k for k, v in values.items() if self.params.get(k) != v}
        self.params.update(values)
        if not changed or self.plan is None:
            return
        # A once pass is stale when its program reads a changed parameter or it reads a target that
        # a stale once pass writes (a bake from a bake: the second runs again after the first).
        stale: set = set()
        stale_targets: set[str] = set()
        for p in self.plan.passes:
            prog = self._programs.get(p.index)
            if not p.once or prog is None:
                continue
            if changed & set(prog.uniforms) or stale_targets & {t for _, t in p.spec.reads}:
                stale.add(prog.key)
                stale_targets.update(p.spec.writes)
        if stale:
            self._once_done = {done for done in self._once_done if done[0] not in stale}

    # ------------------------------------------------------------------ frames

    def frame(self, inputs: FrameInputs, bakes: str | None = None) -> None:
        """Run every pass once with these inputs. `bakes`: only the `once` bakes not yet run, all of
        them ("all") or those whose targets a farm ships ("shippable", see `_shippable`); the frame
        counter stays."""
        plan = self.plan
        assert plan is not None, "apply a plan first"
        cam = inputs.camera
        if cam is None and plan.scene.camera is not None:
            cam = camera_at(plan.scene.camera, inputs.time)
        full = inputs.full_size or plan.size
        aspect = full[0] / full[1]
        matrices: dict[str, Any] = {}
        if cam is not None:
            if self._camera_cache[0] != (cam, aspect):
                self._camera_cache = ((cam, aspect), cam.matrices(aspect))
            matrices = self._camera_cache[1]
        if self._keyboards:
            keyboard = self.keyboard.update(plan.scene.keys if inputs.keys is None else inputs.keys)
            for tgl in self._keyboards:
                tgl.front.write(keyboard.tobytes())
        common = frame_values(inputs, matrices, self._wanted)
        common.update(self.params)
        cleared: set[tuple[str, int]] = set()
        depth_cleared: set[tuple[str, int]] = set()
        timed: list[int] = []
        if bakes == "shippable":
            chosen = {p.index for p in self._shippable().values()}
        elif bakes == "all":
            chosen = {p.index for p in plan.passes if p.once}
        rebaked: set[str] = set()  # targets of `once` passes that ran again this frame
        position = tuple(cam.position) if cam is not None else None  # for `camera_moved`
        for p in plan.passes:
            if bakes is not None and p.index not in chosen:
                continue
            if p.spec.only_if and not p.spec.enabled(self.params):
                continue
            prog = self._programs.get(p.index)
            if p.once:
                once_key = self._once_key(p, prog)
                if once_key in self._once_done and not self._due(p, once_key, inputs.time, position, rebaked):
                    continue
                rebaked.update(p.spec.writes)
                self._once_time[once_key] = inputs.time
                if position is not None:
                    self._once_camera[once_key] = position
            if prog is None:
                self._draw_magenta(p)
                continue
            if self.time_passes:
                query = self._queries.get(p.index)
                if query is None:
                    query = self._queries[p.index] = self.ctx.query(time=True)
                with query:
                    self._run_pass(p, prog, common, cleared, depth_cleared, inputs)
                timed.append(p.index)
            else:
                self._run_pass(p, prog, common, cleared, depth_cleared, inputs)
            if p.once:
                self._once_done.add(once_key)
            for w in p.spec.writes:
                self._targets[w].swap()
        if self.time_passes:
            self.pass_ms = {index: self._queries[index].elapsed / 1e6 for index in timed}
        if bakes is None:
            self.frame_count += 1

    def _due(
        self, p: PassPlan, once_key: tuple, time: float, position: tuple[float, ...] | None, rebaked: set[str]
    ) -> bool:
        """Whether a `once` pass that ran already runs again at frame time `time` with the camera at
        `position`: its `every` seconds have gone by (either way: a clock set back counts too), the
        camera has moved `camera_moved` from where it was, or the pass reads a target that a `once`
        pass before it ran again into this frame (a bake from a bake)."""
        if rebaked & {t for _, t in p.spec.reads}:
            return True
        every, moved = p.spec.every, p.spec.camera_moved
        if every is not None and abs(time - self._once_time.get(once_key, time)) >= every:
            return True
        last = self._once_camera.get(once_key)
        return moved is not None and position is not None and last is not None and math.dist(position, last) >= moved

    def _once_key(self, p: PassPlan, prog: "_Program | None") -> tuple:
        return (prog.key if prog else None, tuple(id(self._targets[w]) for w in p.spec.writes))

    def _shippable(self) -> dict[str, PassPlan]:
        """Targets that `once` bakes alone write, 2D or 3D, by bakes that read no per-frame input
        (time, frame, mouse, date, camera): their contents are the same whenever the bake runs.
        Each maps to the last once pass writing it."""
        plan = self.plan
        assert plan is not None, "apply a plan first"
        per_frame = {u.name for u in BUILTINS if u.value is not None}
        changing = {w for p in plan.passes if not p.once for w in p.spec.writes}  # or baked from such
        out: dict[str, PassPlan] = {}
        for p in plan.passes:
            if not p.once:
                continue
            prog = self._programs.get(p.index)
            writes = set(p.spec.writes)
            if (
                prog is None
                or per_frame & set(prog.uniforms)
                or changing & ({t for _, t in p.spec.reads} | writes)
                or any(self._targets[w].target.kind not in ("2d", "3d") for w in writes)
            ):
                changing |= writes
                for w in writes:
                    out.pop(w, None)
                continue
            for w in writes:
                out[w] = p
        return out

    def baked(self) -> dict[str, bytes]:
        """The texels of the shippable targets (see `_shippable`) whose bakes have run, raw: what a
        render farm's caller sends its workers so that each need not bake them again."""
        out: dict[str, bytes] = {}
        ran = [w for w, p in self._shippable().items() if self._once_key(p, self._programs[p.index]) in self._once_done]
        if ran:
            self.ctx.finish()  # glGetTexImage may not wait for the compute writes on every driver
        for w in ran:
            tgl = self._targets[w]
            out[w] = self._read_front(tgl) if tgl.target.kind == "2d" else tgl.front.read()
        return out

    def preload(self, texels: dict[str, bytes]) -> set[str]:
        """Write `baked()` texels of another context into the same targets here; the `once` passes
        that write only preloaded targets then count as run. Targets of another size or format, or
        not shippable here, are left to their own bakes. The targets written."""
        plan = self.plan
        assert plan is not None, "apply a plan first"
        shippable = self._shippable()
        written: set[str] = set()
        for name, raw in texels.items():
            if name not in shippable:
                continue
            tgl = self._targets[name]
            texel_bytes = FORMATS[tgl.target.format][3]
            if len(raw) != math.prod(tgl.size) * texel_bytes:
                continue
            for texture in tgl.textures:
                texture.write(raw)
            if tgl.mipmaps:
                for texture in tgl.textures:
                    texture.build_mipmaps()
            written.add(name)
        for p in plan.passes:
            prog = self._programs.get(p.index)
            if p.once and prog is not None and p.spec.writes and set(p.spec.writes) <= written:
                self._once_done.add(self._once_key(p, prog))
        return written

    def _draw_magenta(self, p: PassPlan) -> None:
        for w in p.spec.writes:
            tgl = self._targets[w]
            if tgl.target.kind == "2d":
                fb = tgl.framebuffers[tgl.back_index]
                fb.use()
                fb.clear(*MAGENTA)
                tgl.swap()

    def _static_values(self, p: PassPlan, prog: _Program) -> tuple[dict[str, Any], tuple[int, ...], bool]:
        """A pass's own uniform values (the size it writes, its channels' units and sizes), the
        texture units of the unbound channels the program samples (they get the black texture), and
        whether the pass draws the view (a poster tile's origin and a sample's offset apply to it)."""
        spec = p.spec
        size = self._targets[spec.writes[0]].size
        values: dict[str, Any] = {}
        values["iResolution"] = (float(size[0]), float(size[1]), float(size[2]) if len(size) > 2 else 1.0)
        values["u_resolution"] = values["iResolution"][:2]
        values["uUVTransform"] = (1.0, 1.0, 0.0, 0.0)
        for b in p.bindings:
            tgl = self._targets[b.target]
            values[b.uniform] = b.unit
            values[f"{b.uniform}Resolution"] = (float(tgl.size[0]), float(tgl.size[1]))  # glslViewer's u_texNResolution
        for channel, target in enumerate(p.channels):
            if target is not None:
                values[f"iChannel{channel}"] = p.units[target]
        for channel, unit in p.black_channels:
            values[f"iChannel{channel}"] = unit
        if "iChannelResolution" in prog.uniforms:
            resolutions = np.zeros((4, 3), "f4")
            for channel, target in enumerate(p.channels):
                if target is not None:
                    resolutions[channel] = (self._targets[target].size + (1,))[:3]
            values["iChannelResolution"] = resolutions
        if spec.kind == "mesh":
            values["uModel"] = _IDENTITY
        if spec.kind == "compute":
            values["uImageSize"] = tuple(size) + (1,) * (3 - len(size))
        black = tuple(unit for channel, unit in p.black_channels if f"iChannel{channel}" in prog.uniforms)
        return values, black, spec.kind != "compute" and not p.once and all(map(self.follows_screen, spec.writes))

    def follows_screen(self, name: str) -> bool:
        """True for the screen and the 2D targets whose size is a scale of it (no size, no file)."""
        if name == "screen":
            return True
        t = self._targets[name].target
        return t.kind == "2d" and t.size is None and t.file is None

    def _view_values(
        self, p: PassPlan, values: dict[str, Any], size: tuple[int, ...], inputs: FrameInputs, common: dict[str, Any]
    ) -> dict[str, Any]:
        """A pass's values when it draws part of a larger picture or a sub-pixel sample: the whole
        picture's resolution, gl_FragCoord's offset, vUV's transform and (mesh passes) a projection
        that puts the picture's part on this target."""
        assert self.plan is not None
        screen = self.plan.size
        scale = (size[0] / screen[0], size[1] / screen[1])
        full = inputs.full_size or screen
        whole = (full[0] * scale[0], full[1] * scale[1])  # the picture in this target's pixels
        offset = (inputs.pixel_offset[0] * scale[0], inputs.pixel_offset[1] * scale[1])
        values = dict(values)
        values["iResolution"] = (float(whole[0]), float(whole[1]), 1.0)
        values["u_resolution"] = values["iResolution"][:2]
        values["uFragCoordOffset"] = offset
        values["uUVTransform"] = (size[0] / whole[0], size[1] / whole[1], offset[0] / whole[0], offset[1] / whole[1])
        projection = common.get("uProjection")
        if p.spec.kind == "mesh" and projection is not None:
            # clip-space affine map from the picture's NDC to this target's: x_t = a x + b w
            a = (whole[0] / size[0], whole[1] / size[1])
            b = (a[0] - 1.0 - 2.0 * offset[0] / size[0], a[1] - 1.0 - 2.0 * offset[1] / size[1])
            to_target = np.eye(4)
            to_target[0, 0], to_target[1, 1] = a
            to_target[0, 3], to_target[1, 3] = b
            # pyrr's matrices are row-vector (clip = p @ P): the column-vector map applies as its transpose
            values["uProjection"] = (np.asarray(projection, "f8") @ to_target.T).astype("f4")
        return values

    def _run_pass(
        self,
        p: PassPlan,
        prog: _Program,
        common: dict[str, Any],
        cleared: set,
        depth_cleared: set,
        inputs: FrameInputs | None = None,
    ) -> None:
        ctx = self.ctx
        spec = p.spec
        first = self._targets[spec.writes[0]]
        size = first.size
        cached = self._pass_values.get(p.index)
        if cached is None:  # computed once per apply: they change only with the targets
            cached = self._pass_values[p.index] = self._static_values(p, prog)
        values, black_units, draws_view = cached
        if (
            draws_view
            and inputs is not None
            and (inputs.pixel_offset != (0.0, 0.0) or inputs.full_size not in (None, self.plan.size))  # type: ignore[union-attr]
        ):
            values = self._view_values(p, values, size, inputs, common)
        for b in p.bindings:
            self._targets[b.target].front.use(location=b.unit)
        for unit in black_units:
            self._black.use(location=unit)
        _set_uniforms(prog, common, values)

        if p.fallback:
            self._run_fragment_kernel(prog, first)
            return
        if spec.kind == "compute":
            for i, w in enumerate(spec.writes):
                tgl = self._targets[w]
                tgl.textures[tgl.back_index].bind_to_image(i, read=True, write=True)
            groups = [
                -(-int(n) // int(local))
                for n, local in zip(tuple(size) + (1,) * (3 - len(size)), prog.local_size, strict=True)
            ]
            prog.program.run(*groups)
            ctx.memory_barrier()
            return

        mesh = spec.kind == "mesh"
        tgl = first
        back = tgl.back_index
        fb = tgl.with_depth(ctx)[back] if mesh else tgl.framebuffers[back]
        fb.use()
        key = (spec.writes[0], back)
        clear = p.clear
        if clear is None:
            clear = DEFAULT_CLEAR if key not in cleared else False
        if clear is not False:
            fb.clear(*clear, depth=1.0)
            if mesh:
                depth_cleared.add(key)
        if mesh and key not in depth_cleared:
            tgl.depth_only.clear(depth=1.0)
            fb.use()
            depth_cleared.add(key)
        cleared.add(key)
        if mesh:
            import moderngl

            flags = moderngl.DEPTH_TEST if spec.depth else 0
            if spec.cull:
                flags |= moderngl.CULL_FACE
            ctx.enable_only(flags)
            prog.vao.render(moderngl.TRIANGLES)
            ctx.enable_only(0)  # fullscreen passes rely on depth test and culling being off
        else:
            prog.vao.render(4, vertices=3)  # 4 = GL_TRIANGLES
        tgl.after_write()

    def _run_fragment_kernel(self, prog: _Program, tgl: _TargetGL) -> None:
        """A compute kernel planned as a fragment shader (OpenGL < 4.3): drawn over a 2D target's
        framebuffer, or over a 3D target's z slices stacked in a 2D slab, copied in through a pixel
        buffer. The slab starts as a copy of the target, so a texel the kernel does not write keeps
        its value, as with compute."""
        back = tgl.textures[tgl.back_index]
        base = prog.uniforms.get("shaderlab_slice_base")
        if tgl.target.kind != "3d":
            if base is not None:
                base.value = 0
            tgl.framebuffers[tgl.back_index].use()
            prog.vao.render(4, vertices=3)
            return
        slab = self._slab(tgl)
        nx, ny, nz = tgl.size
        comps, dtype, _, texel_bytes = FORMATS[tgl.target.format]
        slice_bytes = nx * ny * texel_bytes
        back.read_into(slab.volume)
        for first in range(0, nz, slab.depth):
            count = min(slab.depth, nz - first)
            if slab.depth == nz:
                slab.texture.write(slab.volume)
            else:
                slab.texture.write(
                    slab.volume.read(size=count * slice_bytes, offset=first * slice_bytes),
                    viewport=(0, 0, nx, ny * count),
                )
            if base is not None:
                base.value = first
            slab.framebuffer.viewport = (0, 0, nx, ny * count)
            slab.framebuffer.use()
            prog.vao.render(4, vertices=3)
            slab.framebuffer.read_into(slab.pixels, viewport=(0, 0, nx, ny * count), components=comps, dtype=dtype)
            back.write(slab.pixels, viewport=(0, 0, first, nx, ny, count))

    def _slab(self, tgl: _TargetGL) -> "_Slab":
        key = (tgl.target.format, tuple(tgl.size))
        slab = self._slabs.get(key)
        if slab is None:
            info = self.ctx.info
            limit = int(info.get("GL_MAX_TEXTURE_SIZE") or 4096)
            viewport = info.get("GL_MAX_VIEWPORT_DIMS")
            if viewport:  # a slab is drawn in one viewport, which may be smaller than a texture
                limit = min(limit, int(viewport[1]))
            slab = self._slabs[key] = _Slab(self.ctx, tgl, limit)
        return slab

    def write(self, name: str, data: np.ndarray) -> None:
        """Replace a 2D target's texels (rows in GL order: row 0 at the bottom), e.g. the music texture."""
        self._targets[name].front.write(np.ascontiguousarray(data).tobytes())

    # ------------------------------------------------------------------ accumulation (multi-sample frames)

    def accumulate(self, name: str, first: bool) -> None:
        """Add the 2D target's current contents, in linear light, to its float accumulation
        (`first`: start a new sum). The sum stays on the GPU until `read_accumulated`."""
        import moderngl

        ctx = self.ctx
        tgl = self._targets[name]
        entry = self._accumulators.get(name)
        if entry is None or entry[2] is not tgl:
            if entry is not None:
                entry[1].release(), entry[0].release()
            texture = ctx.texture(tgl.size, 4, dtype="f4")
            entry = (texture, ctx.framebuffer(color_attachments=[texture]), tgl, 0)
        if self._accumulate is None:
            program = ctx.program(vertex_shader=_ACCUMULATE_VERTEX, fragment_shader=_ACCUMULATE_FRAGMENT)
            self._accumulate = (program, ctx.vertex_array(program, []))
        program, vao = self._accumulate
        texture, fbo, _, count = entry
        fbo.use()
        if first:
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            count = 0
        tgl.front.use(location=0)
        program["source"].value = 0
        program["decode"].value = 1 if FORMATS[tgl.target.format][1] == "f1" else 0
        program["opaque"].value = 1 if name == "screen" and not self.scene.alpha else 0
        ctx.enable_only(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        vao.render(4, vertices=3)
        ctx.blend_func = moderngl.DEFAULT_BLENDING
        ctx.enable_only(0)
        self._accumulators[name] = (texture, fbo, tgl, count + 1)

    def read_accumulated(self, name: str) -> np.ndarray:
        """The mean of the samples accumulated for `name`: float32 (h, w, 4), linear, row 0 at the top."""
        texture, fbo, tgl, count = self._accumulators[name]
        w, h = tgl.size
        data = np.frombuffer(fbo.read(components=4, dtype="f4"), "f4").reshape(h, w, 4)[::-1]
        return np.ascontiguousarray(data) * np.float32(1.0 / max(count, 1))

    def _release_accumulators(self) -> None:
        for texture, fbo, _, _ in self._accumulators.values():
            fbo.release(), texture.release()
        self._accumulators = {}

    def reset_state(self) -> None:
        """Every target a per-frame pass writes back to its first-frame contents: zero, or its file."""
        assert self.plan is not None
        written = {w for p in self.plan.passes if not p.once for w in p.spec.writes}
        for name in written:
            tgl = self._targets.get(name)
            if tgl is None or tgl.target.kind == "keyboard":
                continue
            comps, dtype, _, texel = FORMATS[tgl.target.format]
            texels = int(np.prod(tgl.size))
            data = None
            if tgl.target.file is not None and tgl.target.kind != "cube":
                try:
                    data = load_texture(tgl.target.file, tgl.target).tobytes()
                except ShaderlabError:
                    data = None
            for texture in tgl.textures:
                if tgl.target.kind == "cube":
                    for face in range(6):
                        texture.write(face, bytes(texels * texel))
                else:
                    texture.write(data if data is not None and len(data) == texels * texel else bytes(texels * texel))
                if tgl.mipmaps:
                    texture.build_mipmaps()
        # a `once` bake into a target cleared here runs again on the next frame
        rebake = {
            prog.key
            for p in self.plan.passes
            if p.once and written & set(p.spec.writes)
            for prog in [self._programs.get(p.index)]
            if prog is not None
        }
        self._once_done = {done for done in self._once_done if done[0] not in rebake}
        from ..scene.keyboard import KeyboardState

        self.keyboard = KeyboardState()

    # ------------------------------------------------------------------ reading

    def target_texture(self, name: str, back: bool = False):
        """The texture of a target: the newest contents, or (`back`) a ping-pong target's previous frame."""
        tgl = self._targets[name]
        return tgl.textures[1 - tgl.front_index] if back and tgl.target.ping_pong else tgl.front

    def read_texel(self, name: str, x: int, y: int, z: int | None = None, back: bool = False) -> tuple[float, ...]:
        """One texel as four floats (8-bit formats in [0, 1]); (x, y) with row 0 at the bottom, as gl_FragCoord."""
        tgl = self._targets[name]
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        kind = {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype]
        index = (1 - tgl.front_index) if back and tgl.target.ping_pong else tgl.front_index
        if tgl.target.kind == "3d":
            self.ctx.finish()
            nx, ny, nz = tgl.size
            volume = np.frombuffer(tgl.textures[index].read(), kind).reshape(nz, ny, nx, comps)
            texel = volume[z or 0, y, x]
        else:
            raw = tgl.framebuffers[index].read(viewport=(x, y, 1, 1), components=comps, dtype=dtype)
            texel = np.frombuffer(raw, kind)[:comps]
        values = [float(v) / (255.0 if dtype == "f1" else 1.0) for v in texel]
        values += [0.0, 0.0, 1.0][len(values) - 1 :] if len(values) < 4 else []
        return tuple(values[:4])

    def target_size(self, name: str) -> tuple[int, ...]:
        return tuple(self._targets[name].size)

    def target_info(self) -> list[dict[str, Any]]:
        """Each target as made: name, kind, size, format, ping-pong, bytes of GPU memory."""
        out = []
        for name, tgl in self._targets.items():
            t = tgl.target
            texel = FORMATS[t.format][3]
            nbytes = int(np.prod(tgl.size)) * texel * len(tgl.textures) * (6 if t.kind == "cube" else 1)
            out.append(
                dict(name=name, kind=t.kind, size=tuple(tgl.size), format=t.format, ping_pong=t.ping_pong, bytes=nbytes)
            )
        return out

    def screen_texture(self):
        return self._targets["screen"].front

    def read(self, name: str = "screen", *, as_float: bool = False) -> np.ndarray:
        """Target contents with row 0 at the top: uint8 (h, w, 4), or float32 for float targets/as_float."""
        if name not in self._targets:
            names = ", ".join(self._targets)
            raise SceneError(f"no target '{name}'{closest(name, self._targets)}; targets: {names}")
        tgl = self._targets[name]
        if tgl.target.kind == "3d":
            return self.read_3d(name, as_float=as_float)
        if tgl.target.kind in ("cube", "keyboard"):
            raise SceneError(
                f"target '{name}': a {tgl.target.kind} target cannot be read as an image; "
                f"show it through a fullscreen pass"
            )
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        raw = self._read_front(tgl)
        w, h = tgl.size
        data = np.frombuffer(raw, {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype]).reshape(h, w, comps)[::-1]
        # Shadertoy and glslViewer show the screen opaque whatever alpha the shader writes: set on the
        # way out (a masked draw and an alpha clear every frame doubled a trivial frame's cost)
        opaque = name == "screen" and not self.scene.alpha
        if dtype == "f1" and not as_float:
            if comps != 4:
                data = np.concatenate([data, np.zeros((h, w, 4 - comps), "u1")], axis=-1)
                data[..., 3] = 255
            data = np.array(data)  # a writable copy: the readback buffer may be a read-only view
            if opaque:
                data[..., 3] = 255
            return data
        data = data.astype("f4") / (255.0 if dtype == "f1" else 1.0)
        if comps != 4:
            pad = np.zeros((h, w, 4 - comps), "f4")
            pad[..., -1] = 1.0
            data = np.concatenate([data, pad], axis=-1)
        data = np.ascontiguousarray(data)
        if opaque:
            data[..., 3] = 1.0
        return data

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

    def read_3d(self, name: str, *, as_float: bool = False) -> np.ndarray:
        """A 3D target (nz, ny, nx, c): uint8 for 8-bit formats (as 2D targets), float32 for float
        ones or with `as_float` (8-bit values in [0, 1])."""
        tgl = self._targets[name]
        comps, dtype, _, _ = FORMATS[tgl.target.format]
        nx, ny, nz = tgl.size
        self.ctx.finish()  # glGetTexImage may not wait for the compute writes on every driver
        data = np.frombuffer(tgl.front.read(), {"f1": "u1", "f2": "f2", "f4": "f4"}[dtype])
        data = data.reshape(nz, ny, nx, comps)
        if dtype == "f1" and not as_float:
            return np.array(data)  # a writable copy of the readback
        data = data.astype("f4")
        return data / 255.0 if dtype == "f1" else data

    def release(self) -> None:
        self._unbind()
        for t in self._targets.values():
            t.release()
        for prog in self._live_programs().values():
            prog.release()
        for vbo, ibo, _, _ in self._meshes.values():
            vbo.release(), ibo.release()
        for slab in self._slabs.values():
            slab.release()
        self._slabs = {}
        self._black.release()
        self._release_accumulators()
        if self._accumulate is not None:
            self._accumulate[1].release(), self._accumulate[0].release()
            self._accumulate = None
        self._queries = {}  # moderngl's Query has no release(); its GL object goes with the context
        self._targets, self._program_cache, self._programs, self._meshes = {}, {}, {}, {}


def _memory_budget() -> int:
    """Half the physical memory: the most one target may take (llvmpipe textures live in RAM)."""
    import os

    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") // 2
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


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
