"""Relief parallax self-shadowing (glsl/lib/relief.glsl) behind a step: a wall of height 1 (depth 0)
for u < 0.5 and a floor at depth 1 beyond it. A floor point at distance d from the wall, lit from
over the wall at tan(elevation) t, sees the light iff d > depth_uv * t: the light ray climbs the
whole relief depth while moving depth_uv * t across. Expected values come from that geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from imaging import render

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "cloudsea" / "relief_shadow.toml"
WIDTH, HEIGHT, TEXELS, DEPTH_UV, STEPS = 64, 8, 256, 0.2, 16


def _geometry():
    distance = np.broadcast_to(0.5 * (np.arange(WIDTH) + 0.5) / WIDTH, (HEIGHT, WIDTH))
    tan_elevation = (0.25 + 2.0 * (np.arange(HEIGHT) + 0.5) / HEIGHT)[::-1, None]  # row 0 at the top
    return distance, np.broadcast_to(DEPTH_UV * tan_elevation, (HEIGHT, WIDTH))


@pytest.fixture(scope="module")
def shadow(ctx):
    def run(side):
        r = render(ctx, SCENE, sets={"light_side": side, "depth_uv": DEPTH_UV, "shadow_steps": STEPS})
        return r.read("shadow", "float32")

    return run


def test_shadow_edge_behind_a_wall_follows_the_light_elevation(shadow):
    lit = shadow(-1.0)[..., 0]
    distance, reach = _geometry()  # reach: how far from the wall its shadow extends
    texel = 1.0 / TEXELS
    beyond = distance > reach + texel
    inside = distance < reach * (1.0 - 1.0 / STEPS) - texel  # a march sample lies inside the wall
    deep = distance < 0.4 * reach  # the light ray passes the wall well below its top
    assert beyond.sum() > 50 and inside.sum() > 50 and deep.sum() > 20
    np.testing.assert_array_equal(lit[beyond], 1.0)
    assert np.all(lit[inside] < 1.0)
    np.testing.assert_array_equal(lit[deep], 0.0)
    # moving away from the wall never darkens
    assert np.all(np.diff(lit, axis=1) >= 0.0)


def test_light_from_the_open_side_and_on_the_wall_top_is_unshadowed(shadow):
    away = shadow(1.0)
    np.testing.assert_array_equal(away[..., 0], 1.0)  # the wall is behind the floor points
    np.testing.assert_array_equal(shadow(-1.0)[..., 1], 1.0)  # nothing rises above the wall top
