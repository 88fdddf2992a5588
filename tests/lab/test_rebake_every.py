"""`every = SECONDS` on a `once` pass: the bake runs again once the frame time is that far from the
time it last ran at (either way), and a `once` pass that reads what it bakes runs again with it
(volumetric_clouds' light bake, which follows the wind). Checked against the frame time each bake
writes into its target."""

from __future__ import annotations

import pytest

import shaderlab

BAKED = """
[[targets]]
name = "baked"
size = [1, 1]
format = "r32f"
"""

SCENE = (
    BAKED
    + """
[[targets]]
name = "from_baked"
size = [1, 1]
format = "r32f"

[[passes]]
name = "stamp the clock"
kind = "fullscreen"
program = "stamp.glsl"
writes = "baked"
when = "once"
every = 2.0

[[passes]]
name = "a bake of the bake"
kind = "fullscreen"
program = "plus.glsl"
reads = ["baked"]
writes = "from_baked"
when = "once"

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = ["baked", "from_baked"]
writes = "screen"
"""
)


def _programs(folder, stamped="iTime"):
    """The scenes' programs: the bake stamps `stamped` into its target."""
    (folder / "stamp.glsl").write_text(f"void main() {{ fragColor = vec4({stamped}); }}\n")
    (folder / "plus.glsl").write_text("void main() { fragColor = texelFetch(baked, ivec2(0), 0) + 100.0; }\n")
    (folder / "show.glsl").write_text("void main() { fragColor = vec4(0.0, 0.0, 0.0, 1.0); }\n")


@pytest.fixture
def lab(tmp_path, ctx):
    _programs(tmp_path)
    return shaderlab.open(shaderlab.Scene.from_toml(SCENE, base_dir=tmp_path), size=(2, 2), ctx=ctx)


def _stamps(lab, time):
    lab.draw(shaderlab.FrameInputs(time=time, time_delta=1 / 30, frame=0))
    return float(lab.read("baked", "float32")[0, 0, 0]), float(lab.read("from_baked", "float32")[0, 0, 0])


def test_the_bake_runs_again_every_so_many_seconds(lab):
    # (frame time, the time the bake last ran at): 2 s from it, and not before
    for time, baked_at in [(0.5, 0.5), (1.0, 0.5), (2.4, 0.5), (2.5, 2.5), (4.4, 2.5), (4.5, 4.5)]:
        assert _stamps(lab, time) == (baked_at, baked_at + 100.0), time


def test_a_clock_set_back_counts_too(lab):
    assert _stamps(lab, 10.0)[0] == 10.0
    assert _stamps(lab, 8.5)[0] == 10.0  # 1.5 s back: not yet
    assert _stamps(lab, 3.0) == (3.0, 103.0)


def test_a_bake_without_every_stays(tmp_path, ctx):
    _programs(tmp_path)
    scene = shaderlab.Scene.from_toml(SCENE.replace("every = 2.0\n", ""), base_dir=tmp_path)
    lab = shaderlab.open(scene, size=(2, 2), ctx=ctx)
    assert [_stamps(lab, t)[0] for t in (0.25, 5.0, 50.0)] == [0.25, 0.25, 0.25]


def test_info_names_every(lab):
    passes = lab.scene.info()["passes"]
    assert passes[0]["every"] == 2.0 and "every" not in passes[1]


CAMERA_SCENE = (
    """
[camera]
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]

[[camera.keyframes]]
time = 0.0
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
interpolation = "linear"

[[camera.keyframes]]
time = 10.0
position = [10.0, 0.0, 5.0]
target = [10.0, 0.0, 0.0]
"""
    + BAKED
    + """
[[passes]]
name = "stamp the camera"
kind = "fullscreen"
program = "stamp.glsl"
writes = "baked"
when = "once"
camera_moved = 1.5

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = ["baked"]
writes = "screen"
"""
)


def test_the_bake_runs_again_once_the_camera_has_moved_so_far(tmp_path, ctx):
    # the camera flies along x at 1 unit a second; the bake stamps its x
    _programs(tmp_path, stamped="uCameraPos.x")
    lab = shaderlab.open(shaderlab.Scene.from_toml(CAMERA_SCENE, base_dir=tmp_path), size=(2, 2), ctx=ctx)
    stamps = []
    for time in (0.0, 1.0, 1.4, 1.5, 2.5, 3.0, 2.0, 1.4):
        lab.draw(shaderlab.FrameInputs(time=time, time_delta=1 / 30, frame=0))
        stamps.append(round(float(lab.read("baked", "float32")[0, 0, 0]), 5))
    # 1.5 from where it last ran, either way along the path
    assert stamps == [0.0, 0.0, 0.0, 1.5, 1.5, 3.0, 3.0, 1.4]


def test_shaderlab_info_shows_when_a_bake_runs_again(tmp_path):
    import subprocess
    import sys

    _programs(tmp_path)
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.replace("every = 2.0\n", "every = 2.0\ncamera_moved = 0.5\n"))
    out = subprocess.run(
        [sys.executable, "-m", "shaderlab", "info", str(scene)], capture_output=True, text=True, check=True
    ).stdout
    assert "writes baked  (once, every 2 s, when the camera moves 0.5)" in out
    assert "writes from_baked  (once)" in out
