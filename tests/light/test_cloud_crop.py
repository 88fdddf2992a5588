"""The cloudscape's path tracer at cloud scale against Mitsuba 3: a crop of volumetric_clouds'
density (default preset, 16 x 2.5 x 16 km baked into 256x64x256 texels: optical depths up to 156
through it) rendered by density_grid_path, whose delta and ratio tracking through a majorant grid
(lib/path_volume.glsl) are those volumetric_clouds_path traces the layer with, every order of
scattering at the clouds' albedo 0.98.

Independent source: Mitsuba volpath renders of the same grid made by tools/cloud_crop.py
(tests/data/light/cloud_crop.npz, two sampler seeds of 512 samples per pixel). The grid is baked
again here through the GL pipeline (deterministic from the scene's noise seed); its sum and largest
optical depth must be those the reference was made from.

Tolerance, as tests/light/test_path_orders_mitsuba.py: with R0, R1 the Mitsuba seeds and P0, P1 two
path-tracer seeds, s^2 = ((R0 - R1) / 2)^2 + ((P0 - P1) / 2)^2 per 4x4-pixel bin estimates the
variance of the difference of the means. Energy within 4 standard deviations of the total plus 1 %;
mean absolute binned difference within 1.5 mean(s) plus 1 % of the mean bin.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from imaging import case_sets, render

TESTS = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(TESTS.parent / "tools"))
DATA = TESTS / "data" / "light" / "cloud_crop.npz"
SAMPLES_PER_FRAME, FRAMES = 4, 16


def bin4(image):
    h, w = image.shape
    return image.reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


@pytest.fixture(scope="module")
def case():
    if not DATA.is_file():
        pytest.skip(f"missing Mitsuba reference {DATA} (run tools/cloud_crop.py)")
    with np.load(DATA) as z:
        return json.loads(str(z["params"])), {k: z[k].astype("f8") for k in z.files if k != "params"}


@pytest.fixture(scope="module")
def crop_grid(ctx, case, tmp_path_factory):
    import cloud_crop

    params, _ = case
    grid = cloud_crop.bake_crop(ctx)
    assert list(grid.shape) == params["grid"][::-1]
    checks = cloud_crop.grid_checks(grid, params["sigma_t"])
    for key in ("sum", "along_z_max"):
        assert abs(checks[key] / params["checks"][key] - 1.0) < 0.01, (key, checks[key], params["checks"][key])
    path = tmp_path_factory.mktemp("crop") / "crop.npy"
    np.save(path, grid)
    return path


def path_traced(ctx, params, grid_path, size, seed):
    camera = params["camera"]
    lab = render(
        ctx,
        "density_grid_path",
        size=size,
        textures={"density": grid_path},
        frames=FRAMES,
        camera=[
            "position=" + ",".join(map(str, camera["position"])),
            "target=" + ",".join(map(str, camera["target"])),
            f"fov={camera['fov']}",
        ],
        sets=case_sets(
            params,
            box_size=",".join(map(str, params["box_size"])),
            samples_per_frame=SAMPLES_PER_FRAME,
            seed=seed,
        ),
    )
    return lab.read("radiance", "float32")


def test_path_tracer_matches_mitsuba_on_a_crop_of_the_cloud_layer(ctx, case, crop_grid):
    params, ref = case
    r0, r1 = ref["mitsuba_0"], ref["mitsuba_1"]
    size = (r0.shape[1], r0.shape[0])
    p0, p1 = (path_traced(ctx, params, crop_grid, size, seed) for seed in (0, 1))
    # every path counted: none cut by the iteration budget in the dense clouds
    np.testing.assert_array_equal(p0[..., 3], FRAMES * SAMPLES_PER_FRAME)
    b = [bin4(x) for x in (p0[..., 0].astype("f8"), p1[..., 0].astype("f8"), r0, r1)]
    s = np.sqrt(((b[0] - b[1]) / 2) ** 2 + ((b[2] - b[3]) / 2) ** 2)
    bp, br = (b[0] + b[1]) / 2, (b[2] + b[3]) / 2
    assert (br > 0.01 * br.max()).mean() > 0.3, "the crop's clouds should fill much of the frame"
    energy, energy_tol = bp.sum() / br.sum(), (4.0 * np.sqrt((s**2).sum()) + 0.01 * br.sum()) / br.sum()
    error, error_tol = np.abs(bp - br).mean() / br.mean(), (1.5 * s.mean() + 0.01 * br.mean()) / br.mean()
    detail = f"energy ratio {energy:.4f} (tolerance +-{energy_tol:.4f}), binned error {error:.4f} (tolerance {error_tol:.4f})"
    print(detail)
    assert abs(energy - 1.0) <= energy_tol, detail
    assert error <= error_tol, detail
