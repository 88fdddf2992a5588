"""tools/light_validation.py: the sun directions of its rows (analytic: height above the horizon
and the scene's azimuth kept) and its table layout."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent.parent / "tools"))


@pytest.mark.parametrize("height", [5.0, 17.8, 70.0])
def test_sun_rows_keep_the_azimuth_at_the_asked_height(height):
    import light_validation as lv

    default = (-0.55, 0.3, -0.78)
    sun = np.array([float(v) for v in lv.sun_at(height, default).split(",")])
    assert abs(np.linalg.norm(sun) - 1.0) < 1e-4
    assert abs(math.degrees(math.asin(sun[1])) - height) < 1e-3
    assert abs(math.atan2(sun[0], sun[2]) - math.atan2(default[0], default[2])) < 1e-4
    assert abs(lv.sun_height(sun) - height) < 1e-3


def test_markdown_table_has_a_row_per_measurement_and_every_column():
    import light_validation as lv

    table = [
        {"preset": "default", "sun": "low", "single PSNR": 21.19},
        {"preset": "bubbly", "sun": "noon", "single PSNR": 5.5},
    ]
    lines = lv.format_table(table, markdown=True).splitlines()
    assert lines[0] == "| preset | sun | single PSNR |"
    assert lines[2:] == ["| default | low | 21.2 |", "| bubbly | noon | 5.500 |"]


def test_every_cloud_scene_has_a_path_traced_reference():
    """Each shipped scene that marches the cloud layer (it declares ms_octaves) is a row of the tool,
    measured against a path tracer (a scene declaring path_seed) whose density and sky are its own:
    the reference is curved under the physical sky exactly when the scene is."""
    import light_validation as lv

    import shaderlab

    marched = set()
    for path in shaderlab.list_scenes():
        scene = shaderlab.load_scene(path)
        if "ms_octaves" in scene.params and "path_seed" not in scene.params and "cloud_bottom" in scene.params:
            marched.add(path.stem)
    assert marched <= set(lv.REFERENCES), marched - set(lv.REFERENCES)
    for name, reference in lv.REFERENCES.items():
        scene, path_scene = shaderlab.load_scene(name), shaderlab.load_scene(reference)
        assert "path_seed" in path_scene.params, reference
        assert ("planet_radius" in scene.params) == ("planet_radius" in path_scene.params), (name, reference)
