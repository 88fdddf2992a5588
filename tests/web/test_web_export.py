"""The web exporter without a browser: what it refuses (naming the pass and the feature), the GLSL
ES header, the built-in uniforms it covers, the command line, an open lab's scene and the notebook's view."""

from __future__ import annotations

import base64
import gzip
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import shaderlab
from shaderlab.apps.web import RUNTIME_BUILTINS, page_data, runtime_js, to_es
from shaderlab.base.uniforms import BUILTINS

ROOT = Path(__file__).resolve().parents[2]


def _kernel_scene(folder: Path, body: str, extra: str = "") -> Path:
    (folder / "k.comp.glsl").write_text(
        f"layout(local_size_x = 8, local_size_y = 8) in;\n{extra}\n"
        f"void main() {{\n    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);\n    {body}\n}}\n"
    )
    (folder / "show.frag.glsl").write_text("void main() { fragColor = texture(img, vUV); }\n")
    path = folder / "k.toml"
    path.write_text(
        'title = "kernel"\nsize = [16, 16]\n[[targets]]\nname = "img"\nsize = [16, 16]\n'
        '[[passes]]\nname = "fill"\nkind = "compute"\nprogram = "k.comp.glsl"\nwrites = "img"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "show.frag.glsl"\nreads = ["img"]\nwrites = "screen"\n'
    )
    return path


@pytest.mark.parametrize(
    "body, extra, feature",
    [
        ("tile[0] = 1.0; imageStore(img, texel, vec4(tile[0]));", "shared float tile[64];", "shared memory"),
        ("imageAtomicAdd(img, texel, 1u);", "", "atomic operations"),
        ("imageStore(img, texel, imageLoad(img, texel));", "", "imageLoad"),
    ],
)
def test_what_webgl2_cannot_run_is_refused_naming_pass_and_feature(tmp_path, body, extra, feature):
    scene = _kernel_scene(tmp_path, body, extra)
    with pytest.raises(shaderlab.SceneError) as caught:
        shaderlab.export_html(scene, tmp_path / "page.html")
    message = str(caught.value)
    assert "[[passes]] #1 ('fill')" in message and feature in message and "WebGL2" in message
    assert not (tmp_path / "page.html").exists()


def test_a_per_texel_kernel_becomes_a_fragment_pass(tmp_path):
    scene = _kernel_scene(tmp_path, "imageStore(img, texel, vec4(1.0));")
    data = page_data(str(scene))
    kernel = data["passes"][0]
    assert kernel["fallback"] and set(kernel["stages"]) == {"vertex", "fragment"}
    assert "shaderlab_store(" in kernel["stages"]["fragment"] and "imageStore" not in kernel["stages"]["fragment"]


def test_stages_are_glsl_es_300_with_lines_kept():
    data = page_data("worley_slices")
    desktop = shaderlab.plan(shaderlab.load_scene("worley_slices"), gl_version=410)
    for planned, exported in zip(desktop.passes, data["passes"], strict=True):
        for stage in planned.stages:
            es = exported["stages"][stage.name]
            assert es.startswith("#version 300 es\nprecision highp float;")
            assert "layout(binding" not in es and " core" not in es.splitlines()[0]
            # everything after the version line is the planner's text, line for line
            assert es.split("\n", 1)[1].endswith(stage.text.split("\n", 1)[1])
    assert to_es("#version 410 core\nvoid main() {}\n").splitlines()[-1] == "void main() {}"
    with pytest.raises(shaderlab.SceneError, match="#version NNN core"):
        to_es("void main() {}\n")


def test_the_runtime_computes_every_per_frame_builtin():
    per_frame = {u.name for u in BUILTINS if u.value is not None}
    assert per_frame <= RUNTIME_BUILTINS
    table = re.search(r"const FRAME_VALUES = \{(.*?)\n  \};", runtime_js(), re.S).group(1)
    assert set(re.findall(r"^\s*(\w+):", table, re.M)) == RUNTIME_BUILTINS


def _packed(page: Path) -> dict:
    text = page.read_text()
    packed = re.search(r'id="shaderlab-data">([^<]*)</script>', text).group(1)
    return json.loads(gzip.decompress(base64.b64decode(packed)))


def test_an_open_labs_scene_exports_with_its_values_and_size(tmp_path):
    with shaderlab.open("smin_blend", size=(64, 32)) as lab:
        lab.set(strength=0.65)
        shaderlab.export_html(lab.scene, tmp_path / "lab.html", size=lab.size, params=lab.params)
    data = _packed(tmp_path / "lab.html")
    assert data["size"] == [64, 32] and data["values"]["strength"] == 0.65


def test_page_data_lists_each_parameter_with_the_panels_control():
    from shaderlab.lab.controls import control_kind

    scene = shaderlab.load_scene("cartoon_cloud")
    data = page_data(scene)
    assert {p["name"]: p["control"] for p in data["params"]} == {
        name: control_kind(param) for name, param in scene.params.items()
    }


def test_command_writes_a_page_and_refuses_other_suffixes(tmp_path):
    run = [sys.executable, "-m", "shaderlab", "export", "feedback"]
    done = subprocess.run(run + ["-o", str(tmp_path / "f.html"), "--size", "48x32"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "KB" in done.stderr and _packed(tmp_path / "f.html")["size"] == [48, 32]
    bad = subprocess.run(run + ["-o", str(tmp_path / "f.txt")], capture_output=True, text=True)
    assert bad.returncode != 0 and ".html" in bad.stderr and "Traceback" not in bad.stderr


def test_command_refusal_is_one_message(tmp_path):
    scene = _kernel_scene(tmp_path, "barrier(); imageStore(img, texel, vec4(1.0));")
    done = subprocess.run(
        [sys.executable, "-m", "shaderlab", "export", str(scene), "-o", str(tmp_path / "k.html")],
        capture_output=True,
        text=True,
    )
    assert done.returncode != 0 and "Traceback" not in done.stderr
    assert "('fill')" in done.stderr and "barriers" in done.stderr


def test_notebook_web_view_is_an_iframe_of_the_page():
    import html

    import shaderlab.notebook

    view = shaderlab.notebook.web_view("feedback", size=(32, 32))
    shown = view._repr_html_()
    assert shown.startswith("<iframe srcdoc=") and html.unescape(shown).count('id="shaderlab-data"') == 1
