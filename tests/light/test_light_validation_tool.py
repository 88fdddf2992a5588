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
