"""The storage buffers that printf and assert write into, one per pass that has such calls.

Before such a pass runs, its printf record count is zeroed (a frame's records replace the last
frame's), it is bound at the library's binding point and the program is told which invocation
prints (`shaderlab_debug_at`). The assert counters and failure records add up over the frames on
the GPU; they start at zero with the buffer and whenever the pass's calls change (a reload).
Nothing is read back while frames render: `read()` reads the counters, then only the records they
say were written, when asked. Passes without printf or assert have no buffer and cost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..planning.debug import (
    ASSERT_CAPACITY,
    ASSERTS,
    BINDING,
    MAX_CALLS,
    PRINT_CAPACITY,
    PRINTS,
    PROBE_TEXELS,
    SLOT,
    TOTAL_WORDS,
    probe_rows,
)
from ..planning.plan import PassPlan

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["DebugBuffers", "PassWords", "EVERY", "NOBODY"]

EVERY = (-1, -1, -1)  # shaderlab_debug_at: every invocation prints
NOBODY = (-2, -2, -2)  # no invocation prints
_ZEROS = bytes(4 * ASSERTS)  # the counters and the per-call failure counts
_ZERO_PRINTS = bytes(4)  # the printf record count


@dataclass
class PassWords:
    """What one pass's buffer held after it ran."""

    plan: PassPlan
    prints: int  # printf records written (some may not have fit)
    print_records: np.ndarray  # (n, SLOT) uint32
    counters: np.ndarray  # failures per call id (index = call id)
    asserts: int  # failed asserts recorded (some may not have fit)
    assert_records: np.ndarray  # (m, 4) uint32: call, x, y, z
    dropped: int  # printf records that did not fit


class DebugBuffers:
    def __init__(self, ctx: Any):
        self.ctx = ctx
        self.pixel: tuple[int, int] | None = None  # the fragment that prints; None: no fragment prints
        self.invocation: tuple[int, int, int] | None = None  # the compute invocation; None: every one
        self._buffers: dict[int, Any] = {}
        self._plans: dict[int, PassPlan] = {}  # the pass each buffer last ran for
        self._probe_target: tuple[Any, Any] | None = None  # (texture, framebuffer) below OpenGL 4.3
        self._probed: dict[int, tuple[PassPlan, np.ndarray]] = {}  # the words each probe draw wrote

    def bind(self, p: PassPlan, program: Any) -> None:
        """Ready the debug buffer of pass `p` (if it has printf or assert calls) for a run of `program`."""
        if not p.debug:
            return
        if "shaderlab_probe" in program:  # no storage buffers: the probe draw after the pass prints
            program["shaderlab_probe"].value = False
            return
        buffer = self._buffers.get(p.index)
        if buffer is None:
            buffer = self._buffers[p.index] = self.ctx.buffer(reserve=4 * TOTAL_WORDS)
        last = self._plans.get(p.index)
        if last is None or last.debug != p.debug:  # new calls: counts of the old ones would mislead
            buffer.write(_ZEROS)
        else:
            buffer.write(_ZERO_PRINTS)
        buffer.bind_to_storage_buffer(BINDING)
        if "shaderlab_debug_at" in program:
            program["shaderlab_debug_at"].value = self._chosen(p)
        self._plans[p.index] = p

    def probe(self, p: PassPlan, prog: Any, size: tuple[int, ...]) -> None:
        """Below OpenGL 4.3: draw the full-screen pass `p` (its `_Program` `prog`, just drawn over a
        target of `size`) once more into the probe target, every fragment as the chosen pixel, and
        keep the printf words it wrote. Nothing without a chosen pixel or a probe-ready program."""
        program = prog.program
        if not p.debug or self.pixel is None or "shaderlab_probe" not in program:
            return
        if self._probe_target is None:
            texture = self.ctx.texture((PROBE_TEXELS, 1), 4, dtype="f4")
            self._probe_target = (texture, self.ctx.framebuffer(color_attachments=[texture]))
        framebuffer = self._probe_target[1]
        framebuffer.use()
        framebuffer.clear(0.0, 0.0, 0.0, 0.0)
        x, y = self.pixel
        program["shaderlab_debug_at"].value = (x, y, 0)
        program["shaderlab_probe"].value = True
        view = "uUVTransform" in program
        if view:  # vUV of every vertex: the chosen pixel's centre
            program["uUVTransform"].value = (0.0, 0.0, (x + 0.5) / size[0], (y + 0.5) / size[1])
        prog.vao.render(4, vertices=3)  # 4 = GL_TRIANGLES
        program["shaderlab_probe"].value = False
        if view:  # as the frame set it (the executor sends a uniform only when its value changes)
            program["uUVTransform"].value = prog.last_values.get("uUVTransform", (1.0, 1.0, 0.0, 0.0))
        halves = np.frombuffer(framebuffer.read(components=4, dtype="f4"), np.float32).astype(np.uint32)
        self._probed[p.index] = (p, halves[0::2] | (halves[1::2] << 16))

    def _chosen(self, p: PassPlan) -> tuple[int, int, int]:
        if p.spec.kind == "compute" and not p.fallback:
            return self.invocation if self.invocation is not None else EVERY
        return (self.pixel[0], self.pixel[1], 0) if self.pixel is not None else NOBODY

    def read(self) -> list[PassWords]:
        """What every pass's buffer holds now, in pass order: the printf records of its last run, the
        assert counts and failures of all its runs."""
        out = []
        for p, words in self._probed.values():
            rows, dropped = probe_rows(words, self.pixel or (0, 0))
            out.append(
                PassWords(p, len(rows), rows, np.zeros(MAX_CALLS, np.uint32), 0, np.zeros((0, 4), np.uint32), dropped)
            )
        if not self._plans:
            return sorted(out, key=lambda words: words.plan.index)
        self.ctx.memory_barrier()
        for index, p in sorted(self._plans.items()):
            buffer = self._buffers[index]
            head = np.frombuffer(buffer.read(size=4 * ASSERTS), np.uint32)
            prints, asserts = int(head[0]), int(head[1])
            kept = min(prints, PRINT_CAPACITY)
            raw = buffer.read(size=4 * SLOT * kept, offset=4 * PRINTS) if kept else b""
            print_records = np.frombuffer(raw, np.uint32).reshape(kept, SLOT)
            failed = min(asserts, ASSERT_CAPACITY)
            raw = buffer.read(size=16 * failed, offset=4 * ASSERTS) if failed else b""
            assert_records = np.frombuffer(raw, np.uint32).reshape(failed, 4)
            dropped = max(prints - PRINT_CAPACITY, 0)
            out.append(PassWords(p, prints, print_records, head[4:].copy(), asserts, assert_records, dropped))
        return sorted(out, key=lambda words: words.plan.index)

    def clear_asserts(self) -> None:
        """Start the assert counts again from zero (the printf records stay)."""
        for buffer in self._buffers.values():
            buffer.write(_ZEROS[4:], offset=4)

    def release(self) -> None:
        for buffer in self._buffers.values():
            buffer.release()
        if self._probe_target is not None:
            self._probe_target[1].release(), self._probe_target[0].release()
        self._buffers, self._plans, self._probed, self._probe_target = {}, {}, {}, None
