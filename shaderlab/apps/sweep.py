"""`shaderlab sweep`: render a grid of parameter combinations into one labelled contact sheet.

`--vary NAME=A:B:N` gives N evenly spaced values from A to B (both included;
vectors interpolate per component: `sun=0,1,0:1,1,0:3`); `--vary NAME=V1,V2`
lists values (vectors: separated by `;`). The first --vary runs along the
columns, the others (all combinations) down the rows, as in the paper's
coverage and phase figures (Fig. 17/18). Each cell is a fresh render of its own,
so stateful scenes start from frame 0 in every cell. `--jobs N` renders cells
in N spawned processes, each with its own headless EGL context.
"""

from __future__ import annotations

import itertools
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ..base.errors import UsageError, closest
from ..jobs.cells import lab_files, render_cell
from ..jobs.pool import run_in_processes
from ..lab.options import RenderOptions, portable_scene, scene_and_options
from ..scene.model import Param, Scene

if TYPE_CHECKING:
    from PIL import Image, ImageFont

    from ..jobs.farm import Farm

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Vary", "parse_vary", "resolve_vary", "Sweep", "plan_sweep", "render_cells", "contact_sheet", "run_sweep"]

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
TIME = "time"
"""`--vary time=A:B:N`: cells at different frame times (unless the scene has a parameter of that name)."""


@dataclass(frozen=True)
class Vary:
    name: str
    text: str  # what follows NAME=


def parse_vary(text: str) -> Vary:
    """The command-line form only (NAME=...); the values are checked against the scene by `resolve_vary`."""
    name, eq, rest = text.partition("=")
    if not eq or not re.fullmatch(r"[A-Za-z_]\w*", name.strip()) or not rest.strip():
        raise UsageError(
            f"--vary {text}: expected NAME=START:STOP:COUNT or NAME=V1,V2,... "
            "(for example coverage=0.3:0.8:4 or g=0.2,0.6,0.85)"
        )
    return Vary(name.strip(), rest.strip())


def resolve_vary(scene: Scene, vary: Vary) -> list[Any]:
    """The values of one --vary, each checked by the parameter (type and range)."""
    where = f"--vary {vary.name}={vary.text}"
    param = scene.params.get(vary.name)
    if param is None and vary.name == TIME:
        from ..scene.model import Param

        param = Param(TIME, "float", 0.0)  # the frame time in seconds: a filmstrip of an animated scene
    if param is None:
        declared = ", ".join(scene.params) or "(none)"
        raise UsageError(
            f"{where}: scene '{scene.name}' declares no parameter '{vary.name}'"
            f"{closest(vary.name, scene.params)}; it declares: {declared}"
        )
    parts = vary.text.split(":")
    if len(parts) == 3 and param.type != "bool":
        start, stop, count = parts
        if not re.fullmatch(r"\s*\d+\s*", count) or int(count) < 1:
            raise UsageError(
                f"{where}: COUNT in START:STOP:COUNT must be a whole number of at least 1, found '{count}'"
            )
        a = np.array(_numbers(start, param, where))
        b = np.array(_numbers(stop, param, where))
        n = int(count)
        steps = [a + (b - a) * (k / (n - 1) if n > 1 else 0.0) for k in range(n)]
        texts = [",".join(repr(float(v)) for v in step) for step in steps]
        if param.type == "int":
            if any(float(s[0]) != round(float(s[0])) for s in steps):
                raise UsageError(
                    f"{where}: '{vary.name}' is an int and {start}:{stop}:{count} gives "
                    "values that are not whole numbers"
                )
            texts = [str(int(round(float(s[0])))) for s in steps]
    elif len(parts) == 1:
        texts = [t for t in re.split(";" if param.components > 1 else ",", vary.text)]
    else:
        raise UsageError(f"{where}: expected START:STOP:COUNT or a list of values")
    values = [param.parse(t, where) for t in texts]
    if not values:
        raise UsageError(f"{where}: no values")
    return values


def _numbers(text: str, param: Param, where: str) -> list[float]:
    items = text.split(",")
    if len(items) != param.components or not all(re.fullmatch(rf"\s*{_NUMBER}\s*", t) for t in items):
        raise UsageError(
            f"{where}: '{text}' is not {param.components} number(s) for the {param.type} parameter '{param.name}'"
        )
    return [float(t) for t in items]


@dataclass
class Sweep:
    scene: Any
    columns: tuple[str, list[Any]]  # the first --vary
    rows: list[tuple[str, list[Any]]]  # the other --vary options (combined)
    cells: list[list[dict[str, Any]]]  # cells[row][column]: the values set in that cell

    def label(self, values: dict[str, Any], names: list[str]) -> str:
        return ", ".join(f"{n} = {_short(values[n])}" for n in names)


def _short(value: Any) -> str:
    """A value as a label: three significant digits are what a contact sheet can show."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_short(v) for v in value) + ")"
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def plan_sweep(scene: Scene, varies: list[Vary]) -> Sweep:
    if not varies:
        raise UsageError("sweep: give at least one --vary NAME=...")
    names = [v.name for v in varies]
    if len(set(names)) != len(names):
        raise UsageError(f"sweep: a parameter is varied twice: {', '.join(names)}")
    resolved = [(v.name, resolve_vary(scene, v)) for v in varies]
    columns, rows = resolved[0], resolved[1:]
    row_combos = list(itertools.product(*[vals for _, vals in rows])) if rows else [()]
    cells = [
        [{columns[0]: c, **{rows[k][0]: combo[k] for k in range(len(rows))}} for c in columns[1]]
        for combo in row_combos
    ]
    return Sweep(scene, columns, rows, cells)


# ------------------------------------------------------------------ rendering


_worker: dict[str, Any] = {}


def _worker_init() -> None:
    from ..lab.lab import headless

    _worker["ctx"] = headless()


def _worker_cell(job: tuple[Scene, RenderOptions, dict[str, Any], float, int | None]) -> np.ndarray:
    scene, options, values, time, frames = job
    return render_cell(_worker["ctx"], scene, options, values, time, frames)


def render_cells(
    options: RenderOptions | dict[str, Any],
    sweep: Sweep,
    *,
    scene: Scene | None = None,
    time: float = 0.0,
    frames: int | None = None,
    jobs: int = 1,
    ctx: Any = None,
    progress: bool | None = None,
    farm: Farm | None = None,
) -> list[list[np.ndarray]]:
    """Every cell's screen image, rows then columns; in `jobs` spawned processes when jobs > 1, on
    Ray workers with `farm` (a `shaderlab._farm.Farm`; the programs compile here first).
    `options`: a RenderOptions (with `scene`), or `shaderlab.open`'s keywords holding "scene"."""
    from ..jobs.progress import Progress

    scene, options = scene_and_options(options, scene)
    flat = [values for row in sweep.cells for values in row]
    bar = Progress(len(flat), "sweep", progress and farm is None)
    images: list[np.ndarray | None] = [None] * len(flat)
    if farm is not None:
        from ..lab.lab import Lab, headless

        with Lab(scene, options.replace(time=time), ctx=ctx or headless(), watch=False) as lab:  # compile errors here
            files = lab_files(lab)
        for i, image in farm.cells(scene, options, flat, files, time, frames):
            images[i] = image
    elif jobs > 1 and len(flat) > 1:
        portable = portable_scene(scene)
        work = ((portable, options, values, time, frames) for values in flat)
        for i, image in enumerate(run_in_processes(_worker_init, (), _worker_cell, work, min(jobs, len(flat)))):
            images[i] = image
            bar.update(i + 1)
    else:
        from ..lab.lab import headless

        ctx = ctx or headless()
        for i, values in enumerate(flat):
            images[i] = render_cell(ctx, scene, options, values, time, frames)
            bar.update(i + 1)
    rendered = cast("list[np.ndarray]", images)  # every cell has its image by now
    width = len(sweep.cells[0])
    return [rendered[r * width : (r + 1) * width] for r in range(len(sweep.cells))]


# ------------------------------------------------------------------ the sheet


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError, ImportError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def contact_sheet(
    sweep: Sweep, images: list[list[np.ndarray]], gap: int = 6, font_size: int = 13
) -> tuple[Image.Image, list[list[tuple[int, int, int, int]]]]:
    """The labelled grid as a PIL RGB image, and each cell's box (left, top, width, height)."""
    from PIL import Image, ImageDraw

    font = _font(font_size)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))

    def text_size(text: str) -> tuple[int, int]:
        left, top, right, bottom = probe.textbbox((0, 0), text, font=font)
        # Pillow types the box as floats; its fonts measure whole pixels
        return cast(int, right - left), cast(int, bottom - top)

    cell_h, cell_w = images[0][0].shape[:2]
    col_name = sweep.columns[0]
    row_names = [name for name, _ in sweep.rows]
    col_labels = [sweep.label(v, [col_name]) for v in sweep.cells[0]]
    row_labels = [sweep.label(row[0], row_names) for row in sweep.cells] if row_names else [""]
    title = sweep.scene.title + (
        f"   (columns: {col_name}; rows: {', '.join(row_names)})" if row_names else f"   (columns: {col_name})"
    )
    line_h = max(text_size("Ag=0.9")[1], font_size) + 4
    left_w = (max(text_size(t)[0] for t in row_labels) + 2 * gap) if row_names else gap
    top_h = 2 * line_h + gap
    cols, rows = len(sweep.cells[0]), len(sweep.cells)
    pitch = max(cell_w, max(text_size(t)[0] for t in col_labels)) + gap  # labels never overlap
    width = max(left_w + cols * pitch, text_size(title)[0] + 2 * gap)
    height = top_h + rows * (cell_h + gap)
    sheet = Image.new("RGB", (width, height), (245, 245, 245))
    draw = ImageDraw.Draw(sheet)
    ink = (20, 20, 20)
    draw.text((gap, 2), title, fill=ink, font=font)
    boxes = []
    for r in range(rows):
        y = top_h + r * (cell_h + gap)
        if row_names:
            tw, th = text_size(row_labels[r])
            draw.text((left_w - gap - tw, y + (cell_h - th) // 2), row_labels[r], fill=ink, font=font)
        box_row = []
        for c in range(cols):
            x = left_w + c * pitch + (pitch - gap - cell_w) // 2
            if r == 0:
                tw, _ = text_size(col_labels[c])
                draw.text((x + (cell_w - tw) // 2, line_h + 2), col_labels[c], fill=ink, font=font)
            sheet.paste(Image.fromarray(np.ascontiguousarray(images[r][c][..., :3]), "RGB"), (x, y))
            box_row.append((x, y, cell_w, cell_h))
        boxes.append(box_row)
    return sheet, boxes


def run_sweep(
    options: RenderOptions | dict[str, Any],
    varies: list[Vary],
    output: Path,
    *,
    scene: Scene | None = None,
    time: float = 0.0,
    frames: int | None = None,
    jobs: int = 1,
    progress: bool | None = None,
    warmup: int = 0,
    farm: Farm | None = None,
    quiet: bool = False,
) -> tuple[Sweep, list[list[tuple[int, int, int, int]]]]:
    """Plan, render and write the sheet; return (sweep, boxes). `warmup`: frames each cell runs
    before its `frames` (a stateful scene's history settling); `farm`: render the cells on Ray."""
    from ..base.errors import RenderError
    from ..base.files import atomic_write
    from ..scene.loaders import load_scene

    source, options = scene_and_options(options, scene)
    scene = source
    if not hasattr(scene, "params"):
        scene = load_scene(scene, options.include_dirs)
    sweep = plan_sweep(scene, varies)
    n = sum(len(r) for r in sweep.cells)
    if n > 400:
        raise UsageError(f"sweep: {n} cells is too many for one sheet (at most 400)")
    if warmup:
        frames = (frames or scene.frames) + warmup
    images = render_cells(
        options, sweep, scene=source, time=time, frames=frames, jobs=jobs, progress=progress, farm=farm
    )
    sheet, boxes = contact_sheet(sweep, images)
    fmt = "JPEG" if output.suffix.lower() in (".jpg", ".jpeg") else "PNG"
    try:
        atomic_write(output, lambda tmp: sheet.save(tmp, format=fmt))
    except OSError as err:
        raise RenderError(f"cannot write {output}: {err.strerror or err}") from None
    if not quiet:
        print(f"wrote {output}: {len(sweep.cells)} row(s) x {len(sweep.cells[0])} column(s)", file=sys.stderr)
    return sweep, boxes
