"""The planner and the uniform registry: pure data, no GL context (unit tier)."""

from __future__ import annotations

from pathlib import Path

import pytest

import shaderlab
import shaderlab.base.uniforms as _uniforms
from shaderlab.planning.plan import plan

HERE = Path(__file__).resolve().parent.parent
SCENE = """[params.level]
default = 0.5
[params.other]
default = 1.0
[[targets]]
name = "history"
ping_pong = true
[[passes]]
kind = "fullscreen"
program = "a.glsl"
reads = ["history"]
writes = "history"
[[passes]]
kind = "fullscreen"
program = "b.glsl"
reads = ["history"]
"""


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "a.glsl").write_text("void main() { fragColor = texture(history, vUV) + vec4(level); }\n")
    (tmp_path / "b.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(iChannel0, p); }\n")
    return tmp_path


def test_planning_twice_gives_equal_plans(folder):
    scene = shaderlab.Scene.from_toml(SCENE, base_dir=folder)
    a, b = plan(scene, (16, 8)), plan(scene, (16, 8))
    assert [p.key for p in a.passes] == [p.key for p in b.passes]
    assert a.targets == b.targets and a.size == (16, 8) and a.stateful


def test_a_program_gets_only_the_parameters_it_mentions(folder):
    scene = shaderlab.Scene.from_toml(SCENE, base_dir=folder)
    first, second = plan(scene).passes
    assert first.params == {"level"} and second.params == frozenset()
    assert "uniform float level;" in first.stages[1].text and "other" not in first.stages[1].text
    # A new parameter that no program mentions changes no program's source or key.
    more = shaderlab.Scene.from_toml(
        SCENE.replace("[[targets]]", "[params.extra]\ndefault = 2.0\n[[targets]]"), base_dir=folder
    )
    assert [p.key for p in plan(more).passes] == [p.key for p in plan(scene).passes]


def test_the_prelude_comes_from_the_registry(folder):
    scene = shaderlab.Scene.from_toml(SCENE, base_dir=folder)
    text = plan(scene).passes[1].stages[1].text
    for u in _uniforms.BUILTINS:
        declared = u.declaration in text
        assert declared == (u.declare and "fullscreen" in u.kinds), u.name
    assert (
        "uniform sampler2D iChannel0;" in text
        and "void main() { mainImage(fragColor, shaderlab_FragCoord.xy); }" in text
    )
    assert "uModel" not in text and "uImageSize" not in text  # mesh-only and compute-only


def test_reserved_names_are_exactly_the_registry_and_stage_names():
    for u in _uniforms.BUILTINS:
        assert _uniforms.is_reserved(u.name)
    for name in ("fragColor", "vUV", "in_uv", "iChannel7", "gl_Foo", "SHADERLAB_X"):
        assert _uniforms.is_reserved(name)
    for name in ("coverage", "iTimely", "view", "u_timer"):
        assert not _uniforms.is_reserved(name)


def test_frame_values_follow_the_inputs():
    inputs = _uniforms.FrameInputs(time=2.5, time_delta=0.25, frame=7, mouse=(1, 2, 3, 4))
    values = _uniforms.frame_values(inputs, {})
    assert values["iTime"] == 2.5 and values["iFrame"] == 7 and values["iFrameRate"] == 4.0
    assert values["iMouse"] == (1, 2, 3, 4) and values["u_mouse"] == (1, 2)
    assert list(values["iChannelTime"]) == [2.5] * 4
    assert "uView" not in values  # no camera, no camera values


def test_a_missing_include_is_a_pass_error_not_an_exception(folder):
    (folder / "a.glsl").write_text('#include "gone.glsl"\nvoid main() { fragColor = vec4(level); }\n')
    first = plan(shaderlab.Scene.from_toml(SCENE, base_dir=folder)).passes[0]
    assert first.key is None and 'a.glsl:1: cannot find include "gone.glsl"' in first.error


def test_pass_types_per_kind():
    scene = shaderlab.load_scene("cloud_sea")
    kinds = {type(p).__name__: p.kind for p in scene.passes}
    assert kinds == {"ComputePass": "compute", "FullscreenPass": "fullscreen", "MeshPass": "mesh"}
    mesh = next(p for p in scene.passes if p.kind == "mesh")
    assert mesh.sources == (mesh.vertex, mesh.fragment) and not hasattr(mesh, "program")
