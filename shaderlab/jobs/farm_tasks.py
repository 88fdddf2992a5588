"""The farm's work split into tasks: the `--frames` parser, runs of frames (with the warm-up a
stateful scene's chunk re-runs) and the decision how a render is split. Plain Python, no Ray."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..base.errors import UsageError

TASKS_PER_WORKER = 4  # stateless work: small enough tasks to balance the load and to lose little to a crash
MAX_TASK_FRAMES = 32  # frames a task returns at most: results stay small, Ctrl-C and crashes lose little
MAX_TASK_BYTES = 64 * 2**20  # and at most this many bytes of pixels (big frames: fewer frames a task)


# ------------------------------------------------------------------ frame ranges


def parse_frames(text: str) -> tuple[int, int | None] | int:
    """`--frames` as given: `N` (a count: frames 0..N-1) or a slice `A:B`, `A:`, `:B` (frames A..B-1).

    Returns the count, or (A, B) with B None for "to the end". Raises UsageError (no flag named).
    """
    text = text.strip()
    if ":" not in text:
        try:
            count = int(text)
        except ValueError:
            raise UsageError(f"expected a whole number of frames or a range A:B, found '{text}'") from None
        if count < 1:
            raise UsageError(f"must be greater than 0, found '{text}'")
        return count
    a, _, b = text.partition(":")
    a, b = a.strip(), b.strip()
    if (a and not a.isdigit()) or (b and not b.isdigit()) or ":" in b:
        raise UsageError(f"expected a range of frame numbers A:B (A included, B not), found '{text}'")
    first, end = int(a or 0), (int(b) if b else None)
    if end is not None and end <= first:
        raise UsageError(f"the range {text} is empty: B must be greater than A (frames A to B-1)")
    return first, end


# ------------------------------------------------------------------ task splitting


@dataclass(frozen=True)
class FrameTask:
    """Frames `first` .. `end - 1` kept. `chain`: for a stateful scene, the run of tasks this one
    continues (a worker that rendered the chain up to `first` goes on from its state); a worker
    without that state starts at `start` (warm-up frames, not kept). None: a stateless scene."""

    start: int
    first: int
    end: int
    chain: int | None = None

    @property
    def kept(self) -> int:
        return self.end - self.first

    @property
    def cost(self) -> int:
        return self.end - self.start


def split_even(n: int, parts: int) -> list[tuple[int, int]]:
    """[0, n) in `parts` contiguous runs whose lengths differ by at most one (no empty runs)."""
    parts = max(1, min(parts, n))
    return [(k * n // parts, (k + 1) * n // parts) for k in range(parts)]


def chunking(stateful: bool, warmup: int | None, workers: int) -> tuple[int | None, str]:
    """How a render is split, and why: (warm-up frames per chunk or None for one task, reason)."""
    if not stateful:
        return 0, "stateless scene: frames render independently"
    if warmup is None:
        return None, (
            "the scene keeps state between frames and declares no warm-up (scene key 'warmup'), "
            "so every frame depends on all before it: one worker renders them in order (a later chunk "
            "could start from a saved state only once the frames before it were rendered)"
        )
    if workers <= 1:
        return None, "one worker: the frames render in order"
    return warmup, f"the scene keeps state between frames; each chunk re-runs a warm-up of {warmup} frame(s)"


def split_frames(
    first: int,
    end: int,
    workers: int,
    warmup: int | None,
    *,
    tasks_per_worker: int = TASKS_PER_WORKER,
    max_frames: int = MAX_TASK_FRAMES,
) -> list[FrameTask]:
    """Frames first..end-1 as tasks of at most `max_frames` frames, in frame order.

    warmup 0 (a stateless scene): about `tasks_per_worker` tasks per worker. warmup W > 0: one
    chain per worker, each task able to start W frames early (never before 0). warmup None: one
    chain from frame 0 (the state builds up from the first frame), so one worker renders it.
    """
    if end <= first:
        return []
    n = end - first
    if warmup == 0:
        size = min(max_frames, math.ceil(n / (workers * tasks_per_worker)))
        return [FrameTask(first + a, first + a, first + b) for a, b in split_even(n, math.ceil(n / size))]
    chains = split_even(n, workers) if warmup is not None else [(0, n)]
    tasks = []
    for chain, (a, b) in enumerate(chains):
        for c, d in split_even(b - a, math.ceil((b - a) / max_frames)):
            lo = first + a + c
            start = 0 if warmup is None else max(0, lo - warmup)
            tasks.append(FrameTask(start, lo, first + a + d, chain))
    return tasks
