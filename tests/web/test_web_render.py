"""Exported pages in Chromium against `shaderlab render`: the page's fixed-step frame at 160x90 (the
same time, frames and parameter values) within 35 dB PSNR of the lab's, for the cheap shipped
scenes, a small 3D bake (the fragment-kernel path slice by slice), a mesh, and Shadertoy imports;
a control moved in the page against `render --set`; no request leaves the page. One browser."""

from __future__ import annotations

from pathlib import Path

import pytest
from webpage_driver import pages, psnr, skip_without_browser

import shaderlab

ROOT = Path(__file__).resolve().parents[2]
SIZE = (160, 90)
MIN_PSNR = 35.0  # SwiftShader and llvmpipe differ in transcendental functions by an ulp or so
PAGE_BUDGET = 300 * 1024  # bytes of a page without media


def _small_worley(folder: Path) -> Path:
    """worley_slices with a 24^3 noise volume: the same kernel and slices, a bake the software
    rasteriser finishes in seconds (the shipped 128^3 bake takes minutes on it)."""
    text = (ROOT / "scenes" / "worley_slices.toml").read_text()
    text = text.replace("size = [128, 128, 128]", "size = [24, 24, 24]")
    assert "size = [24, 24, 24]" in text
    path = folder / "worley_small.toml"
    path.write_text(text)
    return path


def _mesh_scene(
    folder: Path, mesh: str = 'mesh = { generator = "plane", size = [3.0, 3.0], segments = [4, 4] }'
) -> Path:
    """A mesh seen by a camera (the plane generator, or a file): vertex data, the depth buffer and
    the camera matrices."""
    (folder / "plane.vert.glsl").write_text(
        "out vec2 vTex;\nout vec3 vNormal;\n"
        "void main() {\n    vTex = in_uv;\n    vNormal = in_normal;\n"
        "    gl_Position = uProjection * uView * uModel * vec4(in_position, 1.0);\n}\n"
    )
    (folder / "plane.frag.glsl").write_text(
        "in vec2 vTex;\nin vec3 vNormal;\n"
        "void main() {\n    float checker = mod(floor(vTex.x * 8.0) + floor(vTex.y * 8.0), 2.0);\n"
        "    fragColor = vec4(vec3(0.2 + 0.6 * checker) * (0.5 + 0.5 * vNormal.y), 1.0) * tint;\n}\n"
    )
    path = folder / "plane.toml"
    path.write_text(
        'title = "Plane"\nsize = [160, 90]\n'
        "[camera]\nposition = [1.5, 2.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 50.0\n"
        '[params.tint]\ntype = "color4"\ndefault = [1.0, 0.8, 0.6, 1.0]\n'
        '[[passes]]\nkind = "mesh"\nvertex = "plane.vert.glsl"\nfragment = "plane.frag.glsl"\n'
        f'{mesh}\nwrites = "screen"\n'
    )
    return path


def _mesh_file_scene(folder: Path) -> Path:
    """Two triangles of different depths from an OBJ file (the embedded vertex data, the depth test)."""
    (folder / "quads.obj").write_text(
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0.5 1\nv -0.5 0.8 -0.5\nv 0.8 0.2 0.6\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "f 1/1 3/3 2/2\nf 1/1 4/4 3/3\nf 5/1 6/3 2/2\n"
    )
    return _mesh_scene(folder, 'mesh = { file = "quads.obj" }\ndepth = true')


def _texture_scene(folder: Path) -> Path:
    """A PNG and a float .npy file as textures (the page's PNG and raw-float uploads), sampled
    texel by texel and with linear filtering."""
    import numpy as np
    from PIL import Image

    rng = np.random.default_rng(7)
    Image.fromarray(rng.integers(0, 256, (6, 8, 4), dtype=np.uint8), "RGBA").save(folder / "noise.png")
    np.save(folder / "ramp.npy", rng.random((5, 7, 4), dtype=np.float32) * 2.0)
    (folder / "show.frag.glsl").write_text(
        "void main() {\n"
        "    vec4 a = texelFetch(picture, ivec2(vUV * vec2(8.0, 6.0)), 0);\n"
        "    vec4 b = texture(ramp, vUV) * 0.5;\n"
        "    fragColor = vec4(vUV.x < 0.5 ? a.rgb : b.rgb, 1.0);\n}\n"
    )
    path = folder / "textures.toml"
    path.write_text(
        'title = "Textures"\nsize = [160, 90]\n'
        '[[targets]]\nname = "picture"\nfile = "noise.png"\nfilter = "nearest"\n'
        '[[targets]]\nname = "ramp"\nfile = "ramp.npy"\nformat = "rgba32f"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.frag.glsl"\nreads = ["picture", "ramp"]\nwrites = "screen"\n'
    )
    return path


def _bake_scene(folder: Path) -> Path:
    """A `once` bake with `every` (it runs again at frame 3, t = 0.05 >= 0.04) into a half-float
    target, and two passes that `only_if` picks between by an int parameter."""
    (folder / "bake.frag.glsl").write_text(
        "void main() { fragColor = vec4(fract(iTime * 7.0), level, float(iFrame) / 8.0, 1.0); }\n"
    )
    (folder / "left.frag.glsl").write_text(
        "void main() {\n    vec4 b = texelFetch(baked, ivec2(0), 0);\n"
        "    fragColor = vec4(b.r * vUV.x, b.g, b.b, 1.0);\n}\n"
    )
    (folder / "right.frag.glsl").write_text(
        "void main() {\n    vec4 b = texelFetch(baked, ivec2(0), 0);\n    fragColor = vec4(1.0 - b.rgb, 1.0);\n}\n"
    )
    path = folder / "bakes.toml"
    path.write_text(
        'title = "Bakes"\nsize = [160, 90]\nframes = 5\n'
        '[params.mode]\ntype = "int"\ndefault = 0\nrange = [0, 1]\n'
        "[params.level]\ndefault = 0.25\nrange = [0.0, 1.0]\n"
        '[[targets]]\nname = "baked"\nsize = [4, 4]\nformat = "rgba16f"\n'
        '[[passes]]\nname = "bake"\nkind = "fullscreen"\nprogram = "bake.frag.glsl"\nwrites = "baked"\n'
        'when = "once"\nevery = 0.04\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "left.frag.glsl"\nreads = ["baked"]\nwrites = "screen"\n'
        "only_if = { mode = 0 }\n"
        '[[passes]]\nkind = "fullscreen"\nprogram = "right.frag.glsl"\nreads = ["baked"]\nwrites = "screen"\n'
        "only_if = { mode = 1 }\n"
    )
    return path


@pytest.fixture(scope="module")
def browser():
    skip_without_browser()
    with pages() as opened:
        yield opened


def _scene(name: str, folder: Path) -> str:
    if name == "worley_small":
        return str(_small_worley(folder))
    if name == "plane":
        return str(_mesh_scene(folder))
    if name == "bakes":
        return str(_bake_scene(folder))
    if name == "textures":
        return str(_texture_scene(folder))
    if name == "mesh_file":
        return str(_mesh_file_scene(folder))
    if name.endswith(".json"):
        return str(ROOT / "tests" / "shadertoy" / name)
    return name


CASES = [
    # (scene, time, frames): frames None is the scene's own count
    ("sdf_primitives", 0.0, None),
    ("smin_blend", 0.5, None),
    ("feedback", 0.0, None),
    ("cartoon_cloud", 1.25, None),
    ("worley_small", 0.0, None),
    ("plane", 0.0, None),
    ("mesh_file", 0.0, None),
    ("textures", 0.0, None),
    ("bakes", 0.0, None),
    ("four_buffers.json", 1.0, 3),
    ("cube_buffer.json", 0.5, 2),
    ("keyboard.json", 0.5, 2),
]


@pytest.mark.parametrize("name, time, frames", CASES, ids=[c[0] for c in CASES])
def test_page_frame_matches_render(browser, tmp_path, name, time, frames):
    scene = _scene(name, tmp_path)
    page_path = shaderlab.export_html(scene, tmp_path / "page.html", size=SIZE)
    assert page_path.stat().st_size < PAGE_BUDGET, f"{name}: page is {page_path.stat().st_size} bytes"
    text = page_path.read_text()
    assert not any(word in text for word in ("http://", "https://", " src=", " href=")), "the page names a resource"
    page = browser.open(page_path)
    try:
        options = {"time": time, "width": SIZE[0], "height": SIZE[1]}
        if frames is not None:
            options["frames"] = frames
        web, report = browser.render(page, **options)
        assert report["errors"] == []
        expected = shaderlab.render(scene, size=SIZE, time=time, frames=frames)
        assert web.shape == expected.shape
        assert psnr(web, expected) >= MIN_PSNR, f"{name}: {psnr(web, expected):.1f} dB"
        if name == "feedback":  # four frames of 0.125 from zero: an analytic value as well
            assert abs(int(web[0, 0, 0]) - round(4 * 0.125 * 255)) <= 1
        if name == "bakes":  # the bake ran again on frame 3 (every 0.04 s at 60 fps), at level 0.25
            assert abs(int(web[45, 80, 2]) - round(3 / 8 * 255)) <= 1
            assert abs(int(web[45, 80, 1]) - round(0.25 * 255)) <= 1
    finally:
        page.close()
    assert browser.refused == [] and browser.page_errors == []


CONTROL_CASES = [
    # (scene, parameter, the value the control is moved to, how the control is moved)
    ("smin_blend", "strength", 0.8, "range"),
    ("sdf_primitives", "sun_direction", (0.2, 0.9, -0.3), "number"),
    ("plane", "tint", (0.2, 0.4, 1.0, 1.0), "color"),
    ("bakes", "mode", 1, "range"),
    ("bakes", "level", 0.75, "range"),
]

MOVE_JS = """([name, value, kind]) => {
  const inputs = Array.from(document.querySelectorAll(`input[data-param="${name}"]`));
  if (kind === "color") {
    const hex = "#" + value.slice(0, 3).map((v) => Math.round(v * 255).toString(16).padStart(2, "0")).join("");
    inputs[0].value = hex;
    inputs[0].dispatchEvent(new Event("input"));
  } else {
    const values = Array.isArray(value) ? value : [value];
    inputs.forEach((input, i) => { input.value = String(values[i]); input.dispatchEvent(new Event("input")); });
  }
  return window.shaderlab.params()[name];
}"""


@pytest.mark.parametrize("name, param, value, kind", CONTROL_CASES, ids=[f"{c[0]}-{c[1]}" for c in CONTROL_CASES])
def test_moved_control_matches_render_set(browser, tmp_path, name, param, value, kind):
    scene = _scene(name, tmp_path)
    page = browser.open(shaderlab.export_html(scene, tmp_path / "page.html", size=SIZE))
    try:
        taken = page.evaluate(MOVE_JS, [param, value, kind])
        expected_value = list(value) if isinstance(value, tuple) else value
        assert taken == pytest.approx(expected_value, abs=1e-6)
        web, _ = browser.render(page, time=0.0, width=SIZE[0], height=SIZE[1])
        moved = shaderlab.render(scene, size=SIZE, params={param: value})
        default = shaderlab.render(scene, size=SIZE)
        assert psnr(web, moved) >= MIN_PSNR
        assert psnr(web, default) < psnr(web, moved)  # the control changed the picture
    finally:
        page.close()
    assert browser.refused == []


def test_the_request_guard_sees_requests(browser, tmp_path):
    """The guard above is no formality: a page that asks for a remote image has the request refused
    and recorded."""
    page_path = tmp_path / "asks.html"
    page_path.write_text(
        '<!DOCTYPE html><img src="http://example.invalid/x.png">'
        "<script>window.shaderlab = { ready: Promise.resolve() };</script>"
    )
    before = len(browser.refused)
    page = browser.open(page_path)
    page.wait_for_timeout(200)
    page.close()
    assert browser.refused[before:] == ["http://example.invalid/x.png"]
    del browser.refused[before:]


def test_a_moved_control_rebakes_what_reads_it(browser, tmp_path):
    """Paused, each control change draws a live frame; the `once` bake reads `level`, so a second
    change bakes again (the bake writes level into G, the screen shows it)."""
    page = browser.open(shaderlab.export_html(str(_bake_scene(tmp_path)), tmp_path / "page.html"))
    try:
        greens = []
        for level in (0.5, 0.75):
            page.evaluate(MOVE_JS, ["level", level, "range"])
            pixels = page.evaluate("() => Array.from(window.shaderlab.readPixels().subarray(0, 4))")
            greens.append(pixels[1])
    finally:
        page.close()
    assert all(abs(g - round(v * 255)) <= 1 for g, v in zip(greens, (0.5, 0.75), strict=True)), greens


def test_preset_menu_matches_render_preset(browser, tmp_path):
    page = browser.open(shaderlab.export_html("homogeneous_box", tmp_path / "page.html", size=SIZE))
    try:
        page.select_option("#preset", "multiple_scattering")
        chosen = page.evaluate("() => window.shaderlab.params().ms_octaves")
        web, _ = browser.render(page, width=SIZE[0], height=SIZE[1])
    finally:
        page.close()
    scene = shaderlab.load_scene("homogeneous_box")
    assert chosen == scene.presets["multiple_scattering"]["ms_octaves"]
    with_preset = shaderlab.render("homogeneous_box", size=SIZE, preset="multiple_scattering")
    assert psnr(web, with_preset) >= MIN_PSNR
    assert psnr(web, shaderlab.render("homogeneous_box", size=SIZE)) < psnr(web, with_preset)
