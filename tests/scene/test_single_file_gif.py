"""A GIF of a single file plays in real time without a note: it is rendered at 50 fps (20 ms
delays, the shortest a browser keeps); an fps asked for that a GIF cannot keep still gets the note.
Expected frame values are the shader's formula at t = i / fps."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from PIL import Image, ImageSequence

SHADER = "void mainImage(out vec4 c, in vec2 f) { c = vec4(vec3(iTime * 10.0), 1.0); }\n"


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120
    )


def frames(path):
    with Image.open(path) as gif:
        return [(np.asarray(f.convert("RGB")).astype(int), f.info.get("duration")) for f in ImageSequence.Iterator(gif)]


def test_a_single_file_gif_is_real_time_and_quiet(tmp_path):
    (tmp_path / "t.glsl").write_text(SHADER)
    proc = run("render", tmp_path / "t.glsl", "--size", "4x4", "--frames", "3", "-o", tmp_path / "t.gif")
    assert proc.returncode == 0, proc.stderr
    assert "note" not in proc.stderr, proc.stderr
    got = frames(tmp_path / "t.gif")
    assert [d for _, d in got] == [20, 20, 20]
    for i, (image, _) in enumerate(got):
        # iTime = i / 50; 2/255 for the GIF palette
        assert np.abs(image - round(i / 50 * 10 * 255)).max() <= 2, (i, image[0, 0])


def test_an_fps_a_gif_cannot_keep_gets_the_note(tmp_path):
    (tmp_path / "t.glsl").write_text(SHADER)
    fast = run("render", tmp_path / "t.glsl", "--size", "4x4", "--frames", "2", "--fps", "60", "-o", tmp_path / "f.gif")
    assert fast.returncode == 0 and "60 fps clip plays at 50 fps" in fast.stderr, fast.stderr
    slow = run("render", tmp_path / "t.glsl", "--size", "4x4", "--frames", "2", "--fps", "25", "-o", tmp_path / "s.gif")
    assert slow.returncode == 0 and "note" not in slow.stderr, slow.stderr
    assert [d for _, d in frames(tmp_path / "s.gif")] == [40, 40]
