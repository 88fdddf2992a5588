"""The executor: GL objects for a `Plan` and the per-frame pass loop.

It is handed a moderngl context and never asks where it came from, and it owns every GL object it
creates. `apply(plan)` builds what the plan needs, reusing every target and program whose key did
not change; a new program is compiled and linked before it replaces the old one, so a failed
rebuild keeps the last good program of that pass running (or magenta where there is none) and its
error in `errors`; whether an error is fatal is the caller's choice (`Lab(strict=...)`).
`frame(inputs)` runs the passes once.
Everything about *what* to draw was decided by the planner; this module only does it. The GL
objects are in resources.py, programs and their errors in programs.py, the `once` bakes in
bakes.py, a pass's values in passes.py, reading back in readback.py.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..base.errors import CompileError, SceneError, ShaderlabError, closest
from ..base.uniforms import FrameInputs, frame_values
from ..planning.camera import camera_at
from ..planning.plan import DEFAULT_CLEAR, PassPlan, Plan
from ..scene.model import FORMATS, ComputePass, MeshPass, Scene
from .bakes import OnceBakes
from .debug_buffer import DebugBuffers
from .passes import follows_screen, run_fragment_kernel, static_values, view_values
from .programs import Program, compile_program, set_uniforms
from .readback import Accumulator, read_front, read_image, read_texel, read_volume
from .resources import Meshes, Slab, TargetGL, build_targets, slab_for

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Executor"]

MAGENTA = (1.0, 0.0, 1.0, 1.0)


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
        self._targets: dict[str, TargetGL] = {}
        self._keyboards: list[TargetGL] = []  # Shadertoy keyboard textures, written each frame
        self._wanted: frozenset[str] = frozenset()  # every uniform name a program in use kept
        self._pass_values: dict[int, tuple[dict[str, Any], tuple[int, ...], bool]] = {}  # each pass's static values
        self._programs: dict[int, Program | None] = {}
        self._program_cache: dict[tuple[Any, ...] | None, Program] = {}
        self._meshes = Meshes(ctx)
        self._slabs: dict[tuple[Any, ...], Slab] = {}  # 2D stand-ins for 3D targets of fragment kernels
        self._bakes = OnceBakes()
        self._black = ctx.texture((1, 1), 4, bytes(4))  # what an unused iChannel samples
        from ..scene.keyboard import KeyboardState

        self.keyboard = KeyboardState()
        self.frame_count = 0
        self._camera_cache: tuple[Any, Any] = (None, None)
        self._accumulator = Accumulator(ctx)
        renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
        self._samples_in_draw_thread = "llvmpipe" in renderer or "softpipe" in renderer
        # Optional instrumentation: GPU time of each pass from timer queries (GL_TIME_ELAPSED), in ms,
        # for the last frame. Reading a query waits for its pass, so this is off unless asked for.
        self.time_passes = False
        self.pass_ms: dict[int, float] = {}
        self._queries: dict[int, Any] = {}
        self.debug = DebugBuffers(ctx)  # printf and assert records of the passes that have such calls

    @property
    def scene(self) -> Scene:
        assert self.plan is not None
        return self.plan.scene

    # ------------------------------------------------------------------ building

    def apply(self, plan: Plan, params: dict[str, Any] | None = None) -> None:
        """Make the GL objects of `plan`, reusing what did not change; swap in what compiled.

        A target that cannot be made (too large, a texture file that does not load) raises and
        leaves the previous plan in place, except when the file of a target that exists already goes
        bad (an edit mid-session): that target keeps its last good contents.
        """
        new_targets, self.file_errors = build_targets(self.ctx, plan, self._targets)
        stale = [old for old in self._targets.values() if old not in new_targets.values()]
        if stale:
            self._unbind()
            self._accumulator.release_sums()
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
        self.file_errors += self._meshes.refill(plan, list(self._live_programs().values()))

        before = self._live_programs()
        new_programs: dict[int, Program | None] = {}
        used_keys: set[tuple[Any, ...] | None] = set()
        self.errors = {}
        for p in plan.passes:
            prog = self._program_cache.get(p.key) if p.key is not None else None
            if prog is None:
                try:
                    if p.error is not None:
                        raise CompileError(p.error)
                    prog = compile_program(self.ctx, p, self._meshes)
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
        for cached_key in list(self._program_cache):
            if cached_key not in used_keys:
                del self._program_cache[cached_key]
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

    def _live_programs(self) -> dict[int, Program]:
        progs = list(self._program_cache.values()) + [p for p in self._programs.values() if p is not None]
        return {id(p): p for p in progs}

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
        stale: set[Any] = set()
        stale_targets: set[str] = set()
        for p in self.plan.passes:
            prog = self._programs.get(p.index)
            if not p.once or prog is None:
                continue
            if changed & set(prog.uniforms) or stale_targets & {t for _, t in p.spec.reads}:
                stale.add(prog.key)
                stale_targets.update(p.spec.writes)
        self._bakes.forget(stale)

    # ------------------------------------------------------------------ frames

    def frame(self, inputs: FrameInputs, bakes: str | None = None) -> None:
        """Run every pass once with these inputs. `bakes`: only the `once` bakes not yet run, all of
        them ("all") or those whose targets a farm ships ("shippable", see `OnceBakes.shippable`); the frame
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
                tgl.front.write(keyboard)
        common = frame_values(inputs, matrices, self._wanted)
        common.update(self.params)
        cleared: set[tuple[str, int]] = set()
        depth_cleared: set[tuple[str, int]] = set()
        timed: list[int] = []
        if bakes == "shippable":
            chosen = {p.index for p in OnceBakes.shippable(plan, self._programs, self._targets).values()}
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
                once_key = OnceBakes.key(p, prog, self._targets)
                if once_key in self._bakes.done and not self._bakes.due(p, once_key, inputs.time, position, rebaked):
                    continue
                rebaked.update(p.spec.writes)
                self._bakes.starting(once_key, inputs.time, position)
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
                self._bakes.done.add(once_key)
            for w in p.spec.writes:
                self._targets[w].swap()
        if self.time_passes:
            self.pass_ms = {index: self._queries[index].elapsed / 1e6 for index in timed}
        if bakes is None:
            self.frame_count += 1

    def baked(self) -> dict[str, bytes]:
        """The texels of the `once` targets a render farm ships whose bakes have run (OnceBakes.baked)."""
        assert self.plan is not None, "apply a plan first"
        return self._bakes.baked(self.ctx, self.plan, self._programs, self._targets)

    def preload(self, texels: dict[str, bytes]) -> set[str]:
        """Write another context's `baked()` texels into the same targets (OnceBakes.preload)."""
        assert self.plan is not None, "apply a plan first"
        return self._bakes.preload(texels, self.plan, self._programs, self._targets)

    def _draw_magenta(self, p: PassPlan) -> None:
        for w in p.spec.writes:
            tgl = self._targets[w]
            if tgl.target.kind == "2d":
                fb = tgl.framebuffers[tgl.back_index]
                fb.use()
                fb.clear(*MAGENTA)
                tgl.swap()

    def follows_screen(self, name: str) -> bool:
        """True for the screen and the 2D targets whose size is a scale of it (no size, no file)."""
        return follows_screen(self._targets, name)

    def _run_pass(
        self,
        p: PassPlan,
        prog: Program,
        common: dict[str, Any],
        cleared: set[tuple[str, int]],
        depth_cleared: set[tuple[str, int]],
        inputs: FrameInputs | None = None,
    ) -> None:
        ctx = self.ctx
        spec = p.spec
        first = self._targets[spec.writes[0]]
        size = first.size
        cached = self._pass_values.get(p.index)
        if cached is None:  # computed once per apply: they change only with the targets
            cached = self._pass_values[p.index] = static_values(p, prog, self._targets)
        values, black_units, draws_view = cached
        if (
            draws_view
            and inputs is not None
            and (inputs.pixel_offset != (0.0, 0.0) or inputs.full_size not in (None, self.plan.size))  # type: ignore[union-attr]
        ):
            values = view_values(p, values, size, self.plan.size, inputs, common)  # type: ignore[union-attr]
        for b in p.bindings:
            self._targets[b.target].front.use(location=b.unit)
        for unit in black_units:
            self._black.use(location=unit)
        set_uniforms(prog, common, values)
        self.debug.bind(p, prog.program)

        if p.fallback:
            slab = slab_for(ctx, self._slabs, first) if first.target.kind == "3d" else None
            run_fragment_kernel(prog, first, slab)
            return
        if isinstance(spec, ComputePass):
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

        mesh = isinstance(spec, MeshPass)
        tgl = first
        back = tgl.back_index
        fb = tgl.with_depth(ctx)[back] if mesh else tgl.framebuffers[back]
        fb.use()
        key = (spec.writes[0], back)
        clear = p.clear
        if clear is None:
            clear = DEFAULT_CLEAR if key not in cleared else False
        if isinstance(clear, tuple):  # a colour (False: never cleared)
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

            assert isinstance(spec, MeshPass)
            flags = moderngl.DEPTH_TEST if spec.depth else 0
            if spec.cull:
                flags |= moderngl.CULL_FACE
            ctx.enable_only(flags)
            if p.bindings and self._samples_in_draw_thread:
                # Mesa's software rasterisers run a vertex stage's texture reads while the draw is
                # issued, not when the rasteriser threads get to it: a target that a draw before
                # this one still writes (a fragment pass or a compute kernel planned as one) would
                # be read half written, differently from run to run. Wait for those writes.
                ctx.finish()
            prog.vao.render(moderngl.TRIANGLES)
            ctx.enable_only(0)  # fullscreen passes rely on depth test and culling being off
        else:
            prog.vao.render(4, vertices=3)  # 4 = GL_TRIANGLES
            self.debug.probe(p, prog, size)  # below OpenGL 4.3: printf through one more draw
        tgl.after_write()

    def _slab(self, tgl: TargetGL) -> Slab:
        return slab_for(self.ctx, self._slabs, tgl)

    def write(self, name: str, data: np.ndarray) -> None:
        """Replace a 2D target's texels (rows in GL order: row 0 at the bottom), e.g. the music texture."""
        self._targets[name].front.write(np.ascontiguousarray(data).tobytes())

    # ------------------------------------------------------------------ accumulation (multi-sample frames)

    def accumulate(self, name: str, first: bool) -> None:
        """Add the 2D target's current contents, in linear light, to its float accumulation
        (`first`: start a new sum). The sum stays on the GPU until `read_accumulated`."""
        opaque = name == "screen" and not self.scene.alpha
        self._accumulator.add(name, self._targets[name], first, opaque)

    def read_accumulated(self, name: str) -> np.ndarray:
        """The mean of the samples accumulated for `name`: float32 (h, w, 4), linear, row 0 at the top."""
        return self._accumulator.mean(name)

    def fresh(self) -> None:
        """Start over as a new executor would, keeping the GL objects a next plan may reuse (programs
        by their keys, targets by their specs): targets that frames write back to their first
        contents, every `once` bake to run again, frame 0."""
        if self.plan is not None:
            self.reset_state()
        self._bakes = OnceBakes()
        self.frame_count = 0
        self._camera_cache = (None, None)
        for prog in self._program_cache.values():
            prog.last_values.clear()  # every uniform is sent again: nothing of the last run carries over

    def reset_state(self) -> None:
        """Every target a per-frame pass writes back to its first-frame contents: zero, or its file."""
        assert self.plan is not None
        written = {w for p in self.plan.passes if not p.once for w in p.spec.writes}
        for name in written:
            tgl = self._targets.get(name)
            if tgl is None or tgl.target.kind == "keyboard":
                continue
            tgl.reset()
        # a `once` bake into a target cleared here runs again on the next frame
        rebake = {
            prog.key
            for p in self.plan.passes
            if p.once and written & set(p.spec.writes)
            for prog in [self._programs.get(p.index)]
            if prog is not None
        }
        self._bakes.forget(rebake)
        from ..scene.keyboard import KeyboardState

        self.keyboard = KeyboardState()

    # ------------------------------------------------------------------ reading

    def target_texture(self, name: str, back: bool = False) -> Any:
        """The texture of a target: the newest contents, or (`back`) a ping-pong target's previous frame."""
        tgl = self._targets[name]
        return tgl.textures[1 - tgl.front_index] if back and tgl.target.ping_pong else tgl.front

    def read_texel(self, name: str, x: int, y: int, z: int | None = None, back: bool = False) -> tuple[float, ...]:
        """One texel as four floats (8-bit formats in [0, 1]); (x, y) with row 0 at the bottom, as gl_FragCoord."""
        return read_texel(self.ctx, self._targets[name], x, y, z, back)

    def target_size(self, name: str) -> tuple[int, ...]:
        return tuple(self._targets[name].size)

    def target_info(self) -> list[dict[str, Any]]:
        """Each target as made: name, kind, size, format, ping-pong, bytes of GPU memory."""
        return [dict(name=name, **tgl.info()) for name, tgl in self._targets.items()]

    def screen_texture(self) -> Any:
        return self._targets["screen"].front

    def read(self, name: str = "screen", *, as_float: bool = False) -> np.ndarray:
        """Target contents with row 0 at the top: uint8 (h, w, 4), or float32 for float targets/as_float."""
        if name not in self._targets:
            names = ", ".join(self._targets)
            raise SceneError(f"no target '{name}'{closest(name, self._targets)}; targets: {names}")
        tgl = self._targets[name]
        if tgl.target.kind == "3d":
            return read_volume(self.ctx, tgl, as_float)
        if tgl.target.kind in ("cube", "keyboard"):
            raise SceneError(
                f"target '{name}': a {tgl.target.kind} target cannot be read as an image; "
                f"show it through a fullscreen pass"
            )
        return read_image(tgl, opaque=name == "screen" and not self.scene.alpha, as_float=as_float)

    def read_raw(self, name: str = "screen") -> bytearray:
        """The target's texels as bytes in GL order (bottom row first): the cheapest readback, into
        one buffer kept for the target (the next call overwrites it)."""
        tgl = self._targets[name]
        if tgl.read_buffer is None:
            w, h = tgl.size
            tgl.read_buffer = bytearray(w * h * FORMATS[tgl.target.format][3])
        read_front(tgl, tgl.read_buffer)
        return tgl.read_buffer

    def read_3d(self, name: str, *, as_float: bool = False) -> np.ndarray:
        """A 3D target (nz, ny, nx, c): uint8 for 8-bit formats, float32 for float ones or `as_float`."""
        return read_volume(self.ctx, self._targets[name], as_float)

    def release(self) -> None:
        self._unbind()
        for t in self._targets.values():
            t.release()
        for prog in self._live_programs().values():
            prog.release()
        self._meshes.release()
        for slab in self._slabs.values():
            slab.release()
        self._slabs = {}
        self.debug.release()
        self._black.release()
        self._accumulator.release()
        self._queries = {}  # moderngl's Query has no release(); its GL object goes with the context
        self._targets, self._program_cache, self._programs = {}, {}, {}
