"""volumetric_clouds_sky_path, the path-traced reference of volumetric_clouds_sky (the curved layer
under the physical sky), against that scene's own march where the two must agree:

- With density 0 no path collides: every pixel is the physical sky the march composes behind its
  clouds (the same rays: pixel_jitter off), sun disc and ground included.
- At one bounce (max_bounces 1) the tracer estimates what the march computes by quadrature when
  its art terms are off (no ambient term, no powder, no darkness threshold, single scattering) and
  its light march reaches the sun (light_distance 20 km): the sun through the air's transmittance,
  dimmed by the clouds toward it, scattered once, seen through the air in front. The shape-only
  preset (`bubbly`: no detail erosion) makes the march's light march (the density without detail)
  see the density the tracer tracks.

Independent source: the march (512 view steps, 64 light steps: converged to well under 1 % here).
Tolerance: with P0, P1 the tracer's two independent halves, s = |P0 - P1| / 2 per 4x4-pixel bin estimates the
standard deviation of their mean; the energy over the cloud pixels within 4 standard deviations plus
1 %, the mean absolute binned difference within 1.5 mean(s) plus 1 % of the mean bin (measured at
64x36 with 2 x 24 paths: energy 0.992 (+-0.031), binned 0.9 % (tolerance 2.4 %); with 2 x 64
paths 0.999 and 0.6 % against a noise of 0.5 %). The pixels about the
sun's disc (a point sample of a 0.5 degree disc) are left out of the binned comparison.
max_distance 30 km keeps the majorant bake cheap (the scene marches to 160 km).
"""

from __future__ import annotations

import numpy as np
from imaging import render

SIZE = (64, 36)
REACH = {"max_distance": "30"}
PATHS = 24
CONVERGED_SINGLE = {
    "march_mode": 0,
    "view_steps": 512,
    "light_steps": 64,
    "light_distance": 20,
    "ms_model": 0,
    "use_powder": "false",
    "ambient_strength": 0,
    "darkness_threshold": 0,
}


def luminance(image):
    return image[..., :3].astype("f8") @ np.array([0.2126, 0.7152, 0.0722])


def bin4(image):
    h, w = image.shape
    return image[: h // 4 * 4, : w // 4 * 4].reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def test_without_clouds_the_paths_see_the_marched_sky(ctx):
    sets = {**REACH, "density": 0}
    marched = render(ctx, "volumetric_clouds_sky", size=SIZE, sets=sets).read("radiance", "float32")
    traced = render(
        ctx, "volumetric_clouds_sky_path", size=SIZE, frames=1, sets={**sets, "pixel_jitter": "false"}
    ).read("radiance", "float32")
    assert luminance(marched).std() > 0.01 * luminance(marched).mean(), "the sky should not be one colour"
    np.testing.assert_allclose(traced[..., :3], marched[..., :3], rtol=1e-4, atol=1e-6)
    np.testing.assert_array_equal(traced[..., 3], 1.0)


def test_one_bounce_matches_the_march_without_art_terms(ctx):
    marched = render(ctx, "volumetric_clouds_sky", size=SIZE, preset="bubbly", sets={**REACH, **CONVERGED_SINGLE}).read(
        "radiance", "float32"
    )
    # One lab, two independent halves: the running mean after PATHS frames is the first half's,
    # and twice the mean after 2 PATHS frames less it is the second half's.
    lab = render(
        ctx,
        "volumetric_clouds_sky_path",
        size=SIZE,
        preset="bubbly",
        frames=PATHS,
        sets={**REACH, "max_bounces": 1, "pixel_jitter": "false"},
    )
    first = luminance(lab.read("radiance", "float32"))
    lab.step(PATHS)
    both = lab.read("radiance", "float32")
    np.testing.assert_array_equal(both[..., 3], 2 * PATHS)  # every path counted, none restarted the mean
    traced = [first, 2.0 * luminance(both) - first]
    reference = luminance(marched)
    clouds = marched[..., 3] < 0.95
    assert 0.1 < clouds.mean() < 0.9, f"cloud pixels {clouds.mean():.3f}: the view should hold clouds and sky"
    mean = (traced[0] + traced[1]) / 2
    energy = mean[clouds].mean() / reference[clouds].mean()
    sigma = np.abs(traced[0] - traced[1])[clouds] / 2
    energy_tol = 4.0 * np.sqrt((sigma**2).sum()) / reference[clouds].sum() + 0.01

    disc = (np.maximum(*traced) > 1000.0) | (reference > 1000.0)
    near_disc = np.zeros_like(disc)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            near_disc |= np.roll(disc, (dy, dx), axis=(0, 1))
    keep = bin4((~near_disc).astype("f8")) == 1.0
    b0, b1, br = (bin4(np.where(near_disc, 0.0, x)) for x in (*traced, reference))
    s = (np.abs(b0 - b1) / 2)[keep]
    error = np.abs((b0 + b1) / 2 - br)[keep].mean() / br[keep].mean()
    error_tol = 1.5 * s.mean() / br[keep].mean() + 0.01
    detail = f"energy {energy:.4f} (+-{energy_tol:.4f}), binned error {error:.4f} (tolerance {error_tol:.4f})"
    print(detail)
    assert abs(energy - 1.0) <= energy_tol, detail
    assert error <= error_tol, detail
