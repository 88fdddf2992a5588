"""The bad-input corpus: every case in tests/bad_inputs/ gives its message first and its exit code.

Each case is a folder with the files of a small project and `case.toml`:
`args` (the command line after `shaderlab`, run inside a copy of the folder),
`code` (the exit code) and `message` (a fragment the first line of stderr must
contain; empty for cases that must succeed).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import shaderlab

CORPUS = Path(__file__).resolve().parent.parent / "bad_inputs"
CASES = sorted(p.name for p in CORPUS.iterdir() if (p / "case.toml").is_file())


def test_corpus_is_large_enough():
    assert len(CASES) >= 40


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("name", CASES)
def test_bad_input(tmp_path, name):
    case = tomllib.loads((CORPUS / name / "case.toml").read_text("utf-8"))
    if case.get("min_gl") and shaderlab.headless().version_code < case["min_gl"]:
        version = f"{case['min_gl'] // 100}.{case['min_gl'] // 10 % 10}"
        pytest.skip(f"needs OpenGL {version}: this case depends on the driver's behaviour there")
    work = tmp_path / "work"
    shutil.copytree(CORPUS / name, work)
    (work / "case.toml").unlink()
    before = _snapshot(work)
    env = dict(os.environ, PYTHONIOENCODING="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "shaderlab", *case["args"]], cwd=work, capture_output=True, timeout=120, env=env
    )
    stderr = proc.stderr.decode("utf-8")
    assert proc.returncode == case["code"], stderr
    assert "Traceback" not in stderr
    after = _snapshot(work)
    # shaderlab never writes into its inputs; a failed command writes nothing at all.
    assert {k: v for k, v in after.items() if k in before} == before
    new_files = sorted(set(after) - set(before))
    if case["code"] == 0:
        assert new_files == [case["args"][case["args"].index("-o") + 1]]
    else:
        first_line = stderr.splitlines()[0] if stderr else ""
        assert case["message"] in first_line, stderr
        assert new_files == []
