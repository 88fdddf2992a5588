"""`--keys` on a single file: the keyboard texture goes on a free channel the shader samples, and
a warning says when nothing can see the keys. The expected values are Shadertoy's keyboard rows
(down, pressed this frame, toggled) for a key held from frame 0."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from PIL import Image

KEY_A = 65
SPACE = 32


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120
    )


def png(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA")).astype(int)


KEYS = f"""
void mainImage(out vec4 c, in vec2 f) {{
    float a = texelFetch(iChannel1, ivec2({KEY_A}, 0), 0).x;
    float space = texelFetch(iChannel1, ivec2({SPACE}, 0), 0).x;
    vec3 tint = texture(iChannel0, f / iResolution.xy).rgb;
    c = vec4(a, space, tint.b, 1.0);
}}
"""


def test_keys_on_a_single_file_reach_the_fetched_channel(tmp_path):
    (tmp_path / "keys.glsl").write_text(KEYS)
    proc = run("render", tmp_path / "keys.glsl", "--size", "2x2", "--keys", "A", "-o", tmp_path / "a.png")
    assert proc.returncode == 0, proc.stderr
    # A is down (row 0 = 1), space is not; iChannel0 (not fetched) stays black
    assert (png(tmp_path / "a.png")[..., :3] == [255, 0, 0]).all()
    proc = run("render", tmp_path / "keys.glsl", "--size", "2x2", "-o", tmp_path / "none.png")
    assert proc.returncode == 0 and (png(tmp_path / "none.png")[..., :3] == 0).all()


def test_keys_with_no_free_channel_warn(tmp_path):
    Image.new("RGB", (2, 2), (0, 0, 255)).save(tmp_path / "tex.png")
    (tmp_path / "tex.glsl").write_text(
        "void mainImage(out vec4 c, in vec2 f) { c = texture(iChannel0, f / iResolution.xy); }\n"
    )
    proc = run("render", tmp_path / "tex.glsl", tmp_path / "tex.png", "--keys", "A", "-o", tmp_path / "t.png")
    assert proc.returncode == 0, proc.stderr
    assert "warning" in proc.stderr and "keys are not seen" in proc.stderr and "iChannel0" in proc.stderr
    assert (png(tmp_path / "t.png")[..., :3] == [0, 0, 255]).all()  # the texture is still on iChannel0


def test_keys_on_a_scene_without_a_keyboard_target_warn(tmp_path):
    (tmp_path / "flat.glsl").write_text("out vec4 o; void main() { o = vec4(1.0); }\n")
    (tmp_path / "flat.toml").write_text(
        'title = "flat"\nsize = [2, 2]\n[[passes]]\nkind = "fullscreen"\nprogram = "flat.glsl"\n'
    )
    proc = run("render", tmp_path / "flat.toml", "--keys", "A", "-o", tmp_path / "f.png")
    assert proc.returncode == 0, proc.stderr
    assert "no keyboard target" in proc.stderr and 'kind = "keyboard"' in proc.stderr
