"""The path tracer density_grid_path against Mitsuba 3 order by order of scattering, for two suns in
octants the older Mitsuba cases leave out: behind the cloud to the right and above (+x, +y, -z), and
in front, to the left and below (-x, -y, +z).

Independent source: Mitsuba volpath renders made by tools/mitsuba_reference.py (tests/data/light/,
ORDER_CASES there): with max_depth N + 1 (at most N scattering events, max_bounces N here) for
N = 1, 2, 4, and with every order; two sampler seeds each.

Tolerance, as in test_multiple_scattering.py: with R0, R1 the Mitsuba seeds and P0, P1 two
path-tracer seeds, s^2 = ((R0 - R1) / 2)^2 + ((P0 - P1) / 2)^2 per 4x4-pixel bin estimates the
variance of the difference of the means. Energies agree within 4 standard deviations of the total
plus 1 %; the mean absolute binned difference is within 1.5 mean(s) plus 1 % of the mean bin
(about 1.7x the noise for Gaussian noise; a bias of a few per cent fails it).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from imaging import case_sets, render

TESTS = Path(__file__).resolve().parent.parent
ORDER_DATA = TESTS / "data" / "light"
GRIDS = TESTS / "data" / "ms" / "grids"
SIZE = (48, 48)
CAMERA = ["position=0,0,4", "target=0,0,0", "fov=40"]
CASES = ["puffs_backlit_right", "cumulus_from_below_left"]
ORDERS = {"1": 1, "2": 2, "4": 4, "all": -1}  # reference label: max_bounces
SAMPLES_PER_FRAME, FRAMES = 32, 8


def bin4(image):
    h, w = image.shape
    return image.reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def load_case(name):
    path = ORDER_DATA / f"{name}.npz"
    if not path.is_file():
        pytest.skip(f"missing Mitsuba reference {path} (run tools/mitsuba_reference.py --only {name})")
    with np.load(path) as z:
        return json.loads(str(z["params"])), {k: z[k].astype("f8") for k in z.files if k != "params"}


def path_traced(ctx, params, seed, max_bounces):
    lab = render(
        ctx,
        "density_grid_path",
        size=SIZE,
        camera=CAMERA,
        textures={"density": GRIDS / f"{params['grid']}.npy"},
        frames=FRAMES,
        sets=case_sets(params, max_bounces=max_bounces, samples_per_frame=SAMPLES_PER_FRAME, seed=seed),
    )
    return lab.read("radiance", "float32")[..., 0].astype("f8")


def agreement(p0, p1, r0, r1):
    """(energy ratio, energy tolerance, binned error, binned tolerance), all relative to the reference."""
    b = [bin4(x) for x in (p0, p1, r0, r1)]
    s = np.sqrt(((b[0] - b[1]) / 2) ** 2 + ((b[2] - b[3]) / 2) ** 2)
    bp, br = (b[0] + b[1]) / 2, (b[2] + b[3]) / 2
    energy_tol = (4.0 * np.sqrt((s**2).sum()) + 0.01 * br.sum()) / br.sum()
    error_tol = (1.5 * s.mean() + 0.01 * br.mean()) / br.mean()
    return bp.sum() / br.sum(), energy_tol, np.abs(bp - br).mean() / br.mean(), error_tol


@pytest.mark.parametrize("order", list(ORDERS))
@pytest.mark.parametrize("case", CASES)
def test_path_tracer_matches_mitsuba_order_by_order(ctx, case, order):
    params, ref = load_case(case)
    p0, p1 = (path_traced(ctx, params, seed, ORDERS[order]) for seed in (0, 1))
    energy, energy_tol, error, error_tol = agreement(p0, p1, ref[f"order{order}_0"], ref[f"order{order}_1"])
    detail = (
        f"{case}, orders <= {order}: energy ratio {energy:.4f} (tolerance +-{energy_tol:.4f}), "
        f"binned error {error:.4f} (tolerance {error_tol:.4f})"
    )
    print(detail)
    assert abs(energy - 1.0) <= energy_tol, detail
    assert error <= error_tol, detail


@pytest.mark.parametrize("case", CASES)
def test_each_order_limit_adds_light_in_the_references(case):
    """The cases exercise more than single scattering: each higher limit adds more light than the
    references' noise, so the order-by-order test compares distinct orders."""
    _, ref = load_case(case)
    energies, noise = [], []
    for order in ORDERS:
        r0, r1 = ref[f"order{order}_0"], ref[f"order{order}_1"]
        energies.append((r0 + r1).sum() / 2)
        noise.append(np.sqrt((((bin4(r0) - bin4(r1)) / 2) ** 2).sum()) * 16)
    for i in range(1, len(energies)):
        assert energies[i] - energies[i - 1] > 4.0 * np.hypot(noise[i], noise[i - 1]), (case, energies, noise)
