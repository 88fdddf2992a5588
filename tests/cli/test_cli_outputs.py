"""Every command that writes fails the same clean way on an output it cannot write.

Two kinds of unwritable output: a read-only folder (with an old output of each command in
it, which must survive byte for byte) and a path under a regular file. Each command must
exit 2 with exactly one line on stderr, starting `error:`, no traceback, and leave the
folders as they were. A read-only folder does not stop root, so under root the commands
run without the capability that lets root write anywhere.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent
REPO = TESTS.parent

SHADER = "void mainImage(out vec4 c, in vec2 p) { c = vec4(0.25, 0.5, 0.75, 1.0); }\n"
SWEPT = "uniform float k; // @param 0.0..1.0 = 0.5\nvoid mainImage(out vec4 c, in vec2 p) { c = vec4(k); }\n"

# each writing command with OUT where its output goes, and the name of that output
WRITERS = {
    "render": (["render", "s.glsl", "--size", "8x8", "-o", "OUT/out.png"], "out.png"),
    "watch": (["watch", "s.glsl", "--size", "8x8", "-o", "OUT/out.png"], "out.png"),
    "sweep": (["sweep", "k.glsl", "--size", "8x8", "--vary", "k=0:1:2", "-o", "OUT/sweep.png"], "sweep.png"),
    "compare": (["compare", "s.glsl", "s.glsl", "--size", "8x8", "--diff", "OUT/diff.png"], "diff.png"),
    "gallery": (["gallery", "s.glsl", "--size", "8x8", "-o", "OUT/gallery"], "gallery"),
    "new": (["new", "OUT/fresh"], "fresh"),
    "import": (["import", "four_buffers.json", "-o", "OUT/imported"], "imported"),
    "export": (["export", "s.glsl", "-o", "OUT/s.json"], "s.json"),
    "live": (["live", "s.glsl", "--size", "8x8", "--frames", "1", "--screenshot", "OUT/shot.png"], "shot.png"),
}


def _snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every path under `folder` with its bytes (None for a folder), leaving out the commands' HOME."""
    paths = [p for p in sorted(folder.rglob("*")) if p.relative_to(folder).parts[0] != "home"]
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None) for p in paths}


def _drop_permission_override() -> None:
    """In the child before exec: drop CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH from the bounding set,
    so that even root obeys a folder's mode bits (PR_CAPBSET_DROP = 24; the capabilities are 1 and 2)."""
    libc = ctypes.CDLL(None, use_errno=True)
    for capability in (1, 2):
        if libc.prctl(24, capability, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


def _run(work: Path, args: list[str], code: list[str] | None = None) -> subprocess.CompletedProcess:
    """`shaderlab ARGS` (or `python -c CODE`) in `work`, as a process that a read-only folder stops."""
    command = [sys.executable, "-c", *code] if code else [sys.executable, "-m", "shaderlab", *args]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    preexec = _drop_permission_override if os.geteuid() == 0 else None
    return subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=120, env=env, preexec_fn=preexec)


@pytest.fixture
def project(tmp_path):
    """The inputs, a read-only folder `ro` holding an old output of each command, and a regular file."""
    work = tmp_path / "work"
    work.mkdir()
    (work / "s.glsl").write_text(SHADER)
    (work / "k.glsl").write_text(SWEPT)
    shutil.copy(TESTS / "shadertoy" / "four_buffers.json", work)
    readonly = work / "ro"
    readonly.mkdir()
    for _, name in WRITERS.values():
        old = readonly / name
        if "." in name:
            old.write_bytes(f"old {name}\n".encode())
        else:
            old.mkdir()
            (old / "kept.txt").write_text(f"old {name}\n")
            old.chmod(0o555)
    (work / "afile").write_text("a regular file, not a folder\n")
    readonly.chmod(0o555)
    try:
        probe = _run(work, [], ["open('ro/probe', 'w')"])
        if probe.returncode == 0:
            pytest.skip("cannot make a folder this process cannot write (root without prctl?)")
        yield work
    finally:
        for path in [readonly, *readonly.rglob("*")]:
            if path.is_dir():
                path.chmod(0o755)


@pytest.mark.parametrize("where", ["ro", "afile"])
@pytest.mark.parametrize("command", sorted(WRITERS))
def test_an_unwritable_output_fails_cleanly(project, command, where):
    args, _ = WRITERS[command]
    args = [a.replace("OUT", where) for a in args]
    before = _snapshot(project)
    proc = _run(project, args)
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(lines) == 1 and lines[0].startswith("error:"), proc.stderr
    assert where in lines[0]  # the message names the path it could not write
    # the old outputs are kept byte for byte, and nothing new is left behind
    assert _snapshot(project) == before


def test_a_writable_output_works_for_the_same_commands(project):
    """The same command lines with a writable folder succeed: the failures above are the folders'."""
    (project / "rw").mkdir()
    for command in ("render", "export", "new"):
        args = [a.replace("OUT", "rw") for a in WRITERS[command][0]]
        proc = _run(project, args)
        assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (project / "rw").iterdir()) == ["fresh", "out.png", "s.json"]
