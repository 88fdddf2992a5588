"""tools/mutate.py's table stays in step with the code: every original text occurs exactly once in
its file and every mapped test exists (the run itself is slow and not part of CI; see docs/testing.md)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent


def _tool():
    spec = importlib.util.spec_from_file_location("mutate", ROOT / "tools" / "mutate.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("mutate", module)
    spec.loader.exec_module(module)
    return module


def test_every_mutation_applies_exactly_once():
    tool = _tool()
    assert len(tool.MUTATIONS) >= 40
    assert tool.check(tool.MUTATIONS, ROOT) == []


def test_every_mapped_test_exists():
    tool = _tool()
    for m in tool.MUTATIONS:
        assert m.tests, m.id
        for selection in m.tests:
            file, _, name = selection.partition("::")
            text = (ROOT / file).read_text()
            assert not name or f"def {name}(" in text, f"{m.id}: {selection} not found"


def test_a_stale_mutation_is_reported(tmp_path):
    tool = _tool()
    (tmp_path / "a.glsl").write_text("float f() { return 1.0; }\nfloat g() { return 1.0; }\n")
    stale = [
        tool.Mutation("gone", "a.glsl", "return 2.0;", "return 3.0;", ("tests",)),
        tool.Mutation("twice", "a.glsl", "return 1.0;", "return 3.0;", ("tests",)),
        tool.Mutation("missing-file", "b.glsl", "x", "y", ("tests",)),
    ]
    problems = tool.check(stale, tmp_path)
    assert len(problems) == 3
    assert "gone: original text found 0 times" in problems[0]
    assert "twice: original text found 2 times" in problems[1]
    assert "missing-file: b.glsl does not exist" in problems[2]
