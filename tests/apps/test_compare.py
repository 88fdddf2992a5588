"""`shaderlab compare` and `shaderlab.compare`: PSNR and SSIM against closed forms and scikit-image,
renders with shared options, the difference image, exit codes."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import shaderlab
import shaderlab.apps.compare as _compare

C1, C2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2


def random_image(seed, shape=(40, 48, 4)):
    return np.random.default_rng(seed).integers(0, 256, shape).astype(np.uint8)


def test_psnr_of_a_constant_offset_is_20_log10_of_peak_over_offset():
    base = np.random.default_rng(1).integers(20, 200, (16, 16, 4)).astype(np.uint8)
    for offset in (1, 5, 17):
        shifted = base.copy()
        shifted[..., :3] += offset  # alpha unchanged; it is not part of the metric
        assert _compare.psnr(base, shifted) == pytest.approx(20 * math.log10(255 / offset), abs=1e-9)
    assert _compare.psnr(base, base) == math.inf


def test_ssim_closed_forms():
    a = random_image(2)
    assert _compare.ssim(a, a) == pytest.approx(1.0, abs=1e-12)
    # constant images: no variance, so SSIM is the luminance term (2 m1 m2 + C1) / (m1^2 + m2^2 + C1)
    for m1, m2 in ((100, 100), (100, 140), (10, 250)):
        x = np.full((16, 20, 3), m1, np.uint8)
        y = np.full((16, 20, 3), m2, np.uint8)
        assert _compare.ssim(x, y) == pytest.approx((2 * m1 * m2 + C1) / (m1**2 + m2**2 + C1), rel=1e-9)
    # a pattern and its negative around the same mean are anti-correlated: SSIM below 0
    checker = (np.indices((24, 24)).sum(axis=0) % 2) * 2 - 1
    x = (128 + 40 * checker)[..., None].repeat(3, axis=2)
    y = (128 - 40 * checker)[..., None].repeat(3, axis=2)
    value = _compare.ssim(x.astype(np.uint8), y.astype(np.uint8))
    assert value < 0
    with pytest.raises(shaderlab.UsageError, match="at least 11x11"):
        _compare.ssim(np.zeros((8, 8, 3)), np.zeros((8, 8, 3)))


def test_against_scikit_image():
    metrics = pytest.importorskip("skimage.metrics", reason="scikit-image (test extra) is not installed")
    a = random_image(3)
    noisy = np.clip(a.astype(int) + np.random.default_rng(4).normal(0, 12, a.shape), 0, 255).astype(np.uint8)
    smooth = np.asarray(Image.fromarray(a).filter(__import__("PIL.ImageFilter").ImageFilter.BoxBlur(1)))
    for b in (noisy, smooth):
        want = metrics.structural_similarity(
            a[..., :3],
            b[..., :3],
            channel_axis=2,
            data_range=255,
            gaussian_weights=True,
            sigma=1.5,
            use_sample_covariance=False,
        )
        assert _compare.ssim(a, b) == pytest.approx(want, abs=1e-9)
        assert _compare.psnr(a, b) == pytest.approx(metrics.peak_signal_noise_ratio(a[..., :3], b[..., :3]), abs=1e-9)


REFERENCE = "void mainImage(out vec4 c, in vec2 p) { c = vec4(102.0 / 255.0, p.x / iResolution.x, 0.25, 1.0); }\n"
STUDENT = (
    "uniform float k; // @param 0..1 = 0.0\n"
    "void mainImage(out vec4 c, in vec2 p) { c = vec4(102.0 / 255.0 + k, p.x / iResolution.x, 0.25, 1.0); }\n"
)


def test_compare_renders_both_with_the_same_options(ctx, tmp_path):
    reference = shaderlab.Scene.from_glsl(REFERENCE, name="reference", size=(24, 12))
    student = shaderlab.Scene.from_glsl(STUDENT, name="student", size=(100, 100))
    same = shaderlab.compare(reference, student)
    assert same.a.shape == same.b.shape == (12, 24, 4)  # B at A's size
    assert same.value == math.inf and same.passes()
    # the parameter adds exactly 10 levels to red (102 -> 112)
    off = shaderlab.compare(student, reference, params={"k": 10 / 255}, ctx=ctx)
    offset = off.a[..., 0].astype(int) - off.b[..., 0].astype(int)
    assert np.all(offset == 10)
    assert off.value == pytest.approx(20 * math.log10(255 / 10) + 10 * math.log10(3), abs=1e-9)  # one channel of 3
    assert not off.passes(35) and off.passes(30)
    assert np.all(off.diff[..., 0] == 40) and np.all(off.diff[..., 1:3] == 0)  # |A - B| x 4
    assert off.ssim < 1 and shaderlab.compare(student, reference, params={"k": 10 / 255}, metric="ssim").value < 1
    assert off._repr_png_().startswith(b"\x89PNG")
    # an image already rendered counts as A
    again = shaderlab.compare(off.b, reference)
    assert again.value == math.inf
    with pytest.raises(shaderlab.SceneError, match="neither scene declares a parameter 'kk' \\(did you mean 'k'"):
        shaderlab.compare(reference, student, params={"kk": 0.1})


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120
    )


def test_command_line_exit_codes_and_diff(ctx, tmp_path, capsys):
    (tmp_path / "ref.glsl").write_text(REFERENCE)
    (tmp_path / "student.glsl").write_text(STUDENT)
    ref, student = tmp_path / "ref.glsl", tmp_path / "student.glsl"
    ok = run("compare", ref, student, "--size", "16x16", "--json")  # the installed entry point, once
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout) == dict(metric="psnr", value=None, min=35, passed=True, diff=None)

    def main(*args):  # the same command line in this process (faster than a subprocess per case)
        code = shaderlab.main(["compare", *map(str, args)])
        out, err = capsys.readouterr()
        return code, out, err

    diff = tmp_path / "d.png"
    code, out, _ = main(student, ref, "--size", "16x16", "--set", "k=0.2", "--diff", diff)
    assert code == 1 and "BELOW" in out and "min 35" in out
    image = np.asarray(Image.open(diff))
    assert image.shape == (16, 16, 4) and image[..., 0].min() == 204  # 0.2 = 51 levels, x 4
    code, out, _ = main(ref, ref, "--size", "16x16", "--metric", "ssim", "--min", "0.99")
    assert code == 0 and "ssim 1.0000" in out
    for args, fragment in (
        (("--metric", "mse"), "invalid choice"),
        (("--set", "kk=0.1"), "--set kk=0.1: neither scene"),
        (("--set", "k=2"), "outside its range"),
        (("--diff", tmp_path / "d.jpg"), "--diff"),
        (("--target", "nope"), "--target nope"),
    ):
        code, _, err = main(ref, student, "--size", "16x16", *args)
        assert code == 2 and fragment in err, (args, err)


def test_a_reference_image_file_is_compared_as_it_is(ctx, tmp_path, capsys):
    (tmp_path / "ref.glsl").write_text(REFERENCE)
    (tmp_path / "student.glsl").write_text(STUDENT)
    reference = shaderlab.render(tmp_path / "ref.glsl", size=(20, 14), ctx=ctx)
    Image.fromarray(reference, "RGBA").save(tmp_path / "ref.png")
    np.save(tmp_path / "ref.npy", reference.astype(np.float32) / 255.0)
    same = shaderlab.compare(tmp_path / "ref.png", tmp_path / "student.glsl")
    assert same.b.shape == (14, 20, 4) and same.value == math.inf  # rendered at the image's size
    assert same.names == ("ref.png", "student")
    # a float reference (.npy, values in [0, 1]) against an 8-bit render: both compared in [0, 1]
    off = shaderlab.compare(tmp_path / "ref.npy", tmp_path / "student.glsl", params={"k": 10 / 255})
    assert off.data_range == 1.0
    assert off.value == pytest.approx(20 * math.log10(255 / 10) + 10 * math.log10(3), abs=1e-4)
    code = shaderlab.main(["compare", str(tmp_path / "ref.png"), str(tmp_path / "student.glsl"), "--set", "k=0.2"])
    out, _ = capsys.readouterr()
    assert code == 1 and "BELOW" in out
    assert shaderlab.main(["compare", str(tmp_path / "ref.png"), str(tmp_path / "nope.png")]) == 2
    assert "nope.png: file not found" in capsys.readouterr().err
