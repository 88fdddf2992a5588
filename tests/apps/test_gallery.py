"""`shaderlab gallery`: one PNG per scene and preset, a Markdown and an HTML index.

The test scene writes its parameters into the pixel colour (red = level,
green = tint.g, blue = count / 10), so each picture's colour follows from the
scene file's defaults and preset values alone.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
SCENE = HERE / "scenes" / "teaching" / "uniforms.toml"


def test_gallery_size_keeps_small_scenes_and_shrinks_big_ones():
    from shaderlab.apps.gallery import gallery_size

    assert gallery_size((160, 120), None, 256) == (160, 120)
    assert gallery_size((640, 360), None, 256) == (256, 144)
    assert gallery_size((1000, 333), None, 250) == (250, 83)
    assert gallery_size((640, 360), (32, 24), 256) == (32, 24)


def test_every_scene_and_preset_gets_a_picture_and_an_entry(tmp_path, ctx):
    from shaderlab.apps.gallery import build_gallery

    entries = build_gallery(tmp_path, [str(SCENE), "feedback"], ctx=ctx)
    assert [(e.name, e.preset) for e in entries] == [("uniforms", None), ("uniforms", "bright"), ("feedback", None)]
    assert not any(e.error for e in entries)
    default = np.asarray(Image.open(tmp_path / "uniforms.png")).astype(int)
    bright = np.asarray(Image.open(tmp_path / "uniforms--bright.png")).astype(int)
    assert default.shape == (120, 160, 4)  # the scene's own size, under 256 wide
    assert np.all(np.abs(default[..., :3] - [64, 128, 51]) <= 1)  # level 0.25, tint.g 0.5, count 2
    assert np.all(np.abs(bright[..., :3] - [255, 128, 255]) <= 1)  # preset: level 1, count 10
    feedback = np.asarray(Image.open(tmp_path / "feedback.png")).astype(int)
    assert np.all(np.abs(feedback[..., 0] - round(255 * 4 * 0.125)) <= 1)  # 4 frames of 0.125 each

    md = (tmp_path / "index.md").read_text()
    for heading in ["## Panel uniforms", "## Panel uniforms — preset bright", "## Feedback"]:
        assert heading + "\n" in md
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (tmp_path / link).is_file()
    assert "Test scene: writes its parameters into the pixel colour" in md
    assert "| `level` | float | 0.25 | 0 … 1 | Red channel of every pixel. |" in md
    assert "| `level` | float | 1 | 0 … 1 |" in md  # the preset's value in its own entry
    assert "`shaderlab render uniforms --preset bright`" in md

    class Images(HTMLParser):
        sources: list = []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.sources.append(dict(attrs)["src"])

    page = Images()
    page.feed((tmp_path / "index.html").read_text())
    assert sorted(page.sources) == sorted(["uniforms.png", "uniforms--bright.png", "feedback.png"])
    assert "Red channel of every pixel." in (tmp_path / "index.html").read_text()


def test_a_broken_scene_is_listed_and_the_rest_still_render(tmp_path):
    broken = tmp_path / "scenes"
    broken.mkdir()
    shutil.copy(SCENE, broken / "uniforms.toml")
    (broken / "uniforms.frag.glsl").write_text("void main() { fragColor = vec4(undeclared_name); }\n")
    out = tmp_path / "gallery"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "shaderlab",
            "gallery",
            str(broken / "uniforms.toml"),
            "feedback",
            "-o",
            str(out),
            "--size",
            "24x16",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1
    assert "undeclared_name" in proc.stderr and "2 failed" in proc.stderr
    assert np.asarray(Image.open(out / "feedback.png")).shape == (16, 24, 4)
    assert not (out / "uniforms.png").exists()
    assert not (out / "uniforms--bright.png").exists()
    md = (out / "index.md").read_text()
    assert "## Panel uniforms\n\nFailed:" in md and "![Feedback](feedback.png)" in md


def test_output_must_be_a_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", "gallery", "feedback", "-o", str(tmp_path / "file")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "is not a folder" in proc.stderr


def test_no_presets_renders_only_the_defaults(tmp_path):
    from shaderlab.apps.gallery import build_gallery

    entries = build_gallery(tmp_path, [str(SCENE)], presets=False, size=(8, 6))
    assert [(e.name, e.preset) for e in entries] == [("uniforms", None)]
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["uniforms.png"]
