"""`only_if` on a pass: the pass runs only while its int or bool parameters have the values named,
so one scene can hold two programs for one job and a parameter picks which runs (volumetric_clouds'
march_mode). Checked against the colours each program writes, and the scene errors."""

from __future__ import annotations

import numpy as np
import pytest

import shaderlab

SCENE = """
[params.mode]
type = "int"
default = 0
range = [0, 2]

[params.tint]
default = false

[[targets]]
name = "picture"
format = "rgba32f"

[[passes]]
name = "red"
kind = "fullscreen"
program = "fill.glsl"
writes = "picture"
defines = { FILL = "vec4(1.0, 0.0, 0.0, 1.0)" }
only_if = { mode = 0 }

[[passes]]
name = "green or blue"
kind = "fullscreen"
program = "fill.glsl"
writes = "picture"
defines = { FILL = "(mode == 1 ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(0.0, 0.0, 1.0, 1.0))" }
only_if = { mode = [1, 2] }

[[passes]]
name = "tint"
kind = "fullscreen"
program = "tint.glsl"
reads = ["picture"]
writes = "screen"
"""


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "fill.glsl").write_text("void main() { fragColor = FILL + 0.0 * float(mode); }\n")
    (tmp_path / "tint.glsl").write_text(
        "void main() { vec4 c = texelFetch(picture, ivec2(gl_FragCoord.xy), 0);"
        " fragColor = tint ? vec4(c.rgb * 0.5, 1.0) : c; }\n"
    )
    return lambda text=SCENE: shaderlab.Scene.from_toml(text, base_dir=tmp_path)


@pytest.mark.parametrize(("mode", "colour"), [(0, (1, 0, 0)), (1, (0, 1, 0)), (2, (0, 0, 1))])
def test_the_parameter_picks_the_pass_that_runs(ctx, scene, mode, colour):
    image = shaderlab.render(scene(), size=(4, 4), params={"mode": mode}, dtype=np.float32)
    assert np.allclose(image[..., :3], colour, atol=1e-6)


def test_switching_the_parameter_in_a_running_lab_switches_the_pass(ctx, scene):
    lab = shaderlab.open(scene(), size=(4, 4))
    assert np.allclose(lab.step().read(dtype=np.float32)[..., :3], (1, 0, 0))
    lab.set(mode=2)
    assert np.allclose(lab.step().read(dtype=np.float32)[..., :3], (0, 0, 1))
    lab.set(mode=0, tint=True)
    assert np.allclose(lab.step().read(dtype=np.float32)[..., :3], (0.5, 0, 0), atol=1 / 255)


def test_info_names_the_condition(scene):
    passes = scene().info()["passes"]
    assert passes[0]["only_if"] == {"mode": [0]} and passes[1]["only_if"] == {"mode": [1, 2]}
    assert "only_if" not in passes[2]


@pytest.mark.parametrize(
    ("condition", "message"),
    [
        ("{ mdoe = 1 }", r"#2 \('green or blue'\) only_if: unknown parameter 'mdoe' \(did you mean 'mode'\?\)"),
        ('{ mode = "1" }', r"only_if: 'mode' is an int parameter, got '1'"),
        ("{ mode = 1.5 }", r"only_if: 'mode' is an int parameter, got 1.5"),
        ("{ tint = 1 }", r"only_if: 'tint' is a bool parameter, got 1"),
        ("{ mode = [] }", r"only_if: 'mode' needs at least one value"),
    ],
)
def test_a_bad_condition_is_a_scene_error_naming_the_pass(scene, condition, message):
    with pytest.raises(shaderlab.SceneError, match=message):
        scene(SCENE.replace("only_if = { mode = [1, 2] }", f"only_if = {condition}"))


def test_a_float_parameter_cannot_switch_a_pass(scene):
    text = SCENE.replace("[params.tint]\ndefault = false", "[params.tint]\ndefault = 0.5") + "\n"
    text = text.replace("fragColor = tint ?", "fragColor = tint > 0.0 ?")
    with pytest.raises(shaderlab.SceneError, match=r"only_if: 'tint' is a float parameter"):
        scene(text.replace("only_if = { mode = 0 }", "only_if = { tint = 0 }"))
