"""The pixel inspector's words: the channels a view can show and one probed texel as a line of text."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["CHANNELS", "format_probe"]

CHANNELS = ("rgb", "r", "g", "b", "a")


def format_probe(probe: dict[str, Any]) -> str:
    where = f"({probe['x']}, {probe['y']}" + (f", {probe['z']})" if probe["z"] is not None else ")")
    values = ", ".join(_number(v) for v in probe["value"])
    back = " back" if probe["back"] else ""
    return f"{probe['target']}{back} {where} {probe['format']}: ({values}), written by {probe['written_by']}"


def _number(v: float) -> str:
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "Inf" if v > 0 else "-Inf"
    return f"{v:.6g}"
