"""`#include "lygia/..."` found as glslViewer finds it (next to the shader, in any folder above,
the LYGIA environment variable, an -I folder), and a missing checkout named with where to get it.
The lygia here is a two-file fake made in tmp_path; its value is checked against its formula."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

HALF = 0.25  # what the fake lygia's function returns, as a colour


def run(*args, env=None, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **(env or {})},
        cwd=cwd,
    )


def fake_lygia(folder):
    """A lygia checkout with a file that includes another by a relative path, as lygia's do."""
    (folder / "lygia" / "math").mkdir(parents=True)
    (folder / "lygia" / "math" / "const.glsl").write_text(f"#define FAKE_QUARTER {HALF}\n")
    (folder / "lygia" / "color").mkdir()
    (folder / "lygia" / "color" / "quarter.glsl").write_text(
        '#include "../math/const.glsl"\nvec3 quarter() { return vec3(FAKE_QUARTER); }\n'
    )
    return folder / "lygia"


SHADER = '#include "lygia/color/quarter.glsl"\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(quarter(), 1.0); }\n'


def rendered(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


@pytest.mark.parametrize("where", ["beside", "above"])
def test_lygia_next_to_the_shader_or_above(tmp_path, where):
    fake_lygia(tmp_path)
    shader_dir = tmp_path if where == "beside" else tmp_path / "sketches" / "day1"
    shader_dir.mkdir(parents=True, exist_ok=True)
    (shader_dir / "s.frag").write_text(SHADER)
    proc = run("render", shader_dir / "s.frag", "--size", "2x2", "-o", tmp_path / "o.png")
    assert proc.returncode == 0, proc.stderr
    assert (rendered(tmp_path / "o.png") == round(HALF * 255)).all()


@pytest.mark.parametrize("how", ["LYGIA=checkout", "LYGIA=parent", "-I checkout", "-I parent"])
def test_lygia_elsewhere_by_environment_or_include_folder(tmp_path, how):
    checkout = fake_lygia(tmp_path / "libs")
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "s.frag").write_text(SHADER)
    folder = checkout if how.endswith("checkout") else checkout.parent
    env = {"LYGIA": str(folder)} if how.startswith("LYGIA") else {}
    extra = ["-I", folder] if how.startswith("-I") else []
    proc = run("render", tmp_path / "work" / "s.frag", *extra, "--size", "2x2", "-o", tmp_path / "o.png", env=env)
    assert proc.returncode == 0, proc.stderr
    assert (rendered(tmp_path / "o.png") == round(HALF * 255)).all()


def test_missing_lygia_says_where_to_get_it(tmp_path):
    (tmp_path / "s.frag").write_text(SHADER)
    env = {"LYGIA": ""}
    proc = run("check", "s.frag", cwd=tmp_path, env=env)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "s.frag:1:" in proc.stderr
    assert "git clone https://github.com/patriciogonzalezvivo/lygia" in proc.stderr, proc.stderr
    assert "LYGIA" in proc.stderr and "file not found" not in proc.stderr


def test_a_misspelt_lygia_file_names_the_checkout(tmp_path):
    fake_lygia(tmp_path)
    (tmp_path / "s.frag").write_text('#include "lygia/color/quartre.glsl"\nvoid mainImage(out vec4 c, in vec2 f) {}\n')
    proc = run("check", "s.frag", cwd=tmp_path, env={"LYGIA": ""})
    assert proc.returncode == 1 and "lygia checkout lygia has no such file" in proc.stderr, proc.stderr
