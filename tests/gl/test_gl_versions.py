"""Running below OpenGL 4.3: compute kernels as fragment shaders give the compute bake's texels, a
kernel that skips a texel leaves it as it was, the headless backends (OSMesa, SHADERLAB_GL) work
or say why not, and CRLF / non-ASCII files compile and write.

The comparisons of both paths need compute shaders, so they run on a 4.3+ context (the driver's
default here) and are skipped, with the reason, on the 4.1 pass of the suite; that pass runs every
shipped scene through the fragment path against the same reference images instead."""

from __future__ import annotations

import os
import subprocess
import sys
from ctypes.util import find_library
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import shaderlab
from shaderlab.gl.executor import Executor
from shaderlab.planning.plan import plan

ROOT = Path(__file__).resolve().parent.parent.parent


def _run(ctx, scene, gl_version, params=None, frames=1):
    executor = Executor(ctx)
    the_plan = plan(scene, (8, 8), gl_version=gl_version)
    executor.apply(the_plan, {**scene.param_values(None), **(params or {})})
    assert executor.errors == {}, executor.errors
    for i in range(frames):
        executor.frame(shaderlab.FrameInputs(time=0.25 * i, frame=i))
    return executor, the_plan


def _written(scene):
    return sorted({w for p in scene.passes if p.kind == "compute" for w in p.writes})


# (scene, parameters): every shipped scene with a compute bake, with the parameters that turn its bakes on
BAKES = [
    ("volumetric_clouds", {}),
    ("volumetric_clouds_temporal", {}),
    ("volumetric_clouds_temporal_half", {}),
    ("volumetric_clouds_path", {}),
    ("volumetric_clouds_sky", {}),
    ("volumetric_clouds_sky_path", {}),
    ("sky", {}),
    ("worley_slices", {}),
    ("cloud_sea_landscape", {}),
    ("cloud_sea", {}),
    ("cloud_sea_flat", {}),
    ("density_grid", {"ms_model": 1}),
    ("density_grid", {"ms_model": 2}),
    ("density_grid_path", {}),
]
# Tolerance: 8-bit targets within one step (1/255: both round the same float to unorm, a
# different fragment/compute code path may differ in the last float bit); float targets 1e-5
# relative (the same operations compiled for another stage).
UNORM_STEP = 1.0 / 255.0
SMALL = {2: (40, 24), 3: (12, 10, 8)}  # compute-written targets shrunk, to keep the bakes quick


def test_every_shipped_compute_bake_is_compared():
    with_compute = {p.stem for p in shaderlab.list_scenes() if _written(shaderlab.load_scene(p))}
    assert with_compute <= {name for name, _ in BAKES}


@pytest.mark.compute
@pytest.mark.parametrize(
    "name, params", BAKES, ids=[f"{n}{''.join(f'-{k}={v}' for k, v in p.items())}" for n, p in BAKES]
)
def test_fragment_kernel_bakes_the_same_texels_as_compute(ctx, name, params):
    scene = shaderlab.load_scene(name)
    written = _written(scene)
    targets = {
        n: replace(t, size=SMALL[len(t.size)]) if n in written and t.size is not None else t
        for n, t in scene.targets.items()
    }
    scene = replace(scene, targets=targets)
    compute, compute_plan = _run(ctx, scene, ctx.version_code, params)
    fragment, fragment_plan = _run(ctx, scene, 410, params)
    try:
        assert not any(p.fallback for p in compute_plan.passes)
        assert [p.fallback for p in fragment_plan.passes] == [p.spec.kind == "compute" for p in fragment_plan.passes]
        baked = 0
        for target in written:
            a = compute.read(target, as_float=True)
            b = fragment.read(target, as_float=True)
            assert a.shape == b.shape
            baked += float(a.std()) > 1e-3  # a bake these parameters leave off stays zero on both paths
            if scene.targets[target].format.endswith("8"):
                np.testing.assert_allclose(b, a, rtol=0, atol=UNORM_STEP + 1e-6, err_msg=target)
            else:
                np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-6, err_msg=target)
        assert baked, "every bake is flat: nothing was compared"
    finally:
        compute.release()
        fragment.release()


_FILL = """layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(cell, uImageSize))) return;
    imageStore(grid, cell, vec4(0.25, 0.5, float(cell.z) / 255.0, 1.0));
}
"""
_EVERY_OTHER = """layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;
void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if ((cell.x + cell.y + cell.z) % 2 == 1) return;  // odd texels keep what the first pass wrote
    imageStore(grid, cell, vec4(1.0, float(cell.x) / 255.0, float(cell.y) / 255.0, 0.75));
}
"""


def _grid_scene(tmp_path, size):
    (tmp_path / "fill.comp.glsl").write_text(_FILL)
    (tmp_path / "every_other.comp.glsl").write_text(_EVERY_OTHER)
    (tmp_path / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(grid, vec3(0.5)); }")
    toml = f"""
[[targets]]
name = "grid"
kind = "3d"
size = {list(size)}
format = "rgba8"
filter = "nearest"

[[passes]]
kind = "compute"
program = "fill.comp.glsl"
writes = "grid"
when = "once"

[[passes]]
kind = "compute"
program = "every_other.comp.glsl"
writes = "grid"
when = "once"

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = {{ grid = "grid" }}
"""
    return shaderlab.Scene.from_toml(toml, base_dir=tmp_path)


def _expected_grid(size):
    nx, ny, nz = size
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    expected = np.empty((nz, ny, nx, 4))
    expected[..., 0], expected[..., 1], expected[..., 2], expected[..., 3] = 0.25, 0.5, z / 255.0, 1.0
    even = (x + y + z) % 2 == 0
    expected[even] = np.stack([np.ones_like(x), x / 255.0, y / 255.0, np.full(x.shape, 0.75)], -1)[even]
    return np.round(expected * 255.0) / 255.0


@pytest.mark.parametrize(
    "size",
    [(6, 5, 7), (4, 200, 90)],  # one slab; 200 rows x 90 slices > 16384 rows: several slabs
    ids=["one-slab", "several-slabs"],
)
def test_a_fragment_kernel_that_skips_texels_leaves_them_as_they_were(ctx, tmp_path, size):
    scene = _grid_scene(tmp_path, size)
    executor, the_plan = _run(ctx, scene, 410)
    try:
        assert the_plan.passes[0].fallback and the_plan.passes[1].fallback
        if size[1] * size[2] > int(ctx.info["GL_MAX_TEXTURE_SIZE"]):
            assert executor._slab(executor._targets["grid"]).depth < size[2]  # really drawn in several slabs
        np.testing.assert_allclose(executor.read("grid", as_float=True), _expected_grid(size), atol=1e-6)
    finally:
        executor.release()


@pytest.mark.compute
def test_the_same_scene_on_compute_gives_the_same_grid(ctx, tmp_path):
    size = (6, 5, 7)
    executor, _ = _run(ctx, _grid_scene(tmp_path, size), ctx.version_code)
    try:
        np.testing.assert_allclose(executor.read("grid", as_float=True), _expected_grid(size), atol=1e-6)
    finally:
        executor.release()


def test_a_2d_fragment_kernel_that_returns_early_keeps_a_loaded_texture(ctx, tmp_path):
    """bake_weather = false writes nothing, so a weather map given as a file stays (volumetric_clouds)."""
    from PIL import Image

    image = np.zeros((16, 16, 4), np.uint8)
    image[..., 0] = np.arange(16)[None, :] * 16
    image[..., 3] = 255
    Image.fromarray(image, "RGBA").save(tmp_path / "weather.png")
    scene = shaderlab.load_scene("volumetric_clouds").with_textures({"weather": str(tmp_path / "weather.png")})
    scene = replace(
        scene, targets={n: replace(t, size=(8, 8, 8)) if t.kind == "3d" else t for n, t in scene.targets.items()}
    )
    executor, the_plan = _run(ctx, scene, 410, {"bake_weather": False})
    try:
        assert any(p.fallback and p.spec.writes == ("weather",) for p in the_plan.passes)
        np.testing.assert_array_equal(executor.read("weather")[..., 0], image[..., 0])
    finally:
        executor.release()


# ----------------------------------------------------------------------------- processes


def _shaderlab(args, cwd, **env):
    full = dict(os.environ, PYTHONIOENCODING="utf-8", **env)
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *args], cwd=cwd, capture_output=True, timeout=300, env=full
    )


def _backend_missing(name):
    if name == "osmesa" and find_library("OSMesa") is None:
        return "libOSMesa is not installed (apt-get install libosmesa6)"
    if name == "window" and not os.environ.get("DISPLAY"):
        return "needs a display (run under xvfb-run)"
    return None


@pytest.mark.parametrize("backend", ["osmesa", "window"])
def test_other_headless_backends_render_the_same_image_as_the_default_one(ctx, tmp_path, backend):
    if _backend_missing(backend):
        pytest.skip(_backend_missing(backend))
    args = ["render", "sdf_primitives", "--size", "48x32", "-o", f"{backend}.png"]
    proc = _shaderlab(args, tmp_path, SHADERLAB_GL=backend)
    assert proc.returncode == 0, proc.stderr.decode()
    from PIL import Image

    other = np.asarray(Image.open(tmp_path / f"{backend}.png")).astype(int)
    default = shaderlab.render("sdf_primitives", size=(48, 32)).astype(int)
    # all are Mesa's llvmpipe here: the same rasteriser, so the same bytes within one step
    assert np.abs(other - default).max() <= 1
    assert default.std() > 10


def test_an_unknown_shaderlab_gl_value_is_a_usage_error(tmp_path):
    proc = _shaderlab(["render", "feedback", "--size", "8x8", "-o", "x.png"], tmp_path, SHADERLAB_GL="metal")
    stderr = proc.stderr.decode()
    assert proc.returncode == 2 and "Traceback" not in stderr
    assert "SHADERLAB_GL='metal': expected one of: egl, osmesa, cgl, wgl, window" in stderr.splitlines()[0]
    assert not (tmp_path / "x.png").exists()


def test_on_mesa_limited_to_4_1_a_kernel_with_barriers_fails_with_one_message(ctx, tmp_path):
    if "Mesa" not in ctx.info["GL_VERSION"]:
        pytest.skip("MESA_GL_VERSION_OVERRIDE needs Mesa")
    (tmp_path / "k.comp.glsl").write_text(
        "layout(local_size_x = 8, local_size_y = 8) in;\n"
        "void main() {\n    barrier();\n    imageStore(out_image, ivec2(gl_GlobalInvocationID.xy), vec4(1.0));\n}\n"
    )
    (tmp_path / "scene.toml").write_text(
        '[[targets]]\nname = "out_image"\nsize = [8, 8]\n\n'
        '[[passes]]\nkind = "compute"\nprogram = "k.comp.glsl"\nwrites = "out_image"\n\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.glsl"\nreads = { out_image = "out_image" }\n'
    )
    (tmp_path / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(out_image, p / 8.0); }")
    proc = _shaderlab(
        ["render", "scene.toml", "-o", "x.png"],
        tmp_path,
        MESA_GL_VERSION_OVERRIDE="4.1",
        MESA_GLSL_VERSION_OVERRIDE="410",
    )
    stderr = proc.stderr.decode()
    assert proc.returncode == 1 and "Traceback" not in stderr
    assert stderr.count("\n") == 1, stderr
    assert "k.comp.glsl: [[passes]] #1: compute shaders need OpenGL 4.3; this context offers OpenGL 4.1" in stderr
    assert "it uses barriers" in stderr
    assert not (tmp_path / "x.png").exists()


def test_crlf_shader_errors_keep_their_line_numbers_and_non_ascii_outputs_are_written(ctx, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "ateliér"
    folder.mkdir()
    (folder / "bad.glsl").write_bytes(
        b"\xef\xbb\xbf// line 1\r\n\r\nvoid mainImage(out vec4 c, in vec2 p) {\r\n    c = vec4(nope);\r\n}\r\n"
    )
    with pytest.raises(shaderlab.CompileError) as err:
        shaderlab.open(str(folder / "bad.glsl"), size=(8, 8), ctx=ctx)
    assert str(err.value).splitlines()[0].startswith("ateliér/bad.glsl:4: error:")
    (folder / "good.glsl").write_bytes(
        b"void mainImage(out vec4 c, in vec2 p) {\r\n    c = vec4(1.0, 0.5, 0.0, 1.0);\r\n}\r\n"
    )
    proc = _shaderlab(["render", "ateliér/good.glsl", "--size", "4x4", "-o", "ateliér/résultat ü.png"], tmp_path)
    assert proc.returncode == 0, proc.stderr.decode()
    from PIL import Image

    pixels = np.asarray(Image.open(folder / "résultat ü.png"))
    assert (pixels[0, 0] == (255, 128, 0, 255)).all()


def test_check_says_which_compute_passes_run_as_fragment_shaders_on_4_1(ctx, tmp_path):
    if "Mesa" not in ctx.info["GL_VERSION"]:
        pytest.skip("MESA_GL_VERSION_OVERRIDE needs Mesa")
    computes = sum(p.kind == "compute" for p in shaderlab.load_scene("volumetric_clouds").passes)
    proc = _shaderlab(
        ["check", "volumetric_clouds"], tmp_path, MESA_GL_VERSION_OVERRIDE="4.1", MESA_GLSL_VERSION_OVERRIDE="410"
    )
    assert proc.returncode == 0, proc.stderr.decode()
    assert f"({computes} compute pass(es) as fragment shaders on OpenGL 4.1)" in proc.stdout.decode()
