"""Schneider's cloud-type height gradient (glsl/lib/volume.glsl, cloudTypeGradient; SIGGRAPH 2015
"The real-time volumetric cloudscapes of Horizon Zero Dawn", GPU Pro 7): the shader against a numpy
reference of the documented formula on a grid, and the properties the formula is built for.

Its use in cloudDensity (and so in the light march) is checked against the numpy cloud model in
test_march_terms.py; the weather presets that use it by their reference images in test_volumetric.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from imaging import render

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "volumetric" / "cloud_type_gradient.toml"
WIDTH, HEIGHT = 60, 11
# float32 arithmetic of a few remaps: far below any visible difference, above rounding.
ATOL = 1e-5


def sat(x):
    return np.clip(x, 0.0, 1.0)


def ramp(h, a, b, c, d):
    """Schneider's gradient of one type: up over [a, b], down over [c, d] of the height fraction."""
    return sat((h - a) / (b - a)) * sat(1.0 - (h - c) / (d - c))


def gradient_reference(h, cloud_type):
    """Stratus (0, 0.05, 0.15, 0.3), cumulus (0, 0.06, 0.4, 0.7) and cumulonimbus (0, 0.05, 0.75, 1)
    weighted 1 - SAT(2t), 1 - |2t - 1| and SAT(2t - 1): linear blends between neighbouring types."""
    t = sat(cloud_type)
    stratus, cumulus, cumulonimbus = 1.0 - sat(2.0 * t), 1.0 - np.abs(2.0 * t - 1.0), sat(2.0 * t - 1.0)
    return (
        stratus * ramp(h, 0.0, 0.05, 0.15, 0.3)
        + cumulus * ramp(h, 0.0, 0.06, 0.4, 0.7)
        + cumulonimbus * ramp(h, 0.0, 0.05, 0.75, 1.0)
    )


@pytest.fixture(scope="module")
def grid(ctx):
    """(heights (WIDTH,), types (HEIGHT,), r, g) with row 0 = cloud type 0."""
    values = render(ctx, SCENE).read("gradient", "float32")[::-1]  # row 0 = bottom of the target
    h = -0.1 + 1.2 * (np.arange(WIDTH) + 0.5) / WIDTH
    t = np.arange(HEIGHT) / (HEIGHT - 1)
    return h, t, values[..., 0], values[..., 1]


def test_gradient_matches_numpy_reference(grid):
    h, t, shader, shader_wide = grid
    np.testing.assert_allclose(shader, gradient_reference(h[None, :], t[:, None]), atol=ATOL)
    # types outside [0, 1] clamp to stratus and cumulonimbus
    np.testing.assert_allclose(shader_wide, gradient_reference(h[None, :], 2.0 * t[:, None] - 0.5), atol=ATOL)


def test_gradient_is_zero_outside_the_layer_and_within_zero_one(grid):
    h, _, shader, shader_wide = grid
    outside = (h <= 0.0) | (h >= 1.0)
    assert outside.sum() >= 8  # the grid reaches past both ends of the layer
    np.testing.assert_array_equal(shader[:, outside], 0.0)
    np.testing.assert_array_equal(shader_wide[:, outside], 0.0)
    # the weights of neighbouring types sum to 1, so the blend stays in [0, 1]
    assert shader.min() >= 0.0 and shader.max() <= 1.0 + ATOL


def test_stratus_is_low_and_cumulonimbus_reaches_the_top(grid):
    h, t, shader, _ = grid
    stratus, cumulus, cumulonimbus = shader[0], shader[HEIGHT // 2], shader[-1]
    assert t[0] == 0.0 and t[HEIGHT // 2] == 0.5 and t[-1] == 1.0
    # stratus: a full-density layer confined to the lowest 30 % of the layer
    assert stratus.max() == pytest.approx(1.0, abs=ATOL)
    np.testing.assert_array_equal(stratus[h >= 0.3], 0.0)
    # cumulus: full density in the middle, nothing above 70 %
    assert cumulus[(h > 0.1) & (h < 0.4)].min() == pytest.approx(1.0, abs=ATOL)
    np.testing.assert_array_equal(cumulus[h >= 0.7], 0.0)
    # cumulonimbus: full density up to 75 % and still cloud near the top, (1 - h) / 0.25 there
    assert cumulonimbus[(h > 0.1) & (h < 0.75)].min() == pytest.approx(1.0, abs=ATOL)
    near_top = (h > 0.9) & (h < 1.0)
    np.testing.assert_allclose(cumulonimbus[near_top], (1.0 - h[near_top]) / 0.25, atol=ATOL)


def test_cloud_tops_rise_with_the_type(grid):
    h, _, shader, _ = grid
    top = np.array([h[row > 0.0].max() for row in shader])  # the highest height with cloud, per type
    assert np.all(np.diff(top) >= 0.0)
    assert top[0] < 0.3 < 0.95 < top[-1]
    # the total cloud a column allows (its depth) grows with the type too
    depth = shader.sum(axis=1)
    assert np.all(np.diff(depth) > 0.0)
