"""A built wheel, installed into a fresh virtual environment, finds glsl/ and scenes/ and renders."""

from __future__ import annotations

import subprocess
import sys
import venv
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent.parent


def test_wheel_install_renders(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist), str(ROOT)],
        check=True,
        timeout=300,
    )
    (wheel,) = dist.glob("shaderlab-*.whl")
    env_dir = tmp_path / "env"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, timeout=600)
    work = tmp_path / "work"  # outside the checkout, so nothing is found beside the sources
    work.mkdir()
    (work / "uses_lib.glsl").write_text(
        '#include "lib/common.glsl"\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(saturate(2.0), 0, 0, 1); }\n'
    )
    exe = env_dir / "bin" / "shaderlab"
    listing = subprocess.run([str(exe), "list"], capture_output=True, text=True, cwd=work, timeout=120)
    assert listing.returncode == 0 and "feedback" in listing.stdout
    for args in (["feedback", "-o", "f.png"], ["uses_lib.glsl", "--size", "4x4", "-o", "u.png"]):
        proc = subprocess.run([str(exe), "render", *args], capture_output=True, text=True, cwd=work, timeout=120)
        assert proc.returncode == 0, proc.stderr
    assert (
        "site-packages"
        in subprocess.run(
            [str(py), "-c", "import shaderlab; print(shaderlab.__file__)"], capture_output=True, text=True, cwd=work
        ).stdout
    )
    # feedback: 4 frames x 0.125 = 0.5 in every channel; uses_lib: saturate(2.0) = 1.
    assert abs(int(np.asarray(Image.open(work / "f.png"))[0, 0, 0]) - 128) <= 1
    assert np.asarray(Image.open(work / "u.png"))[0, 0, 0] == 255
