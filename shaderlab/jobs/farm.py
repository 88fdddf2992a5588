"""The render farm: frames of a render, cells of a sweep and entries of a gallery on Ray workers.

`--farm ray` joins the Ray cluster that RAY_ADDRESS names, or one started on this machine, or
starts a local runtime; `--farm HOST:PORT` joins the cluster whose head is there as a Ray driver
(this machine on the cluster's network); `--farm ray://HOST:PORT` joins a cluster through Ray Client. Nothing here
imports Ray until a `Farm` connects: the frame-range parser and the task splitting (farm_tasks.py)
and the scene bundle (bundles.py) are plain Python (and unit-tested without Ray); the worker is
farm_worker.py, the caller's side of a job (the queue, retries) farm_dispatch.py.

- The work is split into tasks (runs of frames, groups of cells, single gallery entries). Each
  worker is a Ray actor that opens one headless context and renders many tasks; the caller
  keeps at most two tasks in flight per worker and writes the results in order.
- The scene travels as a *bundle*: every file the caller's lab read (the scene TOML and the files
  it extends, each GLSL file and #include, textures, meshes, cube faces), stored by content hash,
  put in the object store once and written out once per worker into a temporary folder that
  mirrors the caller's absolute paths, so relative paths and include search order resolve as
  they did on the caller.
- A worker that dies costs its task only: the task goes back on the queue and another worker
  (or a replacement actor) renders it; every frame arrives exactly once.
- Stateful scenes are split only when a warm-up is declared (the scene's `warmup` key, or
  `--warmup N`): each chunk re-runs that many frames before its first kept frame. Otherwise
  the whole run is one task on one worker.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import sys
import time as _time
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from ..base.errors import RenderError, UsageError
from ..base.interrupt import sigterm_as_interrupt
from ..lab.options import RenderOptions
from .bundles import make_bundle, portable_job
from .cells import lab_files
from .farm_dispatch import Dispatch, Slot, kill_actor
from .farm_tasks import (
    MAX_TASK_BYTES,
    MAX_TASK_FRAMES,
    TASKS_PER_WORKER,
    chunking,
    parse_frames,
    split_even,
    split_frames,
)
from .farm_worker import FarmWorker
from .progress import Progress

__all__ = ["FARM_EXTRA_MESSAGE", "parse_frames", "local_runtime_options", "is_loopback", "use_loopback", "Farm"]

FARM_EXTRA_MESSAGE = "the render farm needs Ray: pip install 'shaderlab[farm]'"
CLIENT_ADDRESS = re.compile(r"ray://[^\s/:]+:\d+")  # Ray Client: the head's client server port
CLUSTER_ADDRESS = re.compile(r"[^\s/:]+:\d+")  # a head's address (its GCS port, 6379 by default)
LOOPBACK = "127.0.0.1"  # where a Ray runtime the farm starts itself listens, unless told otherwise
CONNECT_PROBE_S = 5.0  # how long a HOST:PORT head may take to accept a TCP connection
CLIENT_CONNECT_TRIES = 3  # attempts at a ray:// address before giving up (see Farm.connect)


def local_runtime_options(address: str | None, node_ip_address: str) -> dict[str, Any]:
    """What `ray.init` takes besides the address: a runtime this command starts itself (no address,
    no cluster running on this machine) listens on `node_ip_address` only, loopback by default, since
    a Ray node runs whatever code reaches it; joining a running cluster keeps that cluster's address."""
    if address is not None:
        return {}
    try:
        from ray._private.services import canonicalize_bootstrap_address

        running = canonicalize_bootstrap_address(None)  # type: ignore[arg-type]  # RAY_ADDRESS, or the cluster `ray start` left
    except Exception:  # a Ray without this helper: start nothing on the network either way
        running = None
    return {} if running is not None else {"_node_ip_address": node_ip_address}


def is_loopback(host: str) -> bool:
    return host == "localhost" or host.startswith("127.") or host == "::1"


def use_loopback(ray: Any) -> None:
    """Make this process's Ray take 127.0.0.1 for its own address. Ray otherwise swaps a loopback
    address for the machine's network one, so a head started on 127.0.0.1 could not be joined and
    a runtime of its own would listen on the network; `RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0` is
    Ray's switch for that (read when Ray is imported: the processes Ray starts see it)."""
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    constants = getattr(getattr(ray, "_private", None), "ray_constants", None)
    if constants is not None and hasattr(constants, "ENABLE_RAY_CLUSTER"):
        constants.ENABLE_RAY_CLUSTER = False  # this process imported Ray already


class Farm:
    """Ray workers for one command. `address`: "ray" (RAY_ADDRESS, else a cluster running on this
    machine, else a new local runtime on `node_ip_address`, loopback unless named), "HOST:PORT" (a
    cluster's head, joined as a Ray driver) or "ray://HOST:PORT" (Ray Client)."""

    def __init__(
        self,
        address: str = "ray",
        *,
        workers: int | None = None,
        cpus_per_worker: int = 1,
        gpus_per_worker: float = 0,
        output: str | Path | None = None,
        pattern: str | None = None,
        progress: bool | None = None,
        hook: Callable[[str, "Farm"], None] | None = None,
        node_ip_address: str = LOOPBACK,
    ):
        if address != "ray" and not (CLIENT_ADDRESS.fullmatch(address) or CLUSTER_ADDRESS.fullmatch(address)):
            raise UsageError(f"farm: expected 'ray', 'HOST:PORT' or 'ray://HOST:PORT', found '{address}'")
        self.address = address
        self.node_ip_address = node_ip_address
        self.workers = workers
        self.cpus = max(1, int(cpus_per_worker))
        self.gpus = float(gpus_per_worker)
        self.output = None if output is None else str(Path(output).resolve())
        self.pattern = pattern
        self.progress = progress
        self.hook = hook
        self.slots: list[Slot] = []
        self.retries = 0
        self.used = 0
        self.tasks: list[Any] = []  # the last job's tasks (frame tasks, cell lists or gallery entries)
        self._hellos: dict[Any, Slot] = {}  # a starting worker's hello reference -> its slot
        self.ray: Any = None

    # ---------------------------------------------------------------- connecting

    def connect(self) -> Any:
        if self.ray is not None:
            return self.ray
        try:
            import ray
        except ImportError:
            raise UsageError(FARM_EXTRA_MESSAGE) from None
        if not ray.is_initialized():
            address = self.address if self.address != "ray" else os.environ.get("RAY_ADDRESS") or None
            if address is not None and CLUSTER_ADDRESS.fullmatch(address):
                _reachable(address)  # Ray itself retries an unreachable head for minutes
            kwargs: dict[str, Any] = dict(logging_level="WARNING", log_to_driver=False)
            if address is None or not address.startswith("ray://"):
                kwargs.update(include_dashboard=False, configure_logging=True)
            kwargs.update(local_runtime_options(address, self.node_ip_address))
            host = address.removeprefix("ray://").rsplit(":", 1)[0] if address else kwargs.get("_node_ip_address", "")
            if host and is_loopback(host):
                use_loopback(ray)
            # A Ray Client head starts a server per client; on a busy head that start can miss its own
            # timeout ("Initialization failure from server"), and a second try usually finds it up.
            tries = CLIENT_CONNECT_TRIES if address is not None and address.startswith("ray://") else 1
            for attempt in range(1, tries + 1):
                try:
                    ray.init(address=address, **kwargs)
                    sigterm_as_interrupt()  # ray.init sets a SIGTERM handler that exits; stop as Ctrl-C does
                    break
                except ConnectionError as err:
                    if attempt < tries:
                        _time.sleep(2.0)
                        continue
                    raise RenderError(f"farm: cannot connect to {address}: {str(err).splitlines()[0]}") from None
                except (RuntimeError, ValueError) as err:
                    shown = address or "a local Ray runtime"
                    raise RenderError(f"farm: cannot connect to {shown}: {str(err).splitlines()[0]}") from None
        self.ray = ray
        return ray

    def _worker_count(self, tasks: int) -> int:
        ray = self.connect()
        if self.workers:
            wanted = self.workers
        else:
            resources = ray.cluster_resources()
            if self.gpus:
                wanted = int(resources.get("GPU", 0) // self.gpus)
            else:
                wanted = int(resources.get("CPU", 1) // self.cpus)
            if wanted < 1:
                raise RenderError(
                    f"farm: the cluster has no room for a worker of {self.cpus} CPU(s) and {self.gpus:g} GPU(s)"
                )
        return max(1, min(wanted, tasks))

    def _start(self, n: int) -> None:
        ray = self.ray
        actor = ray.remote(num_cpus=self.cpus, num_gpus=self.gpus, max_restarts=0, max_task_retries=0)(FarmWorker)
        self._actor_class = actor
        for _ in range(n):
            self._spawn()

    def _spawn(self) -> Slot:
        slot = Slot(self._actor_class.remote(self.cpus, self.gpus), len(self.slots) + 1)
        self.slots.append(slot)
        self._hellos[slot.actor.hello.remote()] = slot
        return slot

    # ---------------------------------------------------------------- one job

    def _run(
        self,
        method: str,
        payloads: list[Any],
        weights: list[int],
        files: set[Path],
        spec: dict[str, Any],
        unit: str,
        late: Callable[[], dict[str, Any]] | None = None,
    ) -> Iterator[tuple[int, list[Any]]]:
        """Yield (task index, results) in task order while the workers render the tasks.

        A payload's `chain` (stateful frames) keeps the tasks of one chain on one worker while it lives.
        `late()` adds to the spec once the workers are starting (the caller's bakes, made meanwhile)."""
        if not payloads:
            return
        ray = self.connect()
        job = hashlib.sha256(f"{os.getpid()} {_time.time()} {id(self)}".encode()).hexdigest()[:16]
        bundle = make_bundle(files, _data_dirs())
        refs = [ray.put(bundle)]  # in a list: the workers fetch it only when they lack the bundle
        self.slots, self._hellos, self.retries, self.tasks = [], {}, 0, list(payloads)
        self._start(self._worker_count(len(payloads)))
        spec_ref = ray.put({**spec, **late()} if late else spec)
        bar = Progress(sum(weights), "farm", self.progress, unit=unit)
        if self.hook:
            self.hook("submitted", self)
        dispatch = Dispatch(self, method, payloads, weights, (job, bundle.id, refs, spec_ref), bar)
        started = _time.monotonic()
        try:
            while not dispatch.finished:
                dispatch.submit()
                yield from dispatch.step()
        finally:
            dispatch.cancel()
            for slot in self.slots:
                kill_actor(ray, slot.actor)
            self.used = sum(1 for s in self.slots if s.frames)
            self._summary(sum(weights) if dispatch.finished else bar.done, unit, _time.monotonic() - started)

    def _summary(self, count: int, unit: str, seconds: float) -> None:
        workers = [s for s in self.slots if s.frames]
        each = ", ".join(f"{s.name}: {s.frames}" for s in workers)
        rate = count / seconds if seconds > 0 else 0.0
        print(
            f"farm: {count} {unit} in {seconds:.1f} s ({rate:.2f}/s) on {len(workers)} worker(s) ({each}); "
            f"{self.retries} retr{'y' if self.retries == 1 else 'ies'} (tasks rendered again)",
            file=sys.stderr,
        )

    # ---------------------------------------------------------------- renders, sweeps, galleries

    def frames(
        self,
        scene: Any,
        options: RenderOptions,
        lab: Any,
        target: str,
        output: Any,
        encoding: Any,
        first: int,
        end: int,
        warmup: int | None,
    ) -> Iterable[tuple[int, Any]]:
        """(frame number, image or None) for frames first..end-1, in order, like a local render."""
        workers = self._worker_count(end - first)
        chunk, reason = chunking(lab.plan.stateful, warmup, workers)
        print(f"farm: {reason}", file=sys.stderr)
        size = lab.plan.targets[target].size or lab.size
        from ..scene.model import FORMATS

        as_float = output.is_npy or output.is_exr or encoding.bit_depth == 16
        wide = as_float or FORMATS[lab.plan.targets[target].target.format][1] != "f1"  # read as float32
        frame_bytes = math.prod(size) * 4 * (4 if wide else 1)
        tasks = split_frames(
            first, end, workers, chunk, max_frames=max(1, min(MAX_TASK_FRAMES, MAX_TASK_BYTES // frame_bytes))
        )
        spec = dict(
            job=portable_job(scene, options),
            target=target,
            output=str(output.path),
            encoding=encoding,
            stateful=lab.plan.stateful,
            out=self.output,
            pattern=self.pattern,
            # a local render makes its bakes on its first frame: the first task's start (a slice's
            # first frame, or where a stateful render's warm-up begins)
            bake_frame=min(t.start for t in tasks),
        )

        def bake() -> dict[str, Any]:
            """The caller's bakes (while the workers start), so that no worker bakes them again."""
            baked = lab._bake(spec["bake_frame"])
            if baked:
                mib = sum(map(len, baked.values())) / 2**20
                print(f"farm: the bakes of {', '.join(baked)} travel with the job ({mib:.1f} MiB)", file=sys.stderr)
            return dict(baked=baked)

        files = lab_files(lab)
        for k, images in self._run("frames", tasks, [t.kept for t in tasks], files, spec, "frames", bake):
            yield from zip(range(tasks[k].first, tasks[k].end), images, strict=True)

    def cells(
        self,
        scene: Any,
        options: RenderOptions,
        cells: list[dict[str, Any]],
        files: set[Path],
        time: float,
        frames: int | None,
    ) -> Iterable[tuple[int, Any]]:
        """(cell index, image) for a sweep's cells, in order."""
        groups = split_even(len(cells), self._worker_count(len(cells)) * TASKS_PER_WORKER)
        payloads = [cells[a:b] for a, b in groups]
        spec = dict(job=portable_job(scene, options), time=time, frames=frames)
        for k, images in self._run("cells", payloads, [b - a for a, b in groups], files, spec, "cells"):
            yield from zip(range(groups[k][0], groups[k][1]), images, strict=True)

    def entries(self, entries: list[dict[str, Any]], files: set[Path]) -> Iterator[tuple[int, Any]]:
        """(entry index, image or an error text) for a gallery's entries, in order; each entry a
        dict of its scene, its RenderOptions and its frames."""
        payloads = [dict(job=portable_job(e["scene"], e["options"]), frames=e["frames"]) for e in entries]
        for k, result in self._run("entry", payloads, [1] * len(payloads), files, {}, "images"):
            item = result[0]
            yield k, item["error"] if isinstance(item, dict) else item


def _reachable(address: str, timeout: float = CONNECT_PROBE_S) -> None:
    """A RenderError unless something accepts TCP connections at a head's HOST:PORT."""
    import socket

    host, port = address.rsplit(":", 1)
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise RenderError(
            f"farm: cannot connect to {address}: {reason} (is a Ray head running there? `ray start --head`)"
        ) from None


def _data_dirs() -> dict[str, str]:
    """The caller's glsl/ and scenes/ folders (those it has): a worker points its own at their copies."""
    from ..base.paths import data_dir

    dirs = {}
    for name in ("glsl", "scenes"):
        try:
            dirs[name] = str(data_dir(name).resolve())
        except FileNotFoundError:
            pass
    return dirs
