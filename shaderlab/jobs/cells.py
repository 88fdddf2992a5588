"""Units of work every runner shares: one cell of a sweep rendered on a context, and the files a
lab read (what a worker must be sent)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..lab.lab import Lab
from ..lab.options import RenderOptions

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["render_cell", "lab_files", "TIME"]

TIME = "time"  # the sweep axis that varies the clock rather than a parameter


def lab_files(lab: Lab) -> set[Path]:
    """Every file a lab read: its plan's dependencies and the scene file with the files it extends."""
    scene = lab.scene
    files = set(lab.dependencies)
    for p in (scene.path, *scene.bases):
        if p not in scene.sources and Path(p).is_file():
            files.add(Path(p).resolve())
    return files


def render_cell(
    ctx: Any, scene: Any, options: RenderOptions, values: dict[str, Any], time: float, frames: int | None
) -> np.ndarray:
    """One sweep cell: the scene with `values` over the options' parameters (the axis "time" sets
    the clock unless the scene has a parameter of that name), rendered on `ctx`."""
    values = dict(values)
    if TIME in values and not (hasattr(scene, "params") and TIME in scene.params):
        time = values.pop(TIME)
    params = {**options.params, **values}  # exact values: the --set text of a vector would round them
    with Lab(scene, replace(options, params=params, time=time), ctx=ctx, watch=False) as lab:
        return lab.step(frames or lab.scene.frames).read("screen", "uint8")
