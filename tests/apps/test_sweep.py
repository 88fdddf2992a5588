"""`shaderlab sweep`: --vary parsing, the grid of combinations, the labelled sheet and --jobs.

The test scene writes its parameters into the pixel colour (red = level,
green = tint.g, blue = count / 10, black when lit is false), so each cell's
expected colour is round(255 * value) without running the program.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
SCENE = str(HERE / "scenes" / "teaching" / "uniforms.toml")


def scene():
    from shaderlab.scene.loaders import load_scene

    return load_scene(SCENE)


def values(text):
    from shaderlab.apps.sweep import parse_vary, resolve_vary

    return resolve_vary(scene(), parse_vary(text))


def test_range_form_is_evenly_spaced_with_both_ends():
    assert values("level=0.3:0.8:4") == pytest.approx(list(np.linspace(0.3, 0.8, 4)), abs=1e-12)
    assert values("level=0.5:0.5:1") == [0.5]
    assert values("count=0:10:6") == [0, 2, 4, 6, 8, 10]
    expected = np.linspace([0.0, 0.0, 1.0], [1.0, 0.5, 0.0], 3)
    assert np.allclose(values("tint=0,0,1:1,0.5,0:3"), expected)


def test_list_form_and_vectors():
    assert values("level=0.2,0.6,0.85") == [0.2, 0.6, 0.85]
    assert values("lit=true,false") == [True, False]
    assert values("tint=1,0,0;0,1,0") == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]


@pytest.mark.parametrize(
    "text, message",
    [
        ("levle=0:1:3", "declares no parameter 'levle' (did you mean 'level'?)"),
        ("level=0:2:3", "outside its range [0, 1]"),
        ("level=0:1:x", "COUNT in START:STOP:COUNT must be a whole number"),
        ("level=0:1", "expected START:STOP:COUNT or a list"),
        ("count=0:1:3", "gives values that are not whole numbers"),
        ("tint=1,0:0,1:2", "is not 3 number(s)"),
        ("level=a,b", "expected a number"),
    ],
)
def test_bad_vary_values_name_the_problem(text, message):
    from shaderlab.base.errors import UsageError

    with pytest.raises(UsageError) as info:
        values(text)
    assert message in str(info.value)


def test_grid_is_columns_by_row_combinations():
    from shaderlab.apps.sweep import parse_vary, plan_sweep

    sweep = plan_sweep(scene(), [parse_vary("level=0:1:3"), parse_vary("count=0,5"), parse_vary("lit=true,false")])
    assert len(sweep.cells) == 4 and all(len(row) == 3 for row in sweep.cells)
    assert [row[0]["count"] for row in sweep.cells] == [0, 0, 5, 5]
    assert [row[0]["lit"] for row in sweep.cells] == [True, False, True, False]
    assert [cell["level"] for cell in sweep.cells[2]] == [0.0, 0.5, 1.0]


def test_sheet_cells_show_each_combination_and_labels(tmp_path):
    from shaderlab.apps.sweep import parse_vary, run_sweep

    out = tmp_path / "sheet.png"
    sweep, boxes = run_sweep(
        {"scene": SCENE, "size": (40, 30), "params": {"tint": "0,1,0"}},
        [parse_vary("level=0:1:3"), parse_vary("count=0,5")],
        out,
    )
    sheet = np.asarray(Image.open(out).convert("RGB")).astype(int)
    for r, count in enumerate([0, 5]):
        for c, level in enumerate([0.0, 0.5, 1.0]):
            x, y, w, h = boxes[r][c]
            cell = sheet[y : y + h, x : x + w]
            want = [round(255 * level), 255, round(255 * count / 10)]
            assert np.all(np.abs(cell - want) <= 1), (r, c)
    # Labels: the strip above each column and left of each row holds dark text on the light background.
    for c in range(3):
        x, y, w, h = boxes[0][c]
        assert (sheet[:y, x : x + w].sum(axis=2) < 200).sum() > 10
    for r in range(2):
        x, y, w, h = boxes[r][0]
        assert (sheet[y : y + h, :x].sum(axis=2) < 200).sum() > 10
    # Cells do not overlap and keep their order left to right, top to bottom.
    assert boxes[0][0][0] < boxes[0][1][0] < boxes[0][2][0] and boxes[0][0][1] < boxes[1][0][1]


def test_jobs_gives_the_same_sheet_as_one_process(tmp_path):
    from shaderlab.apps.sweep import parse_vary, run_sweep
    from shaderlab.scene.loaders import find_scene, load_scene

    options = {"scene": "feedback", "size": (24, 24)}
    vary = [parse_vary("increment=0.05:0.2:4")]
    _, boxes = run_sweep(options, vary, tmp_path / "one.png")
    run_sweep(options, vary, tmp_path / "two.png", jobs=2)
    one = np.asarray(Image.open(tmp_path / "one.png"))
    two = np.asarray(Image.open(tmp_path / "two.png"))
    assert one.shape == two.shape and np.array_equal(one, two)
    # feedback is stateful (ping-pong): every cell starts from zero, so after the scene's frames a
    # cell holds frames * increment, wherever it sits in the grid and whichever process drew it.
    frames = load_scene(find_scene("feedback")).frames
    for (x, y, w, h), increment in zip(boxes[0], [0.05, 0.1, 0.15, 0.2], strict=False):
        assert np.all(np.abs(one[y : y + h, x : x + w, :3].astype(int) - round(255 * frames * increment)) <= 1)


def test_cli_errors_exit_2(tmp_path):
    cmd = [sys.executable, "-m", "shaderlab", "sweep", "feedback", "-o", str(tmp_path / "s.png")]
    for extra, message in [
        ([], "at least one --vary"),
        (["--vary", "nope"], "expected NAME=START:STOP:COUNT"),
        (["--vary", "increment=0,1", "--vary", "increment=0.5"], "varied twice"),
    ]:
        proc = subprocess.run(cmd + extra, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    proc = subprocess.run(
        cmd[:-1] + [str(tmp_path / "s.gif"), "--vary", "increment=0,1"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2 and ".png or .jpg" in proc.stderr
