"""`once` passes: which bakes have run (for which program and targets), when they run again (every N
seconds, when the camera moves, when a bake they read ran again), and the bakes a render farm ships:
their texels read here and written into another context's targets."""

from __future__ import annotations

import math
from typing import Any

from ..base.uniforms import BUILTINS
from ..planning.plan import PassPlan, Plan
from ..scene.model import FORMATS
from .programs import Program
from .readback import read_front
from .resources import TargetGL

__all__ = ["OnceBakes"]


class OnceBakes:
    """The state of a plan's `once` passes, each known by its key: (program key, the identities of
    the targets it writes), so that a new program or a target made anew runs the bake again."""

    def __init__(self) -> None:
        self.done: set[tuple[Any, ...]] = set()
        self.time: dict[tuple[Any, ...], float] = {}  # the frame time each `once` pass last ran at
        self.camera: dict[tuple[Any, ...], tuple[float, ...]] = {}  # and the camera's position then

    @staticmethod
    def key(p: PassPlan, prog: Program | None, targets: dict[str, TargetGL]) -> tuple[Any, ...]:
        return (prog.key if prog else None, tuple(id(targets[w]) for w in p.spec.writes))

    def due(
        self, p: PassPlan, key: tuple[Any, ...], time: float, position: tuple[float, ...] | None, rebaked: set[str]
    ) -> bool:
        """Whether a `once` pass that ran already runs again at frame time `time` with the camera at
        `position`: its `every` seconds have gone by (either way: a clock set back counts too), the
        camera has moved `camera_moved` from where it was, or the pass reads a target that a `once`
        pass before it ran again into this frame (a bake from a bake)."""
        if rebaked & {t for _, t in p.spec.reads}:
            return True
        every, moved = p.spec.every, p.spec.camera_moved
        if every is not None and abs(time - self.time.get(key, time)) >= every:
            return True
        last = self.camera.get(key)
        return moved is not None and position is not None and last is not None and math.dist(position, last) >= moved

    def starting(self, key: tuple[Any, ...], time: float, position: tuple[float, ...] | None) -> None:
        """A bake runs now: remember when and where the camera was."""
        self.time[key] = time
        if position is not None:
            self.camera[key] = position

    def forget(self, program_keys: set[Any]) -> None:
        """The bakes of these programs run again on the next frame."""
        if program_keys:
            self.done = {done for done in self.done if done[0] not in program_keys}

    @staticmethod
    def shippable(plan: Plan, programs: dict[int, Program | None], targets: dict[str, TargetGL]) -> dict[str, PassPlan]:
        """Targets that `once` bakes alone write, 2D or 3D, by bakes that read no per-frame input
        (time, frame, mouse, date, camera): their contents are the same whenever the bake runs.
        Each maps to the last once pass writing it."""
        per_frame = {u.name for u in BUILTINS if u.value is not None}
        changing = {w for p in plan.passes if not p.once for w in p.spec.writes}  # or baked from such
        out: dict[str, PassPlan] = {}
        for p in plan.passes:
            if not p.once:
                continue
            prog = programs.get(p.index)
            writes = set(p.spec.writes)
            if (
                prog is None
                or per_frame & set(prog.uniforms)
                or changing & ({t for _, t in p.spec.reads} | writes)
                or any(targets[w].target.kind not in ("2d", "3d") for w in writes)
            ):
                changing |= writes
                for w in writes:
                    out.pop(w, None)
                continue
            for w in writes:
                out[w] = p
        return out

    def baked(
        self, ctx: Any, plan: Plan, programs: dict[int, Program | None], targets: dict[str, TargetGL]
    ) -> dict[str, bytes]:
        """The texels of the shippable targets whose bakes have run, raw: what a render farm's
        caller sends its workers so that each need not bake them again."""
        out: dict[str, bytes] = {}
        shippable = self.shippable(plan, programs, targets)
        ran = [w for w, p in shippable.items() if self.key(p, programs[p.index], targets) in self.done]
        if ran:
            ctx.finish()  # glGetTexImage may not wait for the compute writes on every driver
        for w in ran:
            tgl = targets[w]
            out[w] = read_front(tgl) if tgl.target.kind == "2d" else tgl.front.read()
        return out

    def preload(
        self, texels: dict[str, bytes], plan: Plan, programs: dict[int, Program | None], targets: dict[str, TargetGL]
    ) -> set[str]:
        """Write `baked()` texels of another context into the same targets here; the `once` passes
        that write only preloaded targets then count as run. Targets of another size or format, or
        not shippable here, are left to their own bakes. The targets written."""
        shippable = self.shippable(plan, programs, targets)
        written: set[str] = set()
        for name, raw in texels.items():
            if name not in shippable:
                continue
            tgl = targets[name]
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
            prog = programs.get(p.index)
            if p.once and prog is not None and p.spec.writes and set(p.spec.writes) <= written:
                self.done.add(self.key(p, prog, targets))
        return written
