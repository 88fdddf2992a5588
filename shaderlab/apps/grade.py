"""`shaderlab grade`: a folder of submissions rendered and measured against a reference scene.

Each submission (a `.glsl` file, or a scene folder) renders every check of a rubric (a size, a
time, parameter values) in a process of its own, killed when it runs past the timeout, so a
shader that does not compile, crashes the driver or loops forever is one row of the grades with
its error, never the end of the run. The reference renders the same way first. Each check passes
when the submission's PSNR (dB, over RGB) or SSIM against the reference's image reaches the
check's minimum, and earns its points.

A submission's status: `ok` (every check passed), `failed` (a check below its minimum, or an
error other than a compile error), `compile_error`, `timeout`, `empty` (an empty file or folder).
"""

from __future__ import annotations

import math
import re
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..base.errors import RenderError, SceneError, UsageError
from .grade_render import render_isolated

__all__ = ["Check", "Measure", "Grade", "load_rubric", "default_checks", "find_submissions", "grade", "STATUSES"]

STATUSES = ("ok", "failed", "compile_error", "timeout", "empty")
DEFAULT_TIMEOUT = 30.0
DEFAULT_MIN_PSNR = 30.0
CHECK_KEYS = ("name", "size", "time", "frames", "params", "min_psnr", "min_ssim", "points")
SSIM_WINDOW = 11  # SSIM's Gaussian window: images must be at least this wide and tall
NAME_PATTERN = r"[A-Za-z0-9_-]+"


@dataclass(frozen=True)
class Check:
    """One rendering of both scenes, compared: passes at `min_psnr` dB or `min_ssim` (each given must hold)."""

    name: str
    size: tuple[int, int]
    time: float = 0.0
    frames: int | None = None
    params: dict[str, Any] = field(default_factory=dict)
    min_psnr: float | None = None
    min_ssim: float | None = None
    points: float = 1.0


@dataclass
class Measure:
    """A submission's image against the reference's for one check."""

    check: Check
    psnr: float
    ssim: float | None
    passed: bool


@dataclass
class Grade:
    submission: str
    status: str
    points: float
    max_points: float
    error: str = ""
    measures: dict[str, Measure] = field(default_factory=dict)
    images: str = ""  # the folder (relative to the output folder) with its renders and diffs


# ------------------------------------------------------------------ the rubric


def _number(value: Any, where: str, low: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"{where}: expected a number, found {value!r}")
    if low is not None and value < low:
        raise SceneError(f"{where}: expected a number of at least {low:g}, found {value!r}")
    return float(value)


def _size(value: Any, where: str) -> tuple[int, int]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 4096 for v in value)
    ):
        raise SceneError(f"{where}: expected [width, height], whole numbers from 1 to 4096, found {value!r}")
    return value[0], value[1]


def _check(entry: Any, where: str, default_size: tuple[int, int], declared: dict[str, Any]) -> Check:
    from ..base.errors import closest

    if not isinstance(entry, dict):
        raise SceneError(f"{where}: expected a table ([[checks]]), found {entry!r}")
    name = entry.get("name")
    if not isinstance(name, str) or not re.fullmatch(NAME_PATTERN, name):
        raise SceneError(f"{where}.name: expected a name of letters, digits, '_' or '-', found {name!r}")
    where = f"{where} ({name})"
    for key in entry:
        if key not in CHECK_KEYS:
            raise SceneError(
                f"{where}: unknown key '{key}'{closest(key, CHECK_KEYS)}; expected: {', '.join(CHECK_KEYS)}"
            )
    size = _size(entry["size"], f"{where}.size") if "size" in entry else default_size
    frames = entry.get("frames")
    if frames is not None and (isinstance(frames, bool) or not isinstance(frames, int) or frames < 1):
        raise SceneError(f"{where}.frames: expected a whole number of at least 1, found {frames!r}")
    params = entry.get("params", {})
    if not isinstance(params, dict):
        raise SceneError(f"{where}.params: expected a table of parameter values, found {params!r}")
    for param in params:
        if param not in declared:
            raise SceneError(
                f"{where}.params: the reference declares no parameter '{param}'{closest(param, declared)}; "
                f"it declares: {', '.join(sorted(declared)) or '(none)'}"
            )
    min_psnr = _number(entry["min_psnr"], f"{where}.min_psnr") if "min_psnr" in entry else None
    min_ssim = _number(entry["min_ssim"], f"{where}.min_ssim") if "min_ssim" in entry else None
    if min_psnr is None and min_ssim is None:
        raise SceneError(f"{where}: give min_psnr (dB) or min_ssim (0 to 1), the least a passing submission reaches")
    if min_ssim is not None and min(size) < SSIM_WINDOW:
        raise SceneError(f"{where}: min_ssim needs a size of at least {SSIM_WINDOW}x{SSIM_WINDOW}, found {size}")
    return Check(
        name=name,
        size=size,
        time=_number(entry.get("time", 0.0), f"{where}.time"),
        frames=frames,
        params=dict(params),
        min_psnr=min_psnr,
        min_ssim=min_ssim,
        points=_number(entry.get("points", 1), f"{where}.points", low=0.0),
    )


def load_rubric(path: str | Path, reference: Any) -> list[Check]:
    """The `[[checks]]` of a TOML rubric, checked against the reference `Scene` (its size is the
    default size, its parameters the ones a check may set)."""
    import tomllib

    from ..base.paths import display_path

    path = Path(path)
    shown = display_path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SceneError(f"{shown}: rubric not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(f"{shown}: cannot read the rubric: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{shown}: not valid TOML: {err}") from None
    unknown = sorted(set(data) - {"checks"})
    if unknown:
        raise SceneError(f"{shown}: unknown key '{unknown[0]}'; a rubric holds [[checks]] tables only")
    entries = data.get("checks")
    if not isinstance(entries, list) or not entries:
        raise SceneError(f"{shown}: no [[checks]]; each check has a name, min_psnr or min_ssim, and points")
    default_size = (int(reference.size[0]), int(reference.size[1]))
    checks = [_check(e, f"{shown}: checks[{i}]", default_size, reference.params) for i, e in enumerate(entries)]
    names = [c.name for c in checks]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SceneError(f"{shown}: the check name '{twice[0]}' is used twice; each check needs its own")
    return checks


def default_checks(reference: Any) -> list[Check]:
    """Without a rubric: the reference's size at time 0, at least 30 dB, one point."""
    size = (int(reference.size[0]), int(reference.size[1]))
    return [Check(name="image", size=size, min_psnr=DEFAULT_MIN_PSNR)]


# ------------------------------------------------------------------ submissions


def find_submissions(folder: Path) -> list[Path]:
    """The `.glsl` files and the folders in `folder`, by name (hidden ones left out)."""
    if not folder.is_dir():
        raise UsageError(f"grade: {folder} is not a folder of submissions (.glsl files or scene folders)")
    found = [p for p in sorted(folder.iterdir()) if not p.name.startswith(".")]
    submissions = [p for p in found if p.is_dir() or p.suffix.lower() == ".glsl"]
    if not submissions:
        raise UsageError(f"grade: no submissions in {folder}: expected .glsl files or scene folders")
    return submissions


def _scene_of(path: Path) -> tuple[str | None, str, str]:
    """(what to load, status, error): a submission's scene, or why there is none to render."""
    if path.is_file():
        if not path.read_text(encoding="utf-8", errors="replace").strip():
            return None, "empty", "the file is empty"
        return str(path), "", ""
    files = [p for p in path.rglob("*") if p.is_file() and not p.name.startswith(".")]
    if not files or all(not p.read_bytes().strip() for p in files):
        return None, "empty", "the folder has no files, or only empty ones"
    tomls = [path / f"{path.name}.toml", path / "scene.toml"]
    if any(t.is_file() for t in tomls):
        return str(path), "", ""
    shaders = sorted(path.glob("*.glsl"))
    if len(shaders) == 1:
        return str(shaders[0]), "", ""
    return None, "failed", f"no {path.name}.toml or scene.toml, and not a single .glsl file, in the folder"


def _slug(name: str, taken: set[str]) -> str:
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "submission"
    unique, n = slug, 2
    while unique in taken:
        unique, n = f"{slug}-{n}", n + 1
    taken.add(unique)
    return unique


def _measure(check: Check, reference_png: Path, image_png: Path, diff_png: Path) -> Measure:
    from ..outputs.files import write_png
    from .compare import difference_image, psnr, read_image, ssim

    reference, image = read_image(reference_png), read_image(image_png)
    if reference.shape != image.shape:
        raise RenderError(f"{image_png.name}: {image.shape[1]}x{image.shape[0]}, not the check's size")
    value = psnr(reference, image)
    similarity = ssim(reference, image) if min(check.size) >= SSIM_WINDOW else None
    write_png(diff_png, difference_image(reference, image, 255.0))
    passed = (check.min_psnr is None or value >= check.min_psnr) and (
        check.min_ssim is None or (similarity is not None and similarity >= check.min_ssim)
    )
    return Measure(check, value, similarity, passed)


def _below(measure: Measure) -> str:
    check = measure.check
    parts = []
    if check.min_psnr is not None and measure.psnr < check.min_psnr:
        parts.append(f"PSNR {measure.psnr:.2f} dB < {check.min_psnr:g}")
    if check.min_ssim is not None and (measure.ssim or 0.0) < check.min_ssim:
        parts.append(f"SSIM {measure.ssim or 0.0:.4f} < {check.min_ssim:g}")
    return f"{check.name}: {', '.join(parts)}"


def _grade_one(path: Path, slug: str, checks: list[Check], out_dir: Path, timeout: float, render: Any) -> Grade:
    max_points = sum(c.points for c in checks)
    source, status, error = _scene_of(path)
    grade = Grade(path.name, status, 0.0, max_points, error, images=f"submissions/{slug}")
    if source is None:
        return grade
    folder = out_dir / grade.images
    grade.status, grade.error = render(source, checks, folder, timeout)
    if grade.status != "ok":
        return grade
    for check in checks:
        png = folder / f"{check.name}.png"
        grade.measures[check.name] = _measure(
            check, out_dir / "reference" / png.name, png, folder / f"{check.name}-diff.png"
        )
    grade.points = sum(m.check.points for m in grade.measures.values() if m.passed)
    below = [_below(m) for m in grade.measures.values() if not m.passed]
    if below:
        grade.status, grade.error = "failed", "; ".join(below)
    return grade


def grade(
    submissions: str | Path,
    reference: str,
    out_dir: str | Path,
    *,
    rubric: str | Path | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    jobs: int = 1,
    farm: str | None = None,
    log: Any = None,
) -> list[Grade]:
    """Grade every submission in a folder against `reference` (a scene name or path), writing the
    renders, diffs, `grades.csv` and `index.html` into `out_dir`; returns the grades by name.

    `jobs`: submissions graded at a time; `farm`: a Ray farm address ("ray", "HOST:PORT",
    "ray://HOST:PORT") whose workers render instead of local processes (at least one submission
    per CPU of the cluster at a time)."""
    from ..scene.loaders import load_scene
    from .grade_report import write_csv, write_html

    log = log or (lambda line: print(line, file=sys.stderr))
    if timeout <= 0 or jobs < 1:
        raise UsageError(f"grade: the timeout ({timeout:g} s) and jobs ({jobs}) must be above 0")
    paths = find_submissions(Path(submissions))
    reference_scene = load_scene(reference)
    checks = load_rubric(rubric, reference_scene) if rubric is not None else default_checks(reference_scene)
    renderer = None
    render: Any = render_isolated
    if farm is not None:
        from .grade_farm import FarmRenderer

        renderer = FarmRenderer(farm)
        render, jobs = renderer.render, max(jobs, renderer.workers)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        # the reference is the teacher's own: a slow machine, not a runaway shader, is why it would be late
        status, error = render(reference, checks, out / "reference", max(timeout, DEFAULT_TIMEOUT))
        if status != "ok":
            raise RenderError(f"the reference {reference} did not render ({status}): {error}")
        taken: set[str] = set()
        slugs = [_slug(p.name, taken) for p in paths]

        def one(pair: tuple[Path, str]) -> Grade:
            result = _grade_one(pair[0], pair[1], checks, out, timeout, render)
            log(f"{result.submission}: {result.status}, {result.points:g}/{result.max_points:g} points")
            return result

        with ThreadPoolExecutor(max_workers=jobs) as pool:  # each thread waits on one render
            grades = list(pool.map(one, zip(paths, slugs, strict=True)))
    finally:
        if renderer is not None:
            renderer.close()
    write_csv(out / "grades.csv", grades, checks)
    write_html(out / "index.html", grades, checks, reference)
    return grades
