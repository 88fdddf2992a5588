"""Tests for gaps a mutation run (tools/mutate.py) found: each checks a documented property that
the other tests let through."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from imaging import render

HERE = Path(__file__).resolve().parent.parent
GAPS = HERE / "scenes" / "gaps"
CORE = HERE / "scenes" / "core"


def test_temporal_march_order_covers_every_block_pixel_and_each_quarter_every_4_frames(ctx):
    """temporal.glsl: frames 0-15 march each pixel of a 4x4 block once, and any 4 consecutive frames
    (cyclically) cover each 2x2 quarter of the block once."""
    order = render(ctx, GAPS / "bayer.toml").read("order", "float32")[0, :, :2].astype(int)
    assert sorted(map(tuple, order)) == [(x, y) for x in range(4) for y in range(4)]
    for start in range(16):
        window = [tuple(order[(start + k) % 16] // 2) for k in range(4)]
        assert sorted(window) == [(0, 0), (0, 1), (1, 0), (1, 1)], f"frames {start}..{start + 3}: {window}"


def test_a_mesh_pass_clears_its_target_every_frame(ctx):
    """The plane moves 1.5 units between frame 0 and frame 1: where only frame 0 covered the screen,
    frame 1 shows the clear colour (0, 0, 0, 1), not the old plane."""
    n = 32
    image = render(ctx, GAPS / "moving_mesh.toml").read("screen").astype(int)
    scale = 1.0 / (4.0 * math.tan(math.radians(30.0)))  # NDC per world unit at the plane, height 4, fov 60
    x = (np.arange(n) + 0.5) / n * 2 - 1
    y = x[:, None]
    margin = 1.5 / n * 2
    old_only = (
        (np.abs(x)[None, :] < scale - margin) & (x[None, :] < 0.5 * scale - margin) & (np.abs(y) < scale - margin)
    )
    new = (x[None, :] > 0.5 * scale + margin) & (x[None, :] < 2.5 * scale - margin) & (np.abs(y) < scale - margin)
    assert old_only.sum() > 50 and new.sum() > 50
    assert np.all(image[old_only] == [0, 0, 0, 255])
    assert np.all(np.abs(image[new][:, :3] - [128, 255, 128]) <= 1)


def test_frame_i_is_at_time_start_plus_i_over_fps(ctx):
    """docs/usage.md: frame i is at T + i/F; a single image gets the last frame. gradient.glsl's blue is
    fract(iTime / 4)."""
    for frames, fps, start in ((3, 4.0, 0.0), (5, 2.0, 0.3)):
        image = render(ctx, CORE / "gradient.glsl", size=(8, 8), frames=frames, fps=fps, time=start).read()
        expected = ((start + (frames - 1) / fps) * 0.25) % 1.0 * 255
        assert np.all(np.abs(image[..., 2].astype(float) - expected) <= 1.0), (frames, fps, start)
