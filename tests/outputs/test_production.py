"""Production renders: supersampling, motion blur, poster tiles, EXR / 16-bit PNG /
colour chunks, keyframed parameters. Every expected value comes from an independent computation:
a 16x render box-filtered in numpy, renders at the sample times averaged in numpy, the untiled
render, numpy's interpolation, and files read back with readers that are not the writers."""

from __future__ import annotations

import numpy as np
import pytest
from exr_reader import read_exr

import shaderlab


def srgb_to_linear(v):
    v = np.asarray(v, "f8")
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(v):
    v = np.clip(np.asarray(v, "f8"), 0, 1)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055)


# A disc moving right at 40 px/s over a dark background: every edge is sharp, so both the
# supersampled edges and the motion-blurred streak differ a lot from one sample.
MOVING_DISC = """
void mainImage(out vec4 c, in vec2 p) {
    vec2 centre = vec2(12.0 + 40.0 * iTime, 0.5 * iResolution.y);
    float inside = step(length(p - centre), 7.0);
    c = vec4(mix(vec3(0.05, 0.1, 0.2), vec3(1.0, 0.8, 0.3), inside), 1.0);
}
"""


def test_sample_pattern_is_stratified_and_n_rooks():
    from shaderlab.lab.lab import sample_offsets

    for n in (2, 3, 4, 5):
        points = np.array(sample_offsets(n)) + 0.5
        assert points.shape == (n * n, 2) and np.all((points > 0) & (points < 1))
        cells = {(int(x * n), int(y * n)) for x, y in points}
        assert len(cells) == n * n  # one sample in each of the n x n cells
        assert len({int(x * n * n) for x in points[:, 0]}) == n * n  # one in each of the n^2 columns
        assert len({int(y * n * n) for y in points[:, 1]}) == n * n  # and rows
        assert np.allclose(points.mean(axis=0), 0.5)  # no bias: the pattern is centred on the pixel


def test_ssaa_edges_match_a_16x_render_filtered_down(ctx):
    """sdf_primitives at 4x4 samples against a 16x-size render box-filtered in linear light.

    Stated error (8-bit codes, RGB): mean < 0.5, 99th percentile <= 4, and on the edge pixels
    (where one sample is off by more than 8 codes) the mean error at least 5x smaller than one
    sample's. Measured on llvmpipe: mean 0.23, p99 3 against one sample's mean 2.6.
    """
    w, h = 96, 54
    one = shaderlab.render("sdf_primitives", size=(w, h), ctx=ctx)[..., :3].astype("f8")
    aa = shaderlab.render("sdf_primitives", size=(w, h), ssaa=4, ctx=ctx)[..., :3].astype("f8")
    big = shaderlab.render("sdf_primitives", size=(16 * w, 16 * h), ctx=ctx)[..., :3]
    linear = srgb_to_linear(big / 255.0).reshape(h, 16, w, 16, 3).mean(axis=(1, 3))
    reference = np.rint(linear_to_srgb(linear) * 255.0)
    err_aa, err_one = np.abs(aa - reference), np.abs(one - reference)
    assert err_aa.mean() < 0.5 and np.percentile(err_aa, 99) <= 4, (err_aa.mean(), np.percentile(err_aa, 99))
    edges = err_one.max(axis=-1) > 8
    assert edges.sum() > 50  # the scene has edges to test
    assert err_aa[edges].mean() * 5 < err_one[edges].mean(), (err_aa[edges].mean(), err_one[edges].mean())


def test_ssaa_jitters_mesh_passes_through_the_projection(ctx):
    """A mesh pass over a full-screen pass (tests/scenes/core/mesh.toml): 4x4 samples against a
    16x render filtered down. Stated: mean < 0.05 codes and p99 <= 1 (one sample: mean 0.32, max 13)."""
    from pathlib import Path

    scene = Path(__file__).parent.parent / "scenes" / "core" / "mesh.toml"
    aa = shaderlab.render(scene, size=(32, 32), ssaa=4, ctx=ctx)[..., :3].astype("f8")
    big = shaderlab.render(scene, size=(512, 512), ctx=ctx)[..., :3]
    reference = np.rint(linear_to_srgb(srgb_to_linear(big / 255.0).reshape(32, 16, 32, 16, 3).mean(axis=(1, 3))) * 255)
    err = np.abs(aa - reference)
    assert err.mean() < 0.05 and np.percentile(err, 99) <= 1, (err.mean(), np.percentile(err, 99))
    one = shaderlab.render(scene, size=(32, 32), ctx=ctx)[..., :3].astype("f8")
    assert np.abs(one - reference).max() > 8  # the edges one sample gets wrong are there


def test_ssaa_averages_in_linear_light(ctx):
    """A pixel half black, half white averages to linear 0.5 (sRGB code 188), not to code 128."""
    scene = shaderlab.Scene.from_glsl(
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(vec3(step(p.x, 2.0)), 1.0); }", name="split"
    )
    image = shaderlab.render(scene, size=(4, 1), ssaa=2, ctx=ctx)
    # the pixel [1, 2) holds 2 of its 4 samples left of x = 2 (rotated grid x: 0.125 .. 0.875)
    expected = np.rint(linear_to_srgb(0.5) * 255)
    assert image[0, 1, 0] == 255 and image[0, 2, 0] == 0
    half = shaderlab.render(
        shaderlab.Scene.from_glsl(
            "void mainImage(out vec4 c, in vec2 p) { c = vec4(vec3(step(p.x, 1.5)), 1.0); }", name="half"
        ),
        size=(4, 1),
        ssaa=2,
        ctx=ctx,
    )
    assert half[0, 1, 0] == expected, (half[0, 1], expected)


def test_multisample_needs_a_stateless_scene(ctx):
    with pytest.raises(shaderlab.UsageError, match="ping-pong target 'accum'.*stateless"):
        shaderlab.render("feedback", size=(16, 16), ssaa=2, ctx=ctx)
    with pytest.raises(shaderlab.UsageError, match="stateless"):
        shaderlab.render("feedback", size=(16, 16), shutter=0.5, ctx=ctx)


def test_motion_blur_is_the_average_of_renders_at_the_sample_times(ctx):
    scene = shaderlab.Scene.from_glsl(MOVING_DISC, name="disc")
    fps, shutter, samples, t = 10.0, 0.5, 4, 0.3
    blurred = shaderlab.render(
        scene, size=(64, 24), time=t, fps=fps, shutter=shutter, motion_samples=samples, ctx=ctx
    ).astype("f8")
    times = [t + shutter / fps * (k + 0.5) / samples for k in range(samples)]  # midpoints of the open shutter
    renders = [shaderlab.render(scene, size=(64, 24), time=ti, fps=fps, ctx=ctx) for ti in times]
    linear = np.mean([srgb_to_linear(r[..., :3] / 255.0) for r in renders], axis=0)
    reference = np.rint(linear_to_srgb(linear) * 255.0)
    assert np.abs(blurred[..., :3] - reference).max() <= 1
    still = shaderlab.render(scene, size=(64, 24), time=t, fps=fps, ctx=ctx)[..., :3].astype("f8")
    assert np.abs(still - reference).max() > 100  # the blur is there: one sample is far from it


@pytest.mark.parametrize(
    "scene, size, tile",
    [("sdf_primitives", (75, 41), (32, 17)), ("cloud_sea_flat", (64, 40), (40, 25))],
)
def test_tiled_equals_untiled(ctx, scene, size, tile):
    """Fullscreen (camera from gl_FragCoord) and mesh passes (projection per tile) alike, with tiles
    that do not divide the picture."""
    whole = shaderlab.render(scene, size=size, ctx=ctx)
    tiled = shaderlab.render(scene, size=size, tile=tile, ctx=ctx)
    assert tiled.shape == whole.shape
    diff = np.abs(tiled.astype(int) - whole.astype(int))
    assert diff.max() <= (0 if scene == "sdf_primitives" else 2), diff.max()  # mesh: rasterisation rounding
    assert (diff > 0).mean() < 0.002


def test_tiled_shadertoy_file_sees_the_full_resolution(ctx):
    scene = shaderlab.Scene.from_glsl(
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, fract(p.x * 0.37), 1.0); }",
        name="ramp",
    )
    tiled = shaderlab.render(scene, size=(50, 30), tile=(16, 16), dtype="float32", ctx=ctx)
    y, x = np.mgrid[0:30, 0:50]
    gl_y = 29 - y  # row 0 is the top; fragCoord.y counts from the bottom
    expected_r = (x + 0.5) / 50
    expected_g = (gl_y + 0.5) / 30
    assert np.abs(tiled[..., 0] - expected_r).max() < 1 / 255 + 1e-6
    assert np.abs(tiled[..., 1] - expected_g).max() < 1 / 255 + 1e-6


def test_poster_png_is_streamed_band_by_band_and_equals_the_untiled_render(ctx, tmp_path):
    import png  # pypng: an independent PNG reader

    out = tmp_path / "poster.png"
    assert shaderlab.main(["render", "sdf_primitives", "--size", "90x50", "--tile", "32x16", "-o", str(out)]) == 0
    width, height, rows, info = png.Reader(filename=str(out)).asRGBA8()
    poster = np.array([np.frombuffer(bytes(r), np.uint8) for r in rows]).reshape(height, width, 4)
    whole = shaderlab.render("sdf_primitives", size=(90, 50), ctx=ctx)
    assert (width, height) == (90, 50) and np.array_equal(poster, whole)
    from PIL import Image

    assert Image.open(out).info.get("srgb") == 0  # sRGB chunk, perceptual intent


def test_png_16_bit_keeps_what_8_bits_round_away(ctx, tmp_path):
    import png

    out8, out16 = tmp_path / "a8.png", tmp_path / "a16.png"
    args = ["render", "sdf_primitives", "--size", "40x24", "--ssaa", "3"]
    assert shaderlab.main(args + ["-o", str(out8)]) == 0
    assert shaderlab.main(args + ["-o", str(out16), "--bit-depth", "16"]) == 0
    w, h, rows, info = png.Reader(filename=str(out16)).read()
    assert info["bitdepth"] == 16 and info["alpha"]
    deep = np.array([np.asarray(r, "f8") for r in rows]).reshape(h, w, 4) / 65535.0
    from PIL import Image

    shallow = np.asarray(Image.open(out8).convert("RGBA"), "f8") / 255.0
    assert np.abs(deep - shallow).max() <= 0.5 / 255 + 1e-6  # the same picture ...
    assert len(np.unique(deep[..., :3])) > 2 * len(np.unique(shallow[..., :3]))  # ... with more levels
    # without supersampling a 16-bit file of an 8-bit screen is the 8-bit values times 257
    plain = tmp_path / "plain16.png"
    assert shaderlab.main(["render", "sdf_primitives", "--size", "40x24", "--bit-depth", "16", "-o", str(plain)]) == 0
    w, h, rows, _ = png.Reader(filename=str(plain)).read()
    values = np.array([np.asarray(r) for r in rows]).reshape(h, w, 4)
    eight = shaderlab.render("sdf_primitives", size=(40, 24), ctx=ctx).astype(int)
    assert np.array_equal(values, eight * 257)


HDR = """
[[targets]]
name = "radiance"
format = "rgba32f"

[[passes]]
kind = "fullscreen"
program = "hdr.frag.glsl"
writes = "radiance"

[[passes]]
kind = "fullscreen"
program = "show.frag.glsl"
reads = { radiance = "radiance" }
"""


@pytest.fixture
def hdr_scene(tmp_path):
    (tmp_path / "hdr.frag.glsl").write_text("void main() { fragColor = vec4(3.5 * vUV.x, 0.25, 100.0, 1.0); }\n")
    (tmp_path / "show.frag.glsl").write_text("void main() { fragColor = texture(radiance, vUV); }\n")
    (tmp_path / "hdr.toml").write_text(HDR)
    return tmp_path / "hdr.toml"


def test_exr_of_a_float_target_keeps_values_above_one(ctx, hdr_scene, tmp_path):
    for kind, tol in (("float", 1e-6), ("half", 2e-3)):
        out = tmp_path / f"r_{kind}.exr"
        args = ["render", str(hdr_scene), "--size", "20x4", "--target", "radiance", "--exr", kind, "-o", str(out)]
        assert shaderlab.main(args) == 0
        channels, header = read_exr(out)
        x = (np.arange(20) + 0.5) / 20
        assert np.allclose(channels["R"], 3.5 * x[None, :], rtol=tol, atol=tol)
        assert np.allclose(channels["B"], 100.0, rtol=tol)
        assert np.allclose(channels["G"], 0.25, rtol=tol)
        assert header["chromaticities"] == pytest.approx((0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290))


def test_exr_of_the_screen_is_linear_light(ctx, tmp_path):
    out = tmp_path / "screen.exr"
    assert shaderlab.main(["render", "sdf_primitives", "--size", "32x18", "--exr", "float", "-o", str(out)]) == 0
    channels, _ = read_exr(out)
    screen = shaderlab.render("sdf_primitives", size=(32, 18), ctx=ctx)
    for i, name in enumerate("RGB"):
        assert np.allclose(channels[name], srgb_to_linear(screen[..., i] / 255.0), atol=1e-6)
    assert np.allclose(channels["A"], 1.0)


def test_float_target_to_png_is_tone_mapped_only_when_asked(ctx, hdr_scene, tmp_path):
    from PIL import Image

    raw, mapped = tmp_path / "raw.png", tmp_path / "mapped.png"
    base = ["render", str(hdr_scene), "--size", "20x4", "--target", "radiance"]
    assert shaderlab.main(base + ["-o", str(raw)]) == 0
    assert shaderlab.main(base + ["-o", str(mapped), "--tonemap", "reinhard"]) == 0
    raw_image, mapped_image = Image.open(raw), Image.open(mapped)
    assert "srgb" not in raw_image.info and mapped_image.info.get("srgb") == 0
    raw_rgb = np.asarray(raw_image.convert("RGBA"), "f8")
    x = (np.arange(20) + 0.5) / 20
    assert np.array_equal(raw_rgb[0, :, 0], np.rint(np.clip(3.5 * x, 0, 1) * 255))  # clipped as it is
    expected = np.rint(linear_to_srgb(3.5 * x / (1 + 3.5 * x)) * 255)
    assert np.abs(np.asarray(mapped_image.convert("RGBA"), "f8")[0, :, 0] - expected).max() <= 1


KEYED = """
[params.level]
default = 0.0
keys = [[0.0, 0.2], [2.0, 0.8, "smooth"], [3.0, 0.4]]

[params.tint]
type = "color"
default = [0.0, 0.0, 0.0]
interpolation = "step"
keys = [{ time = 0.0, value = [1.0, 0.0, 0.5] }, { time = 1.5, value = [0.0, 1.0, 0.25] }]

[[passes]]
kind = "fullscreen"
program = "keyed.frag.glsl"
"""


Q8 = 0.5 / 255 + 1e-6  # the screen is 8-bit: a value is within half a code of what was written


def _smooth(a, b, u):
    return a + (b - a) * u * u * (3 - 2 * u)


def _level(t):
    if t <= 2.0:
        return float(np.interp(t, [0.0, 2.0], [0.2, 0.8]))
    return _smooth(0.8, 0.4, min((t - 2.0) / 1.0, 1.0))


def test_keyed_parameters_follow_their_curves(ctx, tmp_path):
    (tmp_path / "keyed.frag.glsl").write_text("void main() { fragColor = vec4(level, tint.g, tint.b, 1.0); }\n")
    (tmp_path / "keyed.toml").write_text(KEYED)
    scene = shaderlab.load_scene(tmp_path / "keyed.toml")
    with shaderlab.open(scene, size=(2, 2), fps=4.0, ctx=ctx) as lab:
        for i, image in enumerate(lab.frames(14, dtype="float32")):
            t = i / 4.0
            assert image[0, 0, 0] == pytest.approx(_level(t), abs=Q8), t
            tint = (1.0, 0.0, 0.5) if t < 1.5 else (0.0, 1.0, 0.25)
            assert image[0, 0, 1:3] == pytest.approx(tint[1:], abs=Q8), t
        lab.set(level=0.5).step()  # a value set by hand wins over the keys
        assert lab.read(dtype="float32")[0, 0, 0] == pytest.approx(0.5, abs=Q8)
    # the command line's --key replaces the scene's keys; vectors per component
    image = shaderlab.render(
        scene, size=(2, 2), time=1.0, keyframes={"level": "0:0,4:1", "tint": "0:0,0,0;2:0,1,0.5"}, dtype="float32"
    )
    assert image[0, 0, :3] == pytest.approx([0.25, 0.5, 0.25], abs=Q8)


def test_keys_in_numbers():
    from shaderlab.scene.keys import Key, evaluate, parse_keys_text

    keys = (Key(0.0, (0.0, 10.0)), Key(1.0, (1.0, 20.0), "step"), Key(3.0, (5.0, 0.0)))
    ts = np.linspace(-1, 4, 41)
    got = np.array([evaluate(keys, t) for t in ts])
    linear_part = ts <= 1.0
    assert np.allclose(got[linear_part, 0], np.interp(ts[linear_part], [0, 1], [0, 1]))
    assert np.allclose(got[linear_part, 1], np.interp(ts[linear_part], [0, 1], [10, 20]))
    held = (ts >= 1.0) & (ts < 3.0)
    assert np.allclose(got[held], [1.0, 20.0]) and np.allclose(got[ts >= 3.0], [5.0, 0.0])

    def number(text, where):
        return float(text)

    parsed = parse_keys_text("0:0.3,4:0.8:smooth", number, 1, "--key x")
    assert parsed == (Key(0.0, (0.3,)), Key(4.0, (0.8,), "smooth"))
    with pytest.raises(shaderlab.UsageError, match="strictly increasing"):
        parse_keys_text("1:0,1:1", number, 1, "--key x")
    with pytest.raises(shaderlab.UsageError, match="did you mean 'smooth'"):
        parse_keys_text("0:0:smoth,1:1", number, 1, "--key x")


def test_bad_keys_in_a_scene_file_name_the_key(tmp_path):
    (tmp_path / "k.glsl").write_text("void main() { fragColor = vec4(level); }\n")
    text = KEYED.replace("keyed.frag.glsl", "k.glsl").replace('[2.0, 0.8, "smooth"]', "[0.0, 0.8]")
    with pytest.raises(shaderlab.SceneError, match=r"\[params.level\]: key times must be strictly increasing"):
        shaderlab.Scene.from_toml(text, base_dir=tmp_path)


def test_camera_keyframes_take_an_interpolation(tmp_path):
    from shaderlab.planning.camera import camera_at

    text = """
[camera]
[[camera.keyframes]]
time = 0.0
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
interpolation = "linear"
fov = 30.0
[[camera.keyframes]]
time = 2.0
position = [4.0, 2.0, 4.0]
target = [0.0, 1.0, 0.0]
fov = 60.0
[[passes]]
kind = "fullscreen"
program = "k.glsl"
"""
    (tmp_path / "k.glsl").write_text("void main() { fragColor = vec4(1.0); }\n")
    scene = shaderlab.Scene.from_toml(text, base_dir=tmp_path)
    state = camera_at(scene.camera, 0.5)
    assert state.position == pytest.approx((1.0, 0.5, 4.0)) and state.target == pytest.approx((0.0, 0.25, 0.0))
    assert state.fov == pytest.approx(37.5)


def test_info_shows_curves_and_sweep_makes_a_filmstrip(ctx, tmp_path, capsys):
    (tmp_path / "keyed.frag.glsl").write_text("void main() { fragColor = vec4(level, tint.g, tint.b, 1.0); }\n")
    (tmp_path / "keyed.toml").write_text(KEYED)
    assert shaderlab.main(["info", str(tmp_path / "keyed.toml")]) == 0
    out = capsys.readouterr().out
    assert "keys: 0:0.2 [linear] -> 2:0.8 [smooth] -> 3:0.4" in out and "keys: 0:1,0,0.5 -> 1.5:0,1,0.25 (step)" in out
    from shaderlab.apps.sweep import Vary, plan_sweep, render_cells

    options = {"scene": shaderlab.load_scene(tmp_path / "keyed.toml"), "size": (4, 4)}
    sweep = plan_sweep(options["scene"], [Vary("time", "0:3:4")])
    cells = render_cells(options, sweep, ctx=ctx)[0]
    for t, cell in zip([0.0, 1.0, 2.0, 3.0], cells, strict=True):
        assert abs(int(cell[0, 0, 0]) - round(_level(t) * 255)) <= 1, t


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--ssaa", "17"], "--ssaa 17: expected 1 to 16"),
        (["--motion-samples", "4"], "--motion-samples: give the shutter too"),
        (["--key", "rondness=0:1"], "did you mean 'roundness'?"),
        (["--key", "roundness=0:9"], "--key roundness=0:9: parameter 'roundness' = 9.0 is outside its range"),
        (["--key", "roundness=1:0,0:0.5"], "strictly increasing"),
        (["--audio", "nope.wav"], "--audio nope.wav: file not found"),
        (["--bit-depth", "16", "-o", "x.gif"], "--bit-depth 16: x.gif is not a PNG"),
        (["--exposure", "2"], "--exposure: scales linear light before a tone curve"),
    ],
)
def test_production_flags_report_one_clear_error(tmp_path, monkeypatch, capsys, args, fragment):
    monkeypatch.chdir(tmp_path)
    assert shaderlab.main(["render", "sdf_primitives", "--size", "8x8", *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
