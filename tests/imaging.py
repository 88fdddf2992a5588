"""Helpers for tests: render a scene headless, compare with a reference image."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REFERENCES = Path(__file__).resolve().parent / "references"
FAILURES = Path(__file__).resolve().parent / "_failures"


def render(
    ctx,
    scene,
    *,
    size=None,
    sets: dict[str, str] | None = None,
    preset=None,
    frames: int | None = None,
    time: float = 0.0,
    fps: float | None = None,
    textures=None,
    camera=None,
    defines=(),
    strict: bool = True,
):
    """Open a lab like `shaderlab render` would, run its frames, and return it (call .read(...) on it).

    sets/camera use command-line syntax: {"coverage": "0.5"}, ["position=0,0,4"].
    """
    import shaderlab

    cam = dict(item.split("=", 1) for item in (camera or []))
    lab = shaderlab.open(
        str(scene) if not isinstance(scene, shaderlab.Scene) else scene,
        size=size,
        params={k: str(v) for k, v in (sets or {}).items()},
        preset=preset,
        textures=textures,
        camera=cam,
        defines=list(defines),
        time=time,
        fps=fps,
        ctx=ctx,
        strict=strict,
    )
    lab.step(frames or lab.scene.frames)
    return lab


def assert_image_reasonable(image: np.ndarray) -> None:
    """Not blank, not one colour, no NaN (vispy's check beside exact references)."""
    assert image.size > 0
    data = image.astype("f8")
    assert np.all(np.isfinite(data)), "image has NaN/inf"
    assert data[..., :3].std() > 1.0 if image.dtype == np.uint8 else data[..., :3].std() > 1e-3, (
        "image is a single colour"
    )


# Reference policy (docs/testing.md): tests/references/RENDERER.txt names the GL_RENDERER that made
# the references. On that renderer a render must match exactly up to REFERENCE_RENDERER_MAX levels
# (float rounding inside the driver is deterministic, so anything larger is a real change). On any
# other renderer the test's own stated tolerance applies: drivers differ in transcendental
# precision, texture filtering weights and float contraction, which moves soft cloud edges by a
# few levels. A missing reference fails when the environment variable CI is set (a skip there would
# hide it) and is a skip naming the path elsewhere.
RENDERER_FILE = REFERENCES / "RENDERER.txt"
REFERENCE_RENDERER_MAX = 1
REGEN_SUMMARY = FAILURES / "regen-summary.md"
current_renderer: str | None = None  # set by the ctx fixture in conftest.py
regen_records: list[str] = []  # one line per regenerated reference, written by conftest at the end


def reference_renderer() -> str | None:
    return RENDERER_FILE.read_text().strip() if RENDERER_FILE.is_file() else None


def reference_tolerance(mean_tol: float, max_tol: float, renderer: str | None = None) -> tuple[float, float, str]:
    """(mean, max, why) tolerance for a comparison on `renderer` (default: the test context's)."""
    renderer = renderer if renderer is not None else current_renderer
    made_by = reference_renderer()
    if renderer is not None and renderer == made_by:
        return (
            float(REFERENCE_RENDERER_MAX),
            float(REFERENCE_RENDERER_MAX),
            f"same renderer as the references ({made_by})",
        )
    return (
        mean_tol,
        max_tol,
        (f"renderer {renderer!r} differs from the references' {made_by!r}: the test's stated cross-driver tolerance"),
    )


def _record_regen(name: str, image: np.ndarray, path: Path) -> None:
    from PIL import Image

    if not path.is_file():
        regen_records.append(f"| {name} | new | - | - | - |")
        return
    old = np.asarray(Image.open(path).convert("RGBA"))
    if old.shape != image.shape:
        regen_records.append(
            f"| {name} | size {old.shape[1]}x{old.shape[0]} -> {image.shape[1]}x{image.shape[0]} | - | - | - |"
        )
        return
    diff = np.abs(image[..., :3].astype("i2") - old[..., :3].astype("i2"))
    changed = float((diff.max(axis=-1) > 0).mean())
    status = "unchanged" if not diff.any() else "CHANGED"
    regen_records.append(f"| {name} | {status} | {diff.mean():.3f} | {int(diff.max())} | {100 * changed:.2f} % |")


def write_regen_summary() -> Path | None:
    """Write the diff summary of a --regen-references run for the reviewer; None when nothing was regenerated."""
    if not regen_records:
        return None
    FAILURES.mkdir(exist_ok=True)
    lines = [
        "# Regenerated references",
        "",
        f"renderer: {current_renderer}",
        "",
        "Look at every CHANGED image before committing it.",
        "",
        "| reference | status | mean diff | max diff | pixels changed |",
        "| --- | --- | --- | --- | --- |",
        *regen_records,
        "",
    ]
    REGEN_SUMMARY.write_text("\n".join(lines))
    return REGEN_SUMMARY


def assert_matches_reference(
    image: np.ndarray, name: str, regen: bool, *, mean_tol: float, max_tol: float = 255.0
) -> None:
    """Compare an (h, w, 4) uint8 image with tests/references/NAME.png.

    mean_tol: allowed mean absolute difference over RGB in 0-255 units on a renderer other than the
    one that made the references; max_tol: allowed largest single-channel difference there. On the
    reference renderer both are REFERENCE_RENDERER_MAX.
    """
    from PIL import Image

    assert image.shape[0] <= 256 and image.shape[1] <= 256, "reference images are at most 256x256"
    path = REFERENCES / f"{name}.png"
    if regen:
        REFERENCES.mkdir(exist_ok=True)
        _record_regen(name, image, path)
        Image.fromarray(image, "RGBA").save(path, optimize=True)
        if current_renderer is not None:
            RENDERER_FILE.write_text(current_renderer + "\n")
        return
    if not path.is_file():
        message = f"missing reference image {path} (run pytest --regen-references and look at it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    reference = np.asarray(Image.open(path).convert("RGBA"))
    assert reference.shape == image.shape, f"size {image.shape} differs from reference {reference.shape}"
    mean_tol, max_tol, why = reference_tolerance(mean_tol, max_tol)
    diff = np.abs(image[..., :3].astype("i2") - reference[..., :3].astype("i2"))
    mean, peak = float(diff.mean()), int(diff.max())
    if mean > mean_tol or peak > max_tol:
        FAILURES.mkdir(exist_ok=True)
        Image.fromarray(image, "RGBA").save(FAILURES / f"{name}-actual.png")
        Image.fromarray(reference, "RGBA").save(FAILURES / f"{name}-reference.png")
        amplified = np.clip(diff * 8, 0, 255).astype("u1")
        Image.fromarray(amplified, "RGB").save(FAILURES / f"{name}-diff.png")
        pytest.fail(
            f"{name}: mean difference {mean:.3f} (tolerance {mean_tol}), "
            f"max {peak} (tolerance {max_tol}; {why}); images in {FAILURES}"
        )


def case_sets(params, **extra):
    """A Mitsuba reference case's medium and sun (tests/data/*/CASE.json) as the volume scenes'
    --set values, plus `extra`."""
    sets = {
        "sigma_t": params["sigma_t"],
        "albedo": params["albedo"],
        "g": params["g"],
        "sun_dir": ",".join(map(str, params["sun_dir"])),
        "sun_irradiance": params["sun_irradiance"],
    }
    return {**sets, **extra}
