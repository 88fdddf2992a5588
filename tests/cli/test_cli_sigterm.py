"""SIGTERM (`timeout`, CI runners, systemd) stops a render as Ctrl-C does: exit 130, `interrupted`,
no traceback, and no hidden `.NAME.XXXX.tmp` file left by an atomic write.

The poster case is exact: a tiled PNG is written into its temporary file for the whole render,
and the signal is sent while that file exists. The sequence cases signal while frames are being
written, in this process and with worker processes (the whole process group, as a CI runner does).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

REPO = Path(__file__).resolve().parents[2]
SHADER = "void mainImage(out vec4 c, in vec2 p) { c = vec4(fract(p / 7.0), 0.5, 1.0); }\n"

CASES = {
    "poster": (["--size", "8192x8192", "--tile", "256x256", "-o", "poster.png"], ".poster.png.*.tmp", False),
    "sequence": (["--size", "96x96", "--frames", "100000", "-o", "frames/%05d.png"], "frames/00002.png", False),
    "sequence-jobs": (
        ["--size", "96x96", "--frames", "100000", "--jobs", "2", "-o", "frames/%05d.png"],
        "frames/00002.png",
        True,
    ),
}


def _wait_for(folder: Path, pattern: str, proc: subprocess.Popen, limit: float = 90.0) -> None:
    deadline = time.monotonic() + limit  # a hang guard, not a measurement
    while time.monotonic() < deadline and proc.poll() is None:
        if list(folder.glob(pattern)):
            return
        time.sleep(0.01)
    pytest.fail(f"{pattern} did not appear (exit code {proc.poll()})")


@pytest.mark.parametrize("case", sorted(CASES))
def test_sigterm_leaves_no_temporary_files(tmp_path, case):
    args, started, whole_group = CASES[case]
    (tmp_path / "s.glsl").write_text(SHADER)
    proc = subprocess.Popen(
        [sys.executable, "-m", "shaderlab", "render", "s.glsl", *args],
        cwd=tmp_path,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
        start_new_session=True,
    )
    try:
        _wait_for(tmp_path, started, proc)
        if whole_group:
            os.killpg(proc.pid, signal.SIGTERM)
        else:
            proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.strip().splitlines()[-1] == "interrupted"
    assert [p.name for p in tmp_path.rglob(".*")] == []
    assert not (tmp_path / "poster.png").exists()  # an interrupted poster is not left half drawn
    frames = sorted((tmp_path / "frames").glob("*.png"))
    if "sequence" in case:
        assert len(frames) >= 3
        # every frame handed over is complete and decodes to the shader's values: red = fract(x / 7)
        # at pixel centre x = 3.5 is 0.5, blue is 0.5 everywhere (8-bit: 128)
        for frame in (frames[0], frames[-1]):
            image = np.asarray(Image.open(frame)).astype(int)
            assert image.shape == (96, 96, 4)
            assert abs(image[-1, 3, 0] - 128) <= 1 and np.all(np.abs(image[..., 2] - 128) <= 1)
