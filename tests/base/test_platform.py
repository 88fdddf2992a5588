"""Portability without GL: which backends are tried and what their failure says, what a 4.1 context
gets planned (GLSL version, compute kernels as fragment shaders, the errors where they cannot be),
window sizes on Retina displays, and Windows paths (PureWindowsPath, since Windows cannot run here),
CRLF files, byte-order marks and non-ASCII names."""

from __future__ import annotations

from pathlib import Path, PurePosixPath, PureWindowsPath

import pytest

import shaderlab
import shaderlab.gl.context as _context
from shaderlab.base.paths import file_name, join_file, looks_like_path
from shaderlab.outputs.files import OutputSpec
from shaderlab.planning.plan import glsl_version, per_texel_problem, plan

# ----------------------------------------------------------------------------- backends


@pytest.mark.parametrize(
    "platform, order",
    [
        ("linux", ("egl", "osmesa", "window")),
        ("darwin", ("cgl", "window")),
        ("win32", ("wgl", "window")),
    ],
)
def test_backend_order_per_platform(platform, order):
    assert _context.backend_order(platform) == order


def test_shaderlab_gl_forces_one_backend_and_names_the_choices_when_wrong():
    assert _context.backend_order("linux", forced=" OSMesa ") == ("osmesa",)
    assert _context.backend_order("darwin", forced="window") == ("window",)
    with pytest.raises(shaderlab.UsageError) as err:
        _context.backend_order("linux", forced="vulkan")
    assert "SHADERLAB_GL='vulkan'" in str(err.value)
    assert "egl, osmesa, cgl, wgl, window" in str(err.value)


def test_one_error_lists_every_backend_tried_in_order_with_its_reason(monkeypatch):
    def failing(reason):
        def make():
            raise RuntimeError(reason)

        return make

    monkeypatch.setitem(_context._BACKEND_MAKERS, "egl", failing("eglInitialize failed (0x3001)"))
    monkeypatch.setitem(_context._BACKEND_MAKERS, "osmesa", failing("libOSMesa not found"))
    monkeypatch.setitem(_context._BACKEND_MAKERS, "window", failing("no display"))
    with pytest.raises(shaderlab.RenderError) as err:
        _context.headless_context(order=("egl", "osmesa", "window"))
    text = str(err.value)
    assert "\n" not in text
    assert text.index("egl: eglInitialize failed (0x3001)") < text.index("osmesa: libOSMesa not found")
    assert text.index("osmesa: libOSMesa not found") < text.index("window: no display")
    assert "SHADERLAB_GL" in text


def test_a_context_older_than_3_3_is_refused_with_its_version(monkeypatch):
    released = []

    class Old:
        version_code = 210
        extra = None

        def release(self):
            released.append(True)

    monkeypatch.setitem(_context._BACKEND_MAKERS, "egl", Old)
    with pytest.raises(shaderlab.RenderError) as err:
        _context.headless_context(order=("egl",))
    assert "egl: OpenGL 2.1, shaderlab needs 3.3 core or later" in str(err.value)
    assert released == [True]


def test_window_asks_for_4_1_core_forward_compatible_on_macos_and_3_3_core_elsewhere():
    mac = dict(_context.window_hints("darwin"))
    assert (mac["CONTEXT_VERSION_MAJOR"], mac["CONTEXT_VERSION_MINOR"]) == (4, 1)
    assert mac["OPENGL_PROFILE"] == "OPENGL_CORE_PROFILE" and mac["OPENGL_FORWARD_COMPAT"] == 1
    linux = dict(_context.window_hints("linux"))
    assert (linux["CONTEXT_VERSION_MAJOR"], linux["CONTEXT_VERSION_MINOR"]) == (3, 3)


def test_retina_window_is_sized_in_screen_units_so_the_framebuffer_has_the_render_size():
    # content scale 2: a 640x360 window has a 1280x720 framebuffer; 640x360 pixels need 320x180 units
    assert _context.window_size_for((640, 360), (1280, 720), (640, 360)) == (320, 180)
    assert _context.window_size_for((640, 360), (640, 360), (640, 360)) == (640, 360)
    assert _context.window_size_for((300, 200), (450, 300), (300, 200)) == (200, 133)  # scale 1.5


def test_mouse_position_maps_to_the_same_render_pixel_whatever_the_content_scale():
    render = (640, 360)
    # the cursor at the window's centre and at its top-left corner, on a scale-1 and a scale-2 window
    assert _context.cursor_to_pixels((320, 180), (640, 360), render) == (320.0, 180.0)
    assert _context.cursor_to_pixels((160, 90), (320, 180), render) == (320.0, 180.0)
    assert _context.cursor_to_pixels((0, 0), (320, 180), render) == (0.0, 360.0)  # y up, like iMouse


# ----------------------------------------------------------------------------- planning for 4.1


@pytest.mark.parametrize(
    "gl, glsl", [(460, 430), (450, 430), (430, 430), (420, 420), (410, 410), (400, 400), (330, 330)]
)
def test_glsl_version_follows_the_context(gl, glsl):
    assert glsl_version(gl) == glsl


def test_a_4_1_plan_emits_glsl_410_and_runs_every_compute_bake_as_a_fragment_kernel():
    scene = shaderlab.load_scene("volumetric_clouds")
    modern, old = plan(scene, (32, 16)), plan(scene, (32, 16), gl_version=410)
    assert [p.spec.kind for p in old.passes] == [p.spec.kind for p in modern.passes]
    for new, before in zip(old.passes, modern.passes, strict=True):
        assert new.error is None, new.error
        assert all(s.text.startswith("#version 410 core\n") for s in new.stages)
        assert all(s.text.startswith("#version 430 core\n") for s in before.stages)
        if new.spec.kind == "compute":
            assert new.fallback and not before.fallback
            assert [s.name for s in new.stages] == ["vertex", "fragment"]
            fragment = new.stages[1].text
            assert "imageStore" not in fragment and "local_size_x" not in fragment
            assert "image3D" not in fragment and "image2D" not in fragment
            assert "gl_GlobalInvocationID" not in fragment
            assert new.local_size == before.local_size


def test_every_shipped_scene_plans_without_errors_on_4_1_and_3_3():
    for path in shaderlab.list_scenes():
        scene = shaderlab.load_scene(path)
        for gl in (410, 330):
            errors = [p.error for p in plan(scene, (16, 16), gl_version=gl).passes if p.error]
            assert errors == [], (path.name, gl, errors)


_KERNEL = """layout(local_size_x = 8, local_size_y = 8) in;
{extra}
void main() {{
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    {body}
}}
"""


def _kernel(body, extra=""):
    return _KERNEL.format(body=body, extra=extra)


@pytest.mark.parametrize(
    "code, problem",
    [
        (_kernel("imageStore(out_image, texel, vec4(1.0));"), None),
        (_kernel("if (texel.x > 3) return; imageStore(out_image, texel, vec4(1.0));"), None),
        (_kernel("imageStore(out_image, ivec2(gl_GlobalInvocationID.xy), vec4(1.0));"), None),
        (_kernel("tile[0] = 1.0; imageStore(out_image, texel, vec4(tile[0]));", "shared float tile[64];"), "shared"),
        (_kernel("barrier(); imageStore(out_image, texel, vec4(1.0));"), "barriers"),
        (_kernel("imageStore(out_image, texel, imageLoad(out_image, texel));"), "imageLoad"),
        (_kernel("imageAtomicAdd(counts, texel, 1u);"), "atomic"),
        (_kernel("imageStore(out_image, texel + ivec2(1, 0), vec4(1.0));"), "texel + ivec2(1, 0)"),
        (_kernel("texel.x += 1; imageStore(out_image, texel, vec4(1.0));"), "'texel'"),
        (_kernel("imageStore(out_image, ivec2(7, 7), vec4(1.0));"), "ivec2(7, 7)"),
    ],
)
def test_which_kernels_can_run_as_fragment_shaders(code, problem):
    found = per_texel_problem(code, ("out_image",))
    if problem is None:
        assert found is None
    else:
        assert found is not None and problem in found


def test_a_kernel_writing_two_images_cannot():
    assert "2 images" in per_texel_problem(_kernel("imageStore(a, texel, vec4(1.0));"), ("a", "b"))


def _compute_scene(kernel: str, tmp_path: Path, target: str = 'kind = "2d"\nsize = [8, 8]') -> shaderlab.Scene:
    (tmp_path / "k.comp.glsl").write_text(kernel)
    (tmp_path / "show.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = texture(out_image, p / 8.0); }")
    toml = f"""
[[targets]]
name = "out_image"
{target}

[[passes]]
kind = "compute"
program = "k.comp.glsl"
writes = "out_image"

[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = {{ out_image = "out_image" }}
"""
    return shaderlab.Scene.from_toml(toml, base_dir=tmp_path)


def test_a_kernel_that_cannot_fall_back_gets_one_error_naming_pass_feature_and_versions(tmp_path):
    scene = _compute_scene(_kernel("barrier(); imageStore(out_image, texel, vec4(1.0));"), tmp_path)
    error = plan(scene, (8, 8), gl_version=410).passes[0].error
    assert error is not None and "\n" not in error
    assert "k.comp.glsl: [[passes]] #1" in error
    assert "compute shaders need OpenGL 4.3" in error and "this context offers OpenGL 4.1" in error
    assert "it uses barriers" in error
    assert plan(scene, (8, 8), gl_version=450).passes[0].error is None


def test_a_fragment_pass_using_image_load_store_on_4_1_is_an_error_naming_the_feature(tmp_path):
    (tmp_path / "a.glsl").write_text(
        "layout(rgba8) uniform image2D img;\nvoid mainImage(out vec4 c, in vec2 p) { c = imageLoad(img, ivec2(p)); }"
    )
    scene = shaderlab.Scene.from_toml('[[passes]]\nkind = "fullscreen"\nprogram = "a.glsl"\n', base_dir=tmp_path)
    error = plan(scene, (8, 8), gl_version=410).passes[0].error
    assert "a.glsl: [[passes]] #1: image load/store needs OpenGL 4.3; this context offers OpenGL 4.1" in error


def test_a_version_the_context_lacks_is_an_error_naming_both(tmp_path):
    (tmp_path / "a.glsl").write_text("#version 450\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(1.0); }")
    scene = shaderlab.Scene.from_toml('[[passes]]\nkind = "fullscreen"\nprogram = "a.glsl"\n', base_dir=tmp_path)
    error = plan(scene, (8, 8), gl_version=410).passes[0].error
    assert "#version 450 needs OpenGL 4.5; this context offers OpenGL 4.1" in error
    assert plan(scene, (8, 8), gl_version=450).passes[0].stages[1].text.startswith("#version 450 core")


# ----------------------------------------------------------------------------- paths


def test_windows_names_in_scenes_and_includes():
    base = PureWindowsPath("C:/Users/Zoë/Documents/lab")
    assert join_file(base, "glsl\\ciel.glsl") == PureWindowsPath("C:/Users/Zoë/Documents/lab/glsl/ciel.glsl")
    assert join_file(base, "glsl/ciel.glsl") == PureWindowsPath("C:\\Users\\Zoë\\Documents\\lab\\glsl\\ciel.glsl")
    assert join_file(base, "..\\shared\\noise.glsl").parts[-3:] == ("..", "shared", "noise.glsl")
    assert join_file(base, "D:\\cours\\nuages.glsl") == PureWindowsPath("D:/cours/nuages.glsl")  # absolute wins
    assert join_file(base, "\\\\server\\share\\a.glsl") == PureWindowsPath("//server/share/a.glsl")  # UNC
    assert join_file(base, "/lib/a.glsl") == PureWindowsPath("C:/lib/a.glsl")  # rooted: the base's drive


def test_a_scene_written_on_windows_reads_on_posix():
    base = PurePosixPath("/home/ana/lab")
    assert join_file(base, "glsl\\ciel.glsl") == PurePosixPath("/home/ana/lab/glsl/ciel.glsl")
    assert file_name("shaders\\sous-dossier\\é.glsl", windows=False) == PurePosixPath("shaders/sous-dossier/é.glsl")
    assert file_name("C:\\data\\x.png", windows=False) == PurePosixPath("C:\\data\\x.png")  # not ours to rewrite


@pytest.mark.parametrize(
    "arg, windows, expected",
    [
        ("cloud_sea", True, False),
        ("cloud_sea", False, False),
        ("C:\\lab\\ma scène.toml", True, True),
        ("C:scene", True, True),  # a drive-relative path
        ("lab\\scene", False, True),
        ("x.TOML", False, True),
        ("shader.frag", True, True),
    ],
)
def test_scene_argument_is_a_path_or_a_name(arg, windows, expected):
    assert looks_like_path(arg, windows=windows) is expected


def test_windows_output_patterns():
    spec = OutputSpec(PureWindowsPath("C:\\Users\\Zoë\\rendus\\image%04d.PNG"))  # type: ignore[arg-type]
    assert spec.is_sequence and spec.suffix == ".png"
    assert spec.frame_path(7) == PureWindowsPath("C:/Users/Zoë/rendus/image0007.PNG")
    clip = OutputSpec(PureWindowsPath("D:\\clips\\nuée.gif"))  # type: ignore[arg-type]
    assert clip.is_animation and not clip.is_sequence


def _crlf_bom(text: str) -> bytes:
    return b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode("utf-8")


def test_crlf_bom_backslashes_and_non_ascii_names_load_and_plan(tmp_path):
    folder = tmp_path / "scènes ü"
    (folder / "lib").mkdir(parents=True)
    (folder / "shaders").mkdir()
    (folder / "lib" / "couleur.glsl").write_bytes(_crlf_bom("vec3 couleur() { return vec3(0.25, 0.5, 1.0); }\n"))
    (folder / "shaders" / "nuée.glsl").write_bytes(
        _crlf_bom(
            '#include "..\\lib\\couleur.glsl"\n'
            "#define HALF \\\n    0.5\n"
            "void mainImage(out vec4 c, in vec2 p) { c = vec4(couleur() * HALF, 1.0); }\n"
        )
    )
    (folder / "scène.toml").write_bytes(
        _crlf_bom(
            'title = "Nuée"\nsize = [8, 4]\n\n[[passes]]\nkind = "fullscreen"\nprogram = \'shaders\\nuée.glsl\'\n'
        )
    )
    scene = shaderlab.load_scene(str(folder / "scène.toml"))
    assert scene.title == "Nuée" and scene.size == (8, 4)
    pass_plan = plan(scene).passes[0]
    assert pass_plan.error is None, pass_plan.error
    text = pass_plan.stages[1].text
    assert "\r" not in text and "\ufeff" not in text
    assert {p.name for p in pass_plan.dependencies} == {"nuée.glsl", "couleur.glsl"}
    # the single file, by a path with non-ASCII folders
    assert shaderlab.load_scene(str(folder / "shaders" / "nuée.glsl")).passes[0].program.name == "nuée.glsl"


def test_explicit_uniform_locations_and_sampler_bindings_are_dropped_where_glsl_lacks_them(tmp_path):
    (tmp_path / "a.glsl").write_text(
        "layout(location = 3) uniform vec3 tint;\n"
        "layout(binding = 1) uniform sampler2D extra;\n"
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(tint, texture(extra, p).r); }\n"
    )
    scene = shaderlab.Scene.from_toml('[[passes]]\nkind = "fullscreen"\nprogram = "a.glsl"\n', base_dir=tmp_path)
    old = plan(scene, (8, 8), gl_version=410).passes[0].stages[1].text
    assert "layout(location = 3)" not in old and "layout(binding = 1)" not in old
    assert "uniform vec3 tint;" in old and "uniform sampler2D extra;" in old
    modern = plan(scene, (8, 8), gl_version=450).passes[0].stages[1].text
    assert "layout(location = 3) uniform vec3 tint;" in modern
    assert "layout(binding = 1) uniform sampler2D extra;" in modern
