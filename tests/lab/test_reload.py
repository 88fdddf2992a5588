"""Hot reload: edits to shaders, includes and the scene file; broken saves keep the last good state."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import shaderlab
from shaderlab.base.watch import Watcher

SCENE = """title = "reload"
size = [8, 8]
[params.level]
default = {level}
range = [0.0, 1.0]
[[passes]]
kind = "fullscreen"
program = "main.glsl"
"""
MAIN = '#include "colour.glsl"\nvoid main() {{ fragColor = vec4(colour() * {scale}, level, 1.0); }}\n'
COLOUR = "vec2 colour() {{ return vec2({r}, {g}); }}\n"


def pixel(lab: shaderlab.Lab) -> tuple[int, ...]:
    lab.draw(shaderlab.FrameInputs())
    return tuple(int(v) for v in lab.read()[4, 4, :3])


def save(path: Path, text: str) -> None:
    path.write_text(text)


@pytest.fixture
def project(tmp_path):
    save(tmp_path / "scene.toml", SCENE.format(level=0.0))
    save(tmp_path / "main.glsl", MAIN.format(scale="1.0"))
    save(tmp_path / "colour.glsl", COLOUR.format(r="1.0", g="0.0"))
    return tmp_path


def make_session(ctx, folder: Path, logs: list) -> shaderlab.Lab:
    return shaderlab.open(folder / "scene.toml", ctx=ctx, strict=False, log=logs.append)


def test_shader_edit_break_and_fix(ctx, project):
    logs: list[str] = []
    s = make_session(ctx, project, logs)
    assert pixel(s) == (255, 0, 0)
    save(project / "main.glsl", MAIN.format(scale="0.5"))
    assert s.poll() == {(project / "main.glsl").resolve()}
    assert pixel(s) == (128, 0, 0)
    save(project / "main.glsl", MAIN.format(scale="0.5 +"))
    s.poll()
    assert pixel(s) == (128, 0, 0)  # the last good program keeps running
    assert any("main.glsl:2: error" in e for e in s.errors)
    assert "main.glsl:2: error" in logs[-1]
    save(project / "main.glsl", MAIN.format(scale="0.25"))
    s.poll()
    assert s.errors == []
    assert pixel(s) == (64, 0, 0)


def test_included_file_edit_rebuilds_its_programs(ctx, project):
    s = make_session(ctx, project, [])
    save(project / "colour.glsl", COLOUR.format(r="0.0", g="1.0"))
    s.poll()
    assert pixel(s) == (0, 255, 0)
    save(project / "colour.glsl", COLOUR.format(r="0.0", g="oops"))
    s.poll()
    assert pixel(s) == (0, 255, 0)
    assert any("colour.glsl:1: error" in e for e in s.errors)
    save(project / "colour.glsl", COLOUR.format(r="1.0", g="1.0"))
    s.poll()
    assert (pixel(s), s.errors) == ((255, 255, 0), [])


def test_scene_file_edit_break_and_fix(ctx, project):
    s = make_session(ctx, project, [])
    save(project / "scene.toml", SCENE.format(level=1.0))
    s.poll()
    assert pixel(s) == (255, 0, 255)
    save(project / "scene.toml", SCENE.format(level=1.0).replace("[[passes]]", "[[passes]"))
    s.poll()
    assert pixel(s) == (255, 0, 255)
    assert any("scene.toml" in e and "invalid TOML" in e for e in s.errors)
    save(project / "scene.toml", SCENE.format(level=0.0))
    s.poll()
    assert (pixel(s), s.errors) == ((255, 0, 0), [])


def test_no_good_program_draws_magenta_then_recovers(ctx, project):
    save(project / "main.glsl", "void main() { fragColor = broken; }\n")
    s = make_session(ctx, project, [])
    assert pixel(s) == (255, 0, 255)
    save(project / "main.glsl", MAIN.format(scale="1.0"))
    s.poll()
    assert pixel(s) == (255, 0, 0)


def test_watcher_compares_content(tmp_path):
    path = tmp_path / "a.glsl"
    save(path, "one")
    w = Watcher([path])
    os.utime(path, ns=(1, 1))  # autosave that changes nothing: new mtime, same content
    assert w.poll() == set()
    save(path, "two")
    assert w.poll() == {path.resolve()}
    save(path, "six")  # a second save within the same second, same size
    assert w.poll() == {path.resolve()}


def test_watcher_rename_save_and_vanishing_file(tmp_path):
    path = tmp_path / "a.glsl"
    save(path, "one")
    w = Watcher([path])
    tmp = tmp_path / "a.glsl.swp"
    save(tmp, "two")
    os.replace(tmp, path)  # editors that save by rename
    assert w.poll() == {path.resolve()}
    assert w.poll() == set()  # seen once
    path.unlink()
    assert w.poll() == set() and w.missing == {path.resolve()}
    save(path, "three")
    assert w.poll() == {path.resolve()} and w.missing == set()


def test_watch_command_rewrites_image_on_save(tmp_path):
    """`shaderlab watch` end to end: a save re-renders the PNG; a broken save keeps the old one."""
    import subprocess
    import sys
    import time

    from PIL import Image

    shader = tmp_path / "s.glsl"
    out = tmp_path / "out.png"
    text = "void mainImage(out vec4 c, in vec2 p) {{ c = vec4({v}, 0.0, 0.0, 1.0); }}\n"
    shader.write_text(text.format(v="1.0"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "shaderlab", "watch", str(shader), "--size", "4x4", "-o", str(out)],
        stderr=subprocess.PIPE,
        text=True,
    )

    def wait_for(predicate, timeout=30.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            try:
                if predicate():
                    return True
            except (OSError, SyntaxError):
                pass
            time.sleep(0.02)
        return False

    import threading

    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    red = lambda: int(np.asarray(Image.open(out))[0, 0, 0])  # noqa: E731
    try:
        assert wait_for(lambda: out.exists() and red() == 255)
        good = out.read_bytes()
        shader.write_text(text.format(v="0.0 +"))
        # the broken save is reported and nothing is written: the old image is kept, and said to be
        assert wait_for(lambda: any("s.glsl:1: error" in line for line in lines))
        error_at = next(i for i, line in enumerate(lines) if "s.glsl:1: error" in line)
        assert wait_for(lambda: any("keeps the last good render" in line for line in lines[error_at:]))
        assert not any(line.startswith("wrote") for line in lines[error_at:])
        assert out.read_bytes() == good  # the last good image stays, byte for byte (not magenta)
        shader.write_text(text.format(v="0.5"))
        assert wait_for(lambda: red() == 128)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        reader.join(timeout=30)
    assert any("s.glsl:1: error" in line for line in lines)


def test_parameter_that_changes_type_takes_its_new_default(ctx, project):
    s = make_session(ctx, project, [])
    s._keep_params = True  # as in live, where panel values survive reloads
    s.set(level=1.0)
    save(project / "scene.toml", SCENE.format(level="[0.25, 0.5, 0.75]").replace("range = [0.0, 1.0]\n", ""))
    save(project / "main.glsl", MAIN.format(scale="1.0").replace("level, 1.0", "level.z, 1.0"))
    s.poll()
    assert s.errors == []
    assert s.params["level"] == (0.25, 0.5, 0.75)
    assert pixel(s) == (255, 0, 191)


def test_watcher_waits_for_content_after_truncation(tmp_path):
    path = tmp_path / "a.glsl"
    save(path, "one")
    w = Watcher([path])
    path.write_bytes(b"")  # an editor mid-save: truncated, not yet written
    assert w.poll() == set()
    save(path, "two")
    assert w.poll() == {path.resolve()}


def test_scene_edit_with_an_impossible_target_keeps_the_last_good_scene(ctx, project):
    s = make_session(ctx, project, [])
    good = SCENE.format(level=0.0)
    save(
        project / "scene.toml",
        good + '[[targets]]\nname = "huge"\nkind = "3d"\nsize = [2048, 2048, 2048]\nformat = "rgba32f"\n',
    )
    s.poll()
    assert pixel(s) == (255, 0, 0)
    assert any("target 'huge'" in e and "GiB" in e for e in s.errors)
    save(project / "scene.toml", SCENE.format(level=1.0))
    s.poll()
    assert (pixel(s), s.errors) == ((255, 0, 255), [])


def test_mesh_file_edit_reloads_and_a_broken_one_keeps_the_last(ctx, tmp_path):
    core = Path(__file__).resolve().parent.parent / "scenes" / "core"
    for name in ("mesh.vert.glsl", "mesh.frag.glsl"):
        save(tmp_path / name, (core / name).read_text())
    save(tmp_path / "m.obj", "v -0.5 0 -0.5\nv 0.5 0 -0.5\nv -0.5 0 0.5\nf 1 3 2\n")
    save(
        tmp_path / "scene.toml",
        'size = [16, 16]\n[camera]\nposition = [0, 3, 0.01]\n[[passes]]\nkind = "mesh"\n'
        'vertex = "mesh.vert.glsl"\nfragment = "mesh.frag.glsl"\nmesh = { file = "m.obj" }\n',
    )
    s = make_session(ctx, tmp_path, [])
    s.draw(shaderlab.FrameInputs())
    small = s.read()
    save(tmp_path / "m.obj", "v 0 0 0\nf 1 2 x\n")
    s.poll()
    s.draw(shaderlab.FrameInputs())
    assert np.array_equal(s.read(), small)
    assert any("m.obj:2: malformed OBJ line" in e for e in s.errors)
    save(tmp_path / "m.obj", "v -1 0 -1\nv 1 0 -1\nv -1 0 1\nv 1 0 1\nf 1 3 2\nf 2 3 4\n")
    s.poll()
    s.draw(shaderlab.FrameInputs())
    reloaded = s.read()
    fresh = shaderlab.open(shaderlab.load_scene(tmp_path / "scene.toml"), ctx=ctx)
    fresh.draw(shaderlab.FrameInputs())
    assert s.errors == [] and np.array_equal(reloaded, fresh.read())
    assert (reloaded[..., 1] > 0).sum() > (small[..., 1] > 0).sum()
    fresh.close()
