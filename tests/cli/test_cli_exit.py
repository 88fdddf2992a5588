"""How the `shaderlab` program ends after a render: at once, yet with the atexit handlers run, the
output flushed and any other thread's work finished (the file a test's own thread writes)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from PIL import Image

REPO = Path(__file__).resolve().parents[2]
GRADIENT = REPO / "tests" / "scenes" / "core" / "gradient.glsl"


def _program(tmp_path: Path, before: str) -> subprocess.CompletedProcess[str]:
    code = (
        "import atexit, sys, threading, time\n"
        "from shaderlab.cli import run\n"
        f"{before}\n"
        f"sys.argv = ['shaderlab', 'render', {str(GRADIENT)!r}, '--size', '8x6', '-o', {str(tmp_path / 'a.png')!r}]\n"
        "run()\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)


def test_a_render_ends_with_its_atexit_handlers_run_and_its_output_flushed(tmp_path):
    proc = _program(tmp_path, "atexit.register(lambda: print('handler ran'))\nprint('unflushed', end='')")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "unflushedhandler ran\n"
    assert "wrote" in proc.stderr
    assert Image.open(tmp_path / "a.png").size == (8, 6)


def test_another_thread_still_running_is_waited_for(tmp_path):
    late = tmp_path / "late.txt"
    worker = f"threading.Thread(target=lambda: (time.sleep(0.5), open({str(late)!r}, 'w').write('done'))).start()"
    proc = _program(tmp_path, worker)
    assert proc.returncode == 0, proc.stderr
    assert late.read_text() == "done"


def test_a_render_started_with_standard_output_closed_writes_its_file(tmp_path):
    """`shaderlab render ... >&-`: Python then has no sys.stdout; the render still writes and says so
    on standard error, exit code 0, no traceback."""
    out = tmp_path / "closed.png"
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", "render", str(GRADIENT), "--size", "8x6", "-o", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
        timeout=120,
        pass_fds=(),
        preexec_fn=lambda: os.close(1),
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "wrote" in proc.stderr and Image.open(out).size == (8, 6)
