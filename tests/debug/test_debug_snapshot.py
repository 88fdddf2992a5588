"""State snapshots: ten frames, a snapshot and ten more are the twenty frames of one run, bit for bit;
a snapshot of another scene or size is refused naming what differs; --save-state / --resume."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import shaderlab
from shaderlab.base.errors import SceneError


def _targets(lab):
    return {name: lab.read(name) for name, spec in lab.plan.targets.items() if spec.target.kind == "2d"}


@pytest.mark.parametrize(
    "scene, size",
    [("feedback", (16, 16)), ("phantom_cloud", (48, 27))],
)
def test_ten_frames_a_snapshot_and_ten_more_equal_twenty(ctx, tmp_path, scene, size):
    with shaderlab.open(scene, size=size, ctx=ctx, watch=False) as lab:
        lab.step(20)
        straight = _targets(lab)
        straight_time, straight_frame = lab.time, lab.frame
    with shaderlab.open(scene, size=size, ctx=ctx, watch=False) as lab:
        lab.step(10)
        shaderlab.save_snapshot(lab.snapshot(), tmp_path / "s.npz")
    with shaderlab.open(scene, size=size, ctx=ctx, watch=False) as lab:  # a fresh lab: nothing carried over
        lab.restore(shaderlab.load_snapshot(tmp_path / "s.npz"))
        assert lab.frame == 10
        lab.step(10)
        resumed = _targets(lab)
        assert (lab.time, lab.frame) == (straight_time, straight_frame)
    with shaderlab.open(scene, size=size, ctx=ctx, watch=False) as lab:  # frames 10-19 without the state
        jumped = _targets(lab.goto(10).step(10))
    assert straight.keys() == resumed.keys()
    for name in straight:
        assert np.array_equal(straight[name], resumed[name]), name
    assert any(not np.array_equal(straight[name], jumped[name]) for name in straight)  # the state matters


def test_feedback_snapshot_holds_both_halves_and_the_values_numpy_expects(ctx):
    increment = 0.125
    with shaderlab.open("feedback", size=(8, 8), ctx=ctx, watch=False) as lab:
        lab.step(3)
        snap = lab.snapshot()
    front, back = (np.frombuffer(half.tobytes(), "f4").reshape(8, 8, 4) for half in snap["textures"]["accum"])
    assert np.all(front == np.float32(3 * increment)) and np.all(back == np.float32(2 * increment))
    assert snap["frame"] == 3 and snap["scene"] == "feedback" and snap["size"] == [8, 8]
    assert snap["layout"]["accum"] == dict(kind="2d", format="rgba32f", size=[8, 8], ping_pong=True)


def test_a_snapshot_of_another_scene_or_size_is_refused(ctx):
    with shaderlab.open("feedback", size=(8, 8), ctx=ctx, watch=False) as lab:
        lab.step()
        snap = lab.snapshot()
    with shaderlab.open("feedback", size=(16, 8), ctx=ctx, watch=False) as lab:
        with pytest.raises(SceneError, match=r"a snapshot at 8x8; this render is 16x8 \(give --size 8x8\)"):
            lab.restore(snap)
    with shaderlab.open("phantom_cloud", size=(8, 8), ctx=ctx, watch=False) as lab:
        with pytest.raises(SceneError, match="a snapshot of scene 'feedback'; this is scene 'phantom_cloud'"):
            lab.restore(snap)


def _run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_save_state_and_resume_on_the_command_line(tmp_path):
    common = ("feedback", "--size", "8x8", "--target", "accum")
    proc = _run("render", *common, "--frames", "6", "-o", "six.npy", "--save-state", "s.npz", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = _run("render", *common, "--frames", "4", "-o", "ten.npy", "--resume", "s.npz", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    straight = _run("render", *common, "--frames", "10", "-o", "straight.npy", cwd=tmp_path)
    assert straight.returncode == 0, straight.stderr
    ten, reference = np.load(tmp_path / "ten.npy"), np.load(tmp_path / "straight.npy")
    assert np.array_equal(ten, reference)
    assert np.allclose(reference[..., :3], 10 * 0.125)  # the scene adds `increment` each frame
    proc = _run(
        "render", "feedback", "--size", "8x8", "--frames", "2", "-o", "f_%02d.png", "--resume", "s.npz", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert sorted(f.name for f in tmp_path.glob("f_*.png")) == ["f_06.png", "f_07.png"]  # numbered on from frame 6
    shown = np.asarray(Image.open(tmp_path / "f_06.png"))[..., :3].astype(float)
    assert np.allclose(shown, 7 * 0.125 * 255, atol=1)  # frame 6 is the seventh: 7 increments, as 8-bit
    proc = _run("render", *common, "--frames", "2:4", "-o", "z.npy", "--resume", "s.npz", cwd=tmp_path)
    assert (
        proc.returncode == 2 and "--resume: the saved state sets the first frame; leave out --frames 2:4" in proc.stderr
    )
    proc = _run("render", "feedback", "--size", "4x4", "-o", "x.png", "--resume", "s.npz", cwd=tmp_path)
    assert proc.returncode != 0 and "--resume s.npz: a snapshot at 8x8; this render is 4x4" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = _run("render", *common, "-o", "w.npy", "--save-state", "missing/s.npz", cwd=tmp_path)
    assert proc.returncode == 2 and "--save-state missing/s.npz: folder 'missing' does not exist" in proc.stderr
    assert not (tmp_path / "w.npy").exists()  # refused before any frame
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    proc = _run("render", *common, "-o", "y.npy", "--resume", "junk.npz", cwd=tmp_path)
    assert proc.returncode == 2 and "junk.npz: not a shaderlab snapshot" in proc.stderr


def test_a_once_bake_is_restored_and_not_run_again(ctx, tmp_path):
    (tmp_path / "bake.frag.glsl").write_text("void main() { fragColor = vec4(iTime + 0.25); }\n")
    (tmp_path / "show.frag.glsl").write_text("void main() { fragColor = texelFetch(baked, ivec2(0), 0); }\n")
    toml = (
        'size = [4, 4]\nfps = 8.0\n[[targets]]\nname = "baked"\nformat = "r32f"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "bake.frag.glsl"\nwrites = "baked"\nwhen = "once"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.frag.glsl"\nreads = ["baked"]\n'
    )
    scene = shaderlab.Scene.from_toml(toml, base_dir=tmp_path)
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        lab.step(3)
        snap = lab.snapshot()
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        lab.restore(snap).step()
        baked = lab.read("baked")
    assert np.all(baked[..., 0] == np.float32(0.25))  # baked at frame 0 (iTime 0), not at frame 3


def test_a_ping_pong_cube_target_goes_on_from_its_snapshot(ctx, tmp_path):
    (tmp_path / "cube.frag.glsl").write_text(
        "void mainCubemap(out vec4 c, in vec2 fc, in vec3 ro, in vec3 rd) {\n"
        "    c = vec4(rd * 0.5 + 0.5, 1.0) + texture(sky, rd) * 0.1;\n}\n"
    )
    (tmp_path / "show.glsl").write_text(
        "void mainImage(out vec4 c, in vec2 p) {\n    vec2 a = p / iResolution.xy * 6.2831;\n"
        "    c = texture(iChannel0, vec3(cos(a.x), sin(a.y), sin(a.x)));\n}\n"
    )
    (tmp_path / "c.toml").write_text(
        'size = [32, 16]\n[[targets]]\nname = "sky"\nkind = "cube"\nsize = [8, 8]\nformat = "rgba16f"\nping_pong = true\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "cube.frag.glsl"\nreads = ["sky"]\nwrites = "sky"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.glsl"\nreads = { iChannel0 = "sky" }\n'
    )
    scene = str(tmp_path / "c.toml")
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        straight = lab.step(6).read()
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        snap = lab.step(3).snapshot()
    assert [len(half) for half in snap["textures"]["sky"]] == [6 * 8 * 8 * 8] * 2  # six faces of 8x8 rgba16f, twice
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        resumed = lab.restore(snap).step(3).read()
    with shaderlab.open(scene, ctx=ctx, watch=False) as lab:
        jumped = lab.goto(3).step(3).read()
    assert np.array_equal(straight, resumed) and not np.array_equal(straight, jumped)
