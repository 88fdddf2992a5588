"""Loop subdivision (tools/loop_subdivide.py) on an open, curved mesh, against points computed by
hand from the rules (Loop 1987; Hoppe et al. 1994 for the boundary):

- interior vertex of valence n: (1 - n beta) v + beta sum(neighbours), beta = (5/8 - (3/8 + cos(2 pi/n)/4)^2)/n
- interior edge: 3/8 (v0 + v1) + 1/8 (the two opposite corners)
- boundary vertex: 3/4 v + 1/8 (its two boundary neighbours); a corner (boundary turning by more than
  30 degrees) stays where it is
- boundary edge: its midpoint

The straight, evenly spaced boundaries of the plane tests cannot tell 3/4, 1/8 from other weights
(the neighbours' midpoint is the vertex itself); a bowl with a round rim and one sharp corner can.
Each expected point is written out one at a time in plain Python, not with the tool's vectorised code.
"""

from __future__ import annotations

import math

import numpy as np
from test_cloudsea import _tool

RIM = 24


def bowl():
    """A fan: centre 0 at the bottom of a bowl, rim vertices 1..24 on a tilted, wavy circle; rim
    vertex 1 is pulled out to a sharp corner."""
    positions = [(0.0, -0.3, 0.0)]
    for k in range(RIM):
        a = 2.0 * math.pi * k / RIM
        radius = 1.3 if k == 0 else 1.0 + 0.05 * math.cos(3 * a)
        positions.append((radius * math.cos(a), 0.15 * math.sin(2 * a) + 0.1 * math.cos(a), radius * math.sin(a)))
    faces = [(0, 1 + k, 1 + (k + 1) % RIM) for k in range(RIM)]
    return np.array(positions), np.array(faces)


def expected_points(positions):
    p = [np.array(v) for v in positions]
    centre, rim = p[0], p[1:]
    n = RIM
    beta = (5.0 / 8.0 - (3.0 / 8.0 + math.cos(2.0 * math.pi / n) / 4.0) ** 2) / n
    vertices = [(1.0 - n * beta) * centre + beta * sum(rim)]
    for k in range(RIM):
        if k == 0:
            vertices.append(rim[0])  # the corner
        else:
            vertices.append(0.75 * rim[k] + 0.125 * (rim[k - 1] + rim[(k + 1) % RIM]))
    edges = []
    for k in range(RIM):
        # spoke centre - rim k: opposite corners are rim k - 1 and rim k + 1
        edges.append(0.375 * (centre + rim[k]) + 0.125 * (rim[k - 1] + rim[(k + 1) % RIM]))
        edges.append(0.5 * (rim[k] + rim[(k + 1) % RIM]))  # boundary edge
    return np.array(vertices), np.array(edges)


def test_the_bowl_has_one_corner_and_a_smooth_rim():
    positions, _ = bowl()
    rim = positions[1:]
    turns = []
    for k in range(RIM):
        a, b = rim[k] - rim[k - 1], rim[(k + 1) % RIM] - rim[k]
        turns.append(math.degrees(math.acos(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b))))
    assert turns[0] > 60 and max(turns[1:]) < 30  # the test's premise: one corner, the rest smooth


def test_loop_subdivision_of_an_open_curved_mesh_matches_the_rules():
    tool = _tool()
    positions, faces = bowl()
    new_positions, new_faces = tool.loop_subdivide(positions, faces, 1)
    vertices, edges = expected_points(positions)
    assert len(new_positions) == len(vertices) + len(edges) and len(new_faces) == 4 * RIM
    # the original vertices keep their indices (V' = V + E)
    np.testing.assert_allclose(new_positions[: len(vertices)], vertices, atol=1e-12)
    # every expected edge point is exactly one of the new points
    produced = new_positions[len(vertices) :]
    distance = np.linalg.norm(produced[:, None, :] - edges[None, :, :], axis=-1)
    assert np.all(distance.min(axis=0) < 1e-12)
    assert sorted(distance.argmin(axis=0)) == list(range(len(edges)))


def test_two_levels_keep_the_corner_and_shrink_the_rim_by_the_boundary_rule():
    """Level 2 on the level-1 mesh applies the same rules: the corner stays put at every level, and a
    rim vertex's new position depends only on the rim (the 1D cubic B-spline rule), not on the interior."""
    tool = _tool()
    positions, faces = bowl()
    twice = tool.loop_subdivide(positions, faces, 2)[0]
    np.testing.assert_allclose(twice[1], positions[1], atol=1e-12)
    # rim vertex 5 after level 1 (by hand), and its two rim neighbours (the boundary-edge midpoints)
    v5 = expected_points(positions)[0][5]
    neighbours = [0.5 * (positions[4] + positions[5]), 0.5 * (positions[5] + positions[6])]
    np.testing.assert_allclose(twice[5], 0.75 * v5 + 0.125 * (neighbours[0] + neighbours[1]), atol=1e-12)
