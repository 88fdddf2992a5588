"""The public Python API: what a notebook or a script sees (`import shaderlab`, render, open/Lab,
Scene.from_glsl/from_toml), checked against the command line, numpy and the scene's own numbers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import shaderlab

HERE = Path(__file__).resolve().parent.parent
GRADIENT = HERE / "scenes" / "core" / "gradient.glsl"
SHIPPED = [p.stem for p in shaderlab.list_scenes()]


def test_import_loads_neither_numpy_nor_gl():
    code = "import sys, shaderlab; print(sorted(m for m in ('numpy', 'moderngl', 'PIL') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_every_public_name_is_listed_and_resolves():
    names = set(dir(shaderlab))
    for name in shaderlab.__all__:
        assert name in names
        assert getattr(shaderlab, name) is not None
    assert {"render", "open", "Lab", "Scene", "headless"} <= set(shaderlab.__all__)
    assert not [n for n in shaderlab.__all__ if n.startswith("_") and n != "__version__"]
    assert shaderlab.mesh.load_mesh.__doc__


# The cloud path tracers' majorant bakes span their reach (60 and 160 km: 10-20 s here); 30 km keeps
# them cheap.
CHEAPER = {"volumetric_clouds_path": {"max_distance": "30"}, "volumetric_clouds_sky_path": {"max_distance": "30"}}


@pytest.mark.parametrize("scene", SHIPPED)
def test_render_gives_the_pixels_of_the_command_line(ctx, tmp_path, scene):
    """Bit for bit, for every shipped scene at a small size and two frames (the CLI runs through the
    same Lab; the path tracers would otherwise accumulate their scenes' 64 frames)."""
    from PIL import Image

    out = tmp_path / "cli.png"
    sets = CHEAPER.get(scene, {})
    command = ["render", scene, "--size", "40x24", "--frames", "2", "-o", str(out)]
    command += [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    assert shaderlab.main(command) == 0
    cli = np.asarray(Image.open(out).convert("RGBA"))
    api = shaderlab.render(scene, size=(40, 24), frames=2, params=sets, dtype="uint8")
    assert api.shape == (24, 40, 4) and np.array_equal(api, cli)


def test_misspelt_parameter_fails_with_did_you_mean(ctx):
    with pytest.raises(shaderlab.SceneError, match=r"no parameter 'incremnt' \(did you mean 'increment'\?\)"):
        shaderlab.render("feedback", params={"incremnt": 0.5})
    with pytest.raises(shaderlab.SceneError, match="increment.*outside its range"):
        shaderlab.render("feedback", params={"increment": 3.0})
    with pytest.raises(shaderlab.SceneError, match="expected a number"):
        shaderlab.render("feedback", params={"increment": (1.0, 2.0)})


def test_feedback_accumulates_the_increment_per_frame(ctx):
    """feedback adds `increment` to every channel each frame: after n frames the value is n * increment."""
    image = shaderlab.render("feedback", size=(8, 8), frames=3, params={"increment": 0.25}, target="accum")
    assert image.dtype == np.float32
    np.testing.assert_allclose(image[..., :3], 0.75, atol=1e-6)


def test_scene_from_glsl_text_renders_the_analytic_gradient(ctx):
    scene = shaderlab.Scene.from_glsl(GRADIENT.read_text(), name="cell")
    w, h = 20, 10
    image = shaderlab.render(scene, size=(w, h), time=2.0, dtype="float32")
    xs = (np.arange(w) + 0.5) / w
    ys = ((np.arange(h) + 0.5) / h)[::-1]  # row 0 at the top
    np.testing.assert_allclose(image[..., 0], np.broadcast_to(xs, (h, w)), atol=0.5 / 255 + 1e-6)
    np.testing.assert_allclose(image[..., 1], np.broadcast_to(ys[:, None], (h, w)), atol=0.5 / 255 + 1e-6)
    np.testing.assert_allclose(image[..., 2], 0.5, atol=0.5 / 255 + 1e-6)  # fract(2.0 * 0.25)


def test_scene_from_glsl_compile_error_names_the_cell_and_line(ctx):
    scene = shaderlab.Scene.from_glsl("void mainImage(out vec4 c, in vec2 p) {\n  c = vec4(oops);\n}\n", name="cell")
    with pytest.raises(shaderlab.CompileError) as info:
        shaderlab.render(scene, size=(4, 4))
    assert "cell.glsl:2:" in str(info.value) and "oops" in str(info.value)


def test_scene_from_toml_is_validated_like_a_file(tmp_path):
    (tmp_path / "main.glsl").write_text("void main() { fragColor = vec4(level); }\n")
    good = '[params.level]\ndefault = 0.5\n[[passes]]\nkind = "fullscreen"\nprogram = "main.glsl"\n'
    scene = shaderlab.Scene.from_toml(good, base_dir=tmp_path)
    assert scene.params["level"].default == 0.5 and scene.passes[0].program == (tmp_path / "main.glsl").resolve()
    with pytest.raises(shaderlab.SceneError, match=r"unknown key 'progam' \(did you mean 'program'\?\)"):
        shaderlab.Scene.from_toml(good.replace("program", "progam"), base_dir=tmp_path)
    with pytest.raises(shaderlab.SceneError, match=r"\[params.uView\]: parameter 'uView' clashes with a built-in"):
        shaderlab.Scene.from_toml(good.replace("level", "uView"), base_dir=tmp_path)
    with pytest.raises(shaderlab.SceneError, match=r"scene\.toml>:1: invalid TOML"):
        shaderlab.Scene.from_toml("title = \n", base_dir=tmp_path)


def test_load_scene_by_name():
    assert shaderlab.load_scene("feedback").title == "Feedback"
    with pytest.raises(shaderlab.SceneError, match=r"no scene named 'fedback' \(did you mean 'feedback'\?\)"):
        shaderlab.load_scene("fedback")


def test_lab_steps_reads_and_describes_itself(ctx):
    with shaderlab.open("feedback", size=(6, 4), ctx=ctx) as lab:
        assert lab.frame == 0 and lab.time == 0.0
        frames = list(lab.frames(2, "accum"))
        np.testing.assert_allclose([f[0, 0, 0] for f in frames], [0.125, 0.25], atol=1e-6)
        lab.set(increment=0.5).step()
        assert lab.frame == 3 and lab.time == pytest.approx(2 / lab.fps)
        assert lab.read("accum", "float32")[0, 0, 0] == pytest.approx(0.75)
        assert lab.read("screen").dtype == np.uint8 and lab.image().size == (6, 4)
        info = lab.info()
        assert info["values"] == {"increment": 0.5} and info["stateful"] and info["size"] == [6, 4]
        assert [t["name"] for t in info["targets"]] == ["screen", "accum"]
        with pytest.raises(shaderlab.SceneError, match=r"no target 'acum' \(did you mean 'accum'\?\)"):
            lab.read("acum")
        with pytest.raises(shaderlab.SceneError, match="did you mean 'increment'"):
            lab.set(incremen=1.0)


def test_lab_reload_keeps_the_last_good_program(ctx, tmp_path):
    shader = tmp_path / "s.glsl"
    shader.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(1.0, 0.0, 0.0, 1.0); }\n")
    with shaderlab.open(shader, size=(4, 4), ctx=ctx, strict=False, log=lambda m: None) as lab:
        assert tuple(lab.read()[0, 0]) == (255, 0, 0, 255)
        shader.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(0.0, 1.0, 0.0, 1.0) + ; }\n")
        errors = lab.reload()
        assert errors and "s.glsl:1: error" in errors[0]
        assert tuple(lab.step().read()[0, 0]) == (255, 0, 0, 255)
        shader.write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(0.0, 1.0, 0.0, 1.0); }\n")
        assert lab.reload() == [] and tuple(lab.step().read()[0, 0]) == (0, 255, 0, 255)


def test_repr_png_is_the_current_frame(ctx):
    from io import BytesIO

    from PIL import Image

    with shaderlab.open(GRADIENT, size=(8, 4), ctx=ctx) as lab:
        shown = np.asarray(Image.open(BytesIO(lab._repr_png_())).convert("RGBA"))
        assert np.array_equal(shown, lab.read())


def test_extends_merges_by_the_documented_rules(tmp_path):
    for name in ("a.glsl", "b.glsl", "c.glsl"):
        (tmp_path / name).write_text("void main() { fragColor = vec4(level); }\n")
    (tmp_path / "base.toml").write_text(
        'title = "base"\nsize = [8, 8]\n[params.level]\ndefault = 0.5\nrange = [0.0, 1.0]\ndoc = "kept"\n'
        "[presets.p]\nlevel = 0.1\n[presets.q]\nlevel = 0.2\n"
        '[[targets]]\nname = "t1"\n[[targets]]\nname = "t2"\n'
        '[[passes]]\nname = "one"\nkind = "fullscreen"\nprogram = "a.glsl"\nwrites = "t1"\n'
        '[[passes]]\nname = "two"\nkind = "fullscreen"\nprogram = "b.glsl"\n'
    )
    (tmp_path / "sub").mkdir()
    child = (
        'extends = "../base.toml"\ntitle = "child"\n[params.level]\ndefault = 0.25\n[presets.q]\nlevel = 0.9\n'
        '[[targets]]\nname = "t2"\nremove = true\n'
        '[[passes]]\nreplaces = "one"\nname = "uno"\nkind = "fullscreen"\nprogram = "../c.glsl"\nwrites = "t1"\n'
        '[[passes]]\nname = "two"\nwrites = "t1"\n'
    )
    scene = shaderlab.Scene.from_toml(child, base_dir=tmp_path / "sub")
    assert scene.title == "child" and scene.size == (8, 8)
    level = scene.params["level"]
    assert (level.default, level.range, level.doc) == (0.25, (0.0, 1.0), "kept")
    assert scene.presets == {"p": {"level": 0.1}, "q": {"level": 0.9}}
    assert list(scene.targets) == ["t1"]
    assert [(p.name, p.program.name, p.writes) for p in scene.passes] == [
        ("uno", "c.glsl", ("t1",)),
        ("two", "b.glsl", ("t1",)),
    ]
    assert scene.bases == ((tmp_path / "base.toml").resolve(),)
    with pytest.raises(shaderlab.SceneError, match=r"replaces 'onee', but the base scene has no such entry"):
        shaderlab.Scene.from_toml(child.replace('replaces = "one"', 'replaces = "onee"'), base_dir=tmp_path / "sub")
    (tmp_path / "loop.toml").write_text('extends = "loop.toml"\n')
    with pytest.raises(shaderlab.SceneError, match="extends cycle"):
        shaderlab.load_scene(tmp_path / "loop.toml")


def test_shipped_extending_scenes_equal_their_bases_where_they_do_not_differ():
    flat, sea = shaderlab.load_scene("cloud_sea_flat"), shaderlab.load_scene("cloud_sea")
    assert flat.params["rpm"].default is False and sea.params["rpm"].default is True
    assert flat.params["rpm"].doc == sea.params["rpm"].doc
    assert [p.sources for p in flat.passes] == [p.sources for p in sea.passes]
    temporal = shaderlab.load_scene("volumetric_clouds_temporal")
    assert [p.name for p in temporal.passes][-7:] == [
        "march 1 pixel of each 4x4 block",
        "march 1 pixel of each 4x4 block, the paper's march",
        "lowest fresh colour about each block",
        "highest fresh colour about each block",
        "resolve into the history",
        "tone map",
        "remember the camera",
    ]
    assert temporal.passes[-2].reads == (("radiance", "history"),)
