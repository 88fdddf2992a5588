"""The command line: exit codes, output formats, exact sizes, determinism, messages without tracebacks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
GRADIENT = HERE / "scenes" / "core" / "gradient.glsl"


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_png_has_exact_size_and_is_deterministic(tmp_path):
    for name in ("a.png", "b.png"):
        proc = run("render", GRADIENT, "--size", "37x21", "--time", "0.5", "-o", tmp_path / name)
        assert proc.returncode == 0, proc.stderr
    a = np.asarray(Image.open(tmp_path / "a.png"))
    b = np.asarray(Image.open(tmp_path / "b.png"))
    assert a.shape == (21, 37, 4)
    assert np.array_equal(a, b)


def test_sequence_and_animations(tmp_path):
    proc = run("render", GRADIENT, "--size", "16x8", "--frames", "3", "--fps", "4", "-o", tmp_path / "f_%03d.png")
    assert proc.returncode == 0, proc.stderr
    frames = [np.asarray(Image.open(tmp_path / f"f_{i:03d}.png")) for i in range(3)]
    # blue channel is fract(iTime / 4) with iTime = i / fps
    assert [int(f[0, 0, 2]) for f in frames] == [round(((i / 4) * 0.25 % 1) * 255) for i in range(3)]
    for suffix in ("gif", "webp", "apng"):
        out = tmp_path / f"clip.{suffix}"
        proc = run("render", GRADIENT, "--size", "16x8", "--frames", "3", "-o", out)
        assert proc.returncode == 0, proc.stderr
        with Image.open(out) as im:
            assert im.size == (16, 8)
            assert getattr(im, "n_frames", 1) == 3


def test_npy_output_is_linear_float(tmp_path):
    proc = run(
        "render", "feedback", "--frames", "5", "--set", "increment=0.3", "--target", "accum", "-o", tmp_path / "a.npy"
    )
    assert proc.returncode == 0, proc.stderr
    data = np.load(tmp_path / "a.npy")
    assert data.shape == (32, 32, 4) and data.dtype == np.float32
    np.testing.assert_allclose(data, 1.5, atol=1e-6)  # 5 frames x 0.3, not clamped to 1


@pytest.mark.parametrize(
    "args, code, fragment",
    [
        (["render", GRADIENT, "--size", "0x10"], 2, "width and height must be at least 1"),
        (["render", GRADIENT, "--size=-4x10"], 2, "width and height must be at least 1"),
        (["render", GRADIENT, "--size", "wide"], 2, "expected WIDTHxHEIGHT"),
        # a stateless scene beyond the driver's texture size renders in tiles (test_production); a stateful one cannot
        (["render", "feedback", "--size", "100000x8"], 2, "exceeds this driver's maximum 2d texture size"),
        (["render", "feedback", "--set", "incremnt=1"], 2, "did you mean 'increment'?); it declares: increment"),
        (["render", "feedback", "--set", "increment=nan"], 2, "must be finite"),
        (["render", "feedback", "--set", "increment=0.1,0.2"], 2, "takes a number, found 2 value(s)"),
        (["render", "feedback", "--preset", "fast"], 2, "has no preset 'fast'"),
        (["render", "feedback", "--target", "acum"], 2, "did you mean 'accum'?"),
        (["render", "no_such_scene"], 2, "no scene named 'no_such_scene'"),
        (["render", GRADIENT, "-o", "missing_dir/x.png"], 2, "folder 'missing_dir' does not exist"),
        (["render", GRADIENT, "-o", "x.tiff"], 2, "unknown output type '.tiff'"),
        (["frobnicate"], 2, "invalid choice: 'frobnicate'"),
    ],
)
def test_usage_errors(tmp_path, args, code, fragment):
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == code
    assert fragment in proc.stderr
    assert "Traceback" not in proc.stderr


def test_compile_error_exit_1_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.glsl"
    bad.write_text("void mainImage(out vec4 c, in vec2 p) {\n    c = vec4(nope);\n}\n")
    proc = run("render", "bad.glsl", "-o", "x.png", cwd=tmp_path)
    assert proc.returncode == 1
    assert proc.stderr.splitlines()[0] == "bad.glsl:2: error: `nope' undeclared"
    assert not (tmp_path / "x.png").exists()
    proc = run("check", "bad.glsl", cwd=tmp_path)
    assert proc.returncode == 1 and "bad.glsl:2: error" in proc.stderr
    proc = run("render", "bad.glsl", "-o", "x.png", "--debug", cwd=tmp_path)
    assert "Traceback" in proc.stderr


def test_failed_render_keeps_existing_output(tmp_path):
    out = tmp_path / "keep.png"
    assert run("render", GRADIENT, "--size", "8x8", "-o", out).returncode == 0
    before = out.read_bytes()
    bad = tmp_path / "bad.glsl"
    bad.write_text("void mainImage(out vec4 c, in vec2 p) { c = nope; }\n")
    assert run("render", bad, "-o", out).returncode == 1
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".keep")] == []


def test_list_info_check():
    proc = run("list")
    assert proc.returncode == 0
    assert "feedback" in proc.stdout and "Ping-pong accumulation" in proc.stdout
    proc = run("info", "feedback")
    assert proc.returncode == 0
    assert "increment (float) = 0.125 in [0, 1]" in proc.stdout and "ping-pong" in proc.stdout
    proc = run("check", "feedback")
    assert proc.returncode == 0 and "2 program(s) compiled" in proc.stdout


def test_defines_and_include_dirs(tmp_path):
    (tmp_path / "inc").mkdir()
    (tmp_path / "inc" / "level.glsl").write_text("float level() { return LEVEL; }\n")
    (tmp_path / "s.glsl").write_text(
        '#include "level.glsl"\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(level(), 0.0, 0.0, 1.0); }\n'
    )
    proc = run("render", "s.glsl", "-I", "inc", "-D", "LEVEL=0.5", "--size", "4x4", "-o", "o.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert np.asarray(Image.open(tmp_path / "o.png"))[0, 0, 0] == 128


def test_info_names_the_art_terms_and_the_presets_using_them(tmp_path):
    (tmp_path / "p.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(1.0); }\n")
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[params.glow]\ndefault = 0.5\nart = true\n[params.size]\ndefault = 1.0\n"
        "[presets.bright]\nglow = 0.9\n[presets.big]\nsize = 2.0\n"
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\n'
    )
    proc = run("info", scene)
    assert proc.returncode == 0, proc.stderr
    assert "glow (float, art) = 0.5" in proc.stdout and "size (float) = 1" in proc.stdout
    assert "art terms: glow; presets using art terms: bright (glow)" in proc.stdout
