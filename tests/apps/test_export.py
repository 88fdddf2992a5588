"""Animation export: `render --duration/--fps/--jobs` to .mp4, .gif, .webp and PNG sequences.

tests/scenes/core/gradient.glsl is predicted by numpy: rgb = (x/w, y/h,
fract(0.25 t)) at pixel centres, with frame i at t = i / fps. feedback adds
`increment` per frame, so frame i holds (i + 1) * increment.
"""

from __future__ import annotations

import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageSequence

HERE = Path(__file__).resolve().parent.parent
GRADIENT = str(HERE / "scenes" / "core" / "gradient.glsl")


def gradient(w, h, t):
    """The expected frame, row 0 at the top, as floats in [0, 255]."""
    x = (np.arange(w) + 0.5) / w
    y = (np.arange(h)[::-1] + 0.5) / h
    img = np.zeros((h, w, 3))
    img[..., 0] = x[None, :]
    img[..., 1] = y[:, None]
    img[..., 2] = (0.25 * t) % 1.0
    return img * 255.0


def shaderlab(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "shaderlab", *args], capture_output=True, text=True, timeout=timeout)


def test_frame_count_covers_the_duration():
    from shaderlab.outputs.video import frame_count

    assert frame_count(4, 30) == 120
    assert frame_count(0.5, 10) == 5
    assert frame_count(0.11, 10) == 2  # frames at 0 and 0.1 s both start inside 0.11 s


def test_stateful_scenes_are_detected():
    import shaderlab

    assert shaderlab.load_scene("feedback").info()["stateful"]  # ping-pong accumulation
    assert not shaderlab.load_scene(GRADIENT).info()["stateful"]
    assert shaderlab.plan(shaderlab.load_scene("phantom_cloud"), (16, 16)).stateful  # a history buffer


def test_mp4_has_every_frame_at_the_right_time(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="needs the `video` extra")
    out = tmp_path / "clip.mp4"
    proc = shaderlab(
        "render", GRADIENT, "--duration", "1", "--fps", "10", "--size", "64x32", "-o", str(out), "--progress"
    )
    assert proc.returncode == 0, proc.stderr
    assert "10/10" in proc.stderr  # the progress bar reached the end
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert tuple(meta["size"]) == (64, 32) and meta["fps"] == pytest.approx(10)
    frames = [np.frombuffer(f, "u1").reshape(32, 64, 3).astype(float) for f in reader]
    assert len(frames) == 10
    for i, frame in enumerate(frames):
        # H.264 (yuv420p, chroma at half resolution) is lossy: mean error within 4/255, edges within 40/255.
        diff = np.abs(frame - gradient(64, 32, i / 10))
        assert diff.mean() < 4.0 and np.percentile(diff, 99) < 40, i


def test_mp4_of_an_odd_size_is_padded_to_even(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="needs the `video` extra")
    out = tmp_path / "odd.mp4"
    proc = shaderlab("render", GRADIENT, "--frames", "2", "--size", "33x17", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    reader = imageio_ffmpeg.read_frames(str(out))
    assert tuple(next(reader)["size"]) == (34, 18)  # yuv420p needs even sizes
    frame = np.frombuffer(next(reader), "u1").reshape(18, 34, 3).astype(float)
    assert np.abs(frame[:17, :33] - gradient(33, 17, 0.0)).mean() < 5.0


def test_missing_video_extra_names_it(tmp_path, monkeypatch, capsys):
    from shaderlab import main

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import now fails as if not installed
    assert main(["render", GRADIENT, "--frames", "2", "-o", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err
    assert "imageio-ffmpeg" in err and "pip install 'shaderlab[video]'" in err
    assert not (tmp_path / "x.mp4").exists()


def test_parallel_png_sequence_equals_prediction(tmp_path):
    pattern = tmp_path / "f_%03d.png"
    proc = shaderlab(
        "render", GRADIENT, "--duration", "0.5", "--fps", "8", "--size", "32x16", "--jobs", "2", "-o", str(pattern)
    )
    assert proc.returncode == 0, proc.stderr
    files = sorted(tmp_path.glob("f_*.png"))
    assert [f.name for f in files] == [f"f_{i:03d}.png" for i in range(4)]  # ceil(0.5 * 8) frames
    for i, f in enumerate(files):
        image = np.asarray(Image.open(f))[..., :3].astype(float)
        assert np.abs(image - gradient(32, 16, i / 8)).max() <= 1.0  # 8-bit rounding


def test_gif_with_jobs_equals_gif_in_one_process(tmp_path):
    args = ["render", GRADIENT, "--duration", "0.5", "--fps", "10", "--size", "32x16"]
    assert shaderlab(*args, "-o", str(tmp_path / "one.gif")).returncode == 0
    proc = shaderlab(*args, "-o", str(tmp_path / "two.gif"), "--jobs", "3")
    assert proc.returncode == 0, proc.stderr

    def frames(path):
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(path))]

    one, two = frames(tmp_path / "one.gif"), frames(tmp_path / "two.gif")
    assert len(one) == len(two) == 5
    assert all(np.array_equal(a, b) for a, b in zip(one, two, strict=False))
    for i, frame in enumerate(one):  # GIF: 255-colour palette per frame, so a few levels of error
        assert np.abs(frame - gradient(32, 16, i / 10)).mean() < 3.0


def test_stateful_scene_renders_in_order_even_with_jobs(tmp_path):
    out = tmp_path / "feedback.webp"
    proc = shaderlab(
        "render",
        "feedback",
        "--duration",
        "0.5",
        "--fps",
        "10",
        "--jobs",
        "2",
        "--set",
        "increment=0.1",
        "-o",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "rendering its frames in order" in proc.stderr
    frames = [np.asarray(f.convert("RGB")).astype(int) for f in ImageSequence.Iterator(Image.open(out))]
    assert len(frames) == 5
    for i, frame in enumerate(frames):  # lossless WebP
        assert np.all(np.abs(frame - round(255 * 0.1 * (i + 1))) <= 1), i


def test_mp4_frames_are_fed_to_ffmpeg_off_the_render_thread(tmp_path, monkeypatch):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="needs the `video` extra")
    import shaderlab
    from shaderlab.jobs.render import render_to
    from shaderlab.outputs.files import parse_output

    threads = []
    real = imageio_ffmpeg.write_frames

    def recording(*args, **kwargs):
        frames = real(*args, **kwargs)

        def wrapper():
            frames.send(None)  # start ffmpeg, as the caller's first send(None) starts this wrapper
            while True:
                try:
                    item = yield
                except GeneratorExit:
                    frames.close()
                    return
                threads.append(threading.current_thread())
                frames.send(item)

        return wrapper()

    monkeypatch.setattr(imageio_ffmpeg, "write_frames", recording)
    with shaderlab.open(GRADIENT, size=(16, 16)) as lab:
        render_to(lab, parse_output(str(tmp_path / "c.mp4")), frames=3)
    assert len(threads) == 3 and all(t is not threading.main_thread() for t in threads)
    assert (tmp_path / "c.mp4").stat().st_size > 0


def test_duration_and_frames_conflict():
    proc = shaderlab("render", GRADIENT, "--duration", "1", "--frames", "3", "-o", "x.gif")
    assert proc.returncode == 2 and "not both" in proc.stderr
    proc = shaderlab("render", GRADIENT, "--jobs", "0", "-o", "x.gif")
    assert proc.returncode == 2 and "must be greater than 0" in proc.stderr
