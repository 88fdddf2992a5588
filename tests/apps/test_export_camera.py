"""`shaderlab export` of a scene with a camera: the camera is baked into the code (Shadertoy has no
camera uniforms), so the JSON renders back as the scene does (PSNR against shaderlab's own render
of the scene, tolerance stated below); the Image output has Shadertoy's id; `check` on JSON that
reads camera uniforms with no camera warns."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
from imaging import render

from shaderlab.base.uniforms import BUILTINS

SHADERTOY_UNIFORMS = {
    "iResolution",
    "iTime",
    "iTimeDelta",
    "iFrame",
    "iFrameRate",
    "iMouse",
    "iDate",
    "iChannelResolution",
    "iChannelTime",
    "iSampleRate",
}
SHADERTOY_IMAGE_ID = "4dfGRr"
MIN_PSNR_DB = 35.0  # float rounding of the baked matrices against the uploaded ones


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=180
    )


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(float) - b.astype(float)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


def test_a_camera_scene_exports_and_renders_back(ctx, tmp_path):
    out = tmp_path / "cloud.json"
    proc = run("export", "cartoon_cloud", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "camera" in proc.stderr and "uCameraPos" in proc.stderr  # says what it baked
    doc = json.loads(out.read_text())["Shader"]
    image = next(p for p in doc["renderpass"] if p["type"] == "image")
    assert image["outputs"][0]["id"] == SHADERTOY_IMAGE_ID
    # every shaderlab-only built-in the code names is defined in the Common pass, as Shadertoy needs
    common = "\n".join(p["code"] for p in doc["renderpass"] if p["type"] == "common")
    code = "\n".join(p["code"] for p in doc["renderpass"])
    ours = {u.name for u in BUILTINS} - SHADERTOY_UNIFORMS
    used = ours & set(re.findall(r"\b\w+\b", code))
    assert used, "the scene reads no camera uniform any more; pick another camera scene"
    for name in used:
        assert re.search(rf"^#define {name}\b", common, re.M), name
    assert not re.search(r"^\s*uniform\b", code, re.M)  # Shadertoy declares its own, and only those

    scene = render(ctx, "cartoon_cloud", size=(32, 32)).read()[..., :3]
    back = render(ctx, out, size=(32, 32)).read()[..., :3]
    assert scene.std() > 5  # a picture, not a flat sky
    assert psnr(scene, back) >= MIN_PSNR_DB, psnr(scene, back)
    wide = render(ctx, out, size=(48, 27)).read()[..., :3]  # the aspect follows the canvas
    assert psnr(render(ctx, "cartoon_cloud", size=(48, 27)).read()[..., :3], wide) >= MIN_PSNR_DB


def test_check_warns_for_camera_uniforms_with_no_camera(tmp_path):
    code = "void mainImage(out vec4 c, in vec2 f) { c = vec4(uCameraPos, 1.0); }"
    passes = [{"name": "Image", "type": "image", "code": code, "inputs": [], "outputs": []}]
    (tmp_path / "cam.json").write_text(json.dumps({"Shader": {"info": {"name": "cam"}, "renderpass": passes}}))
    proc = run("check", tmp_path / "cam.json")
    assert "uCameraPos" in proc.stderr and "no camera" in proc.stderr and "read 0" in proc.stderr, proc.stderr
    assert "cam.json [Image]" in proc.stderr  # the pass, not the temporary file
