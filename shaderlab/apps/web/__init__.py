"""`shaderlab export SCENE -o page.html`: a scene as one self-contained WebGL2 page.

The exporter itself lives in `shaderlab.outputs.web` (below the lab, so `Lab.to_html` can use it);
this is the command's side: the report of what was written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...outputs.web import export_html, page_data, page_html

__all__ = ["export_html", "page_data", "page_html", "export_command"]


def export_command(scene: str, output: str | Path, **options: Any) -> str:
    """Write the page; the line the command prints (the page's size)."""
    path = export_html(scene, output, **options)
    return f"wrote {path} ({path.stat().st_size / 1024:.0f} KB, one self-contained WebGL2 page)"
