"""`shaderlab grade --farm`: each scene's renders as one task on shaderlab's Ray farm.

The submission's files (the `.glsl` file, or the whole scene folder) travel with the task; a
worker writes them into a temporary folder and renders them there exactly as a local grade does,
in a process of its own killed at the timeout, and sends back the PNGs and the render log. The
reference renders on the farm too, so both sides of every comparison come from the same kind of
renderer. A reference given by scene name is the workers' own installed scene.
"""

from __future__ import annotations

import tempfile
from functools import partial
from pathlib import Path
from typing import Any

__all__ = ["FarmRenderer"]

ANSWER_MARGIN_S = 120.0  # beyond a task's own timeout: a lost worker or node is an error, not a hang
SHIPPED = "submission"  # the folder a task's files go to on the worker
PLACE = "<shipped>/"  # stands for that folder in the messages a worker sends back


def _files_of(source: str) -> tuple[dict[str, bytes], str]:
    """(files by relative path, what to load relative to them) for a scene file or folder; a scene
    name (not a path here) travels as the name alone."""
    path = Path(source)
    if path.is_file():
        return {path.name: path.read_bytes()}, path.name
    if path.is_dir():
        files = {
            f"{path.name}/{p.relative_to(path).as_posix()}": p.read_bytes()
            for p in sorted(path.rglob("*"))
            if p.is_file() and not p.name.startswith(".")
        }
        return files, path.name
    return {}, source


def _write_bytes(path: Path, data: bytes) -> None:
    path.write_bytes(data)


def _render_remote(
    files: dict[str, bytes], source: str, checks: list[Any], timeout: float
) -> tuple[str, str, dict[str, bytes], bytes]:
    """On a worker: (status, error, {check: png bytes}, log bytes) of rendering the shipped scene."""
    from .grade_render import render_isolated

    with tempfile.TemporaryDirectory(prefix="shaderlab-grade-") as tmp:
        shipped = Path(tmp) / SHIPPED
        for name, data in files.items():
            target = shipped / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        load = str(shipped / source) if files else source
        out = Path(tmp) / "out"
        status, error = render_isolated(load, checks, out, timeout)
        images = {c.name: (out / f"{c.name}.png").read_bytes() for c in checks if (out / f"{c.name}.png").is_file()}
        log = (out / "render.log").read_bytes() if (out / "render.log").is_file() else b""
        return status, error.replace(f"{shipped}/", PLACE), images, log


class FarmRenderer:
    """`render(source, checks, folder, timeout)` like `render_isolated`, on Ray workers of one CPU each."""

    def __init__(self, address: str):
        from ..jobs.farm import Farm

        self.farm = Farm(address)
        self.ray = self.farm.connect()
        self.task = self.ray.remote(num_cpus=1, max_retries=0)(_render_remote)
        self.workers = max(1, int(self.ray.cluster_resources().get("CPU", 1)))

    def render(self, source: str, checks: list[Any], folder: Path, timeout: float) -> tuple[str, str]:
        from ..base.files import atomic_write
        from ..base.paths import display_path

        files, load = _files_of(source)
        pending = self.task.remote(files, load, checks, timeout)
        try:
            status, error, images, log = self.ray.get(pending, timeout=timeout + ANSWER_MARGIN_S)
        except Exception as err:  # Ray's own errors (a worker or node lost, no answer in time)
            self.ray.cancel(pending, force=True)
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            return "failed", f"farm: {first}"
        if files:  # name the files where they are here, as a local grade does
            here = display_path(Path(source).parent)
            error = error.replace(PLACE, "" if here == "." else f"{here}/")
        folder.mkdir(parents=True, exist_ok=True)
        for check in checks:
            for stale in (folder / f"{check.name}.png", folder / f"{check.name}-diff.png"):
                stale.unlink(missing_ok=True)
        received: dict[str, bytes] = {f"{n}.png": d for n, d in images.items()}
        received["render.log"] = log
        for name, data in received.items():
            atomic_write(folder / name, partial(_write_bytes, data=data))
        return status, error

    def close(self) -> None:
        if self.ray is not None and self.ray.is_initialized():
            self.ray.shutdown()
