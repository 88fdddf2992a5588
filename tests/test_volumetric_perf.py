"""Fast cloud marching (issue 7, targets 2 and 3): the fast march and the temporal scene against a
512-step march of the paper's fixed-step integrator. No timing here (tools/bench.py measures time).

PSNR is of the tone-mapped, sRGB-encoded radiance in [0, 1] (float, before 8-bit rounding), peak 1:
what tools/bench.py reports. The bench's targets are 35 dB (fast) and 30 dB (temporal) at 640x360;
these small renders state their own bounds below, a little under what they measure, so the jitter
pattern at a small size does not flake.
"""

from __future__ import annotations

import numpy as np
import pytest
from imaging import render

SIZE = (128, 72)  # divisible by 4: the temporal scene's 4x4 blocks tile it exactly
REFERENCE = {"march_mode": "0", "view_steps": "512", "light_steps": "24"}


def tone_mapped(radiance):
    """ACES filmic (Narkowicz fit) then sRGB: volumetric/tonemap.frag.glsl at exposure 1, in numpy."""
    x = np.maximum(radiance[..., :3].astype("f8"), 0.0)
    a = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.where(a > 0.0031308, 1.055 * a ** (1.0 / 2.4) - 0.055, a * 12.92)


def psnr(image, reference):
    mse = np.mean((tone_mapped(image) - tone_mapped(reference)) ** 2)
    return 10.0 * np.log10(1.0 / mse)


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
