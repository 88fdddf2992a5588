"""The path tracer density_grid_path against the ray march density_grid it must equal at one bounce, for
a sun in each of the eight octants and a random camera each (off-axis: the camera looks at a point
away from the box's centre), and its progressive accumulation over frames.

Independent sources: density_grid's quadrature (checked against numpy in test_volumetric.py;
256 view and 64 light steps leave it converged to well under 0.1 % here), and the number of paths
requested (frames x samples_per_frame), which the alpha channel must count.

Tolerance: the mean absolute difference after 4x4-pixel binning at most 5 % of the mean bin. With
512 paths per pixel through pixel centres the fixed tracer leaves 1-2.5 % (Monte Carlo noise,
measured over these eight cases); an accumulation that starts over every frame keeps only the last
frame's 4 paths and leaves 9-14 % in the four octants where it happens.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from imaging import render

GRID = Path(__file__).resolve().parent.parent / "data" / "ms" / "grids" / "cumulus.npy"
SIZE = (48, 48)
MEDIUM = {"sigma_t": 6.0, "albedo": 0.9, "g": 0.7, "sun_irradiance": 2.0}
SAMPLES_PER_FRAME, FRAMES = 4, 128
BINNED_TOLERANCE = 0.05


def bin4(image):
    h, w = image.shape
    return image.reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def octant_cases():
    """Per octant: the sun (+-0.3, +-0.2, +-0.93) and a camera 3.6-4.6 units away in a random
    direction, looking at a random point within 0.35 of the centre, with a random fov."""
    rng = np.random.default_rng(7)
    cases = []
    for octant in range(8):
        signs = np.array([1.0 if octant & bit else -1.0 for bit in (1, 2, 4)])
        sun = signs * np.array([0.3, 0.2, 0.93])
        view = rng.normal(size=3)
        position = view / np.linalg.norm(view) * rng.uniform(3.6, 4.6)
        target = rng.uniform(-0.35, 0.35, 3)
        camera = [
            "position=" + ",".join(f"{v:.4f}" for v in position),
            "target=" + ",".join(f"{v:.4f}" for v in target),
            f"fov={rng.uniform(35.0, 45.0):.3f}",
        ]
        name = "sun" + "".join("+" if s > 0 else "-" for s in signs)
        cases.append(pytest.param(sun, camera, id=name))
    return cases


@pytest.mark.parametrize("sun,camera", octant_cases())
def test_one_bounce_path_tracer_matches_the_march_for_every_octant(ctx, sun, camera):
    sun_dir = ",".join(f"{v:.4f}" for v in sun)
    marched = render(
        ctx,
        "density_grid",
        size=SIZE,
        camera=camera,
        textures={"density": GRID},
        sets={**MEDIUM, "sun_dir": sun_dir, "view_steps": 256, "light_steps": 64, "ms_model": 0},
    ).read("radiance", "float32")[..., 0]
    traced = render(
        ctx,
        "density_grid_path",
        size=SIZE,
        camera=camera,
        textures={"density": GRID},
        frames=FRAMES,
        sets={
            **MEDIUM,
            "sun_dir": sun_dir,
            "max_bounces": 1,
            "samples_per_frame": SAMPLES_PER_FRAME,
            "pixel_jitter": "false",
        },
    ).read("radiance", "float32")
    reference, estimate = bin4(marched.astype("f8")), bin4(traced[..., 0].astype("f8"))
    assert reference.mean() > 0.0, "the camera misses the cloud"
    error = np.abs(estimate - reference).mean() / reference.mean()
    energy = estimate.sum() / reference.sum()
    print(f"sun {sun_dir}: energy ratio {energy:.4f}, binned error {error:.4f} (tolerance {BINNED_TOLERANCE})")
    assert error <= BINNED_TOLERANCE, (sun_dir, error)
    assert abs(energy - 1.0) <= BINNED_TOLERANCE / 2, (sun_dir, energy)
    # every frame's paths count: none restarts the mean, none is cut by the iteration budget
    np.testing.assert_array_equal(traced[..., 3], FRAMES * SAMPLES_PER_FRAME)


def test_accumulation_keeps_every_frame_for_sun_directions_that_round_unevenly(ctx):
    """The settings a frame is accumulated under are compared exactly, so they must be stored exactly:
    for many sun directions and cameras, every frame after the first adds to the mean."""
    rng = np.random.default_rng(11)
    for _ in range(12):
        sun = rng.normal(size=3)
        position = rng.normal(size=3)
        traced = render(
            ctx,
            "density_grid_path",
            size=(8, 8),
            camera=["position=" + ",".join(f"{v:.5f}" for v in 4.0 * position / np.linalg.norm(position))],
            textures={"density": GRID},
            frames=5,
            sets={**MEDIUM, "sun_dir": ",".join(f"{v:.5f}" for v in sun), "max_bounces": 1},
        ).read("radiance", "float32")
        np.testing.assert_array_equal(traced[..., 3], 5.0, err_msg=f"sun {sun}, camera {position}")
