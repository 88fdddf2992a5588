"""`shaderlab live` under a display (Xvfb in the test command): the window shows the headless frame."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs a display (run under xvfb-run)")


@pytest.mark.parametrize("scene", ["feedback", str(HERE / "scenes" / "core" / "mesh.toml")])
def test_live_screenshot_equals_headless_render(tmp_path, scene):
    live = tmp_path / "live.png"
    head = tmp_path / "head.png"
    cmd = [sys.executable, "-m", "shaderlab"]
    proc = subprocess.run(
        cmd + ["live", scene, "--frames", "3", "--fixed-fps", "60", "--screenshot", str(live)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run(
        cmd + ["render", scene, "--frames", "3", "--fps", "60", "-o", str(head)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    a = np.asarray(Image.open(live)).astype(int)
    b = np.asarray(Image.open(head)).astype(int)
    assert a.shape == b.shape
    # Same renderer, same fixed time steps; the window blit is a nearest 1:1 copy: tolerance 1/255.
    assert np.abs(a - b).max() <= 1
