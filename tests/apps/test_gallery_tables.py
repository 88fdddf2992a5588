"""The gallery's Markdown tables keep a pipe in a parameter's doc as a pipe (`\\|`), in what
`write_index` writes and in the committed docs/gallery/index.md. A row is split the way GitHub's
Markdown splits it (at pipes without a backslash) and compared with the scene file's own text."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from shaderlab import Scene
from shaderlab.apps.gallery import Entry, write_index
from shaderlab.scene.model import Param

ROOT = Path(__file__).resolve().parents[2]
DOC = "Rim light where |dot(view ray, normal)| is below this; `a|b` in code"


def cells(row: str) -> list[str]:
    """The cells of a Markdown table row, unescaped, as a GitHub-flavoured renderer reads them."""
    inner = row.strip()[1:-1]
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", inner)]


def test_pipes_in_a_doc_stay_in_their_cell(tmp_path):
    scene = Scene(
        path=tmp_path / "s.toml",
        name="s",
        title="S",
        params={"rim": Param("rim", "float", 0.5, range=(0.0, 1.0), doc=DOC)},
    )
    write_index(tmp_path, [Entry(scene=scene, name="s", image="s.png")])
    rows = [line for line in (tmp_path / "index.md").read_text().splitlines() if line.startswith("| `rim`")]
    assert len(rows) == 1
    assert cells(rows[0]) == ["`rim`", "float", "0.5", "0 … 1", DOC]


def test_the_committed_gallery_keeps_the_scene_files_pipes():
    docs = set()
    for path in sorted((ROOT / "scenes").glob("*.toml")):
        for param in tomllib.loads(path.read_text("utf-8")).get("params", {}).values():
            if isinstance(param, dict) and "|" in str(param.get("doc", "")):
                docs.add(" ".join(param["doc"].split()))
    assert docs, "no shipped scene has a pipe in a doc any more; this test needs another example"
    table = [line for line in (ROOT / "docs" / "gallery" / "index.md").read_text("utf-8").splitlines()]
    rows = [cells(line) for line in table if line.startswith("| `")]
    assert rows and all(len(row) == 5 for row in rows)
    found = {row[4] for row in rows}
    assert docs <= found, docs - found
