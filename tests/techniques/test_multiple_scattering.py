"""Multiple scattering: the path tracer density_grid_path against Mitsuba 3 and density_grid, and the
octave model (ms_octaves) of the ray marchers against the path-traced truth and against itself.

Independent sources: Mitsuba 3 volpath renders made by tools/mitsuba_reference.py (tests/data/ms/,
two sampler seeds each, so their noise is measured, not assumed), density_grid's quadrature (itself
checked against numpy in test_volumetric.py), the float output of the ray marchers before the
octave term existed (tests/data/ms/*_single.npy, rendered from the previous commit), identities
of the octave sum (b = 0 adds nothing; a = b = c = 1 repeats single scattering N times; the escape
weights P^i), and a numpy implementation of the grid model's two bakes (ms_model = 1).

Tolerances (see `_noise`): with R0, R1 the two Mitsuba seeds and P0, P1 two path-tracer seeds, the
per-bin variance of P - R, P = (P0 + P1) / 2, R = (R0 + R1) / 2, is estimated by
s^2 = ((R0 - R1) / 2)^2 + ((P0 - P1) / 2)^2 over 4x4-pixel bins. Energies must agree within 4 standard
deviations of the total plus 1 % (a margin for filtering and float differences between the two
renderers); the mean absolute binned difference within 1.5 mean(s) plus 1 % of the mean bin. For
Gaussian noise mean(s) is about 1.1x the mean absolute difference of two unbiased estimates, so
this allows about 1.7x the noise; a bias of a few per cent fails it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from imaging import case_sets, render

ROOT = Path(__file__).resolve().parent.parent.parent
DATA = Path(__file__).resolve().parent.parent / "data" / "ms"
sys.path.insert(0, str(ROOT / "tools"))
SIZE = (48, 48)
CAMERA = ["position=0,0,4", "target=0,0,0", "fov=40"]


def bin4(image):
    h, w = image.shape
    return image.reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def load_case(name):
    path = DATA / f"{name}.npz"
    if not path.is_file():
        pytest.skip(f"missing Mitsuba reference {path} (run tools/mitsuba_reference.py)")
    with np.load(path) as z:
        return json.loads(str(z["params"])), {k: z[k].astype("f8") for k in z.files if k != "params"}


def grid_texture(params):
    return {"density": DATA / "grids" / f"{params['grid']}.npy"}


def path_traced(ctx, params, seed, samples, frames, **extra):
    r = render(
        ctx,
        "density_grid_path",
        size=SIZE,
        camera=CAMERA,
        textures=grid_texture(params),
        frames=frames,
        sets=case_sets(params, seed=seed, samples_per_frame=samples, **extra),
    )
    return r.read("radiance", "float32").astype("f8")


def _noise(r0, r1, p0, p1):
    """Per-bin standard deviation estimate of P - R (see the module docstring)."""
    b = [bin4(x) for x in (r0, r1, p0, p1)]
    return np.sqrt(((b[0] - b[1]) / 2) ** 2 + ((b[2] - b[3]) / 2) ** 2)


def assert_agrees(p0, p1, r0, r1, what):
    p, r = (p0 + p1) / 2, (r0 + r1) / 2
    s = _noise(r0, r1, p0, p1)
    bp, br = bin4(p), bin4(r)
    energy_sd = np.sqrt((s**2).sum())
    energy_diff = abs(bp.sum() - br.sum())
    energy_tol = 4.0 * energy_sd + 0.01 * br.sum()
    mae = np.abs(bp - br).mean()
    mae_tol = 1.5 * s.mean() + 0.01 * br.mean()
    detail = (
        f"{what}: energy ratio {bp.sum() / br.sum():.4f} (tolerance +-{energy_tol / br.sum():.4f}), "
        f"binned MAE {mae / br.mean():.4f} of the mean (tolerance {mae_tol / br.mean():.4f})"
    )
    print(detail)
    assert energy_diff <= energy_tol, detail
    assert mae <= mae_tol, detail


# --------------------------------------------------------------------------- path tracer


def test_path_tracer_single_scattering_matches_density_grid(ctx):
    """max_bounces = 1 through pixel centres is the integral density_grid's quadrature computes."""
    params, _ = load_case("cumulus_side")
    p0, p1 = (path_traced(ctx, params, seed, 64, 2, max_bounces=1, pixel_jitter="false")[..., 0] for seed in (0, 1))
    marched = render(
        ctx,
        "density_grid",
        size=SIZE,
        camera=CAMERA,
        textures=grid_texture(params),
        sets=case_sets(params, view_steps=256, light_steps=64, ms_model=0),
    ).read("radiance", "float32")[..., 0]
    # density_grid has no noise: its "two seeds" are the same image
    assert_agrees(p0, p1, marched.astype("f8"), marched.astype("f8"), "path tracer (1 bounce) vs density_grid")


@pytest.mark.parametrize("case", ["cumulus_side", "wisps_back"])
def test_path_tracer_single_scattering_matches_mitsuba(ctx, case):
    params, ref = load_case(case)
    p0, p1 = (path_traced(ctx, params, seed, 64, 2, max_bounces=1)[..., 0] for seed in (0, 1))
    assert_agrees(p0, p1, ref["single_0"], ref["single_1"], f"{case}: path tracer (1 bounce) vs Mitsuba max_depth 2")


@pytest.mark.parametrize("case", ["cumulus_front", "puffs_back"])
def test_path_tracer_multiple_scattering_matches_mitsuba(ctx, case):
    params, ref = load_case(case)
    p0, p1 = (path_traced(ctx, params, seed, 32, 8)[..., 0] for seed in (0, 1))
    assert_agrees(p0, p1, ref["multi_0"], ref["multi_1"], f"{case}: path tracer vs Mitsuba volpath max_depth -1")
    # and multiple scattering matters here: the single-scattering reference is far darker
    assert ref["single_0"].sum() < 0.6 * ref["multi_0"].sum()


def test_path_tracer_is_deterministic_and_seeded(ctx):
    params, _ = load_case("puffs_side")
    a = path_traced(ctx, params, 3, 1, 3)
    b = path_traced(ctx, params, 3, 1, 3)
    c = path_traced(ctx, params, 4, 1, 3)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c)[..., 0].mean() > 1e-4
    # alpha counts the samples: 3 frames of 1 sample, none cut by the iteration budget
    np.testing.assert_array_equal(a[..., 3], 3.0)


def test_path_tracer_outside_the_box_and_without_scattering_is_black(ctx):
    params, _ = load_case("puffs_side")
    radiance = path_traced(ctx, params, 0, 1, 1, pixel_jitter="false")[..., 0]
    # camera at z = 4, vertical fov 40 degrees: a pixel centre misses the box [-1, 1]^3 when its ray
    # passes outside the front face (z = 1, 3 units away): |ndc| * tan(20 deg) * 3 > 1
    half = SIZE[0] / 2
    ndc = (np.arange(SIZE[0]) + 0.5 - half) / half
    outside = np.abs(ndc) * np.tan(np.radians(20.0)) * 3.0 > 1.0
    assert outside.sum() == 4
    assert np.all(radiance[:, outside] == 0.0) and np.all(radiance[outside, :] == 0.0)
    assert radiance[~outside][:, ~outside].max() > 0.0
    # albedo 0 absorbs everything at the first collision
    np.testing.assert_array_equal(path_traced(ctx, params, 0, 2, 1, albedo=0.0)[..., 0], 0.0)


def test_path_tracer_accumulation_restarts_when_a_setting_changes(ctx):
    """Live use: samples of old settings never blend into the new image."""
    import shaderlab

    renderer = render(ctx, "density_grid_path", size=(16, 16), frames=3)

    def next_frame(frame, **params):
        renderer.set(**params)
        renderer.draw(shaderlab.FrameInputs(time=frame / 60.0, time_delta=1 / 60.0, frame=frame))
        ctx.finish()
        return renderer.read("radiance", "float32")[..., 3]

    np.testing.assert_array_equal(next_frame(3), 4.0)  # unchanged: a fourth sample
    np.testing.assert_array_equal(next_frame(4, sigma_t=5.0), 1.0)  # new sigma_t: starts over
    np.testing.assert_array_equal(next_frame(5), 2.0)


# --------------------------------------------------------------------------- octave model


# volumetric_clouds' light before the sunlight kernel became its default (with LIGHT_MARCH_DETAIL false).
CLOUDS_LIGHT_BEFORE = {
    "ms_model": 1,
    "use_powder": "true",
    "ambient_strength": 0.8,
    "light_distance": 1.5,
    "fast_light_steps": 3,
}


@pytest.mark.parametrize(
    "name,scene,size,sets,target",
    [
        ("density_grid", "density_grid", (32, 32), {"ms_model": 0}, "radiance"),
        # the fast march with its light march at every sample (march_mode 2), as before the baked
        # light grid (that grid is checked against it in test_volumetric_perf.py)
        ("volumetric_clouds", "volumetric_clouds", (64, 36), {"march_mode": 2}, "radiance"),
        (
            "volumetric_clouds_paper",
            "volumetric_clouds",
            (64, 36),
            {"march_mode": 0, "view_steps": 32, "light_steps": 6},
            "radiance",
        ),
        # (the temporal scenes read the baked light grid, which test_volumetric_perf.py checks against
        # the light marched at every sample; their march is the fast march above)
    ],
)
def test_one_octave_is_exactly_the_single_scattering_of_before(ctx, name, scene, size, sets, target):
    before = np.load(DATA / f"{name}_single.npy")
    if scene != "density_grid":  # the cloud march's light as it was then: its defaults before ms_model 2
        sets = {**sets, **CLOUDS_LIGHT_BEFORE}
    defines = [("LIGHT_MARCH_DETAIL", "false")] if scene != "density_grid" else ()
    now = render(ctx, scene, size=size, sets={**sets, "ms_octaves": 1}, defines=defines).read(target, "float32")
    np.testing.assert_array_equal(now, before)


def _density_grid(ctx, params, **extra):
    """density_grid's radiance; single scattering (or the octaves, with ms_octaves > 1) unless extra
    names another ms_model."""
    extra = {"ms_model": 0, **extra}
    r = render(
        ctx, "density_grid", size=SIZE, camera=CAMERA, textures=grid_texture(params), sets=case_sets(params, **extra)
    )
    return r.read("radiance", "float32")[..., 0].astype("f8")


def test_octaves_with_no_contribution_add_nothing(ctx):
    params, _ = load_case("puffs_front")
    np.testing.assert_array_equal(
        _density_grid(ctx, params, ms_octaves=6, ms_contribution=0.0), _density_grid(ctx, params, ms_octaves=1)
    )


@pytest.mark.parametrize("octaves", [2, 5])
def test_identical_octaves_repeat_single_scattering(ctx, octaves):
    """a = b = c = 1: every octave is octave 0, so the sum is N times single scattering."""
    params, _ = load_case("puffs_side")
    single = _density_grid(ctx, params, ms_octaves=1)
    repeated = _density_grid(
        ctx, params, ms_octaves=octaves, ms_attenuation=1.0, ms_contribution=1.0, ms_eccentricity=1.0
    )
    np.testing.assert_allclose(repeated, octaves * single, rtol=1e-5, atol=1e-7)


def test_path_tracer_reference_image(ctx, regen):
    """The shipped scene as a user first runs it (its default grid, 64 frames = 64 samples per pixel)."""
    from imaging import assert_image_reasonable, assert_matches_reference

    image = render(ctx, "density_grid_path", size=(96, 96)).read("screen")
    assert_image_reasonable(image)
    assert_matches_reference(image, "density_grid_path", regen, mean_tol=1.0, max_tol=24)


def test_escape_correction_weights_octave_i_by_p_to_the_i(ctx):
    """a = b = c = 1 makes every octave equal to single scattering S, so with the escape correction a
    pixel is S * (1 + P + ... + P^(N-1)), P = 1 - T^(1 / thickness), T its view transmittance (alpha)."""
    params, _ = load_case("puffs_side")
    r = (
        render(
            ctx,
            "density_grid",
            size=SIZE,
            camera=CAMERA,
            textures=grid_texture(params),
            sets=case_sets(
                params,
                ms_model=0,
                ms_octaves=4,
                ms_attenuation=1.0,
                ms_contribution=1.0,
                ms_eccentricity=1.0,
                ms_thickness=1.5,
            ),
        )
        .read("radiance", "float32")
        .astype("f8")
    )
    single = _density_grid(ctx, params, ms_octaves=1)
    p = 1.0 - np.maximum(r[..., 3], 1e-30) ** (1.0 / 1.5)
    expected = single * (1.0 + p + p**2 + p**3)
    assert (p[single > 0] < 0.5).any() and (p > 0.9).any()  # thin and thick pixels both tested
    np.testing.assert_allclose(r[..., 0], expected, rtol=1e-4, atol=1e-7)


def _trilinear(volume, p):
    """GL linear + clamp-to-edge lookup of (nz, ny, nx) `volume` at points p (..., 3) in [-1, 1]^3."""
    from test_volumetric import trilinear

    return trilinear(volume, p)


def test_multiple_scattering_grid_matches_numpy(ctx):
    """ms_model = 1: the reduced sun grid and the fluence grid (geometric series of Hillaire 2020 in
    3D) against a numpy implementation of their definitions (ms_fluence.comp.glsl's docstring)."""
    params, _ = load_case("puffs_side")
    sigma, albedo, g = params["sigma_t"], params["albedo"], params["g"]
    r = render(
        ctx,
        "density_grid",
        size=(8, 8),
        camera=CAMERA,
        textures=grid_texture(params),
        sets=case_sets(params, ms_model=1),
    )
    density = np.load(DATA / "grids" / f"{params['grid']}.npy").astype("f8")
    sun_grid, fluence = r.read("ms_sun")[..., 0], r.read("ms_fluence")[..., 0]
    n = sun_grid.shape[0]
    axis = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")
    centres = np.stack([x, y, z], axis=-1)
    reduced = sigma * (1.0 - albedo * g)
    reduced_albedo = albedo * (1.0 - g) / (1.0 - albedo * g)
    sun = np.asarray(params["sun_dir"])

    def to_exit(p, d):
        with np.errstate(divide="ignore"):
            t = np.maximum((-1.0 - p) / d, (1.0 - p) / d)
        return np.maximum(t.min(axis=-1), 0.0)

    dt = to_exit(centres, sun) / 48.0
    depth = sum(reduced * _trilinear(density, centres + sun * ((i + 0.5) * dt)[..., None]) * dt for i in range(48))
    np.testing.assert_allclose(sun_grid, np.exp(-depth), rtol=2e-3, atol=1e-5)

    cells = np.random.default_rng(5).integers(0, n, (40, 3))
    p = centres[cells[:, 2], cells[:, 1], cells[:, 0]]
    k = np.arange(64)
    dz = 1.0 - (2.0 * k + 1.0) / 64.0
    phi = 2.39996323 * k
    dirs = np.stack([np.sqrt(1 - dz * dz) * np.cos(phi), np.sqrt(1 - dz * dz) * np.sin(phi), dz], axis=-1)
    once = np.zeros(len(p))
    transfer = np.zeros(len(p))
    for d in dirs:
        step = to_exit(p, d) / 24.0
        transmittance = np.ones(len(p))
        for j in range(24):
            q = p + d * ((j + 0.5) * step)[:, None]
            step_t = np.exp(-reduced * _trilinear(density, q) * step)
            scattered = transmittance * reduced_albedo * (1.0 - step_t)
            once += scattered * _trilinear(sun_grid.astype("f8"), q)
            transfer += scattered
            transmittance *= step_t
    expected = (once / 64.0) / np.maximum(1.0 - transfer / 64.0, 1e-3)
    assert expected.max() > 10.0 * expected.min()  # bright interior and dim edge texels both sampled
    np.testing.assert_allclose(fluence[cells[:, 2], cells[:, 1], cells[:, 0]], expected, rtol=5e-3, atol=1e-4)


@pytest.mark.parametrize("model", [{"ms_octaves": 4}, {"ms_model": 1}], ids=["octaves", "grid"])
def test_multiple_scattering_models_are_closer_to_mitsuba_than_single_scattering(ctx, model):
    """Against full multiple scattering (mean of the two Mitsuba seeds): in every case both the energy
    and the 4x4-binned error improve on single scattering, and the mean error at least halves."""
    import fit_multiple_scattering as fit

    errors = []
    for name in fit.CASES:
        params, ref = load_case(name)
        truth = (ref["multi_0"] + ref["multi_1"]) / 2.0
        single, approx = _density_grid(ctx, params, ms_octaves=1), _density_grid(ctx, params, **model)
        (e_single, err_single), (e_approx, err_approx) = fit.metrics(single, truth), fit.metrics(approx, truth)
        assert abs(np.log(e_approx)) < abs(np.log(e_single)), (name, e_single, e_approx)
        assert err_approx < err_single, (name, err_single, err_approx)
        errors.append((err_single, err_approx))
    assert np.mean([e[1] for e in errors]) < 0.5 * np.mean([e[0] for e in errors])


# --------------------------------------------------------------------------- light field (ms_model 2)


@pytest.mark.parametrize(
    "case",
    [f"{grid}_{light}" for grid in ("cumulus", "puffs", "wisps") for light in ("front", "side", "back")],
)
def test_light_field_is_within_the_target_of_full_multiple_scattering(ctx, case):
    """ms_model = 2 against Mitsuba's full multiple scattering (mean of two seeds; the GLSL path tracer
    agrees with it, above): image energy within +-10 % and mean absolute error after 4x4 binning at most
    15 % of the mean bin, the issue's targets, in all nine cases: the six that fit ms_beam_g and ms_tail
    and the three held out of the fit (cumulus_side, puffs_back, wisps_front)."""
    import fit_multiple_scattering as fit

    params, ref = load_case(case)
    truth = (ref["multi_0"] + ref["multi_1"]) / 2.0
    energy, error = fit.metrics(_density_grid(ctx, params, ms_model=2), truth)
    single_energy, _ = fit.metrics(_density_grid(ctx, params), truth)
    print(f"{case}: light field energy {energy:.3f}, binned error {error:.3f} (single scattering {single_energy:.3f})")
    assert abs(energy - 1.0) <= 0.10, (case, energy)
    assert error <= 0.15, (case, error)
    assert single_energy < 0.6  # multiple scattering carries most of the light here


def test_light_field_bakes_match_numpy(ctx):
    """ms_model = 2: the first order of the light field (the delta-Eddington-reduced sun scattered once
    by what HG(g) leaves when its forward peak of mass f = g^2 is cut off flat, gathered from 64
    directions) and the sum of orders 2.. with the geometric tail, against a numpy implementation of
    their definitions (ms_scatter / ms_combine .comp.glsl); the cut found here by quadrature."""
    from test_volumetric import trilinear

    params, _ = load_case("puffs_side")
    sigma, albedo, g = params["sigma_t"], params["albedo"], params["g"]
    r = render(
        ctx,
        "density_grid",
        size=(8, 8),
        camera=CAMERA,
        textures=grid_texture(params),
        sets=case_sets(params, ms_model=2, ms_tail=0.3),  # this medium's tail ratio is about 0.32
    )
    density = np.load(DATA / "grids" / f"{params['grid']}.npy").astype("f8")
    f = g * g
    reduced, reduced_albedo, reduced_g = (
        sigma * (1 - albedo * f),
        albedo * (1 - f) / (1 - albedo * f),
        (g - f) / (1 - f),
    )
    sun_grid = r.read("ms_sun")[..., 0].astype("f8")
    order1 = r.read("ms_order1").astype("f8")
    n = sun_grid.shape[0]
    axis = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    sun = np.asarray(params["sun_dir"])

    def to_exit(p, d):
        with np.errstate(divide="ignore"):
            t = np.maximum((-1.0 - p) / d, (1.0 - p) / d)
        return np.maximum(t.min(axis=-1), 0.0)

    def hg(c, gg):
        return (1 - gg * gg) / (4 * np.pi * (1 + gg * gg - 2 * gg * c) ** 1.5)

    # the first order's remainder: (1 - f) R = min(HG(g), cap), the cap where the mass above it is f
    mu = np.linspace(-1.0, 1.0, 200001)
    caps = np.geomspace(hg(-1.0, g), hg(1.0, g), 4001)
    above = np.array([2 * np.pi * np.trapezoid(np.maximum(hg(mu, g) - c, 0.0), mu) for c in caps])
    cap = np.interp(-f, -above, caps)  # mass above the cap falls as the cap rises
    remainder = np.minimum(hg(mu, g), cap) / (1 - f)
    assert abs(2 * np.pi * np.trapezoid(remainder, mu) - 1.0) < 1e-3  # a phase function
    # the cut sits in the forward peak (at about 42 degrees for g = 0.8), so the back-scatter is HG(g)'s,
    # where HG(g') has 1.6x it; the first moment is above g'
    assert hg(np.cos(np.radians(30.0)), g) > cap > hg(np.cos(np.radians(60.0)), g)
    assert (1 - f) * hg(-1.0, reduced_g) > 1.5 * hg(-1.0, g)
    assert 2 * np.pi * np.trapezoid(remainder * mu, mu) > reduced_g

    # the reduced sun transmittance grid: 48 midpoint steps of sigma_t (1 - albedo g^2)
    cells = np.random.default_rng(7).integers(0, n, (40, 3))
    p = np.stack([axis[cells[:, 0]], axis[cells[:, 1]], axis[cells[:, 2]]], axis=-1)
    dt = to_exit(p, sun) / 48.0
    depth = sum(reduced * trilinear(density, p + sun * ((i + 0.5) * dt)[:, None]) * dt for i in range(48))
    np.testing.assert_allclose(sun_grid[cells[:, 2], cells[:, 1], cells[:, 0]], np.exp(-depth), rtol=2e-3, atol=1e-5)

    k = np.arange(64)
    dz = 1.0 - (2.0 * k + 1.0) / 64.0
    phi = 2.39996323 * k
    dirs = np.stack([np.sqrt(1 - dz * dz) * np.cos(phi), np.sqrt(1 - dz * dz) * np.sin(phi), dz], axis=-1)
    fluence, flux = np.zeros(len(p)), np.zeros((len(p), 3))
    for d in dirs:
        step = to_exit(p, d) / 24.0
        transmittance, radiance = np.ones(len(p)), np.zeros(len(p))
        for j in range(24):
            q = p + d * ((j + 0.5) * step)[:, None]
            step_t = np.exp(-reduced * trilinear(density, q) * step)
            source = trilinear(sun_grid, q) * np.minimum(hg(d @ sun, g), cap) / (1 - f)
            radiance += np.where(transmittance >= 1e-4, transmittance * reduced_albedo * (1 - step_t) * source, 0.0)
            transmittance = np.where(transmittance >= 1e-4, transmittance * step_t, transmittance)
        fluence += radiance
        flux -= d * radiance[:, None]
    got = order1[cells[:, 2], cells[:, 1], cells[:, 0]]
    assert fluence.max() > 10.0 * fluence.min()  # lit and shadowed texels both sampled
    np.testing.assert_allclose(got[:, 0], fluence * 4 * np.pi / 64, rtol=5e-3, atol=1e-4)
    np.testing.assert_allclose(got[:, 1:], flux * 4 * np.pi / 64, rtol=5e-3, atol=2e-4)
    # summed over the texels, the flux of once-scattered sunlight runs with the sun's light (g' > 0)
    along = -(got[:, 1:] @ sun).sum()
    print("flux along the sun's light / total |flux|:", along / np.linalg.norm(got[:, 1:], axis=1).sum())
    assert along > 0.3 * np.linalg.norm(got[:, 1:], axis=1).sum()

    # ms_field = orders 2 .. K-1 + order K / (1 - r), r = order K / order K-1 clamped to [0, ms_tail],
    # the orders (on a coarser grid) sampled linearly at the field's texel centres; order 1, the view's
    # other lobe, is not in it
    import shaderlab

    names = [t for t in shaderlab.load_scene("density_grid").targets if t.startswith("ms_order")]
    orders = [r.read(name).astype("f8") for name in sorted(names, key=lambda t: int(t[len("ms_order") :]))]
    field = r.read("ms_field").astype("f8")
    m = field.shape[0]
    centres = (np.arange(m) + 0.5) / m * 2.0 - 1.0
    z, y, x = np.meshgrid(centres, centres, centres, indexing="ij")
    points = np.stack([x, y, z], axis=-1)
    at = [np.stack([trilinear(o[..., c], points) for c in range(4)], axis=-1) for o in orders]
    last, before = at[-1][..., :1], at[-2][..., :1]
    raw = np.divide(last, before, out=np.zeros_like(last), where=before > 0)
    expected = sum(at[1:-1]) + at[-1] / (1 - np.clip(raw, 0.0, 0.3))
    assert len(orders) >= 6 and orders[1].shape[0] < m  # several orders, the later ones coarser
    assert (raw > 0.3).mean() > 0.5  # the clamp acts
    np.testing.assert_allclose(field, expected, rtol=2e-3, atol=1e-6 * np.abs(expected).max())
    # the tail alone: the field with ms_tail = 0.3 minus the field without a tail (only the last bake
    # runs again) is order K * r / (1 - r), r clamped to 0.3 (0.32 unclamped would give 9 % more)
    r.set(ms_tail=0.0)
    r.goto(0).step()
    ctx.finish()
    tail = field[..., 0] - r.read("ms_field").astype("f8")[..., 0]
    clamped = np.clip(raw[..., 0], 0.0, 0.3)
    inside = last[..., 0] > 1e-3 * last.max()
    np.testing.assert_allclose(tail[inside], (last[..., 0] * clamped / (1 - clamped))[inside], rtol=0.05)


def test_a_bake_that_reads_another_bake_follows_a_new_sun(ctx):
    """Live use: after sun_dir changes, every bake downstream of the sun grid runs again (the fluence
    passes of ms_model 1 and 2 read the sun grid, not sun_dir), so the fluence equals a fresh render's."""
    params, _ = load_case("puffs_side")
    other = case_sets(params, ms_model=1, sun_dir="-0.25,0.3,-0.92")
    lab = render(
        ctx,
        "density_grid",
        size=(8, 8),
        camera=CAMERA,
        textures=grid_texture(params),
        sets=case_sets(params, ms_model=1),
    )
    first = lab.read("ms_fluence").copy()
    lab.set(sun_dir=(-0.25, 0.3, -0.92))
    lab.goto(0).step()
    ctx.finish()
    fresh = render(ctx, "density_grid", size=(8, 8), camera=CAMERA, textures=grid_texture(params), sets=other)
    assert np.abs(first - fresh.read("ms_fluence")).max() > 0.01  # the sun moved the field
    np.testing.assert_array_equal(lab.read("ms_fluence"), fresh.read("ms_fluence"))


def test_light_field_only_adds_light_for_any_phase(ctx):
    """Every term of ms_model 2 is light scattered more than once, so the image is finite and at least
    single scattering everywhere, and brighter in all: here with back-scattering (g < 0, no forward peak
    to reduce) and albedo 1 (no absorption: only the tail's clamp bounds the orders)."""
    params, _ = load_case("puffs_side")
    sets = {**case_sets(params), "g": -0.4, "albedo": 1.0, "ms_model": 0}
    lab = render(ctx, "density_grid", size=(16, 16), camera=CAMERA, textures=grid_texture(params), sets=sets)
    single = lab.read("radiance", "float32")[..., 0].astype("f8")
    lab.set(ms_model=2)
    lab.goto(0).step()
    ctx.finish()
    field = lab.read("radiance", "float32")[..., 0].astype("f8")
    assert np.isfinite(field).all() and np.isfinite(lab.read("ms_field")).all()
    assert (field >= single * (1 - 1e-5) - 1e-7).all()
    assert field.sum() > 1.2 * single.sum()
