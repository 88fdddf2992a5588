"""Rendering: ping-pong feedback, compute into 3D textures, Shadertoy mode, mesh passes, outputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from imaging import render

HERE = Path(__file__).resolve().parent.parent
CORE = HERE / "scenes" / "core"


@pytest.mark.parametrize("frames", [1, 3, 7])
def test_ping_pong_accumulates(ctx, frames):
    increment = 0.0625
    r = render(ctx, "feedback", sets={"increment": str(increment)}, frames=frames)
    accum = r.read("accum", "float32")
    np.testing.assert_allclose(accum, frames * increment, atol=1e-6)
    # The display pass reads the frame just written (Shadertoy's Buffer A -> Image semantics).
    screen = r.read("screen")
    expected = round(min(frames * increment, 1.0) * 255)
    assert np.all(np.abs(screen[..., :3].astype(int) - expected) <= 1)


def test_compute_writes_3d_texture(ctx):
    r = render(ctx, CORE / "compute3d.toml")
    volume = r.read("volume")
    nz, ny, nx = 5, 6, 9
    assert volume.shape == (nz, ny, nx, 4)
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    expected = np.stack([x * 0.5, y * z, np.sin(x + 2.0 * y), x + 7 * y + 13 * z], axis=-1)
    np.testing.assert_allclose(volume, expected, atol=2e-5)


@pytest.mark.parametrize("time", [0.0, 1.3])
def test_shadertoy_file_matches_numpy(ctx, time):
    w, h = 40, 24
    r = render(ctx, CORE / "gradient.glsl", size=(w, h), time=time)
    image = r.read("screen").astype(int)
    assert image.shape == (h, w, 4)
    x = (np.arange(w) + 0.5) / w
    y = ((np.arange(h) + 0.5) / h)[::-1]  # row 0 is the top of the image
    expected = np.zeros((h, w, 3))
    expected[..., 0] = x[None, :]
    expected[..., 1] = y[:, None]
    expected[..., 2] = (time * 0.25) % 1.0
    assert np.abs(image[..., :3] - np.rint(expected * 255)).max() <= 1
    assert np.all(image[..., 3] == 255)


def test_mesh_pass_covers_analytic_footprint(ctx):
    """A 2x2 plane seen straight down from height 4 with a 60 degree fov."""
    n = 32
    r = render(ctx, CORE / "mesh.toml")
    image = r.read("screen").astype(int)
    half = 1.0 / (4.0 * math.tan(math.radians(30.0)))  # plane half-size in NDC
    centres = (np.arange(n) + 0.5) / n * 2 - 1
    inside = (np.abs(centres)[None, :] < half - 1.5 / n) & (np.abs(centres)[:, None] < half - 1.5 / n)
    outside = (np.abs(centres)[None, :] > half + 1.5 / n) | (np.abs(centres)[:, None] > half + 1.5 / n)
    normal_colour = np.array([128, 255, 128])
    assert np.all(np.abs(image[inside][:, :3] - normal_colour) <= 1)
    assert np.all(np.abs(image[outside][:, 1] - 255) > 2)  # background gradient, not the plane


def test_same_inputs_same_pixels(ctx):
    a = render(ctx, CORE / "gradient.glsl", size=(16, 16), time=0.7).read()
    b = render(ctx, CORE / "gradient.glsl", size=(16, 16), time=0.7).read()
    assert np.array_equal(a, b)


def test_float_target_read_after_rerender_is_current(ctx):
    """Reading a float target right after a new frame returns that frame, as a fresh renderer computes it."""
    r = render(ctx, "homogeneous_box", size=(24, 24))
    r.set(sigma_t=r.params["sigma_t"] * 0.1)
    r.goto(0).step()
    again = r.read("radiance", "float32")
    fresh = render(ctx, "homogeneous_box", size=(24, 24), sets={"sigma_t": repr(r.params["sigma_t"])}).read(
        "radiance", "float32"
    )
    np.testing.assert_allclose(again, fresh, rtol=0, atol=1e-6)


def test_glslviewer_style_file_runs_unchanged(ctx):
    """The Book of Shaders / glslViewer convention: u_resolution, u_time, gl_FragColor, GL_ES precision."""
    w, h, time = 40, 20, 1.0
    image = render(ctx, CORE / "book_of_shaders.frag", size=(w, h), time=time).read().astype(int)
    x = (np.arange(w) + 0.5) / w
    y = ((np.arange(h) + 0.5) / h)[::-1]
    assert np.abs(image[..., 0] - np.rint(x[None, :] * 255)).max() <= 1
    assert np.abs(image[..., 1] - np.rint(y[:, None] * 255)).max() <= 1
    assert np.all(np.abs(image[..., 2] - round(abs(math.sin(time)) * 255)) <= 1)


def test_shadertoy_sample_rate_and_channel_time(ctx):
    image = render(ctx, CORE / "shadertoy_extras.glsl", size=(4, 4), time=2.5).read().astype(int)
    assert np.all(np.abs(image[..., :3] - [round(0.441 * 255), round(0.25 * 255), round(0.25 * 255)]) <= 1)


def test_a_vertex_stage_reads_what_the_pass_before_it_wrote_this_frame(ctx):
    """tests/scenes/core/vertex_fetch.toml: a full-screen pass writes the frame number n (after busy
    work) into a float target; a 256x256 mesh's vertex stage and its fragment stage both read it.
    Every frame the screen shows n / 8 in both channels: a vertex stage run before the write had
    finished (Mesa's software rasterisers run it as the draw is issued) shows an earlier frame's n.
    Three renders of four frames, each a fresh run of the same frames."""
    for _ in range(3):
        r = render(ctx, CORE / "vertex_fetch.toml", frames=4)
        screen = r.read("screen")[..., :2].astype(int)
        np.testing.assert_allclose(screen, round(4 / 8 * 255), atol=1)
