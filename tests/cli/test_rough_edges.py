"""Rough edges found when shaderlab was tried as a new user would, each through the command line.

Expected pixels come from the scenes' definitions: `feedback` adds 0.125 a frame to a float
buffer and shows it; `tests/scenes/live/trail.toml` keeps a loaded image unchanged (fade 1).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
LIVE = HERE / "scenes" / "live"
CMD = [sys.executable, "-m", "shaderlab"]


def run(*args, cwd=None, timeout=120):
    return subprocess.run(CMD + [str(a) for a in args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def feedback_level(frame: int) -> int:
    """The `feedback` screen after `frame` + 1 frames: (frame + 1) increments of 0.125, 8-bit."""
    return round(255 * min(1.0, 0.125 * (frame + 1)))


def watch_once(tmp_path, output: str, *extra) -> subprocess.CompletedProcess:
    """Start `watch`, wait for its first 'wrote' line, stop it; return stderr as a CompletedProcess."""
    proc = subprocess.Popen(
        CMD + ["watch", "feedback", "-o", output, "--frames", "3", *extra],
        cwd=tmp_path,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines = []
    deadline = time.monotonic() + 60  # hang guard, not a measurement
    assert proc.stderr is not None
    try:
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            if line.startswith("wrote") or "Traceback" in line or line.startswith("error"):
                break
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    return subprocess.CompletedProcess(proc.args, proc.returncode, "", "".join(lines))


@pytest.mark.parametrize("output", ["x.gif", "x.webp", "x.apng"])
def test_watch_writes_animations(tmp_path, output):
    result = watch_once(tmp_path, output)
    assert "Traceback" not in result.stderr and "wrote x" in result.stderr, result.stderr
    with Image.open(tmp_path / output) as im:
        assert im.n_frames == 3
        levels = []
        for i in range(3):
            im.seek(i)
            levels.append(np.asarray(im.convert("RGB")).astype(int)[0, 0, 0])
    assert [abs(level - feedback_level(i)) <= 2 for i, level in enumerate(levels)] == [True] * 3


def test_watch_writes_a_sequence_into_a_new_folder(tmp_path):
    result = watch_once(tmp_path, "frames/%04d.png")
    assert re.search(r"wrote frames/0000\.png \.\. 0002\.png \(32x32, 3 frames\)", result.stderr), result.stderr
    assert not (tmp_path / "frames" / "%04d.png").exists()
    for i in range(3):
        image = np.asarray(Image.open(tmp_path / "frames" / f"{i:04d}.png")).astype(int)
        assert np.all(np.abs(image[..., :3] - feedback_level(i)) <= 1)


def test_watch_writes_mp4(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="MP4 needs the `video` extra")
    result = watch_once(tmp_path, "x.mp4")
    assert "Traceback" not in result.stderr and "wrote x.mp4" in result.stderr, result.stderr
    reader = imageio_ffmpeg.read_frames(str(tmp_path / "x.mp4"))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == (32, 32) and len(frames) == 3


def test_watch_restarts_feedback_on_every_render(tmp_path):
    """Two renders of a stateful scene give the same picture (each starts from empty buffers)."""
    scene_dir = tmp_path / "s"
    scene_dir.mkdir()
    (scene_dir / "f.toml").write_text((HERE.parent / "scenes" / "feedback.toml").read_text())  # programs: search path
    proc = subprocess.Popen(
        CMD + ["watch", str(scene_dir / "f.toml"), "-o", "w.png"], cwd=tmp_path, stderr=subprocess.PIPE, text=True
    )
    assert proc.stderr is not None
    try:
        wrote = 0
        deadline = time.monotonic() + 60
        while wrote < 2 and time.monotonic() < deadline:
            line = proc.stderr.readline()
            if line.startswith("wrote"):
                wrote += 1
                image = np.asarray(Image.open(tmp_path / "w.png")).astype(int)
                assert np.all(np.abs(image[..., :3] - feedback_level(3)) <= 1)  # frames = 4, from zero
                if wrote == 1:
                    (scene_dir / "f.toml").write_text((scene_dir / "f.toml").read_text() + "\n# touched\n")
        assert wrote == 2
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_list_into_a_closed_pipe_ends_quietly():
    proc = subprocess.Popen(CMD + ["list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # like `| head -0`: the reader is gone before anything is written
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert proc.returncode in (0, 141)


def test_list_into_head_prints_its_lines_only():
    proc = subprocess.run(
        f"{sys.executable} -m shaderlab list | head -2", shell=True, capture_output=True, text=True, timeout=60
    )
    assert len(proc.stdout.splitlines()) == 2 and "Error" not in proc.stderr


def test_a_png_loads_into_a_half_float_ping_pong_target(tmp_path):
    rng = np.random.default_rng(3)
    picture = rng.integers(0, 256, (8, 16, 4), dtype=np.uint8)
    picture[..., 3] = 255
    Image.fromarray(picture, "RGBA").save(tmp_path / "img.png")
    out = tmp_path / "out.png"
    proc = run("render", LIVE / "trail.toml", "--texture", f"trail={tmp_path / 'img.png'}", "--frames", "3", "-o", out)
    assert proc.returncode == 0, proc.stderr
    # fade = 1: the buffer keeps the image (k/255 survives float16 and the way back to 8 bits)
    assert np.array_equal(np.asarray(Image.open(out))[..., :3], picture[..., :3])


def test_a_sequence_creates_its_folder(tmp_path):
    proc = run("render", "feedback", "--frames", "3", "-o", "new/deeper/%04d.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (tmp_path / "new" / "deeper").iterdir()) == ["0000.png", "0001.png", "0002.png"]


def gif_delays(path: Path) -> list[int]:
    with Image.open(path) as im:
        delays = []
        for i in range(im.n_frames):
            im.seek(i)
            delays.append(im.info["duration"])
    return delays


def test_gif_delays_are_at_least_20_ms_and_say_so(tmp_path):
    proc = run("render", "feedback", "--frames", "6", "--fps", "60", "-o", "fast.gif", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert gif_delays(tmp_path / "fast.gif") == [20] * 6  # 16.7 ms would play at 100 ms in browsers
    assert "at least 20 ms" in proc.stderr and "50 fps" in proc.stderr
    proc = run("render", "feedback", "--frames", "6", "--fps", "30", "-o", "real.gif", cwd=tmp_path)
    delays = gif_delays(tmp_path / "real.gif")
    assert "at least 20 ms" not in proc.stderr
    assert set(delays) <= {30, 40} and sum(delays) == 200  # 6 frames at 30 fps = 200 ms, in centiseconds


def test_writing_commands_say_what_they_wrote(tmp_path):
    proc = run("render", "feedback", cwd=tmp_path)
    assert proc.returncode == 0 and (tmp_path / "out.png").is_file()
    assert re.search(r"^wrote out\.png \(32x32, the last of 4 frames, [\d.]+ KiB\)$", proc.stderr, re.M), proc.stderr
    proc = run("render", "feedback", "--frames", "5", "-o", "a.gif", cwd=tmp_path)
    assert re.search(r"wrote a\.gif \(32x32, 5 frames, [\d.]+ KiB\)", proc.stderr)
    proc = run("render", "feedback", "--size", "20x10", "-o", "q.png", "-q", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "" and (tmp_path / "q.png").is_file()
    proc = run("render", "feedback", "--target", "accum", "-o", "a.npy", cwd=tmp_path)
    assert re.search(r"wrote a\.npy \(32x32, ", proc.stderr)


def test_no_display_gives_one_message_without_glfw_warnings(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run(
        CMD + ["live", "feedback", "--frames", "1"], capture_output=True, text=True, timeout=60, env=env
    )
    assert proc.returncode == 1
    assert proc.stderr.startswith("error: cannot open a window"), proc.stderr
    assert "GLFWError" not in proc.stderr and "warn" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_replay_of_a_bad_session_file_is_one_message(tmp_path):
    (tmp_path / "s.toml").write_text("clock = [0.0, 1.0]\n")
    proc = run("render", "feedback", "--replay", tmp_path / "s.toml", "-o", tmp_path / "x.png")
    assert proc.returncode == 2 and proc.stderr.startswith("error: --replay") and "Traceback" not in proc.stderr


def test_bench_passes_lists_every_per_frame_pass(tmp_path):
    import json

    proc = run("bench", "volumetric_clouds", "--size", "32x18", "--frames", "3", "--warmup", "1", "--passes", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    info = run("info", "volumetric_clouds").stdout
    # The `once` bakes are not listed, nor the passes that only_if leaves out (march_mode 0's and 2's).
    every_frame = [
        int(m.group(1))
        for m in re.finditer(r"^\s+(\d+)\. .*\(every-frame(?:, only if march_mode = ([\d or]+))?\)$", info, re.M)
        if m.group(2) is None or "1" in m.group(2).split(" or ")
    ]
    assert len(every_frame) == 4  # the span pass, the half-resolution march, upsample and sky, tone map
    assert [row["index"] for row in result["passes"]] == every_frame
    assert all(row["median_ms"] > 0 for row in result["passes"])
    assert sum(row["share"] for row in result["passes"]) == pytest.approx(1.0)
    proc = run("bench", "feedback", "--frames", "3", "--passes")
    assert re.search(r"^1\. fullscreen feedback\.frag\.glsl\s+accum\s+[\d.]+\s+[\d.]+%$", proc.stdout, re.M), (
        proc.stdout
    )


def test_lab_reset_clears_feedback_and_bakes_again(tmp_path, ctx):
    """A `once` bake writes 0.5 into a feedback buffer that a per-frame pass raises by 0.125: after
    reset() the bake runs again, so the first frame is 0.625 as on the very first run (not 0.125)."""
    import shaderlab

    (tmp_path / "bake.frag.glsl").write_text("void main() { fragColor = vec4(0.5); }\n")
    (tmp_path / "add.frag.glsl").write_text(
        "void main() { fragColor = texelFetch(acc, ivec2(gl_FragCoord.xy), 0) + 0.125; }\n"
    )
    (tmp_path / "s.toml").write_text(
        'title = "s"\nsize = [4, 4]\n[[targets]]\nname = "acc"\nformat = "rgba32f"\nping_pong = true\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "bake.frag.glsl"\nwrites = "acc"\nwhen = "once"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "add.frag.glsl"\nreads = ["acc"]\nwrites = "acc"\n'
    )
    with shaderlab.open(tmp_path / "s.toml", ctx=ctx) as lab:
        lab.step(3)
        assert lab.read("acc")[0, 0, 0] == pytest.approx(0.5 + 3 * 0.125)
        lab.reset().step()
        assert lab.frame == 1 and lab.read("acc")[0, 0, 0] == pytest.approx(0.625)
