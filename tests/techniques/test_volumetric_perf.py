"""Fast cloud marching: the fast march and the temporal scene against a
512-step march of the paper's fixed-step integrator. No timing here (tools/bench.py measures time).

PSNR is of the tone-mapped, sRGB-encoded radiance in [0, 1] (float, before 8-bit rounding), peak 1:
what tools/bench.py reports. The bench's targets are 35 dB (fast) and 30 dB (temporal) at 640x360;
these small renders state their own bounds below, a little under what they measure, so the jitter
pattern at a small size does not flake.
"""

from __future__ import annotations

import numpy as np
import pytest
from imaging import render as render_scene

SIZE = (128, 72)  # divisible by 4: the temporal scene's 4x4 blocks tile it exactly
REFERENCE = {"march_mode": "0", "view_steps": "512", "light_steps": "24"}
HERE = __import__("pathlib").Path(__file__).resolve().parent.parent / "scenes" / "volumetric"


def tone_mapped(radiance):
    """ACES filmic (Narkowicz fit) then sRGB: volumetric/tonemap.frag.glsl at exposure 1, in numpy."""
    x = np.maximum(radiance[..., :3].astype("f8"), 0.0)
    a = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.where(a > 0.0031308, 1.055 * a ** (1.0 / 2.4) - 0.055, a * 12.92)


def psnr(image, reference):
    mse = np.mean((tone_mapped(image) - tone_mapped(reference)) ** 2)
    return 10.0 * np.log10(1.0 / mse)


def render(ctx, scene, sets=None, **options):
    """These tests check the march machinery, not the light model: they light with the octaves
    (ms_model 1, one light march per sample; the sunlight kernel marches seven) and the short light
    march of before (1.5 km, 3 fast steps), so the converged march stays affordable and the paper's
    march's 6 equal light steps stay short."""
    light = {"ms_model": "1", "light_distance": "1.5", "fast_light_steps": "3"}
    return render_scene(ctx, scene, sets={**light, **(sets or {})}, **options)


FAST_SIZE = (256, 144)  # the fast march marches at half this; smaller frames lose cloud edges


@pytest.fixture(scope="module")
def still_reference(ctx):
    """512 equal view steps and 24 light steps, no wind: the converged frame, by size."""
    cache = {}

    def at(size):
        if size not in cache:
            cache[size] = render(ctx, "volumetric_clouds", size=size, sets={**REFERENCE, "wind": "0,0"}).read(
                "radiance", "float32"
            )
        return cache[size]

    return at


def test_tone_map_in_numpy_matches_the_shader(ctx):
    """The PSNR's tone curve is the scene's: numpy on the radiance target equals the 8-bit screen."""
    r = render(ctx, "volumetric_clouds", size=(64, 36))
    screen = r.read("screen")[..., :3].astype("f8")
    np.testing.assert_allclose(tone_mapped(r.read("radiance", "float32")) * 255.0, screen, atol=1.0)


def test_fast_march_matches_the_512_step_reference(ctx, still_reference):
    """At 256x144 the fast march measures about 33.7 dB (38.6 dB at 640x360, the bench's size)."""
    reference = still_reference(FAST_SIZE)
    fast = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets={"wind": "0,0"}).read("radiance", "float32")
    paper = render(
        ctx, "volumetric_clouds", size=FAST_SIZE, sets={"march_mode": "0", "view_steps": "64", "wind": "0,0"}
    ).read("radiance", "float32")
    empty = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets={"wind": "0,0", "density": "0"}).read(
        "radiance", "float32"
    )
    # the reference is not trivially close to anything: clouds cover a good part of the frame
    assert (reference[..., 3] < 0.5).mean() > 0.1
    assert psnr(empty, reference) < 25.0
    assert psnr(fast, reference) > 32.0
    assert psnr(paper, reference) > 38.0  # the paper's march at 64 steps converges toward it


def test_span_pass_skips_only_empty_space(ctx, still_reference):
    """The span pass (quarter resolution) tells the half-resolution march where along each ray cloud
    can be; the march skips the rest. Against the march that walks every whole ray
    (tests/scenes/volumetric/clouds_no_span.toml): close to it, and as close to the 512-step frame
    within a few tenths of a dB (the clipped march starts its jittered steps elsewhere, and a wisp
    that every quarter-resolution ray about a pixel steps over is lost)."""
    sets = {"wind": "0,0"}
    reference = still_reference(FAST_SIZE)
    lab = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets=sets)
    clipped, spans = lab.read("radiance", "float32"), lab.read("cloud_span", "float32")
    whole = render(ctx, HERE / "clouds_no_span.toml", size=FAST_SIZE, sets=sets).read("radiance", "float32")
    assert psnr(clipped, whole) > 41.0  # measured 43.6 dB
    assert psnr(clipped, reference) > psnr(whole, reference) - 0.5  # measured 37.4 and 37.7 dB
    assert spans.shape[:2] == (FAST_SIZE[1] // 4, FAST_SIZE[0] // 4)
    assert (spans[..., 0] > spans[..., 1]).mean() > 0.3  # rays with no cloud at all: measured 57 %
    # no density: every ray is empty, the march is skipped and the frame is the sky, as without spans
    empty = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets={**sets, "density": "0"})
    assert np.all(empty.read("cloud_span", "float32")[..., 0] > empty.read("cloud_span", "float32")[..., 1])
    sky = render(ctx, HERE / "clouds_no_span.toml", size=FAST_SIZE, sets={**sets, "density": "0"})
    np.testing.assert_array_equal(empty.read("radiance", "float32"), sky.read("radiance", "float32"))


def test_baked_light_stands_in_for_the_light_march(ctx, still_reference):
    """The half-resolution march reads the light toward the sun from a grid baked once (march.glsl,
    SUN_DEPTH) instead of marching it at every sample (march_mode 2):
    close to that march, and as close to the 512-step frame."""
    sets = {"wind": "0,0"}
    reference = still_reference(FAST_SIZE)
    lab = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets=sets)
    baked, grid = lab.read("radiance", "float32"), lab.read("sun_depth", "float32")
    marched = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets={**sets, "march_mode": "2"}).read(
        "radiance", "float32"
    )
    assert psnr(baked, marched) > 50.0  # measured 55.7 dB
    assert psnr(baked, reference) > psnr(marched, reference) - 0.1  # measured 37.47 and 37.42 dB
    # the grid: 33 heights and the header (the camera, at the origin, in the wind's frame at time 0)
    assert grid.shape == (34, 512, 512, 1)
    np.testing.assert_array_equal(grid[-1, 0, :2, 0], [0.0, 0.0])
    assert grid[:-1].min() >= 0.0 and grid[:-1].max() > 0.1  # a density integral, km: cloud casts light depth
    # the wind blowing (the default), 5 s on: the grid is read where the wind has carried the clouds
    windy = render(ctx, "volumetric_clouds", size=FAST_SIZE, time=5.0).read("radiance", "float32")
    windy_marched = render(ctx, "volumetric_clouds", size=FAST_SIZE, time=5.0, sets={"march_mode": "2"}).read(
        "radiance", "float32"
    )
    assert psnr(windy, windy_marched) > 50.0  # measured 55.1 dB (26.9 read where the clouds were at 0 s)
    # the grid holds the density integral at density 1 (the march scales it): another density bakes
    # the same grid, and density 0 shows no cloud through it
    empty = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets={**sets, "density": "0"})
    np.testing.assert_array_equal(empty.read("sun_depth", "float32"), grid)
    np.testing.assert_array_equal(empty.read("radiance", "float32")[..., 3], 1.0)


def test_light_grid_baked_earlier_elsewhere_stands_in_for_one_baked_now(ctx):
    """The grid is fixed in the clouds' wind-blown frame: baked at time 0, read at 3 s after the wind
    has carried the clouds 0.75 km and the camera has flown 1.8 km west
    (tests/scenes/volumetric/clouds_flying.toml), it gives the frame a grid baked at 3 s gives. The
    bake runs again about where the camera then is in that frame (the header: camera + wind * time)
    once the camera has moved 2 km (`camera_moved`) or 8 s have gone by (`every`)."""
    import shaderlab

    def at(lab, time):
        lab.draw(shaderlab.FrameInputs(time=time, time_delta=1 / 30, frame=0))
        return lab.read("radiance", "float32"), lab.read("sun_depth", "float32")[-1, 0, :2, 0]

    def centre(camera_x, time):
        return [camera_x + 0.25 * time, 0.05 * time]

    flying = shaderlab.open(str(HERE / "clouds_flying.toml"), size=FAST_SIZE, ctx=ctx)
    first, first_centre = at(flying, 0.0)
    stale, stale_centre = at(flying, 3.0)
    fresh, fresh_centre = at(shaderlab.open(str(HERE / "clouds_flying.toml"), size=FAST_SIZE, ctx=ctx, time=3.0), 3.0)
    np.testing.assert_array_equal(stale_centre, first_centre)  # 1.8 km and 3 s: not baked again
    np.testing.assert_allclose(fresh_centre, centre(-1.8, 3.0), atol=1e-5)
    assert psnr(first, fresh) < 30.0  # the clouds and the camera did move
    # measured 50.3 dB: the detail erosion in the light drifts at half the wind's speed again
    assert psnr(stale, fresh) > 47.0
    np.testing.assert_allclose(at(flying, 5.0)[1], centre(-3.0, 5.0), atol=1e-5)  # moved 3 km: baked again
    np.testing.assert_allclose(at(flying, 12.5)[1], centre(-3.0, 5.0), atol=1e-5)  # still, 7.5 s on: kept
    np.testing.assert_allclose(at(flying, 13.0)[1], centre(-3.0, 13.0), atol=1e-5)  # 8 s on: baked again


def test_temporal_converges_on_a_still_frame(ctx, still_reference):
    """No wind: after 16 frames every pixel was marched once (Bayer order over 4x4 blocks) and the
    history is a full fast-march frame; before that, unmarched pixels are block copies (worse)."""

    def history(frames):
        r = render(ctx, "volumetric_clouds_temporal", size=SIZE, frames=frames, sets={"wind": "0,0"})
        return r.read("history", "float32")

    reference = still_reference(SIZE)
    early, converged = history(2), history(16)
    assert psnr(converged, reference) > 33.0
    assert psnr(converged, reference) > psnr(early, reference) + 3.0
    # every pixel carries a marched cloud distance (alpha 0 means never marched)
    assert np.all(converged[..., 3] > 0.0)


def test_temporal_follows_the_wind(ctx):
    """Wind on: in steady state (frame 40) the reprojected history stays close to a reference frame
    rendered at the same time; far closer than the frame a still history would show."""
    fps, frame = 30.0, 40
    wind = "1.0,0.3"  # 4x the default, so the clouds move several pixels over 16 frames
    history = render(ctx, "volumetric_clouds_temporal", size=SIZE, frames=frame + 1, sets={"wind": wind}).read(
        "history", "float32"
    )
    now = render(ctx, "volumetric_clouds", size=SIZE, time=frame / fps, sets={**REFERENCE, "wind": wind}).read(
        "radiance", "float32"
    )
    before = render(
        ctx, "volumetric_clouds", size=SIZE, time=(frame - 15) / fps, sets={**REFERENCE, "wind": wind}
    ).read("radiance", "float32")
    assert psnr(now, before) < psnr(history, now) - 3.0  # the motion over 15 frames is visible
    assert psnr(history, now) > 30.0


# --------------------------------------------------------------------------- temporal resolve


def _temporal_after_change(ctx, defines):
    """Steady state at coverage 0.55 (no wind), then coverage 0.35 for one frame: the history."""
    import shaderlab

    lab = shaderlab.open("volumetric_clouds_temporal", size=SIZE, params={"wind": "0,0"}, defines=defines, ctx=ctx)
    for frame in range(17):
        lab.draw(shaderlab.FrameInputs(time=frame / 30.0, time_delta=1 / 30.0, frame=frame))
    lab.set(coverage=0.35)
    lab.draw(shaderlab.FrameInputs(time=17 / 30.0, time_delta=1 / 30.0, frame=17))
    ctx.finish()
    history = lab.read("history", "float32")
    lab.close()
    return history


def test_neighbourhood_clamp_pulls_stale_history_to_what_is_there_now(ctx):
    """One frame after coverage drops, 15 of 16 pixels are stale history; clamped to the range of
    this frame's fresh samples around them they are far closer to a converged render of the new
    coverage than the unclamped history (which shows the old clouds: the 4x4 screen-door)."""
    now = render(ctx, "volumetric_clouds", size=SIZE, sets={**REFERENCE, "wind": "0,0", "coverage": "0.35"}).read(
        "radiance", "float32"
    )
    clamped = psnr(_temporal_after_change(ctx, {}), now)
    unclamped = psnr(_temporal_after_change(ctx, {"TEMPORAL_CLAMP": "0"}), now)
    assert clamped > unclamped + 3.0, (clamped, unclamped)  # measured 28.2 vs 23.2 dB


def _panned(ctx, temporal_scene, size, shown=lambda history: history):
    """PSNR of a temporal scene's shown history (frame 40, clouds_pan.toml's panning camera) against a
    converged render from that camera: reprojected through the previous frame's camera, and through
    this frame's (TEMPORAL_PREVIOUS_CAMERA 0)."""
    frame = 40
    now = render(ctx, HERE / "clouds_pan.toml", size=size, time=frame / 30.0, sets={**REFERENCE, "wind": "0,0"}).read(
        "radiance", "float32"
    )

    def history(defines):
        r = render(
            ctx, HERE / temporal_scene, size=size, frames=frame + 1, fps=30.0, sets={"wind": "0,0"}, defines=defines
        )
        return shown(r.read("history", "float32"))

    return psnr(history(()), now), psnr(history([("TEMPORAL_PREVIOUS_CAMERA", "0")]), now)


def test_camera_motion_is_reprojected(ctx):
    """A camera panning at 6 degrees/s (about 0.4 pixels per frame here): the history in steady state
    against a converged render from the same camera; reprojecting through this frame's camera instead
    of the previous one (as before) leaves every kept pixel where the camera saw it."""
    moving, stale = _panned(ctx, "clouds_temporal_pan.toml", SIZE)
    assert moving > stale + 2.0, (moving, stale)  # measured 34.8 vs 30.9 dB
    assert moving > 32.0


# --------------------------------------------------------------------------- temporal at half resolution


def _doubled(image):
    """A GL linear read at exactly twice the size, clamp to edge: each output pixel is 3/4 of its
    own texel and 1/4 of the next one toward it, per axis (the edge texel repeated past the edge)."""
    padded = np.pad(image.astype("f8"), ((1, 1), (1, 1), (0, 0)), mode="edge")
    rows = np.empty((2 * image.shape[0], padded.shape[1], image.shape[2]))
    rows[0::2] = 0.75 * padded[1:-1] + 0.25 * padded[:-2]
    rows[1::2] = 0.75 * padded[1:-1] + 0.25 * padded[2:]
    out = np.empty((rows.shape[0], 2 * image.shape[1], image.shape[2]))
    out[:, 0::2] = 0.75 * rows[:, 1:-1] + 0.25 * rows[:, :-2]
    out[:, 1::2] = 0.75 * rows[:, 1:-1] + 0.25 * rows[:, 2:]
    return out


def test_half_resolution_history_is_upsampled_by_the_tone_map(ctx):
    """volumetric_clouds_temporal_half keeps its history at half the output's size; the screen is that
    history read bilinearly and tone mapped, which numpy reproduces to the 8-bit rounding."""
    r = render(ctx, "volumetric_clouds_temporal_half", size=SIZE, frames=3)
    history = r.read("history", "float32")
    assert history.shape[:2] == (SIZE[1] // 2, SIZE[0] // 2)
    screen = r.read("screen")[..., :3].astype("f8")
    np.testing.assert_allclose(tone_mapped(_doubled(history)) * 255.0, screen, atol=1.0)


def test_half_resolution_temporal_converges_on_a_still_frame(ctx, still_reference):
    """No wind: after 16 frames each history pixel was marched once; at 256x144 the upsampled history
    measures 35.4 dB against the 512-step march (30.9 dB at its second frame; at the bench's 640x360,
    37.2 dB at frame 47 against the full-resolution history's 39.3)."""

    def shown(frames):
        r = render(ctx, "volumetric_clouds_temporal_half", size=FAST_SIZE, frames=frames, sets={"wind": "0,0"})
        history = r.read("history", "float32")
        assert np.all(history[..., 3] > 0.0) or frames < 16  # every pixel marched after 16 frames
        return _doubled(history)

    reference = still_reference(FAST_SIZE)
    early, converged = shown(2), shown(16)
    assert psnr(converged, reference) > 34.0
    assert psnr(converged, reference) > psnr(early, reference) + 3.0


def test_half_resolution_temporal_reprojects_camera_motion(ctx):
    """The panning camera of test_camera_motion_is_reprojected with the history at half resolution,
    at 256x144 (its history 128x72): through the previous frame's camera the upsampled history stays
    close to a converged render from the same camera, closer than through this frame's camera."""
    moving, stale = _panned(ctx, "clouds_temporal_half_pan.toml", FAST_SIZE, _doubled)
    assert moving > stale + 1.5, (moving, stale)  # measured 32.6 vs 30.6 dB (sunlight kernel, light grid)
    assert moving > 32.0


@pytest.mark.parametrize(
    "scene, shown", [("volumetric_clouds_temporal", lambda h: h), ("volumetric_clouds_temporal_half", _doubled)]
)
def test_temporal_keeps_the_sun_disc(ctx, scene, shown):
    """At 256x144 the sun's disc (3 pixels across) is narrower than the spacing of one frame's fresh
    samples (4 history pixels, 8 output pixels at half resolution), so a clamp to their range alone
    erases it on most frames; raising the range's top by the disc's radiance on the disc
    (TEMPORAL_SUN_DISC, the default) keeps it as bright as in the marched frame."""
    sets = {"wind": "0,0"}
    marched = render(ctx, "volumetric_clouds", size=FAST_SIZE, sets=sets).read("radiance", "float32")
    disc = marched[..., :3].sum(axis=-1) > 30.0  # the disc: 2 x sun_intensity x sun_color, far above clouds or sky
    assert 1 <= disc.sum() < 40

    def brightest_on_disc(defines):
        r = render(ctx, scene, size=FAST_SIZE, frames=40, sets=sets, defines=defines)
        return shown(r.read("history", "float32"))[disc][:, :3].sum(axis=-1).max()

    kept, erased = brightest_on_disc(()), brightest_on_disc([("TEMPORAL_SUN_DISC", "0")])
    peak = marched[disc][:, :3].sum(axis=-1).max()
    # measured: full resolution 67.6 of 67.6, half 51.1 (the disc's edge blurred by the upsample)
    assert kept > 0.5 * peak, (kept, peak)
    assert erased < 0.5 * peak, (erased, peak)  # measured 6.7 and 6.3


# --------------------------------------------------------------------------- path-traced clouds

PATH_SIZE = (80, 45)


def _path_traced(ctx, samples, seed=0, **sets):
    import shaderlab

    params = {k: str(v) for k, v in {**sets, "path_seed": seed}.items()}
    lab = shaderlab.open("volumetric_clouds_path", size=PATH_SIZE, params=params, ctx=ctx)
    for frame in range(samples):
        lab.draw(shaderlab.FrameInputs(time=0.0, time_delta=1 / 30.0, frame=frame))
    ctx.finish()
    image = lab.read("radiance", "float32")
    lab.close()
    return image


def test_path_traced_clouds_without_density_are_the_marched_sky(ctx):
    """No medium: every path goes straight to the sky, which the march composites at transmittance 1
    (the same sky function, but one ray through the pixel centre vs paths spread over the pixel)."""
    path = _path_traced(ctx, 4, density=0.0)
    sky = render(ctx, "volumetric_clouds", size=PATH_SIZE, sets={"density": "0"}).read("radiance", "float32")
    np.testing.assert_array_equal(path[..., 3], 4.0)  # every sample counted
    assert psnr(path, sky) > 40.0  # measured 44.1 dB (the sun disc and the ground edge within pixels)


def test_path_traced_clouds_are_closer_to_multiple_scattering_than_to_single_scattering(ctx):
    """Ground truth has every order of scattering: the sunlight kernel (ms_model 2, the default) and the
    octaves (1) are both far closer to it than single scattering (0), which is too dark (31.8, 27.8 and
    23.3 dB with the scene's sun at 160x90, docs/validation-light.md). The reference's own noise (two
    seeds of 32 paths) is well above all three."""
    a, b = _path_traced(ctx, 32, 0), _path_traced(ctx, 32, 1)
    reference = 0.5 * (a + b)
    assert psnr(a, b) > 28.0  # measured 30.8 dB; the mean of both is 3 dB better

    def march(model):
        return render_scene(ctx, "volumetric_clouds", size=PATH_SIZE, sets={"ms_model": model}).read(
            "radiance", "float32"
        )

    kernel, octaves, single = march("2"), march("1"), march("0")
    assert psnr(kernel, reference) > psnr(single, reference) + 4.0
    assert psnr(octaves, reference) > psnr(single, reference) + 2.0
    # single scattering loses light: darker than the ground truth, the others closer to its brightness
    truth = reference[..., :3].mean()
    assert single[..., :3].mean() < truth
    for model in (kernel, octaves):
        assert abs(model[..., :3].mean() - truth) < abs(single[..., :3].mean() - truth)
