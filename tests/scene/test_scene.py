"""Scene validation: each class of bad input gives its message (file, key, expected, found) and exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from shaderlab.base.errors import SceneError
from shaderlab.scene.loaders import load_scene

PROGRAM = "void mainImage(out vec4 c, in vec2 p) { c = vec4(1.0); }\n"
PASS = '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\n'

CASES = {
    "bad_toml": ('title = "x\n' + PASS, r"scene\.toml:1: invalid TOML"),
    "unknown_top_key": ('titel = "x"\n' + PASS, r"scene\.toml: unknown key 'titel' \(did you mean 'title'\?\)"),
    "unknown_pass_key": (
        '[[passes]]\nkind = "fullscreen"\nprogam = "p.glsl"\n',
        r"\[\[passes\]\] #1: unknown key 'progam' \(did you mean 'program'\?\)",
    ),
    "bad_pass_kind": (
        '[[passes]]\nkind = "fragmnt"\nprogram = "p.glsl"\n',
        r"\[\[passes\]\] #1: kind 'fragmnt' is not valid.*; expected one of: compute, fullscreen, mesh",
    ),
    "missing_program": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "nope.glsl"\n',
        r"\[\[passes\]\] #1: program 'nope\.glsl' not found",
    ),
    "wrong_type": ('size = "big"\n' + PASS, r"scene\.toml: key 'size' expected a list, found a string 'big'"),
    "bad_size": ("size = [0, 10]\n" + PASS, r"key 'size' expected numbers greater than 0, found \[0, 10\]"),
    "bad_format": (
        '[[targets]]\nname = "t"\nformat = "rgb9"\n' + PASS,
        r"\[\[targets\]\] #1: format 'rgb9' is not valid \(did you mean 'rgba8'\?\); expected one of: rgba8, r8",
    ),
    "unknown_read": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nreads = ["histroy"]\n[[targets]]\nname = "history"\n',
        r"reads names unknown target 'histroy' \(did you mean 'history'\?\)",
    ),
    "param_out_of_range": (
        "[params.k]\ndefault = 2.0\nrange = [0.0, 1.0]\n" + PASS,
        r"\[params\.k\] default: parameter 'k' = 2\.0 is outside its range \[0, 1\]",
    ),
    "param_no_default": ("[params.k]\nrange = [0.0, 1.0]\n" + PASS, r"\[params\.k\]: missing required key 'default'"),
    "preset_unknown_param": (
        "[params.k]\ndefault = 0.5\n[presets.p]\nkk = 1.0\n" + PASS,
        r"\[presets\.p\]: unknown key 'kk' \(did you mean 'k'\?\)",
    ),
    "no_passes": ('title = "x"\n', r"a scene needs at least one \[\[passes\]\] entry"),
    "feedback_without_ping_pong": (
        '[[targets]]\nname = "t"\n[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nreads = ["t"]\nwrites = "t"\n',
        r"set ping_pong = true",
    ),
    "compute_writes_screen": (
        '[[passes]]\nkind = "compute"\nprogram = "p.glsl"\nwrites = "screen"\n',
        r"'screen' is not one",
    ),
    "every_without_once": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nevery = 2.0\n',
        r"\[\[passes\]\] #1: every = 2\.0 needs when = \"once\"",
    ),
    "every_not_positive": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nwhen = "once"\nevery = 0\n',
        r"\[\[passes\]\] #1: every expected a positive number of seconds, found 0",
    ),
    "camera_moved_without_once": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\ncamera_moved = 1\n',
        r"\[\[passes\]\] #1: camera_moved = 1 needs when = \"once\"",
    ),
    "camera_moved_negative": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nwhen = "once"\ncamera_moved = -2.0\n',
        r"\[\[passes\]\] #1: camera_moved expected a positive number of scene units, found -2\.0",
    ),
    "every_not_a_number": (
        '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\nwhen = "once"\nevery = "8s"\n',
        r"\[\[passes\]\] #1: key 'every' expected",
    ),
    "3d_without_size": ('[[targets]]\nname = "v"\nkind = "3d"\n' + PASS, r"a 3d target needs 'size'"),
}


def make_scene(tmp_path: Path, text: str) -> Path:
    (tmp_path / "p.glsl").write_text(PROGRAM)
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_scene_message(tmp_path, name):
    text, pattern = CASES[name]
    with pytest.raises(SceneError, match=pattern):
        load_scene(make_scene(tmp_path, text))


@pytest.mark.parametrize("name", ["unknown_pass_key", "bad_toml", "missing_program"])
def test_bad_scene_cli_exit_code_and_no_traceback(tmp_path, name):
    text, pattern = CASES[name]
    path = make_scene(tmp_path, text)
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", "render", str(path), "-o", str(tmp_path / "o.png")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: ")
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o.png").exists()


def test_valid_scene_round_trip(tmp_path):
    text = (
        'title = "T"\nsize = [32, 16]\n[camera]\nposition = [0, 1, 2]\n[params.v]\ndefault = [1, 2, 3]\n'
        '[params.n]\ndefault = 3\ntype = "int"\nrange = [0, 9]\n[presets.fast]\nn = 1\n'
        '[[targets]]\nname = "half"\nscale = 0.5\nformat = "rgba16f"\nping_pong = true\n'
        + PASS
        + 'reads = { src = "half" }\n'
    )
    scene = load_scene(make_scene(tmp_path, text))
    assert scene.size == (32, 16)
    assert scene.params["v"].type == "vec3" and scene.params["v"].default == (1.0, 2.0, 3.0)
    assert scene.params["n"].type == "int" and scene.param_values("fast")["n"] == 1
    assert scene.targets["half"].resolved_size(scene.size) == (16, 8)
    assert scene.passes[0].reads == (("src", "half"),)
    assert scene.camera.position == (0.0, 1.0, 2.0) and scene.camera.target == (0.0, 0.0, 0.0)
