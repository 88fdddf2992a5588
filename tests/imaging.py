"""Helpers for tests: render a scene headless, compare with a reference image."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REFERENCES = Path(__file__).resolve().parent / "references"
FAILURES = Path(__file__).resolve().parent / "_failures"


def render(ctx, scene, *, size=None, sets: dict[str, str] | None = None, preset=None,
           frames: int | None = None, time: float = 0.0, fps: float | None = None, textures=None,
           camera=None, defines=(), strict: bool = True):
    """Open a lab like `shaderlab render` would, run its frames, and return it (call .read(...) on it).

    sets/camera use command-line syntax: {"coverage": "0.5"}, ["position=0,0,4"].
    """
    import shaderlab

    cam = dict(item.split("=", 1) for item in (camera or []))
    lab = shaderlab.open(str(scene) if not isinstance(scene, shaderlab.Scene) else scene, size=size,
                         params={k: str(v) for k, v in (sets or {}).items()}, preset=preset,
                         textures=textures, camera=cam, defines=list(defines), time=time, fps=fps, ctx=ctx,
                         strict=strict)
    lab.step(frames or lab.scene.frames)
    return lab


def assert_image_reasonable(image: np.ndarray) -> None:
    """Not blank, not one colour, no NaN (vispy's check beside exact references)."""
    assert image.size > 0
    data = image.astype("f8")
    assert np.all(np.isfinite(data)), "image has NaN/inf"
    assert data[..., :3].std() > 1.0 if image.dtype == np.uint8 else data[..., :3].std() > 1e-3, \
        "image is a single colour"


def assert_matches_reference(image: np.ndarray, name: str, regen: bool, *, mean_tol: float,
                             max_tol: float = 255.0) -> None:
    """Compare an (h, w, 4) uint8 image with tests/references/NAME.png.

    mean_tol: allowed mean absolute difference over RGB in 0-255 units;
    max_tol: allowed largest single-channel difference.
    """
    from PIL import Image

    assert image.shape[0] <= 256 and image.shape[1] <= 256, "reference images are at most 256x256"
    path = REFERENCES / f"{name}.png"
    if regen:
        REFERENCES.mkdir(exist_ok=True)
        Image.fromarray(image, "RGBA").save(path, optimize=True)
        return
    if not path.is_file():
        pytest.skip(f"missing reference image {path} (run pytest --regen-references and look at it)")
    reference = np.asarray(Image.open(path).convert("RGBA"))
    assert reference.shape == image.shape, f"size {image.shape} differs from reference {reference.shape}"
    diff = np.abs(image[..., :3].astype("i2") - reference[..., :3].astype("i2"))
    mean, peak = float(diff.mean()), int(diff.max())
    if mean > mean_tol or peak > max_tol:
        FAILURES.mkdir(exist_ok=True)
        Image.fromarray(image, "RGBA").save(FAILURES / f"{name}-actual.png")
        Image.fromarray(reference, "RGBA").save(FAILURES / f"{name}-reference.png")
        amplified = np.clip(diff * 8, 0, 255).astype("u1")
        Image.fromarray(amplified, "RGB").save(FAILURES / f"{name}-diff.png")
        pytest.fail(f"{name}: mean difference {mean:.3f} (tolerance {mean_tol}), "
                    f"max {peak} (tolerance {max_tol}); images in {FAILURES}")
