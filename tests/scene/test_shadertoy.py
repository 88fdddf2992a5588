"""Shadertoy and glslViewer content as it runs there: alpha, #ifdef main, channels, cube maps,
keyboard, glslViewer buffers, legacy names, JSON import/export. Corpus: tests/shadertoy/ (written
for these tests). Every expected value is computed here from the shader's formula or with numpy."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from imaging import render
from PIL import Image

CORPUS = Path(__file__).resolve().parent.parent / "shadertoy"


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def png(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGBA")).astype(int)


def u8(x):
    return np.rint(np.asarray(x, "f8") * 255).astype(int)


# ----------------------------------------------------------------------------- no GL


def test_conditionals_follow_the_preprocessor():
    from shaderlab.source.preprocess import Conditionals, evaluate

    assert evaluate("defined(A) && B > 2", {"A": "", "B": "3"}) == 1
    assert evaluate("!defined A || 0", {"A": "1"}) == 0
    assert evaluate("(X << 2) == 8 && X / 2 == 1", {"X": "2"}) == 1
    lines = [
        "a",
        "#ifdef OTHER",
        "b",
        "#elif X",
        "c",
        "#else",
        "d",
        "#endif",
        "#define Y",
        "#ifndef Y",
        "e",
        "#endif",
        "#if F(1)",
        "f",
        "#else",
        "g",
        "#endif",
        "#if 0",
        "#if 1",
        "h",
        "#endif",
        "#else",
        "i",
        "#endif",
    ]
    c = Conditionals({"X": "1"})
    # an #if we cannot evaluate keeps both branches (like reading the text without a preprocessor)
    assert [line for line in lines if c.line(line)] == ["a", "c", "f", "g", "i"]


def test_safe_names_never_leave_the_folder():
    from shaderlab.scene.shadertoy import safe_name

    for hostile in ("../../etc/passwd", "/abs/path", "..", ".", "", "a\\b:c", "con.glsl", "é\u202e/x", "\0"):
        name = safe_name(hostile, "pass")
        assert name and "/" not in name and "\\" not in name and "." not in name and "\0" not in name
    taken: set[str] = set()
    assert [safe_name("Buffer A", "b", taken), safe_name("buffer a", "b", taken)] == ["buffer_a", "buffer_a_2"]


def test_import_of_hostile_names_stays_in_the_output_folder(tmp_path):
    out = tmp_path / "deep" / "out"
    proc = run("import", CORPUS / "hostile_names.json", "-o", out)
    assert proc.returncode == 0, proc.stderr
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert all(w.startswith("deep/out/") for w in written), written
    assert "passwd" in proc.stdout  # the texture it wanted is listed as missing media, not read
    proc = run("render", out / "scene.toml", "--size", "4x4", "-o", tmp_path / "x.png")
    assert proc.returncode == 0, proc.stderr
    assert (png(tmp_path / "x.png")[..., :3] == u8(0.75)).all()  # 0.5 + 0.25 from the two buffers


# ----------------------------------------------------------------------------- alpha


def test_single_files_are_opaque_unless_alpha(tmp_path):
    for name in ("alpha_rgb_only.glsl", "alpha_depth.frag"):
        proc = run("render", CORPUS / name, "--size", "8x2", "-o", tmp_path / "o.png")
        assert proc.returncode == 0, proc.stderr
        assert (png(tmp_path / "o.png")[..., 3] == 255).all(), name
    img = png(tmp_path / "o.png")
    assert (img[0, :, 0] == u8((np.arange(8) + 0.5) / 8)).all()  # colour untouched by the opaque screen
    proc = run("render", CORPUS / "alpha_depth.frag", "--size", "8x2", "--alpha", "-o", tmp_path / "a.png")
    assert proc.returncode == 0, proc.stderr
    assert (png(tmp_path / "a.png")[..., 3] == u8(0.2)).all()
    assert (png(tmp_path / "a.png")[..., :3] == img[..., :3]).all()


# ----------------------------------------------------------------------------- preprocessor


def test_main_behind_ifdef_and_disabled_include(ctx):
    image = render(ctx, CORPUS / "ifdef_main.glsl", size=(8, 2)).read().astype(int)
    assert (image[0, :, 0] == u8((np.arange(8) + 0.5) / 8)).all() and (image[..., 2] == 255).all()
    # own main when WRAPPED is not defined (blue set), mainImage wrapped by shaderlab when it is
    own = render(ctx, CORPUS / "ifndef_own_main.glsl", size=(2, 2)).read().astype(int)
    wrapped = render(ctx, CORPUS / "ifndef_own_main.glsl", size=(2, 2), defines=[("WRAPPED", "")]).read()
    assert tuple(own[0, 0, :3]) == (0, 255, 255) and tuple(wrapped[0, 0, :3]) == (0, 255, 0)


# ----------------------------------------------------------------------------- textures, legacy names


def _grid(tmp_path, name, seed):
    data = np.random.default_rng(seed).integers(0, 256, (4, 4, 4), dtype=np.uint8)
    data[..., 3] = 255
    Image.fromarray(data, "RGBA").save(tmp_path / name)
    return data


def test_textures_on_a_single_file(tmp_path):
    a, b = _grid(tmp_path, "a.png", 1), _grid(tmp_path, "b.png", 2)
    # --texture iChannel2=... and a positional image (u_tex0, glslViewer style)
    proc = run(
        "render",
        CORPUS / "channels.glsl",
        tmp_path / "b.png",
        "--texture",
        f"iChannel2={tmp_path / 'a.png'}",
        "--size",
        "5x8",
        "-o",
        tmp_path / "o.png",
    )
    assert proc.returncode == 0, proc.stderr
    img = png(tmp_path / "o.png")
    # texel row 0 is the bottom of the picture, as is output row 0: the picture comes out upright
    assert (img[4:8, :4] == a).all()
    assert (img[0:4, :4] == b).all()
    assert (img[:, 4, :3] == [4, 4, 4]).all()  # iChannelResolution[2].xy and u_tex0Resolution.x, / 255


def test_unknown_channel_on_a_single_file_lists_names(tmp_path):
    _grid(tmp_path, "a.png", 1)
    proc = run(
        "render", CORPUS / "channels.glsl", "--texture", f"iChanel0={tmp_path / 'a.png'}", "-o", tmp_path / "o.png"
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "iChanel0" in proc.stderr


def test_legacy_names_and_offline_mouse(tmp_path):
    proc = run(
        "render",
        CORPUS / "legacy.glsl",
        "--size",
        "3x1",
        "--time",
        "2.5",
        "--mouse",
        "30,40,20,10",
        "--frames",
        "2",
        "-o",
        tmp_path / "f%d.png",
    )
    assert proc.returncode == 0, proc.stderr
    first, second = png(tmp_path / "f0.png"), png(tmp_path / "f1.png")
    assert tuple(first[0, 0, :3]) == (u8(0.25), u8(0.3), u8(0.4))  # iGlobalTime = iTime, iMouse.xy
    # button down (z > 0) on both frames; w > 0 only on the frame of the click
    assert tuple(first[0, 2, :3]) == (255, 255, u8(0.2))
    assert tuple(second[0, 2, :3]) == (255, 0, u8(0.2))
    assert second[0, 0, 0] == u8(0.25 + 1 / 60 / 10)


# ----------------------------------------------------------------------------- cube maps


def _faces(n=8):
    """Six faces, each with its own colour in R, and a gradient of x (G) and row (B) inside."""
    faces = np.zeros((6, n, n, 4), np.uint8)
    for f in range(6):
        faces[f, ..., 0] = 20 + 40 * f
        faces[f, ..., 1] = (np.arange(n) * 255 // (n - 1))[None, :]
        faces[f, ..., 2] = (np.arange(n) * 255 // (n - 1))[:, None]
        faces[f, ..., 3] = 255
    return faces


def _cube_lookup(faces, dirs):
    """GL's cube-map face selection and nearest texel (spec table 8.19), in numpy."""
    n = faces.shape[1]
    x, y, z = dirs[..., 0], dirs[..., 1], dirs[..., 2]
    ax, ay, az = abs(x), abs(y), abs(z)
    face = np.where(
        (ax >= ay) & (ax >= az), np.where(x > 0, 0, 1), np.where(ay >= az, np.where(y > 0, 2, 3), np.where(z > 0, 4, 5))
    )
    sc = np.select([face == 0, face == 1, face == 2, face == 3, face == 4], [-z, z, x, x, x], -x)
    tc = np.select([face == 0, face == 1, face == 2, face == 3, face == 4], [-y, -y, z, -z, -y], -y)
    ma = np.select([face < 2, face < 4], [ax, ay], az)
    s = np.clip(((sc / ma + 1) / 2 * n).astype(int), 0, n - 1)
    t = np.clip(((tc / ma + 1) / 2 * n).astype(int), 0, n - 1)
    return faces[face, t, s]


def _panorama_dirs(w, h):
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    lon, lat = (u[None, :] * 2 - 1) * np.pi, (v[:, None] - 0.5) * np.pi
    return np.stack(np.broadcast_arrays(np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)), -1)


def _cube_scene(tmp_path, faces, cross: bool, filter: str = "nearest"):
    names = ["px", "nx", "py", "ny", "pz", "nz"]
    if cross:
        n = faces.shape[1]
        image = np.zeros((3 * n, 4 * n, 4), np.uint8)
        for f, (r, c) in enumerate([(1, 2), (1, 0), (0, 1), (2, 1), (1, 1), (1, 3)]):
            image[r * n : (r + 1) * n, c * n : (c + 1) * n] = faces[f]
        Image.fromarray(image, "RGBA").save(tmp_path / "cross.png")
        source = 'file = "cross.png"'
    else:
        for f, name in enumerate(names):
            Image.fromarray(faces[f], "RGBA").save(tmp_path / f"{name}.png")
        source = "files = [" + ", ".join(f'"{n}.png"' for n in names) + "]"
    (tmp_path / "cube.toml").write_text(f"""
size = [64, 32]
alpha = false
[[targets]]
name = "sky"
kind = "cube"
filter = "{filter}"
{source}
[[passes]]
kind = "fullscreen"
program = "{(CORPUS / "cube_lookup.glsl").as_posix()}"
reads = {{ iChannel0 = "sky" }}
""")
    return tmp_path / "cube.toml"


@pytest.mark.parametrize("cross", [False, True], ids=["six-files", "cross"])
def test_cube_map_from_files_matches_gl_face_table(ctx, tmp_path, cross):
    faces = _faces()
    image = render(ctx, _cube_scene(tmp_path, faces, cross)).read().astype(int)[::-1]  # row 0 = bottom
    expected = _cube_lookup(faces, _panorama_dirs(64, 32)).astype(int)
    face_ok = (image[..., 0] == expected[..., 0]).mean()
    texel_ok = (np.abs(image[..., 1:3] - expected[..., 1:3]).max(-1) == 0).mean()
    # ties at face edges and texel borders may round either way: tolerance 3 % of pixels
    assert face_ok > 0.97 and texel_ok > 0.97, (face_ok, texel_ok)


def test_cubemap_option_on_a_single_file(ctx, tmp_path):
    faces = _faces()
    # six files through a scene, linear as a single file's channel: the same picture
    reference = render(ctx, _cube_scene(tmp_path, faces, cross=False, filter="linear")).read()
    _cube_scene(tmp_path, faces, cross=True)  # writes cross.png
    proc = run(
        "render",
        CORPUS / "cube_lookup.glsl",
        "--cubemap",
        f"iChannel0={tmp_path / 'cross.png'}",
        "--size",
        "64x32",
        "-o",
        tmp_path / "o.png",
    )
    assert proc.returncode == 0, proc.stderr
    image = png(tmp_path / "o.png")
    assert np.array_equal(image[..., :3], reference[..., :3].astype(int))
    proc = run(
        "render",
        CORPUS / "cube_lookup.glsl",
        "--cubemap",
        f"iChannel0={tmp_path / 'px.png'}",
        "-o",
        tmp_path / "bad.png",
    )
    assert proc.returncode == 2 and "cross" in proc.stderr and "Traceback" not in proc.stderr


def test_cube_buffer_pass_stores_its_ray_directions(ctx):
    image = render(ctx, CORPUS / "cube_buffer.json", size=(48, 24)).read().astype("f8")[::-1] / 255
    expected = _panorama_dirs(48, 24) * 0.5 + 0.5
    # linear filtering over 512^2 faces: within 2/255 plus rounding
    assert np.abs(image[..., :3] - expected).max() < 3 / 255


def test_vec3_lookup_on_a_2d_channel_is_one_line_with_a_hint(tmp_path):
    (tmp_path / "c.glsl").write_text(
        "void mainImage(out vec4 c, in vec2 f) {\n    c = texture(iChannel2, vec3(f, 1.0));\n}\n"
    )
    Image.new("RGB", (2, 2)).save(tmp_path / "flat.png")  # a 2D texture where the lookup wants a cube
    proc = run("check", tmp_path / "c.glsl", "--texture", f"iChannel2={tmp_path / 'flat.png'}")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(lines) == 1 and "c.glsl:2:" in lines[0] and "cube" in lines[0], proc.stderr


# ----------------------------------------------------------------------------- keyboard


def test_keyboard_texture_down_pressed_toggled(tmp_path):
    proc = run(
        "render", CORPUS / "keyboard.json", "--size", "3x1", "--keys", "A", "--frames", "2", "-o", tmp_path / "k%d.png"
    )
    assert proc.returncode == 0, proc.stderr
    assert tuple(png(tmp_path / "k0.png")[0, 0, :3]) == (255, 255, 255)  # down, pressed this frame, toggled
    assert tuple(png(tmp_path / "k1.png")[0, 0, :3]) == (255, 0, 255)  # still down, no new press
    assert png(tmp_path / "k1.png")[0, 2, 0] == 0  # space is not held
    proc = run("render", CORPUS / "keyboard.json", "--size", "3x1", "-o", tmp_path / "none.png")
    assert proc.returncode == 0 and (png(tmp_path / "none.png")[..., :3] == 0).all()
    proc = run("render", CORPUS / "keyboard.json", "--keys", "SPACEBAR", "-o", tmp_path / "bad.png")
    assert proc.returncode == 2 and "SPACEBAR" in proc.stderr and "Traceback" not in proc.stderr


def test_keyboard_state_rows_held_pressed_toggled():
    from shaderlab.scene.keyboard import KeyboardState

    k = KeyboardState()
    frames = [np.frombuffer(k.update(keys), np.uint8).reshape(3, 256) for keys in ([65], [65], [], [65])]
    assert [tuple(f[:, 65] // 255) for f in frames] == [(1, 1, 1), (1, 0, 1), (0, 0, 1), (1, 1, 0)]


# ----------------------------------------------------------------------------- glslViewer buffers


def test_glslviewer_buffers_double_buffer_and_v_texcoord(ctx):
    r = render(ctx, CORPUS / "glslviewer_buffers.frag", size=(8, 4), frames=3)
    image = r.read().astype(int)
    x = (np.arange(8) + 0.5) / 8
    y = (np.arange(4)[::-1] + 0.5) / 4
    assert (image[0, :, 0] == u8(x)).all()  # BUFFER_0 -> u_buffer0
    assert (image[..., 1] == u8(3 * 0.125)).all()  # DOUBLE_BUFFER_0 accumulated over 3 frames
    assert (image[:, 0, 2] == u8(y)).all()  # v_texcoord.y
    assert (image[..., 3] == 255).all()


# ----------------------------------------------------------------------------- import


def test_four_buffer_import_with_common(ctx, tmp_path):
    proc = run("import", CORPUS / "four_buffers.json", "-o", tmp_path / "four")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (tmp_path / "four").iterdir()) == [
        "buffer_a.glsl",
        "buffer_b.glsl",
        "buffer_c.glsl",
        "buffer_d.glsl",
        "common.glsl",
        "image.glsl",
        "scene.toml",
    ]
    for source in (tmp_path / "four" / "scene.toml", CORPUS / "four_buffers.json"):
        image = render(ctx, source, size=(8, 4), frames=3).read().astype(int)  # frames 0, 1, 2
        x = (np.arange(8) + 0.5) / 8
        assert (image[0, :, 0] == u8(x)).all()  # B = twice(A.r) this frame, shown * 0.5
        assert (image[..., 1] == u8(3 * 0.25)).all()  # A reads its own previous frame: 3 steps
        assert (image[..., 2] == u8(0.1 + 0.2 + 0.5 * 0.2)).all()  # C = D of frame 1, D = 0.2, D.a = 0.5 kept
        assert (image[..., 3] == 255).all()  # Image alpha 0 shown opaque


def test_texture_samplers_media_and_unsupported(ctx, tmp_path):
    media = tmp_path / "media"
    media.mkdir()
    checker = np.array([[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 255, 255]]], np.uint8)
    Image.fromarray(checker, "RGBA").save(media / "checker2x2.png")
    Image.fromarray(checker, "RGBA").save(media / "checker2x2_linear.png")
    proc = run("import", CORPUS / "texture_samplers.json", "-o", tmp_path / "out")
    assert proc.returncode == 0
    assert "checker2x2.png" in proc.stdout and "missing media" in proc.stdout
    assert "mainSound" in proc.stdout and "sound file" in proc.stdout
    # the same folder again: its files are replaced only when asked to (--force)
    proc = run("import", CORPUS / "texture_samplers.json", "-o", tmp_path / "out", "--media", media, "--force")
    assert proc.returncode == 0 and "missing media" not in proc.stdout, proc.stdout
    image = render(ctx, tmp_path / "out" / "scene.toml", size=(4, 2)).read().astype(int)
    # nearest, vflip: the picture upright (top row red, green)
    assert (image[:2, :2, :3] == checker[:, :, :3]).all()
    # linear at the centre of a 2x2 texture: the mean of the four texels
    assert (np.abs(image[:, 2:, :3] - checker[..., :3].mean((0, 1))) <= 1).all()


def test_check_names_unsupported_features(tmp_path):
    (tmp_path / "s.glsl").write_text(
        "vec2 mainSound(int s, float t) { return vec2(0.0); }\n"
        "void mainImage(out vec4 c, in vec2 f) { c = vec4(1.0); }\n"
    )
    proc = run("check", tmp_path / "s.glsl")
    assert "mainSound" in proc.stderr and "not supported" in proc.stderr
    proc = run("check", CORPUS / "texture_samplers.json")
    assert "sound" in proc.stderr.lower()


def test_export_round_trip(ctx, tmp_path):
    proc = run("import", CORPUS / "four_buffers.json", "-o", tmp_path / "four")
    assert proc.returncode == 0
    proc = run("export", tmp_path / "four" / "scene.toml", "-o", tmp_path / "back.json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "back.json").read_text())
    names = [p["name"] for p in doc["Shader"]["renderpass"]]
    assert names == ["Common", "Buffer A", "Buffer B", "Buffer C", "Buffer D", "Image"]
    a = render(ctx, CORPUS / "four_buffers.json", size=(8, 4), frames=3).read()
    b = render(ctx, tmp_path / "back.json", size=(8, 4), frames=3).read()
    assert np.array_equal(a, b)
    proc = run("export", "volumetric_clouds", "-o", tmp_path / "v.json")
    assert "compute" in proc.stderr  # says what does not fit


def test_scene_errors_for_the_new_keys(tmp_path):
    from shaderlab import SceneError, load_scene

    program = (CORPUS / "cube_lookup.glsl").as_posix()
    cases = {
        'keys = ["NOPE"]': "unknown key 'NOPE'",
        "mouse = [1, 2, 3]": "key 'mouse' expected a list of 2 or 4 numbers",
        '[[targets]]\nname = "k"\nkind = "keyboard"\nsize = [4, 4]': "keyboard target is always 256x3",
        '[[targets]]\nname = "c"\nkind = "cube"\nsize = [4, 8]': "faces are square",
        '[[targets]]\nname = "c"\nkind = "cube"\nfiles = ["a.png"]': "six image files",
        '[[targets]]\nname = "c"\nkind = "cube"': "a cube target needs",
    }
    for body, message in cases.items():
        head, _, targets = body.partition("[[targets]]")
        text = f'{head}\n{"[[targets]]" + targets if targets else ""}\n[[passes]]\nkind = "fullscreen"\nprogram = "{program}"\n'
        (tmp_path / "s.toml").write_text(text)
        with pytest.raises(SceneError, match=re.escape(message)):
            load_scene(tmp_path / "s.toml")


def test_cross_of_the_wrong_shape_is_one_message(tmp_path):
    Image.fromarray(np.zeros((10, 30, 4), np.uint8), "RGBA").save(tmp_path / "wide.png")
    proc = run(
        "render",
        CORPUS / "cube_lookup.glsl",
        "--cubemap",
        f"iChannel0={tmp_path / 'wide.png'}",
        "-o",
        tmp_path / "o.png",
    )
    assert proc.returncode == 2 and "wide.png" in proc.stderr and "4x3" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_export_of_a_glslviewer_buffer_file_keeps_defines_and_channels(ctx, tmp_path):
    proc = run("export", CORPUS / "glslviewer_buffers.frag", "-o", tmp_path / "gv.json")
    assert proc.returncode == 0 and "own main()" in proc.stderr  # what Shadertoy itself would not take
    a = render(ctx, CORPUS / "glslviewer_buffers.frag", size=(8, 4), frames=3).read()
    b = render(ctx, tmp_path / "gv.json", size=(8, 4), frames=3).read()
    assert np.array_equal(a, b)
