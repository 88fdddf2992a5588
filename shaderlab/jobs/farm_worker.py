"""A farm worker: one headless context that renders many tasks (runs of frames, groups of a
sweep's cells, gallery entries). `Farm` makes it a Ray actor at run time; nothing here imports
Ray until a worker starts."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import RenderError, ShaderlabError
from ..base.paths import data_dir as _ORIGINAL_DATA_DIR  # a worker points glsl/ and scenes/ at its bundle
from .bundles import localise_job, materialise, mirror
from .cells import render_cell
from .egl_devices import egl_device_for_cuda
from .farm_tasks import FrameTask

if TYPE_CHECKING:
    import numpy as np


class FarmWorker:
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

        ray_util: Any = ray.util  # Ray leaves get_node_ip_address unannotated
        if self.error is not None:
            raise RenderError(self.error)
        return dict(
            pid=os.getpid(),
            node=ray_util.get_node_ip_address(),
            renderer=self.ctx.info.get("GL_RENDERER", ""),
            device=self.device,
            threads=os.environ.get("LP_NUM_THREADS"),
        )

    def _bundle(self, bundle_id: str, refs: list[Any]) -> Path:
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

    def frames(self, job: str, bundle_id: str, refs: list[Any], spec: dict[str, Any], task: FrameTask) -> list[Any]:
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
                lab = Lab(*localise_job(spec["job"], root), ctx=self.ctx, watch=False)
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

    def cells(
        self, job: str, bundle_id: str, refs: list[Any], spec: dict[str, Any], cells: list[dict[str, Any]]
    ) -> list[Any]:

        root = self._bundle(bundle_id, refs)
        scene, options = localise_job(spec["job"], root)
        out: list[Any] = []
        for values in cells:
            try:
                out.append(render_cell(self.ctx, scene, options, values, spec["time"], spec["frames"]))
            except ShaderlabError as err:
                out.append(_failed(err))
        return out

    def entry(self, job: str, bundle_id: str, refs: list[Any], spec: dict[str, Any], item: dict[str, Any]) -> list[Any]:
        from ..lab.lab import Lab

        root = self._bundle(bundle_id, refs)
        try:
            with Lab(*localise_job(item["job"], root), ctx=self.ctx, watch=False) as lab:
                return [lab.step(item["frames"]).read("screen", "uint8")]
        except ShaderlabError as err:
            return [_failed(err)]

    def forget(self, job: str) -> None:
        lab = self.labs.pop(job, None)
        if lab is not None:
            lab.close()


def _write_out(spec: dict[str, Any], index: int, image: np.ndarray) -> np.ndarray | None:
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
