"""The physically based sky (scene `sky`, glsl/sky/): its transmittance table against a numpy
integration of the same atmosphere through Bruneton's mapping written out independently, the colours
physics predicts (a blue zenith at noon, a red sun at the horizon), the sun disc's limb darkening, and
reference images of two times of day (looked at)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from imaging import assert_image_reasonable, assert_matches_reference, render

BOTTOM, TOP = 6360.0, 6460.0
RAYLEIGH = np.array([5.802, 13.558, 33.1]) * 1e-3
OZONE = np.array([0.650, 1.881, 0.085]) * 1e-3


def extinction(h):
    """Hillaire 2020's Earth atmosphere: Rayleigh (8 km), Mie extinction 4.44e-3 (1.2 km), ozone tent."""
    h = np.maximum(h, 0.0)[..., None]
    ozone = np.maximum(0.0, 1.0 - np.abs(h - 25.0) / 15.0)
    return RAYLEIGH * np.exp(-h / 8.0) + 4.44e-3 * np.exp(-h / 1.2) + OZONE * ozone


def transmittance_numpy(r, mu, steps=20000):
    d = -r * mu + math.sqrt(r * r * (mu * mu - 1.0) + TOP * TOP)
    t = (np.arange(steps) + 0.5) * d / steps
    radius = np.sqrt(r * r + t * t + 2.0 * r * mu * t)
    return np.exp(-(extinction(radius - BOTTOM) * d / steps).sum(axis=0))


def r_mu_of(u, v):
    """Bruneton & Neyret 2017, GetRMuFromTransmittanceTextureUv (no half-texel remap)."""
    big_h = math.sqrt(TOP * TOP - BOTTOM * BOTTOM)
    rho = big_h * v
    r = math.sqrt(rho * rho + BOTTOM * BOTTOM)
    d_min, d_max = TOP - r, rho + big_h
    d = d_min + u * (d_max - d_min)
    mu = 1.0 if d == 0.0 else max(-1.0, min(1.0, (big_h * big_h - rho * rho - d * d) / (2.0 * r * d)))
    return r, mu


@pytest.fixture(scope="module")
def table(ctx):
    return render(ctx, "sky", size=(16, 16)).read("transmittance", "float32")


@pytest.mark.parametrize("x,y", [(0, 0), (10, 3), (128, 5), (200, 20), (255, 63), (60, 40)])
def test_transmittance_table_matches_a_numpy_integration(table, x, y):
    h, w = table.shape[:2]
    r, mu = r_mu_of((x + 0.5) / w, (y + 0.5) / h)
    expected = transmittance_numpy(r, mu)
    got = table[h - 1 - y, x, :3]  # .read gives row 0 at the top
    np.testing.assert_allclose(got, expected, rtol=5e-3, atol=1e-5)


def test_noon_zenith_is_blue_and_the_setting_sun_is_red(ctx):
    up = ["target=0,1,0.001", "fov=20"]
    noon = render(ctx, "sky", size=(8, 8), preset="noon", camera=up).read("radiance", "float32")[..., :3].mean((0, 1))
    assert noon[2] > noon[1] > noon[0]  # Rayleigh: sigma_s grows as 1/lambda^4
    # sunset: look at the sun itself (sun_radius 2 degrees fills the view): the light that reaches the
    # ground through ~40 air masses has lost its blue (ozone and Rayleigh), red is left
    sun = (
        render(
            ctx,
            "sky",
            size=(8, 8),
            sets={"time_of_day": "18.4", "sun_radius": "2"},
            camera=["target=-0.9,0.04,0.02", "fov=1"],
        )
        .read("radiance", "float32")[..., :3]
        .mean((0, 1))
    )
    assert sun[0] > 2.0 * sun[2], sun


def test_sun_disc_limb_darkening(ctx):
    """u = 0.6: I(x)/I(0) = 1 - u (1 - sqrt(1 - x^2)) at x = distance from the centre / radius."""
    lat, dec = math.radians(45.0), math.radians(10.0)
    up = math.sin(lat) * math.sin(dec) + math.cos(lat) * math.cos(dec)  # noon: hour angle 0
    north = math.cos(lat) * math.sin(dec) - math.sin(lat) * math.cos(dec)
    sun = np.array([0.0, up, -north])
    n = 65  # odd: a pixel centre on the sun's centre
    image = render(
        ctx,
        "sky",
        size=(n, n),
        preset="noon",
        sets={"sun_radius": "3"},
        camera=[f"target={sun[0]},{sun[1]},{sun[2]}", "fov=8"],
    ).read("radiance", "float32")[..., 0]
    centre = image[n // 2, n // 2]
    pixel_angle = 8.0 / n  # degrees per pixel near the centre
    k = int(0.9 * 3.0 / pixel_angle)
    x = k * pixel_angle / 3.0
    expected = 1.0 - 0.6 * (1.0 - math.sqrt(1.0 - x * x))
    np.testing.assert_allclose(image[n // 2, n // 2 + k] / centre, expected, rtol=0.03)


@pytest.mark.parametrize("preset", ["afternoon", "sunset"])
def test_sky_reference_images(ctx, regen, preset):
    image = render(ctx, "sky", size=(128, 72), preset=None if preset == "afternoon" else preset).read("screen")
    assert_image_reasonable(image)
    assert_matches_reference(image, f"sky_{preset}", regen, mean_tol=1.5, max_tol=48)


# --------------------------------------------------------------------------- clouds under the sky


def test_clouds_under_a_low_sun_are_lit_red(ctx):
    """volumetric_clouds_sky: sunlight reaching the clouds crosses the atmosphere, so with the sun
    3.4 degrees up the light on the clouds is far redder (red over blue) than with the sun 17 degrees up."""

    def red_over_blue(**sets):
        r = render(ctx, "volumetric_clouds_sky", size=(64, 36), sets=sets).read("radiance", "float32")
        clouds = r[..., 3] < 0.3  # mostly cloud
        assert clouds.sum() > 20
        return (r[..., 0][clouds] / r[..., 2][clouds]).mean()

    assert red_over_blue(sun_dir="-0.9,0.06,-0.45") > 1.5 * red_over_blue()


@pytest.mark.parametrize("preset", [None, "evening"])
def test_clouds_under_the_sky_reference_images(ctx, regen, preset):
    image = render(ctx, "volumetric_clouds_sky", size=(160, 90), preset=preset).read("screen")
    assert_image_reasonable(image)
    assert_matches_reference(image, f"volumetric_clouds_sky_{preset or 'default'}", regen, mean_tol=1.5, max_tol=64)


def test_clouds_shadow_the_ground(ctx):
    """Looking down from 0.5 km: where no cloud is in view, the ground is darker with clouds above
    than without (their shadows), and shadowed ground keeps its skylight (not black)."""
    camera = ["position=0,0.5,0", "target=0,-0.4,-8"]

    def ground(**sets):
        r = render(ctx, "volumetric_clouds_sky", size=(64, 36), camera=camera, sets=sets).read("radiance", "float32")
        return r

    lit, shaded = ground(density=0.0), ground()
    clear = shaded[..., 3] > 0.999  # no cloud between the camera and the ground
    assert clear.sum() > 500
    ratio = shaded[..., 0][clear] / lit[..., 0][clear]
    assert ratio.mean() < 0.9
    assert ratio.min() > 0.05


def test_above_the_clouds_reference_image(ctx, regen):
    """Flying at 6 km over the spherical shell: the cloud sea recedes to a curved horizon."""
    image = render(ctx, "volumetric_clouds_sky", size=(160, 90), camera=["position=0,6,0", "target=0,5,-8"]).read(
        "screen"
    )
    assert_image_reasonable(image)
    assert_matches_reference(image, "volumetric_clouds_sky_above", regen, mean_tol=1.5, max_tol=64)
