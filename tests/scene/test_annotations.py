"""Parameters declared in GLSL with `// @param` and `// @color` annotations.

The expected values are read off the annotation text in each test (the form is the
specification); GL tests check that the pixels follow the value the annotation or `--set` gives.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import shaderlab

BODY = "void mainImage(out vec4 c, in vec2 p) { c = vec4(0.0); }\n"


def scene_of(text: str, **kw):
    return shaderlab.Scene.from_glsl(text + BODY, name="ann", **kw)


def test_the_issue_form_and_every_type():
    scene = scene_of(
        'uniform float k; // @param 0.0..1.0 = 0.3 "blend radius"\n'
        "uniform int steps; // @param 1..64 = 8\n"
        'uniform bool shadows; // @param = true "soft shadows"\n'
        "uniform vec2 offset; // @param -1..1 = 0.25, -0.5\n"
        "uniform vec3 axis; // @param = 1,0,0\n"
        "uniform vec4 weights; // @param 0..2 = vec4(0.1, 0.2, 0.3, 0.4)\n"
        'uniform vec3 tint; // @color = 1, 0.5, 0 "sky tint"\n'
        "uniform vec4 fog; // @color = 0.5,0.5,0.5,1\n"
    )
    p = scene.params
    assert list(p) == ["k", "steps", "shadows", "offset", "axis", "weights", "tint", "fog"]
    assert (p["k"].type, p["k"].default, p["k"].range, p["k"].doc) == ("float", 0.3, (0.0, 1.0), "blend radius")
    assert (p["steps"].type, p["steps"].default, p["steps"].range) == ("int", 8, (1.0, 64.0))
    assert isinstance(p["steps"].default, int)
    assert (p["shadows"].type, p["shadows"].default, p["shadows"].doc) == ("bool", True, "soft shadows")
    assert (p["offset"].type, p["offset"].default) == ("vec2", (0.25, -0.5))
    assert (p["axis"].type, p["axis"].default, p["axis"].range) == ("vec3", (1.0, 0.0, 0.0), None)
    assert p["weights"].default == (0.1, 0.2, 0.3, 0.4)
    assert (p["tint"].type, p["tint"].glsl_type, p["tint"].default) == ("color", "vec3", (1.0, 0.5, 0.0))
    assert (p["fog"].type, p["fog"].glsl_type, p["fog"].components) == ("color4", "vec4", 4)


def test_what_else_a_user_writes():
    scene = scene_of(
        "uniform float bare; // @param\n"  # only the tag: 0, no range, no doc
        'uniform float nodoc; // @param -2.5..-0.5 = -1 "negative range"\n'
        "uniform float below; // @param 2..3\n"  # no default: zero moved into the range
        "uniform float sci; // @param 1e-3..2.5E2 = 5e-1\n"
        "uniform float init = 0.75; // @param 0..1\n"  # the initializer is the default
        "uniform vec3 v3 = vec3(0.1, 0.2, 0.3); // @param\n"
        "uniform vec3 same; // @param = 0.5\n"  # one value for every component, like vec3(0.5)
        "uniform highp float es; // @param = .5 'single quotes'\n"
        "layout(location = 7) uniform float loc; // @param=2\n"
        "uniform float plain; // a comment, not an annotation\n"
        "// @param x the position (a doc comment over a function is left alone)\n"
        "uniform float notag; // @brief someone else's tag\n"
    )
    p = scene.params
    assert set(p) == {"bare", "nodoc", "below", "sci", "init", "v3", "same", "es", "loc"}
    assert (p["bare"].default, p["bare"].range, p["bare"].doc) == (0.0, None, "")
    assert (p["nodoc"].default, p["nodoc"].range) == (-1.0, (-2.5, -0.5))
    assert p["below"].default == 2.0
    assert (p["sci"].range, p["sci"].default) == ((0.001, 250.0), 0.5)
    assert p["init"].default == 0.75
    assert p["v3"].default == (0.1, 0.2, 0.3)
    assert p["same"].default == (0.5, 0.5, 0.5)
    assert (p["es"].default, p["es"].doc) == (0.5, "single quotes")
    assert p["loc"].default == 2.0


@pytest.mark.parametrize(
    "line, fragment",
    [
        ("uniform float k; // @param 0..1 = 2", "outside its range"),
        ("uniform float k; // @param 1..0", "LOW <= HIGH"),
        ("uniform float k; // @param 0..1 = 0.3 blend radius", "cannot read the @param annotation of 'k' at 'blend"),
        ("uniform float k; // @prama 0..1", "did you mean 'param'"),
        ("uniform float k; // @color", "@color is for vec3 and vec4"),
        ("uniform vec3 k; // @param = 1, 2", "takes 3 value(s)"),
        ("uniform int k; // @param = 1.5", "whole"),
        ("uniform bool k; // @param 0..1", "takes no range"),
        ("uniform bool k; // @param = 1", "true or = false"),
        ("uniform float a, b; // @param", "one uniform per line"),
        ("uniform float k[3]; // @param", "no arrays"),
        ("uniform mat3 k; // @param", "type 'mat3'"),
        ("uniform float iTime; // @param", "built-in uniform"),
        ("uniform float k; // @param 0..1e999", "finite"),
    ],
)
def test_a_malformed_annotation_names_file_and_line(line, fragment):
    with pytest.raises(shaderlab.SceneError) as err:
        scene_of("// a shader\n\n" + line + "\n")
    assert str(err.value).startswith("<ann.glsl>:3:"), str(err.value)
    assert fragment in str(err.value)


def test_includes_and_a_file_on_disk(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "common.glsl").write_text(
        "uniform float radius; // @param 0.1..2 = 0.5\nfloat helper() { return radius; }\n"
    )
    (tmp_path / "main.glsl").write_text('#include "lib/common.glsl"\nuniform float k; // @param 0..1 = 0.3\n' + BODY)
    scene = shaderlab.load_scene(tmp_path / "main.glsl")
    assert list(scene.params) == ["k", "radius"]  # the file's own first, then its includes
    assert scene.params["radius"].default == 0.5
    assert scene.check_param("k", "0.9") == 0.9
    with pytest.raises(shaderlab.SceneError, match="did you mean 'k'"):
        scene.check_param("kk", 1)
    # the same name annotated differently in two files
    (tmp_path / "lib" / "common.glsl").write_text("uniform float k; // @param 0..2 = 1\n")
    with pytest.raises(shaderlab.SceneError, match="annotated differently"):
        shaderlab.load_scene(tmp_path / "main.glsl")


def test_a_scene_file_reads_its_programs_annotations_and_wins(tmp_path):
    (tmp_path / "shade.glsl").write_text(
        "uniform float k; // @param 0..1 = 0.3\nuniform float gain; // @param 0..4 = 1\n" + BODY
    )
    (tmp_path / "s.toml").write_text(
        'title = "t"\n[params.gain]\ndefault = 2.0\nrange = [0.0, 8.0]\n'
        "[presets.soft]\nk = 0.1\n"
        '[[passes]]\nkind = "fullscreen"\nprogram = "shade.glsl"\n'
    )
    scene = shaderlab.load_scene(tmp_path / "s.toml")
    assert scene.params["gain"].range == (0.0, 8.0) and scene.params["gain"].default == 2.0
    assert scene.params["k"].default == 0.3
    assert scene.param_values("soft")["k"] == 0.1  # a preset may set an annotated parameter


def test_info_and_set_on_the_command_line(tmp_path, ctx, capsys):
    shader = tmp_path / "k.glsl"
    shader.write_text(
        'uniform float k; // @param 0.0..1.0 = 0.3 "blend radius"\n'
        'uniform vec3 tint; // @color = 0.2, 0.4, 0.6 "tint"\n'
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(k, tint.g, tint.b, 1.0); }\n"
    )

    def main(*args):  # the command line in this process
        code = shaderlab.main([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    code, out, err = main("info", shader)
    assert code == 0, err
    assert "k (float) = 0.3 in [0, 1]" in out and "blend radius" in out
    assert "tint (color) = 0.2,0.4,0.6" in out
    from PIL import Image

    for sets, expected in (([], (0.3, 0.4, 0.6)), (["--set", "k=0.8", "--set", "tint=0,1,0.5"], (0.8, 1.0, 0.5))):
        image = tmp_path / "o.png"
        code, _, err = main("render", shader, "--size", "4x4", *sets, "-o", image)
        assert code == 0, err
        pixel = np.asarray(Image.open(image))[0, 0, :3].astype(int)
        assert np.abs(pixel - np.array(expected) * 255).max() <= 1, (sets, pixel)
    bad = subprocess.run(  # the installed entry point: one message, no traceback
        [
            sys.executable,
            "-m",
            "shaderlab",
            "render",
            shader,
            "--size",
            "4x4",
            "--set",
            "k=2",
            "-o",
            tmp_path / "x.png",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "outside its range" in bad.stderr and "Traceback" not in bad.stderr


def test_a_shadertoy_file_and_a_reload_follow_the_annotation(tmp_path, ctx):
    shader = tmp_path / "toy.glsl"
    shader.write_text(
        "uniform float k; // @param 0..1 = 0.25\n"
        "void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n"
        "    fragColor = vec4(k, fragCoord.x / iResolution.x, 0.0, 1.0);\n}\n"
    )
    with shaderlab.open(str(shader), size=(8, 2)) as lab:
        image = lab.step().read()
        assert abs(int(image[0, 0, 0]) - 0.25 * 255) <= 1
        # x = (i + 0.5) / 8 in green, as the shader computes it
        assert np.abs(image[0, :, 1].astype(float) - (np.arange(8) + 0.5) / 8 * 255).max() <= 1
        shader.write_text(shader.read_text().replace("= 0.25", "= 0.75"))
        assert lab.reload() == []
        assert lab.params["k"] == 0.75
        assert abs(int(lab.step().read()[0, 0, 0]) - 0.75 * 255) <= 1
        lab.set(k=0.5)
        assert abs(int(lab.step().read()[0, 0, 0]) - 0.5 * 255) <= 1


def test_export_turns_annotated_uniforms_into_constants(tmp_path, ctx):
    import json

    shader = tmp_path / "toy.glsl"
    shader.write_text(
        "uniform float k; // @param 0..1 = 0.25\n"
        "layout(location = 3) uniform vec3 tint; // @color = 0.2, 0.4, 0.6\n"
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(k, tint.gb, 1.0); }\n"
    )
    out = tmp_path / "toy.json"
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", "export", shader, "-o", out], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    code = json.loads(out.read_text())["Shader"]["renderpass"][0]["code"]
    assert "uniform float k" not in code and "uniform vec3 tint" not in code
    assert "const float k = 0.25;" in code
    assert np.array_equal(shaderlab.render(shader, size=(4, 4)), shaderlab.render(out, size=(4, 4)))


def test_a_reload_of_a_scene_object_keeps_its_textures_and_rereads_annotations(tmp_path, ctx):
    from PIL import Image

    Image.fromarray(np.full((2, 2, 4), 200, np.uint8), "RGBA").save(tmp_path / "grey.png")
    shader = tmp_path / "tex.glsl"
    shader.write_text(
        "uniform float k; // @param 0..1 = 0.25\n"
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(k, texture(iChannel0, vec2(0.5)).g, 0.0, 1.0); }\n"
    )
    scene = shaderlab.load_scene(shader).with_textures({"iChannel0": tmp_path / "grey.png"})
    with shaderlab.open(scene, size=(4, 4)) as lab:
        assert np.abs(lab.step().read()[0, 0, :2].astype(int) - [round(0.25 * 255), 200]).max() <= 1
        shader.write_text(shader.read_text().replace("= 0.25", "= 0.5"))
        assert lab.reload() == []
        assert np.abs(lab.step().read()[0, 0, :2].astype(int) - [round(0.5 * 255), 200]).max() <= 1
