"""Long sessions and lost output: reload soak with GL-object and memory accounting, vanishing files,
interrupted renders, --timeout, and no writes into sources."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from PIL import Image

import shaderlab

HERE = Path(__file__).resolve().parent.parent
GRADIENT = HERE / "scenes" / "core" / "gradient.glsl"
FACTORIES = (
    "program",
    "compute_shader",
    "texture",
    "texture3d",
    "framebuffer",
    "depth_renderbuffer",
    "renderbuffer",
    "buffer",
    "vertex_array",
)

SCENE = """title = "soak"
size = [{w}, 8]
[params.level]
default = {level}
[[targets]]
name = "history"
ping_pong = true
format = "rgba16f"
[[passes]]
kind = "fullscreen"
program = "main.glsl"
reads = ["history"]
writes = "history"
[[passes]]
kind = "fullscreen"
program = "show.glsl"
reads = ["history"]
"""
MAIN = (
    '#include "colour.glsl"\nvoid main() {{ fragColor = mix(texture(history, vUV), '
    "vec4(colour() * {scale}, level, 1.0), 0.5); }}\n"
)
COLOUR = "vec2 colour() {{ return vec2({r}, 0.5); }}\n"
SHOW = "void main() { fragColor = texture(history, vUV); }\n"


class GLObjects:
    """Counts the live moderngl objects created through a context (released ones do not count)."""

    def __init__(self, ctx, monkeypatch):
        self.created = []
        for name in FACTORIES:
            original = getattr(ctx, name)

            def factory(*args, _original=original, **kwargs):
                obj = _original(*args, **kwargs)
                self.created.append(obj)
                return obj

            monkeypatch.setattr(ctx, name, factory)

    @property
    def live(self) -> int:
        return sum(type(o.mglo).__name__ != "InvalidObject" for o in self.created)


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS")


def write(path: Path, text: str) -> None:
    path.write_text(text)


def test_reload_soak_keeps_gl_objects_and_memory_flat(ctx, tmp_path, monkeypatch):
    write(tmp_path / "scene.toml", SCENE.format(w=8, level=0.0))
    write(tmp_path / "main.glsl", MAIN.format(scale="1.0"))
    write(tmp_path / "colour.glsl", COLOUR.format(r="1.0"))
    write(tmp_path / "show.glsl", SHOW)
    objects = GLObjects(ctx, monkeypatch)
    logs: list[str] = []
    session = shaderlab.open(tmp_path / "scene.toml", ctx=ctx, strict=False, log=logs.append)
    render = lambda: session.draw(shaderlab.FrameInputs())  # noqa: E731
    render()
    baseline = objects.live
    versions = {
        "main.glsl": [MAIN.format(scale="0.5"), MAIN.format(scale="0.5 +"), MAIN.format(scale="0.25")],
        "colour.glsl": [COLOUR.format(r="0.2"), COLOUR.format(r="oops"), COLOUR.format(r="0.7")],
        "scene.toml": [
            SCENE.format(w=8, level=0.5),
            SCENE.format(w=8, level=0.5).replace("[[passes]]", "[[pass]]", 1),
            SCENE.format(w=8, level=0.25),
        ],
    }
    rss_start = None
    broken: dict[str, bool] = {}
    for cycle in range(500):
        name = ("main.glsl", "colour.glsl", "scene.toml")[cycle % 3]
        text = versions[name][(cycle // 3) % 3]
        write(tmp_path / name, text + f"// cycle {cycle}\n" if name != "scene.toml" else text + f"# {cycle}\n")
        assert session.poll(), f"cycle {cycle}: change to {name} not seen"
        render()
        assert objects.live == baseline, f"cycle {cycle} ({name}): {objects.live} live GL objects, {baseline} before"
        broken[name] = (cycle // 3) % 3 == 1
        # An error is shown while any file is broken, and names the file when only one is
        # (a syntax error in one file can hide the errors of another in the same program).
        bad = [n for n, b in broken.items() if b]
        assert bool(session.errors) == bool(bad), (cycle, session.errors)
        if len(bad) == 1:
            assert any(bad[0] in e for e in session.errors), (cycle, session.errors)
        if cycle == 30:
            rss_start = rss_bytes()
    for frame in range(5000):
        session.draw(shaderlab.FrameInputs(time=frame / 60, frame=frame))
    session.read()
    assert objects.live == baseline
    growth = rss_bytes() - rss_start
    assert growth < 10 * 2**20, f"resident memory grew by {growth / 2**20:.1f} MiB"
    session.close()
    assert objects.live == 0


def test_deleted_file_keeps_last_good_state_and_returns(ctx, tmp_path):
    write(tmp_path / "scene.toml", SCENE.format(w=8, level=0.0))
    write(tmp_path / "main.glsl", MAIN.format(scale="1.0"))
    write(tmp_path / "colour.glsl", COLOUR.format(r="1.0"))
    write(tmp_path / "show.glsl", SHOW)
    logs: list[str] = []
    session = shaderlab.open(tmp_path / "scene.toml", ctx=ctx, strict=False, log=logs.append)
    for _ in range(8):
        session.draw(shaderlab.FrameInputs())
    before = session.read()
    (tmp_path / "colour.glsl").unlink()
    assert session.poll() == set()
    assert any("colour.glsl is missing; keeping the last good version" in m for m in logs)
    assert session.errors == []
    write(tmp_path / "colour.glsl", COLOUR.format(r="0.0"))
    assert session.poll() == {(tmp_path / "colour.glsl").resolve()}
    for _ in range(8):
        session.draw(shaderlab.FrameInputs())
    after = session.read()
    assert before[4, 4, 0] > 200 and after[4, 4, 0] < 10  # red came from colour(): 1.0, then 0.0
    # An editor that saves by writing a temporary file and renaming it: seen exactly once.
    tmp = tmp_path / ".colour.glsl.swp"
    write(tmp, COLOUR.format(r="0.5"))
    os.replace(tmp, tmp_path / "colour.glsl")
    assert session.poll() == {(tmp_path / "colour.glsl").resolve()}
    assert session.poll() == set()
    session.close()


def test_interrupted_sequence_keeps_earlier_frames(tmp_path):
    """Ctrl-C in the middle of a sequence: frames 0..K-1 are complete PNGs, nothing partial is left."""
    out = tmp_path / "frames"
    out.mkdir()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "shaderlab",
            "render",
            str(GRADIENT),
            "--size",
            "512x512",
            "--frames",
            "100000",
            "-o",
            str(out / "f%05d.png"),
        ],
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: a shell's background job (a CI script's, say) passes SIGINT on ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 60
    while len(list(out.glob("f*.png"))) < 5 and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in stderr and "Traceback" not in stderr
    names = sorted(p.name for p in out.iterdir())
    k = len(names)
    assert k >= 5
    assert names == [f"f{i:05d}.png" for i in range(k)]  # no gaps, no temporaries
    for name in names:
        with Image.open(out / name) as im:
            im.load()  # a truncated file would raise here
            assert im.size == (512, 512)


# One frame of this takes minutes on llvmpipe (65,535 iterations per pixel, llvmpipe's loop limit, at
# 2048x2048): the first draw blocks inside the driver, holding the GIL, far longer than --timeout.
BUSY = """void mainImage(out vec4 c, in vec2 p) {
    float x = p.x * 1e-3;
    for (int i = 0; i < 65535; ++i) x = sin(x * 1.0001 + float(i)) * cos(x + p.y);
    c = vec4(x, 0.0, 0.0, 1.0);
}
"""


def test_timeout_ends_a_render_blocked_in_the_driver(tmp_path):
    shader, out = tmp_path / "busy.glsl", tmp_path / "out" / "long.png"
    shader.write_text(BUSY)
    out.parent.mkdir()
    # the subprocess timeout only guards against a hang; nothing here measures time
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "shaderlab",
            "render",
            str(shader),
            "--size",
            "2048x2048",
            "--frames",
            "1000",
            "--timeout",
            "1",
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1
    assert "timed out after 1 s (--timeout)" in proc.stderr and "Traceback" not in proc.stderr
    assert list(out.parent.iterdir()) == []


def test_commands_never_write_into_sources(tmp_path):
    project = tmp_path / "p"
    project.mkdir()
    write(project / "scene.toml", SCENE.format(w=8, level=0.0))
    write(project / "main.glsl", MAIN.format(scale="1.0"))
    write(project / "colour.glsl", COLOUR.format(r="1.0"))
    write(project / "show.glsl", SHOW)
    snapshot = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in project.iterdir()}
    for args in (
        ["render", "scene.toml", "-o", str(tmp_path / "o.png"), "--frames", "3"],
        ["check", "scene.toml"],
        ["info", "scene.toml"],
        ["render", "scene.toml", "--target", "history", "-o", str(tmp_path / "h.npy")],
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "shaderlab", *args], cwd=project, capture_output=True, text=True, timeout=60
        )
        assert proc.returncode == 0, proc.stderr
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in project.iterdir()} == snapshot
