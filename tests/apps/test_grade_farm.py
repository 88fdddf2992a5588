"""`shaderlab grade --farm ray`: the same grades from Ray workers (a local Ray runtime started by
the command) as from local processes, the endless shader killed on its worker."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from test_grade import ENDLESS, NOT_COMPILING, REFERENCE, RUBRIC, SLIGHTLY_OFF

pytest.importorskip("ray", reason="the farm extra (pip install 'shaderlab[farm]') is not installed")

ROOT = Path(__file__).resolve().parents[2]


def _run(cwd: Path, output: str, *extra: str) -> dict[str, dict[str, str]]:
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}  # a runtime of its own
    env["PYTHONPATH"] = str(ROOT)
    command = [sys.executable, "-m", "shaderlab", "grade", "submissions", "--reference", "reference.glsl"]
    command += ["--rubric", "rubric.toml", "-o", output, *extra]
    run = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=400)
    assert run.returncode == 0, run.stdout + run.stderr
    with open(cwd / output / "grades.csv", newline="", encoding="utf-8") as table:
        return {row["submission"]: row for row in csv.DictReader(table)}


def test_the_farm_grades_as_local_processes_do(tmp_path):
    (tmp_path / "reference.glsl").write_text(REFERENCE)
    (tmp_path / "rubric.toml").write_text(RUBRIC)
    submissions = tmp_path / "submissions"
    submissions.mkdir()
    for name, text in [
        ("correct.glsl", REFERENCE),
        ("slightly_off.glsl", SLIGHTLY_OFF),
        ("not_compiling.glsl", NOT_COMPILING),
    ]:
        (submissions / name).write_text(text)
    local = _run(tmp_path, "local", "--timeout", "120")
    (submissions / "endless.glsl").write_text(ENDLESS)
    farm = _run(tmp_path, "farm", "--timeout", "5", "--farm", "ray")
    assert farm.pop("endless.glsl")["status"] == "timeout"
    assert farm == local  # statuses, points, measures and errors (the files named as they are here)
    assert "submissions/not_compiling.glsl:5" in farm["not_compiling.glsl"]["error"]
    for name in ("correct.glsl", "slightly_off.glsl"):
        for check in ("loose", "strict"):
            here, there = (
                np.asarray(Image.open(tmp_path / side / "submissions" / name / f"{check}.png"))
                for side in ("local", "farm")
            )
            assert np.array_equal(here, there)
