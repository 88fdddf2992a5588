"""The messages a new user meets on the command line: one `error:` line that names the problem and the fix.

Expected values come from the inputs each test writes: the names it declares (for did-you-mean),
the size of the image it saves, the constant colour its shader writes.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import shaderlab
from shaderlab.base.errors import closest
from shaderlab.cli import build_parser

REPO = Path(__file__).resolve().parents[2]
CONSTANT = "void mainImage(out vec4 c, in vec2 p) { c = vec4(0.25, 0.5, 0.75, 1.0); }\n"
PARAMS = "uniform float k; // @param 0.0..1.0 = 0.5\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(k); }\n"


def run(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], cwd=cwd, capture_output=True, text=True, env=env
    )


def one_error(proc) -> str:
    """The single stderr line of a failed command (exit 2), checked to start with one `error:`."""
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and "error: error" not in lines[0], proc.stderr
    return lines[0]


@pytest.fixture
def work(tmp_path):
    (tmp_path / "c.glsl").write_text(CONSTANT)
    (tmp_path / "k.glsl").write_text(PARAMS)
    return tmp_path


# ------------------------------------------------------------------ did-you-mean, case included


@pytest.mark.parametrize(
    "word, choices, expected",
    [
        ("K", ["k", "blend"], "k"),
        ("ichannel0", ["iChannel0", "iChannel1"], "iChannel0"),
        ("mainimage", ["mainImage", "main"], "mainImage"),
        ("rendr", ["render", "live", "list"], "render"),
        ("--sizee", ["--size", "--set", "--ssaa"], "--size"),
        ("STORM", ["storm", "calm"], "storm"),
    ],
)
def test_closest_ignores_case(word, choices, expected):
    assert closest(word, choices) == f" (did you mean '{expected}'?)"


def test_closest_suggests_nothing_for_an_exact_name_or_a_stranger():
    assert closest("k", ["k"]) == "" and closest("zzzz", ["render", "live"]) == ""


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["rendr", "c.glsl"], "invalid choice: 'rendr' (did you mean 'render'?)"),
        (["RENDER", "c.glsl"], "(did you mean 'render'?)"),
        (["render", "c.glsl", "--sizee", "8x8"], "unknown option '--sizee' (did you mean '--size'?)"),
        (["render", "k.glsl", "--set", "K=1", "--size", "8x8"], "(did you mean 'k'?)"),
        (["render", "c.glsl", "--texture", "ichannel0=c.glsl"], "(did you mean 'iChannel0'?)"),
        (["render", "c.glsl", "--texture", "iChannel4=c.glsl"], "a single file takes iChannel0..3"),
        (["render"], "missing SCENE;"),
        (["render", "c.glsl", "--size", "-5x10"], "found '-5x10' (expected WIDTHxHEIGHT such as 640x360)"),
        (["render", "c.glsl", "--size"], "expected a value, as in --size WxH"),
        (["render", "c.glsl", "--mouse", "-3"], "--mouse -3: expected X,Y"),
        (["compare", "c.glsl", "c.glsl", "--metric", "ssim", "--min", "20"], "SSIM lies in [-1, 1]"),
    ],
)
def test_usage_slips_get_one_line_with_the_fix(work, args, fragment):
    assert fragment in one_error(run(*args, cwd=work))


@pytest.mark.parametrize(
    "code, fragment",
    [
        ("c = texture(iChannel4, p);", "a single file has four channels, iChannel0..3"),
        ("c = texture(ichannel0, p / iResolution.xy);", "undeclared (did you mean 'iChannel0'?)"),
    ],
)
def test_undeclared_names_in_a_single_file_get_a_hint(work, code, fragment):
    (work / "bad.glsl").write_text(f"void mainImage(out vec4 c, in vec2 p) {{ {code} }}\n")
    proc = run("render", "bad.glsl", "--size", "4x4", "-o", "out.png", cwd=work)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert fragment in proc.stderr, proc.stderr
    assert not (work / "out.png").exists()


def test_a_misspelt_entry_point_is_named(work):
    (work / "bad.glsl").write_text("void mainimage(out vec4 c, in vec2 p) { c = vec4(1.0); }\n")
    proc = run("render", "bad.glsl", "--size", "4x4", "-o", "out.png", cwd=work)
    lines = proc.stderr.splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: bad.glsl:"), proc.stderr
    assert "it defines mainimage() (did you mean 'mainImage'?)" in lines[0]


def test_a_short_option_takes_a_value_that_starts_with_a_dash(work):
    line = one_error(run("render", "c.glsl", "-D", "-X", "--size", "4x4", cwd=work))
    assert "expected NAME or NAME=VALUE such as -D STEPS=64, found '-X'" in line


def test_existing_folder_as_output_says_it_is_a_folder(work):
    (work / "shots").mkdir()
    line = one_error(run("render", "c.glsl", "--size", "8x8", "-o", "shots", cwd=work))
    assert "-o shots: is a folder" in line and "shots/out.png" in line and "(none)" not in line
    assert list((work / "shots").iterdir()) == []


def test_an_image_given_as_the_scene_says_so(work):
    Image.fromarray(np.zeros((4, 4, 4), np.uint8), "RGBA").save(work / "photo.png")
    line = one_error(run("render", "photo.png", "-o", "out.png", cwd=work))
    assert "photo.png is a PNG image, not a scene" in line and "--texture NAME=photo.png" in line
    assert "binary data" not in line and not (work / "out.png").exists()


def test_api_errors_name_the_parameter_once(work):
    with pytest.raises(shaderlab.ShaderlabError) as err:
        shaderlab.render(work / "k.glsl", size=(4, 4), params={"k": 5})
    assert str(err.value).count("parameter 'k'") == 1 and "outside its range [0, 1]" in str(err.value)


def test_import_refuses_an_existing_folder_unless_forced(work):
    source = REPO / "tests" / "shadertoy" / "four_buffers.json"
    assert run("import", source, "-o", "imported", "-q", cwd=work).returncode == 0
    edited = work / "imported" / "image.glsl"
    edited.write_text("// my edits\n")
    line = one_error(run("import", source, "-o", "imported", cwd=work))
    assert "already exists" in line and "--force" in line
    assert edited.read_text() == "// my edits\n"
    assert run("import", source, "-o", "imported", "--force", "-q", cwd=work).returncode == 0
    assert "mainImage" in edited.read_text()  # the export's Image pass again
    assert "--key " not in _commands()["import"].format_help() and "--api-key" in _commands()["import"].format_help()


# ------------------------------------------------------------------ the parser: help for every option


def _commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_a_command_line_is_parsed_with_its_own_commands_alone():
    # the parser of every command is the reference: the one built for a command parses it the same
    from shaderlab.cli.parser import COMMANDS

    every = _commands()
    assert sorted(COMMANDS) == sorted(every)
    for command, full in every.items():
        sub = next(a for a in build_parser(command)._actions if isinstance(a, argparse._SubParsersAction))
        assert command in sub.choices and len(sub.choices) < len(every)
        assert sub.choices[command].format_help() == full.format_help()


def test_a_glsl_render_command_line_loads_no_other_format_or_command():
    code = (
        "import sys\n"
        "from shaderlab.cli.main import _command\n"
        "from shaderlab.cli.parser import build_parser\n"
        f"argv = ['render', {str(REPO / 'tests/scenes/core/gradient.glsl')!r}, '-o', 'a.png']\n"
        "args = build_parser(_command(argv)).parse_args(argv)\n"
        "from shaderlab.cli.options import lab_options\n"
        "lab_options(args)\n"
        "print(' '.join(sorted(sys.modules)))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    loaded = set(
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout.split()
    )
    assert "shaderlab.scene.single_file" in loaded  # the scene was read
    unwanted = {"shaderlab.scene.toml", "shaderlab.scene.shadertoy", "shaderlab.cli.compare", "shaderlab.cli.sweep"}
    unwanted |= {"tempfile", "hashlib", "difflib", "tomllib", "json", "numpy", "moderngl"}
    assert not loaded & unwanted


@pytest.mark.parametrize("command", sorted(_commands()))
def test_every_option_has_help_text(command):
    parser = _commands()[command]
    hidden = {"--debug"}  # the top-level --debug, accepted after the command too
    for action in parser._actions:
        if set(action.option_strings) & hidden:
            continue
        assert action.help and action.help != argparse.SUPPRESS, (command, action.option_strings or action.dest)


def test_each_option_group_is_declared_once_in_the_source():
    """`-o`, `--frames` and `--time` come from one function each in cli/options.py."""
    cli = REPO / "shaderlab" / "cli"
    text = "".join(path.read_text() for path in cli.glob("*.py"))
    for flag in (
        "-o",
        "--frames",
        "--time",
        "--size",
        "--jobs",
        "--fps",
        "--key",
        "-I",
        "--timeout",
        "--media",
        "--warmup",
        "--progress",
        "-q",
    ):
        declared = re.findall(r'add_argument\(\s*"' + re.escape(flag) + '"', text)
        assert len(declared) == 1, flag


# ------------------------------------------------------------------ compare against an image file


def test_compare_a_shader_with_an_image_takes_the_image_size(work):
    reference = np.empty((10, 12, 4), np.uint8)
    reference[...] = (round(0.25 * 255), round(0.5 * 255), round(0.75 * 255), 255)
    Image.fromarray(reference, "RGBA").save(work / "ref.png")
    proc = run("compare", "c.glsl", "ref.png", "--json", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert '"value": null' in proc.stdout and '"passed": true' in proc.stdout  # identical: PSNR infinite


# ------------------------------------------------------------------ watch while a source is broken


def test_watch_keeps_the_old_image_and_exits_non_zero_when_stopped_while_broken(work):
    shader = work / "w.glsl"
    shader.write_text(CONSTANT)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "shaderlab", "watch", "w.glsl", "--size", "4x4", "-o", "w.png"],
        cwd=work,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stderr is not None
    lines: list[str] = []

    def read_until(fragment: str) -> None:
        deadline = time.monotonic() + 60  # a hang guard, not a measurement
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            if fragment in line:
                return
        pytest.fail(f"no line with {fragment!r}: {''.join(lines)}")

    try:
        read_until("wrote w.png")
        good = (work / "w.png").read_bytes()
        shader.write_text(CONSTANT.replace("0.25", "0.25 +"))
        read_until("keeps the last good render")
        proc.send_signal(signal.SIGTERM)  # stops watch as Ctrl-C does (a test runner may ignore SIGINT)
        rest = proc.stderr.read()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    broken_at = next(i for i, line in enumerate(lines) if "w.glsl:1: error" in line)
    assert not any(line.startswith("wrote") for line in lines[broken_at:])
    assert (work / "w.png").read_bytes() == good
    assert proc.returncode == 1 and "stopped while the last change does not render" in rest
    assert "Traceback" not in rest
