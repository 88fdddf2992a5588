"""The caller's side of one farm job: which task each worker takes next, the tasks in flight, the
results held until their turn, and the tasks a dead worker leaves behind.

A stateful chain's tasks stay on the worker rendering it while that worker lives; a worker keeps
at most two tasks in flight (one while workers are still starting and there is little work left).
"""

from __future__ import annotations

import sys
from collections import deque
from dataclasses import dataclass
from typing import Any, Iterator

from ..base.errors import RenderError
from .progress import Progress

MAX_ATTEMPTS = 3  # a task whose worker died this many times fails the job


@dataclass
class Slot:
    """A worker as the caller sees it: its actor, what it said about itself, its tasks in flight."""

    actor: Any
    number: int
    info: dict[str, Any] | None = None
    inflight: int = 0
    frames: int = 0
    alive: bool = True

    @property
    def name(self) -> str:
        if self.info is None:
            return f"worker {self.number}"
        return f"{self.info['node']} pid {self.info['pid']}"


class Dispatch:
    """One job's tasks on `farm`'s workers (its `slots`, the `_hellos` of those starting, `_spawn`
    for a replacement, `retries` counted, `hook` told of each result). `call_args` go before each
    task's payload in the call to the workers' `method`."""

    def __init__(
        self, farm: Any, method: str, payloads: list[Any], weights: list[int], call_args: tuple[Any, ...], bar: Progress
    ) -> None:
        self.farm = farm
        self.ray = farm.ray
        self.errors = ray_errors(farm.ray)
        self.method = method
        self.payloads = payloads
        self.weights = weights
        self.call_args = call_args
        self.bar = bar
        self.queue = deque(range(len(payloads)))
        self.chains = [getattr(p, "chain", None) for p in payloads]
        self.owner: dict[int, Slot] = {}  # chain -> the worker rendering it
        self.left = {c: self.chains.count(c) for c in set(self.chains) if c is not None}  # tasks of each chain not done
        self.attempts = [0] * len(payloads)
        self.pending: dict[Any, tuple[Slot, int]] = {}
        self.done: dict[int, list[Any]] = {}  # a task's results: images, or error dicts
        self.next_out = 0
        self.spawned_extra = 0

    @property
    def finished(self) -> bool:
        return self.next_out == len(self.payloads)

    def take(self, slot: Slot) -> int | None:
        """The first queued task this worker may render: stateless, of its chain, or a new chain."""
        mine = any(s is slot for s in self.owner.values())
        for pos, k in enumerate(self.queue):
            c = self.chains[k]
            if c is None or self.owner.get(c) is slot or (c not in self.owner and not mine):
                del self.queue[pos]
                if c is not None:
                    self.owner[c] = slot
                return k
        return None

    def _depth(self) -> int:
        # a second task in flight only while there is more work than workers still starting
        return 2 if len(self.queue) > len(self.farm._hellos) else 1

    def submit(self) -> None:
        """Give every started worker what it may take, up to its depth."""
        for slot in self.farm.slots:
            while slot.alive and slot.info is not None and self.queue and slot.inflight < self._depth():
                k = self.take(slot)
                if k is None:
                    break
                ref = getattr(slot.actor, self.method).remote(*self.call_args, self.payloads[k])
                self.pending[ref] = (slot, k)
                slot.inflight += 1

    def step(self) -> Iterator[tuple[int, list[Any]]]:
        """Wait for one answer (a worker's hello or a task's result); yield (task index, results)
        for the tasks now due, in task order."""
        hellos = self.farm._hellos
        if not self.pending and not hellos:
            raise RenderError("farm: no worker is left to render on")
        ready, _ = self.ray.wait([*self.pending, *hellos], num_returns=1)
        ref = ready[0]
        if ref in hellos:
            self._greet(hellos.pop(ref), ref)
            return
        slot, k = self.pending.pop(ref)
        slot.inflight -= 1
        try:
            result = self.ray.get(ref)
        except self.errors as err:
            self._lost(slot, k, err)
            return
        self._keep(slot, k, result)
        while self.next_out in self.done:
            yield self.next_out, self.done.pop(self.next_out)
            self.next_out += 1

    def _greet(self, slot: Slot, ref: Any) -> None:
        try:
            slot.info = self.ray.get(ref)
        except self.errors as err:
            slot.alive = False
            print(f"farm: {slot.name} did not start: {first_line(err)}", file=sys.stderr)
            if not any(s.alive for s in self.farm.slots):
                raise RenderError(f"farm: no worker could start: {first_line(err)}") from None

    def _lost(self, slot: Slot, k: int, err: BaseException) -> None:
        """A task that came back as an error: a bug in the task fails the job; a dead worker's
        tasks go back on the queue (in task order, so a chain's tasks stay in order) and a
        replacement worker starts."""
        ray = self.ray
        if isinstance(err, ray.exceptions.RayTaskError) and not worker_died(ray, err):
            raise RenderError(f"farm: {slot.name} failed: {first_line(err)}") from None
        slot.alive = False
        self.attempts[k] += 1
        print(f"farm: {slot.name} died ({first_line(err)}); its task goes to another worker", file=sys.stderr)
        if self.attempts[k] >= MAX_ATTEMPTS:
            raise RenderError(f"farm: a task failed {self.attempts[k]} times (its workers died); giving up") from None
        back = [k]
        for other, (s, j) in list(self.pending.items()):  # the dead worker's other task, if queued
            if s is slot:
                self.pending.pop(other)
                back.append(j)
        self.farm.retries += len(back)  # tasks rendered again
        self.queue = deque(sorted([*self.queue, *back]))
        for c in [c for c, s in self.owner.items() if s is slot]:
            del self.owner[c]  # its chains go to other workers (which start them with a warm-up)
        kill_actor(ray, slot.actor)
        if self.spawned_extra < 2 * len(self.payloads):
            self.spawned_extra += 1
            self.farm._spawn()

    def _keep(self, slot: Slot, k: int, result: list[Any]) -> None:
        failed = [r["error"] for r in result if isinstance(r, dict) and "error" in r]
        if failed and self.method != "entry":
            raise RenderError(failed[0])
        self.done[k] = result
        chain = self.chains[k]
        if chain is not None:
            self.left[chain] -= 1
            if not self.left[chain]:
                self.owner.pop(chain, None)
        slot.frames += self.weights[k]
        self.bar.add(self.weights[k])
        if self.farm.hook:
            self.farm.hook("result", self.farm)

    def cancel(self) -> None:
        """Cancel the tasks still in flight (the job stopped early)."""
        for ref in self.pending:
            try:
                self.ray.cancel(ref)
            except Exception:
                pass


def ray_errors(ray: Any) -> tuple[type[BaseException], ...]:
    ex = ray.exceptions
    names = (
        "RayActorError",
        "RayTaskError",
        "WorkerCrashedError",
        "ObjectLostError",
        "OwnerDiedError",
        "ActorUnavailableError",
        "NodeDiedError",
        "OutOfMemoryError",
        "RaySystemError",
    )
    return tuple(getattr(ex, n) for n in names if hasattr(ex, n))


def worker_died(ray: Any, err: BaseException) -> bool:
    """A task error that means the worker went away (as opposed to a bug in the task)."""
    cause = getattr(err, "cause", None)
    return isinstance(cause, (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError))


def first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def kill_actor(ray: Any, actor: Any) -> None:
    try:
        ray.kill(actor, no_restart=True)
    except Exception:
        pass
