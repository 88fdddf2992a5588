"""`shaderlab new NAME --template T`: every template writes a scene that checks, renders something
that is not blank or one colour, and follows its parameters; nothing is ever overwritten."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import shaderlab

TEMPLATES = ("fullscreen", "feedback", "raymarch", "volume")


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


@pytest.fixture
def main(monkeypatch, capsys):
    """The command line in this process, from a folder: (exit code, stdout, stderr)."""

    def call(*args, cwd):
        monkeypatch.chdir(cwd)
        code = shaderlab.main([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    return call


@pytest.mark.parametrize("template", TEMPLATES)
def test_template_checks_and_renders_something(ctx, tmp_path, template, main):
    code, out, err = main("new", "lesson", "--template", template, cwd=tmp_path)
    assert code == 0 and "shaderlab live lesson/lesson.toml" in out, err
    assert (tmp_path / "lesson" / "lesson.toml").is_file()
    code, out, err = main("check", "lesson", cwd=tmp_path)  # a folder names its scene
    assert code == 0 and out.startswith("ok:"), err
    scene = shaderlab.load_scene(tmp_path / "lesson" / "lesson.toml")
    assert scene.params, "a template shows how parameters are declared"
    image = shaderlab.render(scene, size=(96, 54), ctx=ctx)[..., :3].astype(float)
    assert image.std() > 10, "nearly one colour"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50
    assert 5 < image.mean() < 250, "blank"


def test_templates_follow_their_parameters(ctx, tmp_path, main):
    for template in TEMPLATES:  # my_NAME: `feedback` is also a shipped scene's name
        assert main("new", f"my_{template}", "--template", template, cwd=tmp_path)[0] == 0

    def render(name, **params):
        folder = tmp_path / f"my_{name}"
        return shaderlab.render(folder / f"my_{name}.toml", size=(64, 36), params=params, ctx=ctx).astype(int)

    # fullscreen (// @param annotations): the tint colours the rings
    red, blue = render("fullscreen", tint=(1, 0, 0)), render("fullscreen", tint=(0, 0, 1))
    assert red[..., 0].mean() > blue[..., 0].mean() + 20 and blue[..., 2].mean() > red[..., 2].mean() + 20
    # feedback: with decay 0.5 the trail fades within a few frames, so fewer pixels are lit than at 0.99
    short, long = render("feedback", decay=0.5), render("feedback", decay=0.99)
    assert (long[..., 0] > 60).sum() > 3 * (short[..., 0] > 60).sum() > 0
    # raymarch: a hard union (blend 0) and a smooth one differ only near the seam
    hard, smooth = render("raymarch", blend=0.0), render("raymarch", blend=0.8)
    changed = np.abs(hard - smooth).max(axis=2) > 8
    assert 0.002 < changed.mean() < 0.3
    # volume: no extinction leaves the background alone
    empty, dense = render("volume", sigma_t=0.0), render("volume", sigma_t=30.0)
    assert np.abs(empty[:4] - dense[:4]).max() <= 1  # the top rows miss the sphere
    assert np.abs(empty - dense).max() > 40


def test_new_never_overwrites(tmp_path, main):
    assert run("new", "mine", cwd=tmp_path).returncode == 0  # the installed entry point, once
    shader = tmp_path / "mine" / "mine.glsl"
    shader.write_text("// my work\n")
    code, _, err = main("new", "mine", "--template", "raymarch", cwd=tmp_path)
    assert code == 2 and "already exists" in err
    assert shader.read_text() == "// my work\n"
    code, _, err = main("new", "x", "--template", "cube", cwd=tmp_path)
    assert code == 2 and "invalid choice" in err
    code, _, err = main("new", "9 lives", cwd=tmp_path)
    assert code == 2 and "scene name" in err and not (tmp_path / "9 lives").exists()
