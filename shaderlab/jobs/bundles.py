"""The scene as it travels to the farm's workers: a *bundle* of every file the caller's lab read,
stored by content hash and written out on a worker into a folder that mirrors the caller's
absolute paths, and the scene and options with their paths moved there."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable

from ..base.errors import RenderError
from ..lab.options import RenderOptions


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


def portable_job(scene: Any, options: RenderOptions) -> tuple[Any, RenderOptions]:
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


def localise_job(job: tuple[Any, RenderOptions], root: Path) -> tuple[Any, RenderOptions]:
    """A worker's copy of `portable_job`'s scene and options: every caller path moved under the bundle folder."""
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
