"""The render farm: frames of a render, cells of a sweep and entries of a gallery on Ray workers.

`--farm ray` joins the Ray cluster that RAY_ADDRESS names, or one started on this machine, or
starts a local runtime; `--farm HOST:PORT` joins the cluster whose head is there as a Ray driver
(this machine on the cluster's network); `--farm ray://HOST:PORT` joins a cluster through Ray Client. Nothing here
imports Ray until a `Farm` connects: the frame-range parser, the task splitting and the scene
bundle are plain Python (and unit-tested without Ray).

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
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable

from ..base.errors import RenderError, ShaderlabError, UsageError
from ..base.interrupt import sigterm_as_interrupt
from ..base.paths import data_dir as _ORIGINAL_DATA_DIR  # a worker points glsl/ and scenes/ at its bundle
from ..lab.options import RenderOptions
from .cells import lab_files, render_cell
from .progress import Progress

__all__ = [
    "FARM_EXTRA_MESSAGE",
    "parse_frames",
    "FrameTask",
    "split_frames",
    "split_even",
    "chunking",
    "Bundle",
    "make_bundle",
    "materialise",
    "remap_paths",
    "egl_devices",
    "pick_egl_device",
    "egl_device_for_cuda",
    "Farm",
]

FARM_EXTRA_MESSAGE = "the render farm needs Ray: pip install 'shaderlab[farm]'"
TASKS_PER_WORKER = 4  # stateless work: small enough tasks to balance the load and to lose little to a crash
MAX_ATTEMPTS = 3  # a task whose worker died this many times fails the job
CLIENT_ADDRESS = re.compile(r"ray://[^\s/:]+:\d+")  # Ray Client: the head's client server port
CLUSTER_ADDRESS = re.compile(r"[^\s/:]+:\d+")  # a head's address (its GCS port, 6379 by default)
LOOPBACK = "127.0.0.1"  # where a Ray runtime the farm starts itself listens, unless told otherwise
CONNECT_PROBE_S = 5.0  # how long a HOST:PORT head may take to accept a TCP connection
CLIENT_CONNECT_TRIES = 3  # attempts at a ray:// address before giving up (see Farm.connect)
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


# ------------------------------------------------------------------ the scene bundle


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class Bundle:
    """Files by absolute path (as on the caller) with their content hashes, and the contents by hash.

    `id` hashes the paths, the hashes and `dirs` (the caller's glsl/ and scenes/ folders), so two
    jobs over the same files share one bundle on a worker.
    """

    id: str
    files: dict[str, str]  # absolute path on the caller -> sha256 of the contents
    blobs: dict[str, bytes]  # sha256 -> contents
    dirs: dict[str, str] = field(default_factory=dict)

    @property
    def size(self) -> int:
        return sum(len(b) for b in self.blobs.values())


def make_bundle(paths: Iterable[Path | str], dirs: dict[str, str] | None = None) -> Bundle:
    """Read every file once (a missing one is a RenderError naming it) and hash it."""
    files: dict[str, str] = {}
    blobs: dict[str, bytes] = {}
    for p in sorted({str(Path(p).resolve()) for p in paths}):
        try:
            data = Path(p).read_bytes()
        except OSError as err:
            raise RenderError(f"cannot read {p} for the farm: {err.strerror or err}") from None
        digest = _digest(data)
        files[p] = digest
        blobs[digest] = data
    dirs = dict(sorted((dirs or {}).items()))
    key = "\n".join(f"{p}\t{d}" for p, d in files.items()) + "\n" + repr(sorted(dirs.items()))
    return Bundle(_digest(key.encode()), files, blobs, dirs)


def mirror(root: Path, path: Path | str) -> Path:
    """Where the caller's absolute `path` lives under a worker's bundle folder `root`."""
    p = Path(path)
    return root / p.relative_to(p.anchor) if p.is_absolute() else p


def materialise(bundle: Bundle, root: Path) -> Path:
    """Write the bundle's files under `root` (mirroring their absolute paths); return root.

    Each file is checked against its hash and written atomically, so a folder left half-written by
    a killed worker is completed by the next one.
    """
    for path, digest in bundle.files.items():
        data = bundle.blobs[digest]
        if _digest(data) != digest:
            raise RenderError(f"bundle file {path} does not match its hash")
        out = mirror(root, path)
        if out.is_file() and out.stat().st_size == len(data) and _digest(out.read_bytes()) == digest:
            continue
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, out)
    return root


def remap_paths(value: Any, fn: Callable[[Path], Path]) -> Any:
    """`value` with every Path inside it (dataclasses, tuples, lists, dicts, keys too) passed through fn."""
    if isinstance(value, Path):
        return fn(value)
    if is_dataclass(value) and not isinstance(value, type):
        changes = {f.name: remap_paths(getattr(value, f.name), fn) for f in fields(value) if f.init}
        return replace(value, **changes)
    if isinstance(value, tuple):
        return tuple(remap_paths(v, fn) for v in value)
    if isinstance(value, list):
        return [remap_paths(v, fn) for v in value]
    if isinstance(value, dict):
        return {remap_paths(k, fn): remap_paths(v, fn) for k, v in value.items()}
    return value


def _portable(scene: Any, options: RenderOptions) -> tuple[Any, RenderOptions]:
    """The scene and options with absolute paths (the worker mirrors them); the scene a path when
    it came from a TOML file (the worker loads it from its copy), or else the Scene itself."""
    from ..base.paths import search_path
    from ..scene.model import Scene

    if isinstance(scene, Scene) and not scene.sources and scene.path.suffix == ".toml":
        scene = str(scene.path.resolve())
    elif isinstance(scene, (str, Path)) and Path(scene).is_file():
        scene = str(Path(scene).resolve())
    # The include search path as the caller has it (-I folders, then SHADERLAB_PATH); glsl/ is the worker's copy.
    options = replace(
        options,
        textures={k: str(Path(v).resolve()) for k, v in options.textures.items()},
        cubemaps={k: tuple(str(Path(f).resolve()) for f in v) for k, v in options.cubemaps.items()},
        include_dirs=tuple(str(p.resolve()) for p in search_path(options.include_dirs)[1:]),
    )
    return scene, options


def _localise(job: tuple[Any, RenderOptions], root: Path) -> tuple[Any, RenderOptions]:
    """A worker's copy of `_portable`'s scene and options: every caller path moved under the bundle folder."""
    scene, options = job
    if isinstance(scene, str):
        scene = str(mirror(root, scene))
    elif scene is not None:
        scene = remap_paths(scene, lambda p: mirror(root, p))
    options = replace(
        options,
        textures={k: str(mirror(root, v)) for k, v in options.textures.items()},
        cubemaps={k: tuple(str(mirror(root, f)) for f in v) for k, v in options.cubemaps.items()},
        include_dirs=tuple(str(mirror(root, d)) for d in options.include_dirs),
    )
    return scene, options


# ------------------------------------------------------------------ GPU selection


EGL_CUDA_DEVICE_NV = 0x323A


def egl_devices(lib: str = "libEGL.so.1") -> list[int | None]:
    """The EGL devices (eglQueryDevicesEXT's list, whose index moderngl's `device_index` takes), each
    with its CUDA ordinal from EGL_NV_device_cuda's EGL_CUDA_DEVICE_NV attribute, or None (Mesa)."""
    import ctypes

    try:
        egl = ctypes.CDLL(lib)
    except OSError:
        return []
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query_devices = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    query_attrib = egl.eglGetProcAddress(b"eglQueryDeviceAttribEXT")
    if not query_devices or not query_attrib:
        return []
    devices_fn = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_int)
    )(query_devices)
    attrib_fn = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_ssize_t))(
        query_attrib
    )
    count = ctypes.c_int(0)
    if not devices_fn(0, None, ctypes.byref(count)) or count.value <= 0:
        return []
    devices = (ctypes.c_void_p * count.value)()
    if not devices_fn(count.value, devices, ctypes.byref(count)):
        return []
    out: list[int | None] = []
    for index in range(count.value):
        value = ctypes.c_ssize_t(-1)
        ok = attrib_fn(devices[index], EGL_CUDA_DEVICE_NV, ctypes.byref(value))
        out.append(int(value.value) if ok else None)
    return out


def pick_egl_device(devices: list[int | None], cuda_ids: list[int]) -> int | None:
    """The index of the EGL device that is CUDA device `cuda_ids[0]` (the GPU Ray assigned), or None."""
    if not cuda_ids:
        return None
    for index, cuda in enumerate(devices):
        if cuda is not None and cuda == int(cuda_ids[0]):
            return index
    return None


def egl_device_for_cuda(cuda_ids: list[int], lib: str = "libEGL.so.1") -> int | None:
    """The EGL device index for the GPU Ray gave this worker (`ray.get_gpu_ids()`, physical ordinals).

    NVIDIA's EGL lists every GPU of the node whatever CUDA_VISIBLE_DEVICES says, and its
    EGL_CUDA_DEVICE_NV attribute is the physical ordinal. None where no device reports that id
    (Mesa, no NVIDIA driver): the context then opens on EGL's default device.
    """
    return pick_egl_device(egl_devices(lib), cuda_ids) if cuda_ids else None


# ------------------------------------------------------------------ the worker (a Ray actor)


class _Worker:
    """One headless context, many tasks. Made a Ray actor by `Farm` (ray.remote at run time)."""

    def __init__(self, cpus: int, gpus: float):
        import ray

        self.error: str | None = None
        self.device: int | None = None
        self.bundles: dict[str, Path] = {}
        self.dirs: dict[str, dict[str, Path]] = {}
        self.labs: dict[str, Any] = {}
        # llvmpipe takes its thread count from LP_NUM_THREADS when the context is made: one per CPU Ray gave us.
        os.environ["LP_NUM_THREADS"] = str(max(1, int(cpus)))
        if gpus:
            self.device = egl_device_for_cuda([int(g) for g in ray.get_gpu_ids()])
        try:
            from ..gl.context import headless_context

            self.ctx = headless_context(self.device)
        except ShaderlabError as err:
            self.error = str(err)

    def hello(self) -> dict[str, Any]:
        import ray

        if self.error is not None:
            raise RenderError(self.error)
        return dict(
            pid=os.getpid(),
            node=ray.util.get_node_ip_address(),
            renderer=self.ctx.info.get("GL_RENDERER", ""),
            device=self.device,
            threads=os.environ.get("LP_NUM_THREADS"),
        )

    def _bundle(self, bundle_id: str, refs: list) -> Path:
        """The bundle's folder on this worker, written on first use; glsl/ and scenes/ point into it."""
        import tempfile

        from ..base import paths as _paths

        if bundle_id not in self.bundles:
            import ray

            bundle = ray.get(refs[0])
            root = materialise(bundle, Path(tempfile.gettempdir()) / "shaderlab-farm" / bundle.id)
            self.bundles[bundle_id] = root
            self.dirs[bundle_id] = {k: mirror(root, v) for k, v in bundle.dirs.items()}
        dirs = self.dirs[bundle_id]
        _paths.data_dir = lambda name: dirs[name] if name in dirs else _ORIGINAL_DATA_DIR(name)  # type: ignore[assignment]
        os.environ.pop("SHADERLAB_PATH", None)  # the caller's search path travels in include_dirs
        return self.bundles[bundle_id]

    def frames(self, job: str, bundle_id: str, refs: list, spec: dict[str, Any], task: FrameTask) -> list:
        """The task's kept frames, in order: arrays, or None each when the worker wrote them to `out`."""
        root = self._bundle(bundle_id, refs)
        try:
            key = f"{job}/{task.chain}"
            lab: Any = self.labs.get(key)
            # A stateful chain goes on from this worker's own state when it stopped just before `first`;
            # otherwise (a new chain, or a task another worker began) it starts afresh at `start`.
            carry_on = lab is not None and (task.chain is None or lab.frame == task.first)
            if not carry_on:
                from ..lab.lab import Lab

                if lab is not None:
                    lab.close()
                lab = Lab(*_localise(spec["job"], root), ctx=self.ctx, watch=False)
                lab._preload(spec.get("baked") or {})  # the caller's bakes: this worker skips them
                # the other bakes (they read the time or the frame) at the frame a local render makes them
                lab._bake(spec.get("bake_frame", task.start), everything=True)
                lab.averaged = {spec["target"]}
                self.labs[key] = lab
                lab.goto(task.start).step(task.first - task.start)
            elif task.chain is None:
                lab.goto(task.first)
            from ..outputs.files import OutputSpec
            from ..outputs.video import frame_image

            images = []
            for i in range(task.first, task.end):
                lab.step()
                image = frame_image(lab, spec["target"], OutputSpec(Path(spec["output"])), spec["encoding"])
                images.append(_write_out(spec, i, image))
            return images
        except ShaderlabError as err:
            return [_failed(err)]

    def cells(self, job: str, bundle_id: str, refs: list, spec: dict[str, Any], cells: list) -> list:

        root = self._bundle(bundle_id, refs)
        scene, options = _localise(spec["job"], root)
        out: list = []
        for values in cells:
            try:
                out.append(render_cell(self.ctx, scene, options, values, spec["time"], spec["frames"]))
            except ShaderlabError as err:
                out.append(_failed(err))
        return out

    def entry(self, job: str, bundle_id: str, refs: list, spec: dict[str, Any], item: dict[str, Any]) -> list:
        from ..lab.lab import Lab

        root = self._bundle(bundle_id, refs)
        try:
            with Lab(*_localise(item["job"], root), ctx=self.ctx, watch=False) as lab:
                return [lab.step(item["frames"]).read("screen", "uint8")]
        except ShaderlabError as err:
            return [_failed(err)]

    def forget(self, job: str) -> None:
        lab = self.labs.pop(job, None)
        if lab is not None:
            lab.close()


def _write_out(spec: dict[str, Any], index: int, image):
    """With a farm output folder the worker writes the frame itself (shared storage) and returns None."""
    out = spec.get("out")
    if out is None:
        return image
    from ..outputs.files import write_png
    from ..outputs.video import rgba8

    write_png(Path(out) / (spec["pattern"] % index), rgba8(image))
    return None


def _failed(err: ShaderlabError) -> dict[str, str]:
    return {"error": str(err)}


# ------------------------------------------------------------------ the caller's side


@dataclass
class _Slot:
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


def local_runtime_options(address: str | None, node_ip_address: str) -> dict[str, Any]:
    """What `ray.init` takes besides the address: a runtime this command starts itself (no address,
    no cluster running on this machine) listens on `node_ip_address` only, loopback by default, since
    a Ray node runs whatever code reaches it; joining a running cluster keeps that cluster's address."""
    if address is not None:
        return {}
    try:
        from ray._private.services import canonicalize_bootstrap_address

        running = canonicalize_bootstrap_address(None)  # RAY_ADDRESS, or the cluster `ray start` left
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
        self.slots: list[_Slot] = []
        self.retries = 0
        self.used = 0
        self.tasks: list = []  # the last job's tasks
        self._hellos: dict = {}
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
        actor = ray.remote(num_cpus=self.cpus, num_gpus=self.gpus, max_restarts=0, max_task_retries=0)(_Worker)
        self._actor_class = actor
        for _ in range(n):
            self._spawn()

    def _spawn(self) -> _Slot:
        slot = _Slot(self._actor_class.remote(self.cpus, self.gpus), len(self.slots) + 1)
        self.slots.append(slot)
        self._hellos[slot.actor.hello.remote()] = slot
        return slot

    # ---------------------------------------------------------------- one job

    def _run(
        self,
        method: str,
        payloads: list,
        weights: list[int],
        files: set[Path],
        spec: dict,
        unit: str,
        late: Callable[[], dict] | None = None,
    ):
        """Yield (task index, results) in task order while the workers render the tasks.

        A payload's `chain` (stateful frames) keeps the tasks of one chain on one worker while it lives.
        `late()` adds to the spec once the workers are starting (the caller's bakes, made meanwhile)."""
        from collections import deque

        from ..base.paths import data_dir

        if not payloads:
            return
        ray = self.connect()
        errors = _ray_errors(ray)
        job = hashlib.sha256(f"{os.getpid()} {_time.time()} {id(self)}".encode()).hexdigest()[:16]
        dirs = {}
        for name in ("glsl", "scenes"):
            try:
                dirs[name] = str(data_dir(name).resolve())
            except FileNotFoundError:
                pass
        bundle = make_bundle(files, dirs)
        refs = [ray.put(bundle)]  # in a list: the workers fetch it only when they lack the bundle
        self.slots, self._hellos, self.retries, self.tasks = [], {}, 0, list(payloads)
        self._start(self._worker_count(len(payloads)))
        spec_ref = ray.put({**spec, **late()} if late else spec)
        bar = Progress(sum(weights), "farm", self.progress, unit=unit)
        if self.hook:
            self.hook("submitted", self)
        queue = deque(range(len(payloads)))
        chains = [getattr(p, "chain", None) for p in payloads]
        owner: dict[int, _Slot] = {}  # chain -> the worker rendering it
        left = {c: chains.count(c) for c in set(chains) if c is not None}  # tasks of each chain not done

        def take(slot: _Slot) -> int | None:
            """The first queued task this worker may render: stateless, of its chain, or a new chain."""
            mine = any(s is slot for s in owner.values())
            for pos, k in enumerate(queue):
                c = chains[k]
                if c is None or owner.get(c) is slot or (c not in owner and not mine):
                    del queue[pos]
                    if c is not None:
                        owner[c] = slot
                    return k
            return None

        attempts = [0] * len(payloads)
        pending: dict[Any, tuple[_Slot, int]] = {}
        done: dict[int, list] = {}
        next_out = 0
        spawned_extra = 0
        started = _time.monotonic()
        try:
            while next_out < len(payloads):
                for slot in self.slots:
                    # a second task in flight only while there is more work than workers still starting
                    while slot.alive and slot.info is not None and queue and slot.inflight < _depth(queue, self):
                        k = take(slot)
                        if k is None:
                            break
                        ref = getattr(slot.actor, method).remote(job, bundle.id, refs, spec_ref, payloads[k])
                        pending[ref] = (slot, k)
                        slot.inflight += 1
                if not pending and not self._hellos:
                    raise RenderError("farm: no worker is left to render on")
                ready, _ = ray.wait([*pending, *self._hellos], num_returns=1)
                ref = ready[0]
                if ref in self._hellos:
                    slot = self._hellos.pop(ref)
                    try:
                        slot.info = ray.get(ref)
                    except errors as err:
                        slot.alive = False
                        print(f"farm: {slot.name} did not start: {_first_line(err)}", file=sys.stderr)
                        if not any(s.alive for s in self.slots):
                            raise RenderError(f"farm: no worker could start: {_first_line(err)}") from None
                    continue
                slot, k = pending.pop(ref)
                slot.inflight -= 1
                try:
                    result = ray.get(ref)
                except errors as err:
                    if isinstance(err, ray.exceptions.RayTaskError) and not _died(ray, err):
                        raise RenderError(f"farm: {slot.name} failed: {_first_line(err)}") from None
                    slot.alive = False
                    attempts[k] += 1
                    print(
                        f"farm: {slot.name} died ({_first_line(err)}); its task goes to another worker", file=sys.stderr
                    )
                    if attempts[k] >= MAX_ATTEMPTS:
                        raise RenderError(
                            f"farm: a task failed {attempts[k]} times (its workers died); giving up"
                        ) from None
                    back = [k]
                    for other, (s, j) in list(pending.items()):  # the dead worker's other task, if queued
                        if s is slot:
                            pending.pop(other)
                            back.append(j)
                    self.retries += len(back)  # tasks rendered again
                    queue = deque(sorted([*queue, *back]))  # task order: a chain's tasks stay in order
                    for c in [c for c, s in owner.items() if s is slot]:
                        del owner[c]  # its chains go to other workers (which start them with a warm-up)
                    _kill(ray, slot.actor)
                    if spawned_extra < 2 * len(payloads):
                        spawned_extra += 1
                        self._spawn()
                    continue
                failed = [r["error"] for r in result if isinstance(r, dict) and "error" in r]
                if failed and method != "entry":
                    raise RenderError(failed[0])
                done[k] = result
                chain = chains[k]
                if chain is not None:
                    left[chain] -= 1
                    if not left[chain]:
                        owner.pop(chain, None)
                slot.frames += weights[k]
                bar.add(weights[k])
                if self.hook:
                    self.hook("result", self)
                while next_out in done:
                    yield next_out, done.pop(next_out)
                    next_out += 1
        finally:
            for ref in pending:
                try:
                    ray.cancel(ref)
                except Exception:
                    pass
            for slot in self.slots:
                _kill(ray, slot.actor)
            self.used = sum(1 for s in self.slots if s.frames)
            self._summary(sum(weights) if next_out == len(payloads) else bar.done, unit, _time.monotonic() - started)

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
            job=_portable(scene, options),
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

        def bake() -> dict:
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
        self, scene: Any, options: RenderOptions, cells: list[dict], files: set[Path], time: float, frames: int | None
    ) -> Iterable[tuple[int, Any]]:
        """(cell index, image) for a sweep's cells, in order."""
        groups = split_even(len(cells), self._worker_count(len(cells)) * TASKS_PER_WORKER)
        payloads = [cells[a:b] for a, b in groups]
        spec = dict(job=_portable(scene, options), time=time, frames=frames)
        for k, images in self._run("cells", payloads, [b - a for a, b in groups], files, spec, "cells"):
            yield from zip(range(groups[k][0], groups[k][1]), images, strict=True)

    def entries(self, entries: list[dict], files: set[Path]):
        """(entry index, image or an error text) for a gallery's entries, in order; each entry a
        dict of its scene, its RenderOptions and its frames."""
        payloads = [dict(job=_portable(e["scene"], e["options"]), frames=e["frames"]) for e in entries]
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


def _depth(queue, farm: Farm) -> int:
    return 2 if len(queue) > len(farm._hellos) else 1


def _ray_errors(ray) -> tuple[type[BaseException], ...]:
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


def _died(ray, err) -> bool:
    """A task error that means the worker went away (as opposed to a bug in the task)."""
    cause = getattr(err, "cause", None)
    return isinstance(cause, (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError))


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def _kill(ray, actor) -> None:
    try:
        ray.kill(actor, no_restart=True)
    except Exception:
        pass
