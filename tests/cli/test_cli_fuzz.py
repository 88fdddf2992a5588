"""Random option values through `shaderlab.cli.main` in this process: no traceback, ever.

Every run either succeeds (0), fails to render (1) or is refused as a usage or scene error
(2) with exactly one `error:` line; any other exception (a bug) fails the test with its
traceback. GL work stays tiny: sizes up to 8x8 and at most two frames when a value is valid.
"""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shaderlab.cli import main

SHADER = "uniform float k; // @param 0.0..1.0 = 0.5\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(k, 0.5, 0.25, 1.0); }\n"


@pytest.fixture(scope="module")
def work():
    folder = Path(tempfile.mkdtemp(prefix="shaderlab-fuzz-"))
    (folder / "k.glsl").write_text(SHADER)
    (folder / "afile").write_text("a regular file\n")
    (folder / "dir").mkdir()
    yield folder
    shutil.rmtree(folder)


noise = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
sizes = st.one_of(st.sampled_from(["8x8", "1x1", "4x2", "0x4", "-5x10", "8X8", " 3x3 ", "x", "8x", "1e3x2"]), noise)
numbers = st.one_of(
    st.sampled_from(["0", "1", "2", "-1", "0.5", "nan", "inf", "-inf", "1e400", "3:4", "0:2", "2:1", ""]), noise
)
outputs = st.sampled_from(
    ["out.png", "o.npy", "o.gif", "frames/%04d.png", "afile/o.png", "dir", "missing/o.png", "o.unknown", "o", ".png"]
)
settings_ = st.one_of(
    st.sampled_from(["k=0.5", "k=2", "K=0.1", "k=", "=1", "k", "k=1,2", "k=nan", "blend=1", "k=0x10"]),
    noise.map(lambda text: f"k={text}"),
    noise,
)


@st.composite
def render_lines(draw):
    args = ["render", "k.glsl"]
    if draw(st.booleans()):
        args += ["--size", draw(sizes)]
    else:
        args += ["--size", "8x8"]  # the scene's own size would be more GL work than this test needs
    if draw(st.booleans()):
        args += ["--time", draw(numbers)]
    args += ["--frames", draw(numbers) if draw(st.booleans()) else "1"]
    if draw(st.booleans()):
        args += ["--set", draw(settings_)]
    if draw(st.booleans()):
        args += [
            draw(st.sampled_from(["--fps", "--ssaa", "--shutter", "--duration", "--mouse", "--keys"])),
            draw(numbers),
        ]
    args += ["-o", draw(outputs)]
    return args


@st.composite
def other_lines(draw):
    command = draw(st.sampled_from(["sweep", "compare", "new", "export", "info", "rendr", "RENDER"]))
    if command == "sweep":
        return ["sweep", "k.glsl", "--size", "8x8", "--vary", draw(settings_), "-o", draw(outputs)]
    if command == "compare":
        metric = draw(st.sampled_from(["psnr", "ssim", "mse"]))
        return ["compare", "k.glsl", "k.glsl", "--size", "8x8", "--metric", metric, "--min", draw(numbers)]
    if command == "new":
        return ["new", draw(st.one_of(outputs, noise.filter(lambda t: t.strip() and not t.startswith("-"))))]
    if command == "export":
        return ["export", "k.glsl", "-o", draw(outputs)]
    if command == "info":
        return ["info", "k.glsl", "--key", draw(settings_)]
    return [command, draw(noise)]


def _check(work: Path, args: list[str]) -> None:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), contextlib.chdir(work):
        code = main(args)
    text = err.getvalue()
    assert code in (0, 1, 2), (args, code, text)
    assert "Traceback" not in text
    if code == 2:
        lines = text.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (args, text)


@settings(max_examples=40, deadline=None)
@given(args=render_lines())
def test_render_options_never_give_a_traceback(work, args):
    _check(work, args)


@settings(max_examples=20, deadline=None)
@given(args=other_lines())
def test_other_commands_never_give_a_traceback(work, args):
    _check(work, args)
