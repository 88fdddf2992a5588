"""Volumetric clouds (paper sec. 3): phase function, Worley bake, light transport against analytic
results and a numpy integrator, and reference images of every scene and preset.

Every expected value comes from numpy (brute force or a fine-step integrator) or a closed form;
nothing here is copied from the shaders' output.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from imaging import assert_image_reasonable, assert_matches_reference, render

ROOT = Path(__file__).resolve().parent.parent.parent
TEST_SCENES = Path(__file__).resolve().parent.parent / "scenes" / "volumetric"


# --------------------------------------------------------------------------- numpy references


def hg_phase(cos_theta, g):
    """Henyey-Greenstein phase (paper eq. 11), per steradian."""
    denom = 1.0 + g * g - 2.0 * g * cos_theta
    return (1.0 - g * g) / (4.0 * np.pi * denom**1.5)


def camera_rays(position, target, fov_deg, width, height, up=(0.0, 1.0, 0.0)):
    """Unit ray directions (h, w, 3), row 0 at the top, through pixel centres of a pinhole camera."""
    position, target, up = (np.asarray(v, "f8") for v in (position, target, up))
    forward = target - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    tan_half = np.tan(np.radians(fov_deg) / 2.0)
    xs = ((np.arange(width) + 0.5) / width * 2.0 - 1.0) * tan_half * width / height
    ys = (1.0 - (np.arange(height) + 0.5) / height * 2.0) * tan_half
    d = forward + xs[None, :, None] * right + ys[:, None, None] * true_up
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def box_span(origin, dirs, half):
    """Entry and exit distances of rays from `origin` through the box [-half, half]; exit <= entry: miss."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = (-np.asarray(half) - origin) / dirs
        t1 = (np.asarray(half) - origin) / dirs
    t_enter = np.maximum(np.minimum(t0, t1).max(axis=-1), 0.0)
    t_exit = np.maximum(t0, t1).min(axis=-1)
    return t_enter, t_exit


def lowbias32(x):
    x = np.asarray(x, dtype=np.uint32)
    x = x ^ (x >> np.uint32(16))
    x = x * np.uint32(0x7FEB352D)
    x = x ^ (x >> np.uint32(15))
    x = x * np.uint32(0x846CA68B)
    return x ^ (x >> np.uint32(16))


def unit_float(x):
    return (lowbias32(x) >> np.uint32(8)).astype("f8") / 16777216.0


def worley_points(cells, salt):
    """All feature points of a tileable grid (cells^3, 3) in [0, 1)^3, same hashing as lib/worley.glsl."""
    with np.errstate(over="ignore"):
        base = lowbias32(np.uint32(salt) * np.uint32(0x9E3779B9) + np.uint32(cells))
        c = np.arange(cells)
        cz, cy, cx = np.meshgrid(c, c, c, indexing="ij")
        index = (cx + cells * (cy + cells * cz)).ravel().astype(np.uint32)
        h = base + np.uint32(3) * index
        offset = np.stack([unit_float(h), unit_float(h + np.uint32(1)), unit_float(h + np.uint32(2))], axis=-1)
    cell = np.stack([cx.ravel(), cy.ravel(), cz.ravel()], axis=-1)
    return (cell + offset) / cells


def brute_force_f1(n, cells, salt, texels):
    """F1 in cell units at the centres of `texels` ((m, 3) integer x, y, z) of an n^3 texture:
    nearest over ALL feature points on the unit torus."""
    texels = (texels + 0.5) / n
    points = worley_points(cells, salt)
    best = np.full(len(texels), np.inf)
    for chunk in np.array_split(points, max(1, len(points) // 512)):
        d = texels[:, None, :] - chunk[None, :, :]
        d -= np.round(d)  # minimum image on the unit torus
        best = np.minimum(best, (d * d).sum(-1).min(axis=1))
    return np.sqrt(best) * cells


def worley_fbm_reference(n, cells, salt, texels):
    inverted = [np.clip(1.0 - brute_force_f1(n, cells << o, salt + o, texels), 0.0, 1.0) for o in range(3)]
    return 0.625 * inverted[0] + 0.25 * inverted[1] + 0.125 * inverted[2]


def trilinear(volume, p):
    """Sample (nz, ny, nx) `volume` at points p (..., 3) in [-1, 1]^3 like GL linear + clamp-to-edge,
    texel centres at (i + 0.5) / n."""
    nz, ny, nx = volume.shape
    u = (p + 1.0) / 2.0 * np.array([nx, ny, nz]) - 0.5
    u = np.clip(u, 0.0, np.array([nx - 1, ny - 1, nz - 1]))
    i0 = np.minimum(np.floor(u).astype(int), np.array([nx - 2, ny - 2, nz - 2]))
    f = u - i0
    result = 0.0
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                w = (
                    (f[..., 0] if dx else 1 - f[..., 0])
                    * (f[..., 1] if dy else 1 - f[..., 1])
                    * (f[..., 2] if dz else 1 - f[..., 2])
                )
                result = result + w * volume[i0[..., 2] + dz, i0[..., 1] + dy, i0[..., 0] + dx]
    return result


def single_scatter_reference(
    grid, sigma_scale, albedo, g, sun_dir, irradiance, origin, dirs, view_steps=160, light_steps=40
):
    """Fine-step numpy quadrature of L = int T(t) sigma_s(t) p(theta) E T_sun(t) dt through [-1, 1]^3."""
    sun = np.asarray(sun_dir, "f8") / np.linalg.norm(sun_dir)
    t_enter, t_exit = box_span(origin, dirs, (1.0, 1.0, 1.0))
    hit = t_exit > t_enter
    result = np.zeros(dirs.shape[:-1])
    d, te, tx = dirs[hit], t_enter[hit], t_exit[hit]
    dt = (tx - te) / view_steps
    s = (np.arange(view_steps) + 0.5)[None, :]
    points = origin + d[:, None, :] * (te[:, None] + s * dt[:, None])[..., None]  # (rays, steps, 3)
    sigma = sigma_scale * trilinear(grid, points)
    depth_before = np.cumsum(sigma, axis=1) * dt[:, None] - sigma * dt[:, None] / 2.0
    # distance to the box boundary toward the sun
    with np.errstate(divide="ignore"):
        exits = np.maximum((-1.0 - points) / sun, (1.0 - points) / sun)
    to_exit = np.maximum(exits.min(axis=-1), 0.0)
    ldt = to_exit / light_steps
    light_depth = np.zeros_like(to_exit)
    for j in range(light_steps):
        light_depth += sigma_scale * trilinear(grid, points + sun * ((j + 0.5) * ldt)[..., None]) * ldt
    phase = hg_phase(d @ sun, g)[:, None]
    integrand = albedo * sigma * phase * irradiance * np.exp(-light_depth) * np.exp(-depth_before)
    result[hit] = (integrand * dt[:, None]).sum(axis=1)
    return result


# --------------------------------------------------------------------------- phase function


def test_hg_phase_integrates_to_one_and_mean_cosine_is_g(ctx):
    r = render(ctx, TEST_SCENES / "phase_moments.toml")
    # the shader integrates over mu = cos(theta); the azimuth gives 2 pi (numpy's, not the shader's)
    moments = 2.0 * np.pi * r.read("moments", "float32")[::-1]  # row 0 = bottom row = single lobe
    gs = np.array([-0.9, -0.5, 0.0, 0.3, 0.7, 0.9])
    single, dual = moments[0], moments[1]
    np.testing.assert_allclose(single[:, 0], 1.0, atol=1e-3)
    np.testing.assert_allclose(single[:, 1], gs, atol=1e-3)
    np.testing.assert_allclose(dual[:, 0], 1.0, atol=1e-3)
    np.testing.assert_allclose(dual[:, 1], 0.7 * gs + 0.3 * (-0.5 * gs), atol=1e-3)


# --------------------------------------------------------------------------- Worley noise


@pytest.fixture(scope="module")
def worley_bake(ctx):
    return render(ctx, TEST_SCENES / "worley_bake.toml")


# 700 random texels of the 16^3 bakes (brute force over every texel would take tens of seconds)
SAMPLED_TEXELS = np.random.default_rng(2024).integers(0, 16, (700, 3))


def _at(baked, channel):
    x, y, z = SAMPLED_TEXELS.T
    return baked[z, y, x, channel]


def test_worley_detail_channels_match_brute_force(worley_bake):
    baked = worley_bake.read("detail_noise")  # channels: fbm at 1, 2, 4, 8 base cells
    seed = 7
    for channel, cells in enumerate((1, 2, 4, 8)):
        expected = worley_fbm_reference(16, cells, seed * 64 + channel * 8, SAMPLED_TEXELS)
        np.testing.assert_allclose(_at(baked, channel), expected, atol=2e-5, err_msg=f"channel {channel}")


def test_worley_shape_channels_match_brute_force(worley_bake):
    baked = worley_bake.read("shape_noise")  # G, B, A: fbm at 2, 4, 8 cells; R: Perlin-Worley
    seed = 7
    for channel, cells, salt in ((1, 2, 8), (2, 4, 16), (3, 8, 24)):
        expected = worley_fbm_reference(16, cells, seed * 64 + salt, SAMPLED_TEXELS)
        np.testing.assert_allclose(_at(baked, channel), expected, atol=2e-5, err_msg=f"channel {channel}")
    assert 0.0 <= baked[..., 0].min() and baked[..., 0].max() <= 1.0 and baked[..., 0].std() > 0.05


def test_worley_tiles_across_faces(worley_bake):
    """Baked with two periods per axis: each half repeats the other exactly, so opposite faces of one
    period are continuous neighbours."""
    baked = worley_bake.read("two_periods")
    np.testing.assert_allclose(baked[:, :, :16], baked[:, :, 16:], atol=1e-5)
    np.testing.assert_allclose(baked[:, :16], baked[:, 16:], atol=1e-5)
    np.testing.assert_allclose(baked[:16], baked[16:], atol=1e-5)
    # the seam of a single period (texel 15 -> 16 == texel 15 -> 0) is as smooth as the interior
    seam = np.abs(baked[:, :, 16] - baked[:, :, 15]).max()
    interior = np.abs(np.diff(baked[:, :, :16], axis=2)).max()
    assert seam <= interior + 1e-6


def test_worley_seed_changes_the_noise(ctx):
    a = render(ctx, TEST_SCENES / "worley_bake.toml").read("detail_noise")
    b = render(ctx, TEST_SCENES / "worley_bake.toml", sets={"seed": "8"}).read("detail_noise")
    np.testing.assert_allclose(_at(b, 1), worley_fbm_reference(16, 2, 8 * 64 + 8, SAMPLED_TEXELS), atol=2e-5)
    assert np.abs(a - b).mean() > 0.01


# --------------------------------------------------------------------------- light transport

BOX_CAMERA = dict(position=(0.6, 0.9, 3.5), target=(0.0, 0.0, 0.0), fov=45.0)


def _camera_args(cam):
    return [
        f"position={','.join(map(str, cam['position']))}",
        f"target={','.join(map(str, cam['target']))}",
        f"fov={cam['fov']}",
    ]


@pytest.mark.parametrize("steps", [1, 5, 64])
def test_homogeneous_box_transmittance_is_beer_lambert(ctx, steps):
    sigma_t, size = 1.3, (48, 40)
    r = render(
        ctx,
        "homogeneous_box",
        size=size,
        camera=_camera_args(BOX_CAMERA),
        sets={"sigma_t": sigma_t, "view_steps": steps, "background": "0,0,0"},
    )
    transmittance = r.read("radiance", "float32")[..., 3]
    dirs = camera_rays(BOX_CAMERA["position"], BOX_CAMERA["target"], BOX_CAMERA["fov"], *size)
    t_enter, t_exit = box_span(np.array(BOX_CAMERA["position"]), dirs, (1.0, 1.0, 1.0))
    expected = np.exp(-sigma_t * np.maximum(t_exit - t_enter, 0.0))
    assert (expected < 0.2).sum() > 100  # the box covers much of the image
    np.testing.assert_allclose(transmittance, expected, rtol=5e-3)


SLAB_CAMERA = dict(position=(0.0, 3.0, 0.5), target=(0.2, 0.0, 0.0), fov=30.0)
SLAB = {
    "box_half_size": "60,0.5,60",
    "background": "0,0,0",
    "albedo": "0.8",
    "g": "0.4",
    "sun_dir": "0.3,0.8,-0.2",
    "sun_irradiance": "2.0",
    "sigma_t": "1.7",
}


def _slab_geometry(size):
    dirs = camera_rays(SLAB_CAMERA["position"], SLAB_CAMERA["target"], SLAB_CAMERA["fov"], *size)
    sun = np.array([0.3, 0.8, -0.2]) / np.linalg.norm([0.3, 0.8, -0.2])
    mu_view = -dirs[..., 1]
    depth = 1.0 / mu_view  # path length through the slab of thickness 1
    return dirs, sun, mu_view, depth


@pytest.mark.parametrize("steps", [1, 3, 32])
def test_slab_single_scattering_unattenuated_sun(ctx, steps):
    size = (32, 32)
    r = render(
        ctx,
        "homogeneous_box",
        size=size,
        camera=_camera_args(SLAB_CAMERA),
        sets={**SLAB, "sun_shadow": "false", "view_steps": steps},
    )
    radiance = r.read("radiance", "float32")[..., 0]
    dirs, sun, _, depth = _slab_geometry(size)
    expected = 2.0 * hg_phase(dirs @ sun, 0.4) * 0.8 * (1.0 - np.exp(-1.7 * depth))
    np.testing.assert_allclose(radiance, expected, rtol=1e-2)


def test_slab_single_scattering_attenuated_sun(ctx):
    size = (32, 32)
    r = render(
        ctx,
        "homogeneous_box",
        size=size,
        camera=_camera_args(SLAB_CAMERA),
        sets={**SLAB, "sun_shadow": "true", "view_steps": 64, "light_steps": 4},
    )
    radiance = r.read("radiance", "float32")[..., 0]
    dirs, sun, mu_view, depth = _slab_geometry(size)
    # point at path length t lies t * mu_view below the top; sun path to the top is that / mu_sun
    k = 1.0 + mu_view / sun[1]
    expected = 2.0 * hg_phase(dirs @ sun, 0.4) * 0.8 * (1.0 - np.exp(-1.7 * depth * k)) / k
    np.testing.assert_allclose(radiance, expected, rtol=2e-2)


def test_paper_integrator_needs_many_steps_analytic_does_not(ctx):
    """The paper's Riemann sum (eqs. 15-17) is off at few steps and converges; the analytic step is exact."""
    size = (16, 16)
    dirs, sun, _, depth = _slab_geometry(size)
    expected = 2.0 * hg_phase(dirs @ sun, 0.4) * 0.8 * (1.0 - np.exp(-1.7 * depth))

    def error(integrator, steps):
        r = render(
            ctx,
            "homogeneous_box",
            size=size,
            camera=_camera_args(SLAB_CAMERA),
            sets={**SLAB, "sun_shadow": "false", "view_steps": steps, "integrator": integrator},
        )
        return np.abs(r.read("radiance", "float32")[..., 0] / expected - 1.0).mean()

    assert error(1, 2) > 0.1
    assert error(1, 400) < 0.01
    assert error(0, 2) < 0.01


def test_density_grid_matches_numpy_integrator(tmp_path):
    """The issue's command, run as written, on a 16^3 random grid."""
    rng = np.random.default_rng(12345)
    grid = rng.uniform(0.0, 1.0, (16, 16, 16)).astype("f4")
    grid_path, out = tmp_path / "grid.npy", tmp_path / "L.npy"
    np.save(grid_path, grid)
    command = [
        sys.executable,
        "-m",
        "shaderlab",
        "render",
        "density_grid",
        "--texture",
        f"density={grid_path}",
        "--set",
        "sigma_t=4",
        "--set",
        "albedo=1",
        "--set",
        "g=0.5",
        "--set",
        "sun_dir=0,0.6,0.8",
        "--set",
        "sun_irradiance=3",
        "--set",
        "ms_model=0",
        "--camera",
        "position=0,0,4",
        "--camera",
        "target=0,0,0",
        "--camera",
        "fov=40",
        "--size",
        "64x64",
        "--target",
        "radiance",
        "-o",
        str(out),
    ]
    subprocess.run(command, check=True, cwd=ROOT, capture_output=True)
    radiance = np.load(out)
    assert radiance.shape == (64, 64, 4)
    dirs = camera_rays((0, 0, 4), (0, 0, 0), 40.0, 64, 64)
    expected = single_scatter_reference(grid, 4.0, 1.0, 0.5, (0, 0.6, 0.8), 3.0, np.array([0.0, 0.0, 4.0]), dirs)
    lit = expected > 0.02 * expected.max()
    assert lit.sum() > 1000
    relative = np.abs(radiance[..., 0][lit] - expected[lit]) / expected[lit]
    assert relative.mean() < 0.02, f"mean relative error {relative.mean():.4f}"
    assert np.all(radiance[..., 0][~(expected > 0)] == 0.0)  # black background outside the box


# --------------------------------------------------------------------------- cloud density terms


def test_density_terms_match_the_paper_equations(ctx):
    """eq. 18 (weather coverage), eq. 19 (shape altering with R = remap) and the height profile."""
    r = render(ctx, TEST_SCENES / "density_terms.toml")
    terms = r.read("terms", "float32")[::-1]  # row 0 = bottom of the target
    h = (np.arange(24) + 0.5) / 24
    v = ((np.arange(20) + 0.5) / 20)[:, None]

    def remap(x, a, b, c, d):
        return c + (x - a) * (d - c) / (b - a)

    sat = lambda x: np.clip(x, 0.0, 1.0)  # noqa: E731
    shape_altering = sat(remap(h, 0, 0.07, 0, 1)) * sat(remap(h, v * 0.2, v, 1, 0))
    coverage = np.maximum(h, sat(0.7 - 0.5) * v * 2)
    bottom = (0.3 + 0.7 * h) * sat(remap(h, 0, 0.1, 0, 1))
    profile = 1.5 * bottom * sat(remap(h, 0.9, 1.0, 1, 0)) * v * 2
    np.testing.assert_allclose(terms[..., 0], shape_altering, atol=1e-5)
    np.testing.assert_allclose(terms[..., 1], coverage, atol=1e-5)
    np.testing.assert_allclose(terms[..., 2], profile, atol=1e-5)


def test_weather_map_from_png_controls_coverage(ctx, tmp_path):
    """A loaded weather map (bake off): zero R and G means WM_c = 0 (eq. 18), so no cloud anywhere;
    full coverage fills the sky."""
    from PIL import Image

    def transmittance(red_green):
        image = np.zeros((256, 256, 4), "u1")
        image[..., 0:2] = red_green
        image[..., 2:4] = 255
        path = tmp_path / f"weather_{red_green}.png"
        Image.fromarray(image, "RGBA").save(path)
        r = render(ctx, "volumetric_clouds", size=(48, 27), textures={"weather": path}, sets={"bake_weather": "false"})
        return r.read("radiance", "float32")[..., 3]

    np.testing.assert_array_equal(transmittance(0), 1.0)
    assert transmittance(255)[:13].mean() < 0.2  # the upper half of the view looks into the layer


# --------------------------------------------------------------------------- clouds behaviour


@pytest.fixture(scope="module")
def clouds(ctx):
    """One small volumetric_clouds renderer (the noise is baked once) re-rendered with other params."""
    import shaderlab

    renderer = render(ctx, "volumetric_clouds", size=(64, 36))
    defaults = dict(renderer.params)

    def radiance(time=0.0, **params):
        renderer.set(**{**defaults, **params})
        renderer.draw(shaderlab.FrameInputs(time=time, time_delta=1 / 30, frame=1, date=(2026.0, 0.0, 1.0, time)))
        # Without a finish, llvmpipe can hand back the previous frame's texels on a re-render.
        ctx.finish()
        return renderer.read("radiance", "float32")

    return radiance


def test_wind_moves_the_clouds_only_when_blowing(clouds):
    still = clouds(0.0, wind=(0.0, 0.0)), clouds(30.0, wind=(0.0, 0.0))
    np.testing.assert_array_equal(still[0], still[1])
    assert np.abs(clouds(30.0, wind=(0.3, 0.1)) - still[0]).mean() > 1e-3


def test_coverage_increases_cloud_opacity(clouds):
    low, mid, high = (1.0 - clouds(coverage=c)[..., 3].mean() for c in (0.3, 0.55, 0.85))
    assert low < mid < high


# --------------------------------------------------------------------------- reference images

REFERENCES = [
    ("volumetric_clouds", None, (160, 90), 1.5, 64),
    ("volumetric_clouds", "detailed", (160, 90), 1.5, 64),
    ("volumetric_clouds", "bubbly", (160, 90), 1.5, 64),
    ("volumetric_clouds", "storm", (160, 90), 1.5, 64),
    ("volumetric_clouds", "fair_weather", (160, 90), 1.5, 64),
    ("volumetric_clouds", "towering_cumulus", (160, 90), 1.5, 64),
    ("volumetric_clouds", "stratocumulus", (160, 90), 1.5, 64),
    ("homogeneous_box", None, (128, 96), 1.0, 24),
    ("worley_slices", None, (256, 64), 1.0, 24),
    ("density_grid", None, (96, 96), 1.0, 24),
]


@pytest.mark.parametrize(
    "scene,preset,size,mean_tol,max_tol", REFERENCES, ids=[f"{s}-{p or 'default'}" for s, p, *_ in REFERENCES]
)
def test_reference_images(ctx, regen, scene, preset, size, mean_tol, max_tol):
    image = render(ctx, scene, size=size, preset=preset).read("screen")
    assert_image_reasonable(image)
    name = scene if preset is None else f"{scene}_{preset}"
    assert_matches_reference(image, name, regen, mean_tol=mean_tol, max_tol=max_tol)
