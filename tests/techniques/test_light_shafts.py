"""Light shafts in `volumetric_clouds_sky` (`light_shafts`, glsl/volumetric/march.glsl airCloudShadow
and the SKY_SUN_SHADOW hook of glsl/sky/render.glsl): the clouds shadow the sunlight the air scatters
toward the camera. Checked on linear radiance: with no clouds the term changes only the sampling of
the same integral; the strength mixes linearly; a shadow only ever darkens; a reference image of the
`shafts` preset (looked at)."""

from __future__ import annotations

import numpy as np
import pytest
from imaging import assert_image_reasonable, assert_matches_reference, render

SCENE = "volumetric_clouds_sky"


def radiance(ctx, **sets) -> np.ndarray:
    return render(ctx, SCENE, size=(64, 36), preset="shafts", sets=sets).read("radiance", "float32")


@pytest.fixture(scope="module")
def on_and_barely(ctx):
    """Shafts at full strength, and at 1e-6 (the same samples, as good as unshadowed)."""
    return radiance(ctx, light_shafts=1.0), radiance(ctx, light_shafts=1e-6)


def test_without_clouds_only_the_sampling_changes(ctx):
    """density 0: no shadow anywhere, so shafts on and off estimate the same in-scattering integral
    (jittered samples crowded toward the camera against evenly spaced ones): equal energy within 3 %
    and a mean pixel difference under 4 % (measured: 1.7 % and 2.5 %)."""
    off, on = radiance(ctx, light_shafts=0.0, density=0.0), radiance(ctx, light_shafts=1.0, density=0.0)
    assert abs(on[..., :3].mean() / off[..., :3].mean() - 1.0) < 0.03
    assert np.abs(on[..., :3] - off[..., :3]).mean() / off[..., :3].mean() < 0.04


def test_strength_mixes_linearly(ctx):
    """The shadow enters as mix(1, T, light_shafts) on a term the radiance is linear in: the 0.5 image
    is the mean of the 0 and 1 images (to float rounding). With the paper's full-resolution march:
    the fast mode's upsample clamps to its taps, which is not linear."""
    on, barely, half = (radiance(ctx, light_shafts=k, march_mode=0) for k in (1.0, 1e-6, 0.5))
    middle = 0.5 * (on[..., :3] + barely[..., :3])
    assert np.abs(half[..., :3] - middle).max() <= 1e-3 * middle.max()


def test_shadows_only_darken_and_shade_the_clear_sky(on_and_barely):
    """A transmittance toward the sun is at most 1: no pixel gets brighter. In the clear sky (no cloud
    in the pixel) the air toward the low sun, under broken clouds, loses a clear part of its light."""
    on, barely = on_and_barely
    assert (on[..., :3] <= barely[..., :3] * (1.0 + 1e-5) + 1e-6).all()
    clear = barely[..., 3] > 0.999
    assert clear.sum() > 200
    ratio = (on[..., :3][clear] / barely[..., :3][clear]).mean()
    assert 0.3 < ratio < 0.95  # measured 0.74


def test_shafts_preset_reference_image(ctx, regen):
    image = render(ctx, SCENE, size=(160, 90), preset="shafts").read("screen")
    assert_image_reasonable(image)
    assert_matches_reference(image, "volumetric_clouds_sky_shafts", regen, mean_tol=1.5, max_tol=64)
