"""printf and assert in GLSL (shaderlab/debug.glsl): values against numpy, the failing pixels against
numpy's prediction, programs without the library untouched, and the command line's exit codes."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import shaderlab
from shaderlab import Scene
from shaderlab.base.errors import CompileError

SIZE = (32, 32)

SHADER = """#include "shaderlab/debug.glsl"
void mainImage(out vec4 color, in vec2 fc) {
    float t = sin(fc.x * 0.37) * fc.y;
    int steps = 0;
    for (int i = 0; i < int(fc.y); i++) steps += i;
    printf("t=%f steps=%d p=%v3f far=%b", t, steps,
           vec3(fc, t * 2.0), fc.x > 16.0);
    assert(fc.x < 10.0);
    color = vec4(fract(t), float(steps) / 512.0, 0.5, 1.0);
}
"""

PLAIN = """void mainImage(out vec4 color, in vec2 fc) {
    float t = sin(fc.x * 0.37) * fc.y;
    int steps = 0;
    for (int i = 0; i < int(fc.y); i++) steps += i;
    color = vec4(fract(t), float(steps) / 512.0, 0.5, 1.0);
}
"""


def _f32(x):
    return np.float32(x)


def test_printf_values_equal_numpy_at_the_chosen_pixel(ctx):
    with shaderlab.open(Scene.from_glsl(SHADER, size=SIZE), ctx=ctx) as lab:
        lines = lab.printf_at(12, 7)
        (record,) = lab.printf_records()
    fx, fy = _f32(12.5), _f32(7.5)  # gl_FragCoord is the pixel's centre
    t = np.sin(fx * _f32(0.37), dtype=np.float32) * fy
    steps = sum(range(7))
    assert record.coord == (12, 7, 0)
    got_t, got_steps, got_p, got_far = record.values
    assert got_t == pytest.approx(float(t), rel=1e-5)  # GLSL's sin need not round as numpy's does
    assert got_steps == steps
    assert got_p == pytest.approx((12.5, 7.5, 2 * float(t)), rel=1e-5)
    assert got_far is False
    assert len(lines) == 1 and lines[0].startswith("shader.glsl:6: (12, 7) t=")
    assert f"steps={steps} " in lines[0] and lines[0].endswith("far=false")


def test_assert_fires_on_exactly_the_pixels_numpy_predicts(ctx):
    with shaderlab.open(Scene.from_glsl(SHADER, size=SIZE), ctx=ctx) as lab:
        lab.step()
        (failure,) = lab.assert_failures()
        lines = lab.assert_lines()
    ys, xs = np.mgrid[0 : SIZE[1], 0 : SIZE[0]]
    failing = (xs + 0.5) >= 10.0  # assert(fc.x < 10.0) at pixel centres
    assert failure.count == int(failing.sum()) == 22 * 32
    rows, cols = np.nonzero(failing)  # raster order: row (y) then column (x)
    expected = [(int(x), int(y), 0) for y, x in zip(rows[:8], cols[:8], strict=True)]
    assert list(failure.first) == expected
    assert failure.call.line == 8 and failure.call.condition == "fc.x < 10.0"
    assert lines[0].startswith("shader.glsl:8: assert(fc.x < 10.0) failed in 704 invocation(s)")


def test_assert_counts_add_up_over_frames_until_cleared(ctx):
    with shaderlab.open(Scene.from_glsl(SHADER, size=SIZE), ctx=ctx) as lab:
        lab.step(3)
        (failure,) = lab.assert_failures()
        assert failure.count == 3 * 22 * 32
        assert failure.first[:3] == ((10, 0, 0), (11, 0, 0), (12, 0, 0))  # each invocation once
        lab.clear_asserts().step()
        (failure,) = lab.assert_failures()
        assert failure.count == 22 * 32


def test_no_fragment_prints_until_a_pixel_is_chosen(ctx):
    with shaderlab.open(Scene.from_glsl(SHADER, size=SIZE), ctx=ctx) as lab:
        lab.step()
        assert lab.printf_records() == []


def test_printf_does_not_change_the_picture_and_without_the_library_nothing_changes(ctx, monkeypatch):
    from shaderlab.planning import plan as planner

    debug_scene = Scene.from_glsl(SHADER, size=SIZE)
    plain_scene = Scene.from_glsl(PLAIN, size=SIZE)
    text = planner.plan(plain_scene).passes[0].stages[-1].text
    monkeypatch.setattr(planner, "instrument", lambda expanded, *args: (expanded.body, ()))
    untouched = planner.plan(plain_scene).passes[0].stages[-1].text
    monkeypatch.undo()
    assert text == untouched  # the planner's rewriting leaves a program without the include as it is
    assert planner.plan(plain_scene).passes[0].debug == ()
    with shaderlab.open(plain_scene, ctx=ctx) as lab:
        plain = lab.read()
        assert lab.executor.debug._buffers == {}  # no storage buffer for it
    with shaderlab.open(debug_scene, ctx=ctx) as lab:
        lab.printf_at(3, 3)
        printed = lab.read()
    assert np.array_equal(plain, printed)


def test_compute_invocations_print_up_to_a_limit_or_the_one_chosen(ctx, tmp_path):
    (tmp_path / "fill.comp.glsl").write_text(
        '#include "shaderlab/debug.glsl"\n'
        "layout(local_size_x = 4, local_size_y = 4) in;\n"
        "void main() {\n"
        "    ivec2 p = ivec2(gl_GlobalInvocationID.xy);\n"
        "    uint k = uint(p.x * 3 + p.y);\n"
        '    printf("k=%u v=%v2d", k, p * 2);\n'
        "    imageStore(values, p, vec4(float(k)));\n"
        "}\n"
    )
    (tmp_path / "show.frag.glsl").write_text("void main() { fragColor = texelFetch(values, ivec2(0), 0); }\n")
    toml = (
        'size = [8, 8]\n[[targets]]\nname = "values"\nsize = [20, 20]\nformat = "r32f"\n'
        '[[passes]]\nkind = "compute"\nprogram = "fill.comp.glsl"\nwrites = "values"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.frag.glsl"\nreads = ["values"]\n'
    )
    scene = Scene.from_toml(toml, base_dir=tmp_path)
    with shaderlab.open(scene, ctx=ctx) as lab:
        lab.step()
        records = lab.printf_records()
        lines = lab.printf_lines()
        assert len(records) == 256  # the buffer keeps 256 of the 400 invocations' records
        assert lines[-1].endswith("144 more printf record(s) did not fit and were not kept")
        for r in records:
            x, y, _ = r.coord
            assert r.values == (x * 3 + y, (2 * x, 2 * y))
        lab.printf_choose(invocation=(5, 11, 0))
        lab.step()
        (record,) = lab.printf_records()
        assert record.coord == (5, 11, 0) and record.values == (26, (10, 22))
        assert lab.printf_lines() == ["fill.comp.glsl:6: (5, 11, 0) k=26 v=(10, 22)"]


def test_format_errors_name_the_file_and_line():
    bad = SHADER.replace('"t=%f steps=%d p=%v3f far=%b"', '"t=%f steps=%q"')
    with pytest.raises(CompileError, match=r"shader\.glsl:6: printf: unknown conversion '%q'; valid: %f"):
        shaderlab.open(Scene.from_glsl(bad, size=SIZE), watch=False)
    bad = SHADER.replace('"t=%f steps=%d p=%v3f far=%b"', '"t=%f"')
    with pytest.raises(
        CompileError, match=r"shader\.glsl:6: printf: the format has 1 conversion\(s\) and the call gives 4"
    ):
        shaderlab.open(Scene.from_glsl(bad, size=SIZE), watch=False)


def test_below_opengl_4_3_assert_and_non_fullscreen_passes_are_refused_naming_feature_and_version(tmp_path):
    from shaderlab.planning.plan import plan

    p = plan(Scene.from_glsl(SHADER, size=SIZE), gl_version=410).passes[0]
    assert p.error == (
        "shader.glsl:8: assert needs storage buffers, OpenGL 4.3; this context offers OpenGL 4.1 "
        "(printf at a chosen pixel works there)"
    )
    (tmp_path / "k.comp.glsl").write_text(
        '#include "shaderlab/debug.glsl"\nlayout(local_size_x = 1) in;\n'
        'void main() {\n    printf("%d", 1);\n    imageStore(t, ivec2(gl_GlobalInvocationID.xy), vec4(1.0));\n}\n'
    )
    toml = (
        '[[targets]]\nname = "t"\nsize = [4, 4]\n[[passes]]\nkind = "compute"\nprogram = "k.comp.glsl"\nwrites = "t"\n'
    )
    p = plan(Scene.from_toml(toml, base_dir=tmp_path), gl_version=410).passes[0]
    assert "printf and assert (shaderlab/debug.glsl) in a compute pass need storage buffers, OpenGL 4.3" in p.error
    assert "this context offers OpenGL 4.1 (there, printf works in full-screen passes only)" in p.error


def _run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_render_assert_and_printf_on_the_command_line(tmp_path):
    shader = tmp_path / "probe.glsl"
    shader.write_text(SHADER)
    proc = _run("render", shader, "--size", "32x32", "-o", "a.png", "--assert", "--printf", "12,7", cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "probe.glsl:6: (12, 7) t=" in proc.stderr
    assert "probe.glsl:8: assert(fc.x < 10.0) failed in 704 invocation(s)" in proc.stderr
    assert "Traceback" not in proc.stderr
    shader.write_text(SHADER.replace("fc.x < 10.0", "fc.x < 100.0"))
    proc = _run("render", shader, "--size", "32x32", "-o", "b.png", "--assert", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    proc = _run("render", shader, "--size", "32x32", "-o", "c.png", "--printf", "40,2", cwd=tmp_path)
    assert proc.returncode == 2 and "--printf 40,2: outside the 32x32 picture" in proc.stderr
    proc = _run("check", shader, "--size", "32x32", "--printf", "1,2", cwd=tmp_path)
    assert proc.returncode == 0 and "probe.glsl:6: (1, 2) t=" in proc.stderr
    (tmp_path / "plain.glsl").write_text(PLAIN)
    proc = _run("render", "plain.glsl", "--size", "8x8", "-o", "d.png", "--printf", "1,1", "--assert", cwd=tmp_path)
    assert proc.returncode == 0
    assert "note: --printf, --assert: no program of this scene calls printf or assert" in proc.stderr


def test_check_finite_reports_nan_and_inf_of_a_float_target(tmp_path):
    (tmp_path / "bad.frag.glsl").write_text(
        "void main() {\n"
        "    vec2 p = gl_FragCoord.xy;\n"
        "    float zero = p.x > 100.0 ? 1.0 : 0.0;\n"
        "    fragColor = vec4(p.x >= 6.0 && p.y < 2.0 ? zero / zero : 0.0, p.y >= 7.0 ? 1.0 / zero : 0.0, 0.0, 1.0);\n"
        "}\n"
    )
    (tmp_path / "show.frag.glsl").write_text("void main() { fragColor = vec4(0.5); }\n")
    (tmp_path / "nan.toml").write_text(
        'size = [8, 8]\n[[targets]]\nname = "field"\nformat = "rgba32f"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "bad.frag.glsl"\nwrites = "field"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.frag.glsl"\n'
    )
    proc = _run("render", "nan.toml", "-o", "a.png", "--check-finite", cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    # numpy's prediction: NaN where x >= 6 and y < 2 (4 texels), Inf in the top row y = 7 (8 texels)
    xs, ys = np.meshgrid(np.arange(8) + 0.5, np.arange(8) + 0.5)
    nan, inf = int(((xs >= 6) & (ys < 2)).sum()), int((ys >= 7).sum())
    assert (
        f"target 'field': {nan} NaN and {inf} Inf value(s); first at (6, 0), (7, 0), (6, 1), (7, 1), (0, 7)"
        in proc.stderr
    )


def test_mesh_stages_print_every_vertex_and_the_chosen_fragment(ctx, tmp_path):
    (tmp_path / "plane.vert.glsl").write_text(
        '#include "shaderlab/debug.glsl"\n'
        "out vec3 vNormal;\n"
        "void main() {\n"
        "    vNormal = in_normal;\n"
        '    printf("v=%v3f", in_position);\n'
        "    gl_Position = uProjection * uView * uModel * vec4(in_position, 1.0);\n"
        "}\n"
    )
    (tmp_path / "plane.frag.glsl").write_text(
        '#include "shaderlab/debug.glsl"\n'
        "in vec3 vNormal;\n"
        "void main() {\n"
        '    printf("n=%v3f", vNormal);\n'
        "    assert(vNormal.y > 0.5);\n"
        "    fragColor = vec4(vNormal * 0.5 + 0.5, 1.0);\n"
        "}\n"
    )
    toml = (
        "size = [32, 32]\n[camera]\nposition = [0.0, 4.0, 0.001]\ntarget = [0.0, 0.0, 0.0]\nfov = 60.0\n"
        '[[passes]]\nkind = "mesh"\nvertex = "plane.vert.glsl"\nfragment = "plane.frag.glsl"\n'
        'mesh = { generator = "plane", size = [2.0, 2.0], segments = [3, 3] }\n'
    )
    with shaderlab.open(Scene.from_toml(toml, base_dir=tmp_path), ctx=ctx) as lab:
        lab.printf_at(16, 16)
        records = lab.printf_records()
        assert lab.assert_failures() == []  # the plane's normal is +y everywhere
    vertices = {r.coord[0]: r.values[0] for r in records if r.call.file == "plane.vert.glsl"}
    grid = np.linspace(-1.0, 1.0, 4)  # a 2 x 2 plane in 3 x 3 segments: 4 x 4 vertices at y = 0
    expected = sorted((float(x), 0.0, float(z)) for x in grid for z in grid)
    assert sorted(vertices) == list(range(16))
    assert np.allclose(sorted(vertices.values()), expected, atol=1e-6)
    (fragment,) = [r for r in records if r.call.file == "plane.frag.glsl"]
    assert fragment.coord == (16, 16, 0) and fragment.values[0] == pytest.approx((0.0, 1.0, 0.0), abs=1e-6)


def _render_41(tmp_path, *args):
    env = {**os.environ, "MESA_GL_VERSION_OVERRIDE": "4.1", "MESA_GLSL_VERSION_OVERRIDE": "410"}
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", "render", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
    )


def test_on_mesa_limited_to_4_1_printf_prints_through_an_extra_draw(ctx, tmp_path):
    if "Mesa" not in ctx.info["GL_VERSION"]:
        pytest.skip("MESA_GL_VERSION_OVERRIDE needs Mesa")
    printing = SHADER.replace("    assert(fc.x < 10.0);\n", "")
    (tmp_path / "probe.glsl").write_text(printing)
    (tmp_path / "plain.glsl").write_text(PLAIN)
    proc = _render_41(tmp_path, "probe.glsl", "--size", "32x32", "-o", "probe.png", "--printf", "12,7")
    assert proc.returncode == 0, proc.stderr
    with shaderlab.open(Scene.from_glsl(printing, name="probe", size=SIZE), ctx=ctx) as lab:  # storage buffers
        expected = lab.printf_at(12, 7)
    assert proc.stderr.splitlines()[:-1] == expected  # the same line as OpenGL 4.5 prints, then "wrote ..."
    proc = _render_41(tmp_path, "plain.glsl", "--size", "32x32", "-o", "plain.png")
    assert proc.returncode == 0, proc.stderr
    probed = np.asarray(Image.open(tmp_path / "probe.png"))
    assert np.array_equal(probed, np.asarray(Image.open(tmp_path / "plain.png")))  # the extra draw leaves it as it is
    (tmp_path / "check.glsl").write_text(SHADER)
    proc = _render_41(tmp_path, "check.glsl", "-o", "x.png", "--printf", "1,1")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith(
        "error: check.glsl:8: assert needs storage buffers, OpenGL 4.3; this context offers OpenGL 4.1"
    )
    assert not (tmp_path / "x.png").exists()
