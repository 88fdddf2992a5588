"""volumetric_clouds' multiple-scattering model (ms_model 2, the sunlight kernel) against its own path
tracer, at 80x45: closer than Wrenninge's octaves (ms_model 1) with a low sun (5 degrees, the case
the octaves get most wrong; with the sun 70 degrees up the octaves are 1-2 dB closer at 160x90,
docs/validation-light.md), and the energy of the clouds within a stated tolerance for both.

Independent source: volumetric_clouds_path (every order of scattering, the same density field, sun
and sky; tests/light/test_path_octants.py and test_path_orders_mitsuba.py check it against the march
at one bounce and against Mitsuba), rendered once by tools/cloud_test_reference.py as two halves of
256 paths per pixel each (tests/data/light/clouds_*.npz).

Tolerances come from the reference's measured noise: the halves a and b differ by the noise of both,
so the mean's own error is mse(a, b) / 4 (on the tone-mapped frame the PSNR is of). A model's error
against the mean includes that noise once; the octaves' error must exceed the kernel's by more than
three times it. Energy: the mean luminance over the pixels the clouds cover, within ENERGY_TOLERANCE
plus four times the halves' relative difference (measured at 160x90: 0.96-0.98 with a low sun,
1.00-1.08 with a high one).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from imaging import render

TESTS = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(TESTS.parent / "tools"))
DATA = TESTS / "data" / "light"
CASES = ["low_sun", "noon_sun"]
COVERED = 0.95  # view transmittance below which a pixel counts as cloud
ENERGY_TOLERANCE = 0.2


def load_case(name):
    path = DATA / f"clouds_{name}.npz"
    if not path.is_file():
        pytest.skip(f"missing path-traced reference {path} (run tools/cloud_test_reference.py)")
    with np.load(path) as z:
        return json.loads(str(z["params"])), z["a"].astype("f8"), z["b"].astype("f8")


def tone_mse(x, y):
    from cloud_metrics import tone_mapped

    return float(np.mean((tone_mapped(x) - tone_mapped(y)) ** 2))


def luminance(image):
    return image[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def march(ctx, params, model):
    sets = {**params["sets"], "ms_model": str(model)}
    lab = render(ctx, "volumetric_clouds", size=tuple(params["size"]), sets=sets, frames=1)
    return lab.read("radiance", "float32").astype("f8")


def test_kernel_is_closer_to_the_path_tracer_than_the_octaves(ctx):
    params, a, b = load_case("low_sun")
    reference = 0.5 * (a + b)
    noise = tone_mse(a, b) / 4.0
    kernel, octaves = march(ctx, params, 2), march(ctx, params, 1)
    kernel_error, octave_error = tone_mse(kernel, reference), tone_mse(octaves, reference)
    assert octave_error - kernel_error > 3.0 * noise, (kernel_error, octave_error, noise)


@pytest.mark.parametrize("case", CASES)
def test_kernel_energy_matches_the_path_tracer(ctx, case):
    params, a, b = load_case(case)
    kernel = march(ctx, params, 2)
    covered = kernel[..., 3] < COVERED
    assert covered.mean() > 0.1  # the clouds fill a good part of the frame
    energy_a, energy_b = luminance(a)[covered].mean(), luminance(b)[covered].mean()
    reference = 0.5 * (energy_a + energy_b)
    ratio = luminance(kernel)[covered].mean() / reference
    noise = abs(energy_a - energy_b) / (2.0 * reference)
    assert abs(ratio - 1.0) < ENERGY_TOLERANCE + 4.0 * noise, (ratio, noise)
