"""`shaderlab grade` on a class made in tmp_path: the reference's own code, a small colour change, a
wrong picture, a shader that does not compile, one that never ends, an empty file and a scene
folder, each graded as its construction says; the CSV and the page; the rubric's checks."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shaderlab.apps.grade import STATUSES, Check, default_checks, grade, load_rubric
from shaderlab.base.errors import SceneError
from shaderlab.scene.loaders import load_scene

ROOT = Path(__file__).resolve().parents[2]
# Seconds per submission. A sound one renders in about 2 s, but the shared machine may be slower many
# times over, so the class runs with a hang guard it never reaches and the endless shader on its own
# with a short timeout.
HANG_GUARD = 120
TIMEOUT = 5

REFERENCE = """\
uniform float blue; // @param 0..1 = 0.5 "the blue channel"
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    fragColor = vec4(uv, blue, 1.0);
}
"""
ORIGINAL = "fragColor = vec4(uv, blue, 1.0);"
# 0.02 more blue is 5 levels of 255 in one channel of three: MSE 25 / 3, PSNR 38.9 dB; SSIM stays near 1
SLIGHTLY_OFF = REFERENCE.replace(ORIGINAL, "fragColor = vec4(uv, blue + 0.02, 1.0);")
WRONG = REFERENCE.replace(ORIGINAL, "fragColor = vec4(1.0 - uv.yx, 0.0, 1.0);")
NOT_COMPILING = REFERENCE.replace(ORIGINAL, "fragColor = vec4(uv, blu, 1.0)")
# llvmpipe ends a shader's loops after 65535 iterations in all; 512 sines in each keep it going for minutes
ENDLESS = """\
#define S x = sin(x * 1.0001 + fragCoord.x);
#define S8 S S S S S S S S
#define S64 S8 S8 S8 S8 S8 S8 S8 S8
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    float x = 0.0;
    for (;;) {
        S64 S64 S64 S64 S64 S64 S64 S64
        if (iTime < -1.0) break;
    }
    fragColor = vec4(x);
}
"""
SCENE_FOLDER_TOML = """\
title = "a submission as a scene folder"
size = [32, 32]

[params.blue]
default = 0.5
range = [0.0, 1.0]

[[passes]]
kind = "fullscreen"
program = "image.glsl"
writes = "screen"
"""
RUBRIC = """\
[[checks]]
name = "loose"
size = [32, 32]
min_ssim = 0.9
points = 1

[[checks]]
name = "strict"
size = [32, 32]
time = 1.0
frames = 2
params = { blue = 0.25 }
min_psnr = 45
points = 2
"""

# submission: (status, points) by construction; each check is worth 1 (loose) and 2 (strict)
EXPECTED = {
    "correct.glsl": ("ok", 3),
    "slightly_off.glsl": ("failed", 1),  # 38.9 dB: SSIM above 0.9 (loose), below 45 dB (strict)
    "wrong.glsl": ("failed", 0),
    "not_compiling.glsl": ("compile_error", 0),
    "empty.glsl": ("empty", 0),
    "scene_folder": ("ok", 3),  # the reference's code in a scene folder (scene.toml names it)
}


def _class(folder: Path) -> Path:
    """The reference shader and a folder of submissions made from it."""
    (folder / "reference.glsl").write_text(REFERENCE)
    submissions = folder / "submissions"
    submissions.mkdir()
    for name, text in [
        ("correct.glsl", REFERENCE),
        ("slightly_off.glsl", SLIGHTLY_OFF),
        ("wrong.glsl", WRONG),
        ("not_compiling.glsl", NOT_COMPILING),
        ("empty.glsl", ""),
    ]:
        (submissions / name).write_text(text)
    scene = submissions / "scene_folder"
    scene.mkdir()
    (scene / "scene.toml").write_text(SCENE_FOLDER_TOML)
    (scene / "image.glsl").write_text(
        REFERENCE.replace('uniform float blue; // @param 0..1 = 0.5 "the blue channel"', "")
    )
    (folder / "rubric.toml").write_text(RUBRIC)
    return submissions


def _grade_cli(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    command = [sys.executable, "-m", "shaderlab", "grade", *args]
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The class graded once by the command line, two submissions at a time."""
    folder = tmp_path_factory.mktemp("class")
    _class(folder)
    run = _grade_cli(
        folder, "submissions", "--reference", "reference.glsl", "--rubric", "rubric.toml", "-o", "out",
        "--timeout", str(HANG_GUARD), "--jobs", "2",
    )  # fmt: skip
    assert run.returncode == 0, run.stdout + run.stderr
    with open(folder / "out" / "grades.csv", newline="", encoding="utf-8") as table:
        rows = {row["submission"]: row for row in csv.DictReader(table)}
    return folder, rows, run


def _png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA"))


def _psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a[..., :3].astype(np.float64) - b[..., :3].astype(np.float64)) ** 2)
    return math.inf if mse == 0 else 10 * math.log10(255.0**2 / mse)


def test_every_submission_gets_the_status_and_points_its_construction_gives(graded):
    _, rows, _ = graded
    assert set(rows) == set(EXPECTED)
    for name, (status, points) in EXPECTED.items():
        row = rows[name]
        assert (row["status"], float(row["points"]), float(row["max_points"])) == (status, points, 3), row
        assert row["status"] in STATUSES


def test_the_errors_say_what_went_wrong(graded):
    _, rows, _ = graded
    assert "not_compiling.glsl:5" in rows["not_compiling.glsl"]["error"]  # the line that lacks its ';'
    assert "empty" in rows["empty.glsl"]["error"]
    assert "strict: PSNR" in rows["slightly_off.glsl"]["error"] and "loose" not in rows["slightly_off.glsl"]["error"]
    assert rows["correct.glsl"]["error"] == ""


def test_the_measures_are_those_of_the_written_images(graded):
    folder, rows, _ = graded
    out = folder / "out"
    for name in ("correct.glsl", "slightly_off.glsl", "wrong.glsl"):
        for check in ("loose", "strict"):
            reference = _png(out / "reference" / f"{check}.png")
            image = _png(out / "submissions" / name / f"{check}.png")
            expected = _psnr(reference, image)
            shown = rows[name][f"{check}_psnr"]
            assert shown == "inf" if math.isinf(expected) else abs(float(shown) - expected) < 0.01
            diff = _png(out / "submissions" / name / f"{check}-diff.png")
            levels = np.abs(reference[..., :3].astype(np.int16) - image[..., :3].astype(np.int16))
            assert np.array_equal(diff[..., :3], np.minimum(levels * 4, 255))
    # 0.02 of blue is 5 levels, give or take the rounding of each side: between 4 and 6 levels
    assert (
        10 * math.log10(255**2 / 12) <= float(rows["slightly_off.glsl"]["loose_psnr"]) <= 10 * math.log10(255**2 / 5.3)
    )
    assert float(rows["slightly_off.glsl"]["loose_ssim"]) > 0.9


def test_the_reference_renders_at_each_check_s_size_time_and_parameters(graded):
    folder, _, _ = graded
    out = folder / "out"
    for check, blue in (("loose", 0.5), ("strict", 0.25)):
        image = _png(out / "reference" / f"{check}.png").astype(np.float64)
        centres = (np.arange(32) + 0.5) / 32
        assert image.shape == (32, 32, 4)
        assert np.abs(image[..., 0] - 255 * centres[None, :]).max() <= 1
        assert np.abs(image[..., 1] - 255 * centres[::-1, None]).max() <= 1
        assert np.abs(image[..., 2] - 255 * blue).max() <= 1


def test_the_page_names_every_submission_and_shows_its_images(graded):
    folder, _, run = graded
    page = (folder / "out" / "index.html").read_text(encoding="utf-8")
    for name in EXPECTED:
        assert f"<b>{name}</b>" in page
    for source in [
        "reference/loose.png",
        "submissions/correct.glsl/strict.png",
        "submissions/wrong.glsl/loose-diff.png",
    ]:
        assert f'src="{source}"' in page and (folder / "out" / source).is_file()
    assert "wrote out/grades.csv" in run.stdout
    # one line per submission; what a render prints is in its render.log
    lines = {f"{name}: {status}, {points}/3 points" for name, (status, points) in EXPECTED.items()}
    assert set(run.stderr.splitlines()) == lines
    assert (folder / "out" / "submissions" / "correct.glsl" / "render.log").is_file()


def test_without_a_rubric_one_check_at_the_reference_s_size_at_30_db(tmp_path):
    scene = tmp_path / "reference"
    scene.mkdir()
    (scene / "scene.toml").write_text(SCENE_FOLDER_TOML)
    (scene / "image.glsl").write_text(
        REFERENCE.replace('uniform float blue; // @param 0..1 = 0.5 "the blue channel"', "")
    )
    submissions = tmp_path / "submissions"
    submissions.mkdir()
    (submissions / "close.glsl").write_text(SLIGHTLY_OFF)  # 38.9 dB: above 30
    (submissions / "wrong.glsl").write_text(WRONG)
    [check] = default_checks(load_scene(scene))
    assert (check.size, check.time, check.min_psnr, check.min_ssim, check.points) == ((32, 32), 0.0, 30.0, None, 1.0)
    grades = grade(submissions, str(scene), tmp_path / "out", timeout=HANG_GUARD, log=lambda line: None)
    assert [(g.submission, g.status, g.points, g.max_points) for g in grades] == [
        ("close.glsl", "ok", 1.0, 1.0),
        ("wrong.glsl", "failed", 0.0, 1.0),
    ]
    assert _png(tmp_path / "out" / "reference" / "image.png").shape == (32, 32, 4)


def test_an_endless_loop_is_killed_at_the_timeout_and_is_a_row(tmp_path):
    (tmp_path / "reference.glsl").write_text(REFERENCE)
    submissions = tmp_path / "submissions"
    submissions.mkdir()
    (submissions / "endless.glsl").write_text(ENDLESS)
    (submissions / "empty.glsl").write_text("  \n")
    grades = grade(
        submissions, str(tmp_path / "reference.glsl"), tmp_path / "out", timeout=TIMEOUT, log=lambda line: None
    )
    assert [(g.submission, g.status, g.points) for g in grades] == [
        ("empty.glsl", "empty", 0),
        ("endless.glsl", "timeout", 0),
    ]
    assert f"still running after {TIMEOUT} s" in grades[1].error
    with open(tmp_path / "out" / "grades.csv", newline="", encoding="utf-8") as table:
        assert [row["status"] for row in csv.DictReader(table)] == ["empty", "timeout"]


# ------------------------------------------------------------------ the rubric, without GL


@pytest.fixture
def reference_scene(tmp_path):
    (tmp_path / "reference.glsl").write_text(REFERENCE)
    return load_scene(tmp_path / "reference.glsl")


def _rubric(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "rubric.toml"
    path.write_text(text)
    return path


def test_a_rubric_reads_into_checks(tmp_path, reference_scene):
    checks = load_rubric(_rubric(tmp_path, RUBRIC), reference_scene)
    assert checks == [
        Check("loose", (32, 32), 0.0, None, {}, None, 0.9, 1.0),
        Check("strict", (32, 32), 1.0, 2, {"blue": 0.25}, 45.0, None, 2.0),
    ]


@pytest.mark.parametrize(
    "text, message",
    [
        (
            '[[checks]]\nname = "a"\nmin_psnr = 30\npoint = 1\n',
            r"checks\[0\] \(a\): unknown key 'point' \(did you mean 'points'\?\)",
        ),
        (
            '[[checks]]\nname = "a"\nmin_psnr = 30\nparams = { red = 1 }\n',
            r"checks\[0\] \(a\)\.params: the reference declares no parameter 'red'; it declares: blue",
        ),
        ('[[checks]]\nname = "a"\npoints = 2\n', r"checks\[0\] \(a\): give min_psnr"),
        ('[[checks]]\nname = "a"\nsize = [8, 8]\nmin_ssim = 0.9\n', r"min_ssim needs a size of at least 11x11"),
        (
            '[[checks]]\nname = "a"\nsize = [0, 8]\nmin_psnr = 30\n',
            r"checks\[0\] \(a\)\.size: expected \[width, height\]",
        ),
        ('[[checks]]\nname = "a"\nmin_psnr = 30\n[[checks]]\nname = "a"\nmin_psnr = 20\n', r"'a' is used twice"),
        ('[[checks]]\nname = "a b"\nmin_psnr = 30\n', r"checks\[0\]\.name: expected a name"),
        ("checks = 3\n", r"no \[\[checks\]\]"),
        ("[[checks]\n", r"not valid TOML"),
    ],
)
def test_a_bad_rubric_is_one_message_naming_the_file_and_key(tmp_path, reference_scene, text, message):
    with pytest.raises(SceneError, match=message) as caught:
        load_rubric(_rubric(tmp_path, text), reference_scene)
    assert "rubric.toml" in str(caught.value)


def test_the_command_line_refuses_a_bad_rubric_or_farm_address_without_a_traceback(tmp_path):
    submissions = _class(tmp_path)
    _rubric(tmp_path, '[[checks]]\nname = "a"\nmin_psnr = 30\npoint = 1\n')
    bad = _grade_cli(tmp_path, str(submissions), "--reference", "reference.glsl", "--rubric", "rubric.toml", "-o", "o")
    assert bad.returncode == 2 and bad.stderr.startswith("error: rubric.toml: checks[0] (a): unknown key 'point'")
    farm = _grade_cli(tmp_path, str(submissions), "--reference", "reference.glsl", "-o", "o", "--farm", "auto")
    assert farm.returncode == 2 and farm.stderr.startswith("error: farm: expected 'ray', 'HOST:PORT' or 'ray://")
    (tmp_path / "nobody").mkdir()
    nobody = _grade_cli(tmp_path, "nobody", "--reference", "reference.glsl", "-o", "o")
    assert nobody.returncode == 2 and nobody.stderr.startswith("error: grade: no submissions in nobody")
    assert "Traceback" not in bad.stderr + farm.stderr + nobody.stderr and not (tmp_path / "o").exists()
