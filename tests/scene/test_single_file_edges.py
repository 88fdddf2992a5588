"""Single GLSL files as newcomers write them: cube lookups on a channel, code-golf `mainImage`
macros, `--set` values in the forms `@param` defaults take, `check` with the textures given.
Every expected picture is the shader's formula evaluated with numpy."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from shaderlab.base.errors import UsageError
from shaderlab.scene.channels import cube_lookups
from shaderlab.scene.model import Param


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def png(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA")).astype(int)


def uv_picture(width: int, height: int, blue: float) -> np.ndarray:
    """(x + 0.5) / w, (y + 0.5) / h, blue as 8-bit, row 0 at the top as in a PNG."""
    x = (np.arange(width) + 0.5) / width
    y = (np.arange(height) + 0.5) / height
    rgb = np.stack(np.broadcast_arrays(x[None, :], y[::-1, None], np.full((1, 1), blue)), -1)
    return np.rint(rgb * 255).astype(int)


CUBE_LOOKUP = """
vec3 sky(vec3 d) { return d * 0.5 + 0.5; }
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    vec3 dir = normalize(vec3(uv * 2.0 - 1.0, 1.0));
    vec4 env = texture(iChannel2, dir);
    fragColor = vec4(env.rgb + vec3(uv, 0.25), 1.0);
}
"""


def test_three_component_lookups_are_cube_channels():
    assert cube_lookups(CUBE_LOOKUP) == {2}
    assert cube_lookups("void f(vec2 uv) { texture(iChannel0, uv); }") == set()
    assert cube_lookups("void f(in vec3 rd, vec3 n) { textureLod(iChannel1, reflect(rd, n), 0.0); }") == {1}
    assert cube_lookups("void f(vec4 p) { texture(iChannel3, p.xyz); texture(iChannel0, p.xy); }") == {3}
    assert cube_lookups("void f(vec2 f) { texture(iChannel0, f / iResolution.xy); }") == set()
    assert cube_lookups("vec3 ray(vec2 p); void f(vec2 p) { texture(iChannel1, 2.0 * ray(p)); }") == {1}
    # the nearest declaration before the lookup wins: `p` is a vec2 here, a vec3 elsewhere
    assert cube_lookups("void a(vec3 p) { p; }\nvoid b(vec2 p) { texture(iChannel0, p); }") == set()
    assert cube_lookups("// texture(iChannel0, vec3(1.0))\nvoid f() {}") == set()
    # a swizzle sets its operand's width, even on a name of unknown type (a macro); a constructor's
    # commas are its own
    assert cube_lookups("#define R iResolution\nvoid f(vec3 d) { texture(iChannel0, d * R.x); }") == {0}
    assert cube_lookups("void f(vec3 a, vec3 b) { texture(iChannel1, (a + b).xy); }") == set()
    assert cube_lookups("void f(vec3 a) { texture(iChannel3, vec4(a, 1.0).xyz); }") == {3}
    assert cube_lookups("void f(vec2 p) { texture(iChannel2, mix(vec2(0.0), p, 0.5)); }") == set()


def test_a_vec3_lookup_compiles_on_a_black_cube(ctx, tmp_path):
    import shaderlab

    (tmp_path / "env.glsl").write_text(CUBE_LOOKUP)
    lab = shaderlab.open(str(tmp_path / "env.glsl"), size=(8, 4), ctx=ctx)
    image = lab.read().astype(int)[..., :3]
    assert lab.scene.targets["iChannel2"].kind == "cube"
    # the cube is black: only the uv gradient remains; 1/255 for rounding
    assert np.abs(image - uv_picture(8, 4, 0.25)).max() <= 1
    lab.close()
    proc = run("check", tmp_path / "env.glsl")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("--cubemap iChannel2=") == 1 and "error" not in proc.stderr, proc.stderr


def test_a_2d_texture_on_a_vec3_lookup_keeps_the_hint(tmp_path):
    Image.new("RGB", (2, 2), (10, 20, 30)).save(tmp_path / "flat.png")
    (tmp_path / "env.glsl").write_text(CUBE_LOOKUP)
    proc = run("check", tmp_path / "env.glsl", "--texture", f"iChannel2={tmp_path / 'flat.png'}")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "env.glsl:6:" in errors[0] and "cube" in errors[0], proc.stderr


@pytest.mark.parametrize(
    "text",
    [
        "#define mainImage(O, u) O = vec4(u / iResolution.xy, 0.5, 1)\n",
        "#define mainImage(O, u)          \\\n    vec2 q = u / iResolution.xy;  \\\n    O = vec4(q, 0.5, 1)\n",
    ],
    ids=["one-line", "continued"],
)
def test_a_main_image_macro_is_expanded_by_main(tmp_path, text):
    (tmp_path / "golf.glsl").write_text(text)
    proc = run("render", tmp_path / "golf.glsl", "--size", "8x4", "-o", tmp_path / "golf.png")
    assert proc.returncode == 0, proc.stderr
    # 1/255 for rounding
    assert np.abs(png(tmp_path / "golf.png")[..., :3] - uv_picture(8, 4, 0.5)).max() <= 1


def test_set_takes_the_forms_a_default_takes():
    tint = Param("tint", "vec3", (1.0, 1.0, 1.0), range=(0.0, 2.0))
    assert tint.parse("0.5", "--set") == (0.5, 0.5, 0.5)
    assert tint.parse("vec3(1, 0.5, 0)", "--set") == (1.0, 0.5, 0.0)
    assert tint.parse(" vec3( 0.25 ) ", "--set") == (0.25, 0.25, 0.25)
    assert tint.parse("1,0,0.5", "--set") == (1.0, 0.0, 0.5)
    assert tint.coerce(0.5, "params") == (0.5, 0.5, 0.5)
    color = Param("ink", "color", (0.0, 0.0, 0.0))
    assert color.parse("vec3(0.1, 0.2, 0.3)", "--set") == (0.1, 0.2, 0.3)
    with pytest.raises(UsageError, match=r"vec2 constructor"):
        tint.parse("vec2(1, 0)", "--set tint=vec2(1, 0)")
    with pytest.raises(UsageError, match=r"found 2 value\(s\)"):
        tint.parse("1,0", "--set tint=1,0")
    with pytest.raises(UsageError, match=r"outside its range"):
        tint.parse("3", "--set tint=3")


def test_set_one_number_on_a_single_file_vector(tmp_path):
    (tmp_path / "tint.glsl").write_text(
        "uniform vec3 tint; // @param = vec3(1.0)\nvoid mainImage(out vec4 c, in vec2 f) { c = vec4(tint, 1.0); }\n"
    )
    proc = run("render", tmp_path / "tint.glsl", "--size", "2x2", "--set", "tint=0.5", "-o", tmp_path / "t.png")
    assert proc.returncode == 0, proc.stderr
    assert (png(tmp_path / "t.png")[..., :3] == round(0.5 * 255)).all()


def test_check_sees_the_textures_given(tmp_path):
    Image.new("RGB", (2, 2), (10, 20, 30)).save(tmp_path / "tex.png")
    (tmp_path / "t.glsl").write_text(
        "void mainImage(out vec4 c, in vec2 f) { c = texture(iChannel0, f / iResolution.xy); }\n"
    )
    bare = run("check", tmp_path / "t.glsl")
    assert bare.returncode == 0 and "iChannel0 is used but nothing is bound" in bare.stderr, bare.stderr
    given = run("check", tmp_path / "t.glsl", "--texture", f"iChannel0={tmp_path / 'tex.png'}")
    assert given.returncode == 0 and "iChannel0" not in given.stderr, given.stderr
    positional = run("check", tmp_path / "t.glsl", tmp_path / "tex.png")
    assert positional.returncode == 0 and "iChannel0" not in positional.stderr, positional.stderr


def test_an_error_shared_by_buffer_passes_is_printed_once(tmp_path):
    (tmp_path / "b.frag").write_text(
        "uniform sampler2D u_buffer0;\n"
        "uniform vec2 u_resolution;\n"
        "void main() {\n"
        "#ifdef BUFFER_0\n"
        "    gl_FragColor = vec4(1.0);\n"
        "#else\n"
        "    gl_FragColor = texture2D(u_buffer0, gl_FragCoord.xy / u_resolution) + only_main;\n"
        "#endif\n"
        "    float x = everywhere;\n"  # line 9: compiled in both passes
        "}\n"
    )
    proc = run("check", tmp_path / "b.frag")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.count("b.frag:9: error: `everywhere' undeclared") == 1, proc.stderr
    assert "b.frag:7: error: `only_main' undeclared" in proc.stderr, proc.stderr


def test_a_cube_lookup_added_in_an_edit_gets_its_cube(ctx, tmp_path):
    import shaderlab

    path = tmp_path / "edit.glsl"
    path.write_text("void mainImage(out vec4 c, in vec2 f) { c = vec4(f / iResolution.xy, 0.25, 1.0); }\n")
    lab = shaderlab.open(str(path), size=(8, 4), ctx=ctx, strict=False)
    assert "iChannel1" not in lab.scene.targets
    path.write_text(CUBE_LOOKUP.replace("iChannel2", "iChannel1"))
    assert lab.reload() == []
    assert lab.scene.targets["iChannel1"].kind == "cube" and "iChannel2" not in lab.scene.targets
    # 1/255 for rounding: the black cube adds nothing to the uv gradient
    assert np.abs(lab.read().astype(int)[..., :3] - uv_picture(8, 4, 0.25)).max() <= 1
    path.write_text(CUBE_LOOKUP.replace("iChannel2", "iChannel3"))
    assert lab.reload() == []
    assert "iChannel1" not in lab.scene.targets and lab.scene.targets["iChannel3"].kind == "cube"
    lab.close()
