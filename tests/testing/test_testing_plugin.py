"""The pytest plugin `shaderlab.testing`: its entry point, a light import, assert_image's measures
against closed forms, and a small project's shader tests run by pytest in a subprocess."""

from __future__ import annotations

import configparser
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import shaderlab.testing
from shaderlab.testing import FAILURES_DIR, assert_image

ROOT = Path(__file__).resolve().parents[2]
SIZE = 32

# fragColor = (uv.x, uv.y, BLUE, 1) with uv = gl_FragCoord.xy / iResolution.xy (pixel centres)
SHADER = """\
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    fragColor = vec4(uv, BLUE, 1.0);
}
"""

PROJECT_TESTS = """\
import shaderlab
from shaderlab.testing import assert_image

made, closed = [], []
_close = shaderlab.Lab.close


def _counting_close(self):
    closed.append(self)
    _close(self)


shaderlab.Lab.close = _counting_close


def test_gradient(shaderlab_render):
    image = shaderlab_render("gradient.glsl", size=(32, 32))
    assert_image(image, "gradient", psnr=40)


def test_gradient_by_ssim(shaderlab_lab):
    lab = shaderlab_lab("gradient.glsl", size=(32, 32))
    made.append(lab)
    lab.step()
    assert_image(lab.read("screen"), "gradient", ssim=0.999)


def test_the_lab_was_closed():
    assert made and made[0] in closed
"""


def _gradient(blue: float) -> np.ndarray:
    """The shader's picture from its formula: row 0 at the top, so y runs down from 1."""
    centres = (np.arange(SIZE) + 0.5) / SIZE
    image = np.empty((SIZE, SIZE, 4), np.float64)
    image[..., 0] = centres[None, :]
    image[..., 1] = centres[::-1, None]
    image[..., 2] = blue
    image[..., 3] = 1.0
    return image * 255.0


def _project(folder: Path, blue: float) -> None:
    (folder / "gradient.glsl").write_text(SHADER.replace("BLUE", f"{blue:.2f}"))
    (folder / "test_shader.py").write_text(PROJECT_TESTS)


def _pytest(folder: Path, *args: str) -> subprocess.CompletedProcess:
    """pytest on the project folder with only this plugin (installed entry points are not loaded)."""
    env = dict(os.environ, PYTEST_DISABLE_PLUGIN_AUTOLOAD="1", PYTHONPATH=str(ROOT))
    command = [sys.executable, "-m", "pytest", "-q", "-p", "shaderlab.testing", "-p", "no:cacheprovider", *args]
    return subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, timeout=240)


def test_setup_cfg_registers_the_plugin_entry_point():
    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    lines = [line.strip() for line in config["options.entry_points"]["pytest11"].splitlines() if line.strip()]
    assert "shaderlab = shaderlab.testing" in lines


def test_the_entry_point_loads_the_plugin_without_naming_it(tmp_path):
    """setup.cfg's pytest11 lines in a distribution's metadata on the path, as an install writes
    them (nothing is installed): pytest then finds the fixtures and the option by itself."""
    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    dist = tmp_path / "site" / "shaderlab_entry_point_probe-0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: shaderlab-entry-point-probe\nVersion: 0\n")
    (dist / "entry_points.txt").write_text(f"[pytest11]\n{config['options.entry_points']['pytest11'].strip()}\n")
    project = tmp_path / "project"
    project.mkdir()
    _project(project, blue=0.5)
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_DISABLE_PLUGIN_AUTOLOAD"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(tmp_path / "site")])
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--shaderlab-update"]
    run = subprocess.run(command, cwd=project, env=env, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "3 passed" in run.stdout and (project / "references" / "gradient.png").is_file()


def test_importing_the_plugin_loads_no_numpy_gl_or_pillow():
    code = "import sys, shaderlab.testing; print(' '.join(sorted(sys.modules)))"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    loaded = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    modules = set(loaded.stdout.split())
    assert "shaderlab.testing" in modules
    assert not {"numpy", "moderngl", "PIL", "glfw", "shaderlab.lab", "shaderlab.apps"} & modules


def _pair(tmp_path: Path, offset: int) -> np.ndarray:
    """A reference (a ramp) in tmp_path/NAME.png; returns the ramp shifted by `offset` levels in RGB."""
    ramp = np.zeros((24, 24, 4), np.uint8)
    ramp[..., :3] = (np.arange(24 * 24 * 3).reshape(24, 24, 3) % 200 + 20).astype(np.uint8)
    ramp[..., 3] = 255
    Image.fromarray(ramp, "RGBA").save(tmp_path / "ramp.png")
    shifted = ramp.copy()
    shifted[..., :3] += np.uint8(offset)
    return shifted


@pytest.fixture
def failures_in_tmp(tmp_path, monkeypatch):
    """The images of the failures these tests make on purpose go to tmp_path, not the project."""
    monkeypatch.setattr(shaderlab.testing, "FAILURES_DIR", str(tmp_path / "failures"))


def test_assert_image_psnr_and_differences_against_closed_forms(tmp_path, failures_in_tmp):
    shifted = _pair(tmp_path, 4)
    expected_psnr = 10 * math.log10(255.0**2 / 16.0)  # every channel off by 4: MSE 16
    assert_image(shifted, "ramp", psnr=expected_psnr - 0.01, references=tmp_path)
    assert_image(shifted, "ramp", mean_diff=4, max_diff=4, references=tmp_path)
    with pytest.raises(pytest.fail.Exception, match=r"PSNR \(dB\) 36\.09, expected at least 36\.5"):
        assert_image(shifted, "ramp", psnr=36.5, references=tmp_path)
    with pytest.raises(pytest.fail.Exception, match=r"max difference 4, expected at most 3"):
        assert_image(shifted, "ramp", max_diff=3, references=tmp_path)


def test_assert_image_defaults_to_35_db_and_never_passes_a_missing_reference(tmp_path, failures_in_tmp):
    assert_image(_pair(tmp_path, 4), "ramp", references=tmp_path)  # 36.09 dB
    with pytest.raises(pytest.fail.Exception, match=r"PSNR \(dB\) 34\.15, expected at least 35"):
        assert_image(_pair(tmp_path, 5), "ramp", references=tmp_path)  # MSE 25: 34.15 dB
    with pytest.raises(pytest.fail.Exception, match=str(tmp_path / "absent.png")):
        assert_image(_pair(tmp_path, 0), "absent", references=tmp_path)


def test_a_project_writes_checks_and_catches_a_changed_shader(tmp_path):
    _project(tmp_path, blue=0.5)
    reference = tmp_path / "references" / "gradient.png"

    missing = _pytest(tmp_path)
    assert missing.returncode == 1, missing.stdout + missing.stderr
    assert f"no reference image {reference}" in missing.stdout
    assert "2 failed, 1 passed" in missing.stdout

    update = _pytest(tmp_path, "--shaderlab-update")
    assert update.returncode == 0, update.stdout + update.stderr
    written = np.asarray(Image.open(reference).convert("RGBA")).astype(np.float64)
    assert np.abs(written - _gradient(0.5)).max() <= 1.0  # the formula, to 8-bit rounding

    again = _pytest(tmp_path)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "3 passed" in again.stdout

    _project(tmp_path, blue=0.6)  # about 25 levels more blue: near 10 log10(255^2 / (25^2 / 3)) = 24.9 dB
    changed = _pytest(tmp_path)
    assert changed.returncode == 1, changed.stdout + changed.stderr
    failures = tmp_path / FAILURES_DIR / "test_shader.py_test_gradient"
    assert str(failures) in changed.stdout
    actual = np.asarray(Image.open(failures / "gradient-actual.png").convert("RGBA")).astype(np.int16)
    kept = np.asarray(Image.open(failures / "gradient-reference.png").convert("RGBA")).astype(np.int16)
    diff = np.asarray(Image.open(failures / "gradient-diff.png").convert("RGB")).astype(np.int16)
    assert np.abs(actual - _gradient(0.6)).max() <= 1
    assert np.array_equal(kept, written.astype(np.int16))
    assert np.array_equal(diff, np.minimum(np.abs(actual - kept)[..., :3] * 8, 255))
    mse = np.mean((actual - kept)[..., :3].astype(np.float64) ** 2)
    assert f"PSNR (dB) {10 * math.log10(255.0**2 / mse):.4g}, expected at least 40" in changed.stdout
