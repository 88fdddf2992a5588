"""The lighting and density terms of the cloud march (glsl/volumetric/march.glsl) and the
Perlin-Worley channel of the shape noise, evaluated by test programs on a grid of points and
compared with numpy implementations of the formulas as documented (paper eqs. 11, 15, 18, 19;
Schneider's powder term; the darkness threshold; the ambient gradient; the height profile).

The fast-march and reference-image tests compare the march with itself; these do not: each term is
written out again below from its definition, so a wrong constant in the shader shows up here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from imaging import render
from test_volumetric import lowbias32, unit_float

TEST_SCENES = Path(__file__).resolve().parent.parent / "scenes" / "volumetric"
SCENE = TEST_SCENES / "march_terms.toml"
WIDTH, HEIGHT = 32, 16

# Parameters of the test (the scene's defaults except where a value makes a term visible).
BASE = dict(
    coverage=0.8,
    density=1.3,
    extinction=6.0,
    light_absorption=1.2,
    darkness_threshold=0.0,
    g_forward=0.6,
    g_back=-0.3,
    back_scatter=0.2,
    ambient_strength=0.8,
    use_powder=True,
    cloud_bottom=1.5,
    cloud_top=4.0,
    shape_size=3.0,
    detail_size=0.8,
    detail_strength=0.45,
    weather_size=5.0,
    wind=(0.25, 0.05),
    sun_dir=(-0.55, 0.5, -0.6),
    sun_color=(1.0, 0.9, 0.7),
    sun_intensity=12.0,
    sky_zenith=(0.1, 0.25, 0.65),
    sky_horizon=(0.5, 0.62, 0.8),
    light_distance=1.5,
    light_steps=6,
    march_mode=0,
    fast_light_steps=3,
    grid_scale=0.37,
)
TIME = 2.0


def _cli(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return ",".join(map(str, value))
    return str(value)


# --------------------------------------------------------------------------- textures


def _textures(tmp_path_factory):
    """Small random noise textures, biased so that most of the layer has cloud, as .npy files."""
    rng = np.random.default_rng(20)
    shape = rng.uniform(0.3, 1.0, (8, 8, 8, 4)).astype("f4")
    shape[..., 0] = rng.uniform(0.5, 1.0, (8, 8, 8))  # Perlin-Worley
    detail = rng.uniform(0.0, 1.0, (8, 8, 8, 4)).astype("f4")
    weather_gl = rng.uniform(0.0, 1.0, (8, 8, 4)).astype("f4")  # [t, s] in GL order, t up
    weather_gl[..., 0] = rng.uniform(0.5, 1.0, (8, 8))
    weather_gl[..., 2] = rng.uniform(0.5, 1.0, (8, 8))
    weather_gl[..., 3] = rng.uniform(0.4, 1.0, (8, 8))
    folder = tmp_path_factory.mktemp("march_terms")
    files = {}
    for name, data in (("shape", shape), ("detail", detail), ("weather", weather_gl[::-1])):
        files[name] = folder / f"{name}.npy"
        np.save(files[name], data)
    return shape, detail, weather_gl, files


def sample_repeat(texture, coords):
    """GL linear filtering with repeat wrap: texture (n_last, ..., n_first, c) indexed [.., y, x],
    coords (..., dims) normalised with x first; texel centres at (i + 0.5) / n."""
    dims = coords.shape[-1]
    sizes = np.array(texture.shape[:dims][::-1])  # x, y(, z)
    u = coords * sizes - 0.5
    i0 = np.floor(u).astype(int)
    f = u - i0
    result = 0.0
    for corner in range(1 << dims):
        offset = np.array([(corner >> k) & 1 for k in range(dims)])
        weight = np.prod(np.where(offset, f, 1.0 - f), axis=-1)
        index = (i0 + offset) % sizes
        texel = texture[tuple(index[..., k] for k in reversed(range(dims)))]
        result = result + weight[..., None] * texel
    return result


# --------------------------------------------------------------------------- numpy terms


def sat(x):
    return np.clip(x, 0.0, 1.0)


def remap(x, a, b, c, d):
    return c + (x - a) * (d - c) / (b - a)


# Schneider's cloud-type gradients (lib/volume.glsl): (a, b, c, d) of SAT(R(h, a, b, 0, 1)) * SAT(R(h, c, d, 1, 0))
CLOUD_TYPE_RAMPS = {
    "stratus": (0.0, 0.05, 0.15, 0.3),
    "cumulus": (0.0, 0.06, 0.4, 0.7),
    "cumulonimbus": (0.0, 0.05, 0.75, 1.0),
}


def cloud_type_ramp(h, ramp):
    a, b, c, d = ramp
    return sat(remap(h, a, b, 0.0, 1.0)) * sat(remap(h, c, d, 1.0, 0.0))


def cloud_type_gradient(h, cloud_type):
    """Weights 1 - SAT(2t), 1 - |2t - 1|, SAT(2t - 1) of the stratus, cumulus and cumulonimbus ramps."""
    t = sat(cloud_type)
    return (
        (1.0 - sat(2.0 * t)) * cloud_type_ramp(h, CLOUD_TYPE_RAMPS["stratus"])
        + (1.0 - np.abs(2.0 * t - 1.0)) * cloud_type_ramp(h, CLOUD_TYPE_RAMPS["cumulus"])
        + sat(2.0 * t - 1.0) * cloud_type_ramp(h, CLOUD_TYPE_RAMPS["cumulonimbus"])
    )


def hg(cos_theta, g):
    return (1.0 - g * g) / (4.0 * np.pi * (1.0 + g * g - 2.0 * g * cos_theta) ** 1.5)


class Clouds:
    """march.glsl's density and lighting, from the definitions in its comments and the paper."""

    def __init__(self, params, shape, detail, weather, time):
        self.p, self.shape, self.detail, self.weather, self.time = params, shape, detail, weather, time

    def height_fraction(self, y):
        return sat((y - self.p["cloud_bottom"]) / (self.p["cloud_top"] - self.p["cloud_bottom"]))

    def density(self, pos, with_detail):
        p = self.p
        wind = np.array([p["wind"][0], 0.0, p["wind"][1]])
        h = self.height_fraction(pos[..., 1])
        moved = pos + wind * self.time
        w = sample_repeat(self.weather, moved[..., [0, 2]] / p["weather_size"])
        # eq. 18: WM_c = max(w_c0, SAT(g_c - 0.5) * w_c1 * 2)
        coverage_here = np.maximum(w[..., 0], sat(p["coverage"] - 0.5) * w[..., 1] * 2.0)
        if p.get("cloud_type", -1.0) < 0.0:
            # eq. 19: SA = SR_b * SR_t with SR_b = SAT(R(p_h, 0, 0.07, 0, 1)), SR_t = SAT(R(p_h, w_h 0.2, w_h, 1, 0))
            altering = sat(remap(h, 0.0, 0.07, 0.0, 1.0)) * sat(remap(h, w[..., 2] * 0.2, w[..., 2], 1.0, 0.0))
        else:
            # the cloud type lowered by the weather map's peak height: cloud_type * mix(1, w_h, variation)
            variation = p.get("cloud_type_variation", 0.5)
            local_type = sat(p["cloud_type"] * (1.0 + (w[..., 2] - 1.0) * variation))
            altering = cloud_type_gradient(h, local_type)
        shear = wind * (h * 0.5 / max(np.linalg.norm(p["wind"]), 1e-3))[..., None]
        s = sample_repeat(self.shape, (moved + shear) / p["shape_size"])
        low_freq_fbm = 0.625 * s[..., 1] + 0.25 * s[..., 2] + 0.125 * s[..., 3]
        base_shape = remap(s[..., 0], -(1.0 - low_freq_fbm), 1.0, 0.0, 1.0)
        shaped = sat(remap(base_shape * altering, 1.0 - p["coverage"] * coverage_here, 1.0, 0.0, 1.0))
        # height profile: (0.3 + 0.7 h) ramped in over h in [0, 0.1], faded out over [0.9, 1], times the
        # weather map's A, the global density and 2
        profile = (0.3 + 0.7 * h) * sat(h / 0.1) * sat((1.0 - h) / 0.1) * w[..., 3] * p["density"] * 2.0
        empty = (coverage_here * altering <= 0.0) | (shaped <= 0.0)
        if not with_detail:
            return np.where(empty, 0.0, shaped * profile)
        d = sample_repeat(self.detail, (moved + wind * self.time * 1.5) / p["detail_size"])
        detail_fbm = sat(remap(0.625 * d[..., 0] + 0.25 * d[..., 1] + 0.125 * d[..., 2], 0.3, 0.7, 0.0, 1.0))
        erosion = (
            p["detail_strength"]
            * np.exp(-p["coverage"] * 0.75)
            * (detail_fbm + (1.0 - 2.0 * detail_fbm) * sat(h * 5.0))
        )
        return np.where(empty, 0.0, sat(remap(shaped, erosion, 1.0, 0.0, 1.0)) * profile)

    def light_optical_depth(self, pos, sun):
        """eq. 15 toward the sun up to the layer top or light_distance: midpoint sum (mode 0) or
        steps doubling in length (mode 1, stopping past optical depth 5.3), times sigma_t."""
        p = self.p
        reach = np.minimum((p["cloud_top"] - pos[..., 1]) / max(sun[1], 0.05), p["light_distance"])
        depth = np.zeros(pos.shape[:-1])
        scale = p["extinction"] * p["light_absorption"]
        if p["march_mode"] == 0:
            dt = reach / p["light_steps"]
            for i in range(p["light_steps"]):
                depth += self.density(pos + sun * ((i + 0.5) * dt)[..., None], False) * dt
            return depth * scale
        n = p["fast_light_steps"]
        first = reach / (2.0**n - 1.0)
        start = np.zeros_like(depth)
        active = np.ones(depth.shape, bool)
        for i in range(n):
            dt = first * 2.0**i
            depth += np.where(active, self.density(pos + sun * (start + 0.5 * dt)[..., None], False) * dt, 0.0)
            start += dt
            active &= depth * scale <= 5.3
        return depth * scale

    def in_scattered(self, pos, sun, cos_theta):
        p = self.p
        cloud = self.density(pos, True)
        light_depth = self.light_optical_depth(pos, sun)
        # Beer's law, with sun transmittance below the darkness threshold cut to 0 (rescaled to [0, 1])
        threshold = p["darkness_threshold"]
        sun_t = sat((np.exp(-light_depth) - threshold) / (1.0 - threshold))
        if p["use_powder"]:
            # powder 1 - exp(-2 tau) at tau = 2 light depth + 0.05 sigma, faded in away from the sun
            tau = 2.0 * light_depth + cloud * p["extinction"] * 0.05
            sun_t = sun_t * (1.0 + (1.0 - np.exp(-2.0 * tau) - 1.0) * (0.5 - 0.5 * cos_theta))
        phase = (1 - p["back_scatter"]) * hg(cos_theta, p["g_forward"]) + p["back_scatter"] * hg(cos_theta, p["g_back"])
        h = self.height_fraction(pos[..., 1])[..., None]
        horizon, zenith = np.array(p["sky_horizon"]) * 0.25, np.array(p["sky_zenith"])
        ambient = p["ambient_strength"] * (horizon + (zenith - horizon) * h)
        sun_light = np.array(p["sun_color"]) * p["sun_intensity"] * (phase * sun_t)[..., None]
        return sun_light + ambient


def grid_points(p):
    """The sample points of march_terms.frag.glsl, (HEIGHT, WIDTH, 3) with row 0 at the top."""
    i = np.arange(WIDTH) + 0.5
    j = (np.arange(HEIGHT) + 0.5)[::-1]
    x = np.broadcast_to(p["grid_scale"] * i + 0.11, (HEIGHT, WIDTH))
    y = np.broadcast_to(
        (p["cloud_bottom"] - 0.1 + j / HEIGHT * (p["cloud_top"] - p["cloud_bottom"] + 0.2))[:, None], (HEIGHT, WIDTH)
    )
    z = np.broadcast_to(0.23 * i + 0.7, (HEIGHT, WIDTH))
    cos_theta = np.broadcast_to(-1.0 + 2.0 * i / WIDTH, (HEIGHT, WIDTH))
    return np.stack([x, y, z], axis=-1), cos_theta


@pytest.fixture(scope="module")
def terms(ctx, tmp_path_factory):
    shape, detail, weather, files = _textures(tmp_path_factory)

    def run(**changes):
        params = {**BASE, **changes}
        r = render(
            ctx,
            SCENE,
            sets={k: _cli(v) for k, v in params.items()},
            time=TIME,
            textures={k: str(v) for k, v in files.items()},
        )
        model = Clouds(params, shape, detail, weather, TIME)
        return r.read("density_terms", "float32"), r.read("lighting", "float32")[..., :3], model

    return run


def _sun(params):
    s = np.array(params["sun_dir"], "f8")
    return s / np.linalg.norm(s)


def test_density_with_and_without_detail(terms):
    shader, _, model = terms()
    pos, _ = grid_points(BASE)
    cheap, full = model.density(pos, False), model.density(pos, True)
    assert (full > 0.05).mean() > 0.3 and (cheap == 0).mean() > 0.05  # the grid sees cloud and gaps
    np.testing.assert_allclose(shader[..., 3], model.height_fraction(pos[..., 1]), atol=1e-5)
    np.testing.assert_allclose(shader[..., 0], cheap, atol=2e-4, err_msg="cloudDensity(p, false)")
    np.testing.assert_allclose(shader[..., 1], full, atol=2e-4, err_msg="cloudDensity(p, true)")
    assert np.all(shader[..., 1] <= shader[..., 0] + 1e-6)  # detail only erodes


@pytest.mark.parametrize("cloud_type,variation", [(0.0, 0.5), (0.3, 0.0), (0.5, 0.5), (0.9, 1.0)])
def test_density_with_cloud_type(terms, cloud_type, variation):
    """cloud_type >= 0: the cloud-type gradient replaces eq. 19's shape altering, in the cheap and full
    density and so in the light march."""
    shader, _, model = terms(cloud_type=cloud_type, cloud_type_variation=variation)
    pos, _ = grid_points(BASE)
    cheap, full = model.density(pos, False), model.density(pos, True)
    assert (cheap > 0.05).mean() > 0.1 and (cheap == 0).mean() > 0.1  # the grid sees cloud and gaps
    np.testing.assert_allclose(shader[..., 0], cheap, atol=2e-4, err_msg="cloudDensity(p, false)")
    np.testing.assert_allclose(shader[..., 1], full, atol=2e-4, err_msg="cloudDensity(p, true)")
    np.testing.assert_allclose(shader[..., 2], model.light_optical_depth(pos, _sun(BASE)), rtol=1e-3, atol=1e-3)


@pytest.mark.parametrize("march_mode", [0, 1])
def test_light_optical_depth(terms, march_mode):
    shader, _, model = terms(march_mode=march_mode)
    pos, _ = grid_points(BASE)
    expected = model.light_optical_depth(pos, _sun(BASE))
    assert expected.max() > 3.0 and (expected < 1.0).mean() > 0.1  # lit and shadowed samples
    np.testing.assert_allclose(shader[..., 2], expected, rtol=1e-3, atol=1e-3)


@pytest.mark.parametrize(
    "case",
    [
        dict(),  # in-scattering with powder and ambient
        dict(use_powder=False),  # without powder
        dict(darkness_threshold=0.4),  # darkness threshold (the storm preset's kind)
        dict(darkness_threshold=0.4, use_powder=False),
        dict(ambient_strength=2.5, sun_intensity=0.0),  # ambient alone
        dict(march_mode=1, back_scatter=0.5, g_back=-0.4),
    ],
    ids=["powder", "no-powder", "darkness", "darkness-no-powder", "ambient", "fast-light"],
)
def test_in_scattered_light(terms, case):
    _, shader, model = terms(**case)
    params = {**BASE, **case}
    pos, cos_theta = grid_points(params)
    expected = model.in_scattered(pos, _sun(params), cos_theta)
    assert expected.std() > 0.05
    np.testing.assert_allclose(shader, expected, rtol=1e-3, atol=1e-3)


def test_darkness_threshold_and_powder_change_the_light(terms):
    """The cases above are not all the same picture: each switch moves the light by a clear margin."""
    base = terms()[1]
    assert np.abs(terms(use_powder=False)[1] - base).max() > 0.5
    assert np.abs(terms(darkness_threshold=0.4)[1] - base).max() > 0.5


# --------------------------------------------------------------------------- Perlin-Worley shape channel


def perlin_tileable(p, cells, salt):
    """Gradient noise with quintic fade, `cells` lattice cells per period, unit gradients from the
    lowbias32 hash as in lib/worley.glsl (z uniform in [-1, 1], azimuth uniform), scaled by 1.5."""
    q = p * cells
    i0 = np.floor(q).astype(np.int64)
    f = q - i0
    u = f**3 * (f * (f * 6.0 - 15.0) + 10.0)
    corners = []
    with np.errstate(over="ignore"):
        for k in range(8):
            o = np.array([k & 1, (k >> 1) & 1, (k >> 2) & 1])
            c = (i0 + o) % cells
            index = (c[..., 0] + cells * (c[..., 1] + cells * c[..., 2])).astype(np.uint32)
            h = lowbias32(np.uint32(salt) * np.uint32(0x85EBCA6B) + index)
            z = unit_float(h) * 2.0 - 1.0
            a = unit_float(h ^ np.uint32(0x5BD1E995)) * 2.0 * np.pi
            r = np.sqrt(1.0 - z * z)
            gradient = np.stack([r * np.cos(a), r * np.sin(a), z], axis=-1)
            corners.append((gradient * (f - o)).sum(-1))

    def lerp(a, b, t):
        return a + (b - a) * t

    x = [lerp(corners[2 * m], corners[2 * m + 1], u[..., 0]) for m in range(4)]
    return lerp(lerp(x[0], x[1], u[..., 1]), lerp(x[2], x[3], u[..., 1]), u[..., 2]) * 1.5


def perlin_worley_reference(n, cells, salt, texels):
    """R of the shape bake: Perlin fbm (4 octaves, amplitude halving, mapped by 0.5 + 1.1 x and
    clamped) lifted by the Worley fbm w as clamp(remap(perlin, -w, 1, 0, 1)) (Schneider 2015)."""
    from test_volumetric import worley_fbm_reference

    p = (texels + 0.5) / n
    total = sum(0.5 ** (o + 1) for o in range(4))
    fbm = sum(0.5 ** (o + 1) * perlin_tileable(p, cells << o, salt + 32 + o) for o in range(4)) / total
    perlin = sat(0.5 + 1.1 * fbm)
    worley = worley_fbm_reference(n, cells, salt, texels)
    return sat((perlin + worley) / (1.0 + worley))


def test_shape_noise_red_channel_is_perlin_worley(ctx):
    baked = render(ctx, TEST_SCENES / "worley_bake.toml").read("shape_noise")  # BASE_CELLS 2, seed 7
    texels = np.random.default_rng(21).integers(0, 16, (400, 3))
    x, y, z = texels.T
    expected = perlin_worley_reference(16, 2, 7 * 64, texels)
    assert 0.05 < expected.std() and 0.0 < expected.mean() < 1.0
    np.testing.assert_allclose(baked[z, y, x, 0], expected, atol=1e-4)
