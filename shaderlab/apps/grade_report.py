"""The grades of `shaderlab grade` as a table (`grades.csv`) and a page (`index.html`).

The CSV has one row per submission: `submission`, `status`, `points`, `max_points`, then per check
`CHECK_psnr` (dB; `inf` for an identical image), `CHECK_ssim` (empty below 11x11 pixels) and
`CHECK_points`, then `error`. The page shows, per check, the reference's image, each submission's
and the difference |reference - submission| x 4, as files beside it.
"""

from __future__ import annotations

import csv
import html
import io
import math
from pathlib import Path
from typing import Any

from ..base.files import atomic_write

__all__ = ["csv_columns", "write_csv", "write_html"]


def csv_columns(checks: list[Any]) -> list[str]:
    per_check = [f"{c.name}_{what}" for c in checks for what in ("psnr", "ssim", "points")]
    return ["submission", "status", "points", "max_points", *per_check, "error"]


def _value(number: float | None, digits: int) -> str:
    if number is None:
        return ""
    return "inf" if math.isinf(number) else f"{number:.{digits}f}"


def write_csv(path: Path, grades: list[Any], checks: list[Any]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(csv_columns(checks))
    for g in grades:
        row = [g.submission, g.status, f"{g.points:g}", f"{g.max_points:g}"]
        for check in checks:
            m = g.measures.get(check.name)
            if m is None:
                row += ["", "", "0"]
            else:
                row += [_value(m.psnr, 2), _value(m.ssim, 4), f"{check.points if m.passed else 0:g}"]
        writer.writerow([*row, g.error])
    text = buffer.getvalue()
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


STYLE = """
body { font-family: sans-serif; margin: 1.5em; }
table { border-collapse: collapse; }
td, th { border: 1px solid #ccc; padding: 4px 8px; vertical-align: top; text-align: left; }
img { image-rendering: pixelated; width: 96px; display: block; }
.ok { color: #060; } .failed, .compile_error, .timeout, .empty { color: #a00; }
figure { display: inline-block; margin: 0 4px; font-size: small; }
pre { white-space: pre-wrap; max-width: 40em; font-size: small; margin: 0; }
"""


def _figure(src: str, caption: str) -> str:
    esc = html.escape
    return f'<figure><img src="{esc(src)}" alt="{esc(caption)}"><figcaption>{esc(caption)}</figcaption></figure>'


def _measure_cell(g: Any, check: Any) -> str:
    m = g.measures.get(check.name)
    if m is None:
        return "<td>—</td>"
    numbers = f"PSNR {_value(m.psnr, 2)} dB" + (f", SSIM {_value(m.ssim, 4)}" if m.ssim is not None else "")
    verdict = "pass" if m.passed else "below the minimum"
    images = _figure(f"{g.images}/{check.name}.png", "submission") + _figure(
        f"{g.images}/{check.name}-diff.png", "difference x4"
    )
    return f"<td>{images}<br>{html.escape(numbers)}: {verdict}</td>"


def write_html(path: Path, grades: list[Any], checks: list[Any], reference: str) -> None:
    esc = html.escape
    head = "".join(
        f"<th>{esc(c.name)}<br><small>{c.size[0]}x{c.size[1]}, t = {c.time:g} s, {c.points:g} point(s)</small></th>"
        for c in checks
    )
    reference_row = "".join(f"<td>{_figure(f'reference/{c.name}.png', 'reference')}</td>" for c in checks)
    rows = []
    for g in grades:
        error = f"<pre>{esc(g.error)}</pre>" if g.error else ""
        cells = "".join(_measure_cell(g, c) for c in checks)
        rows.append(
            f"<tr><td><b>{esc(g.submission)}</b></td><td class='{esc(g.status)}'>{esc(g.status)}{error}</td>"
            f"<td>{g.points:g} / {g.max_points:g}</td>{cells}</tr>"
        )
    page = "\n".join(
        [
            "<!doctype html>",
            '<html lang="en"><head><meta charset="utf-8"><title>shaderlab grades</title>',
            f"<style>{STYLE}</style></head><body>",
            f"<h1>Grades against {esc(reference)}</h1>",
            f"<table><tr><th>submission</th><th>status</th><th>points</th>{head}</tr>",
            f"<tr><td><b>reference</b></td><td>{esc(reference)}</td><td></td>{reference_row}</tr>",
            *rows,
            "</table></body></html>",
            "",
        ]
    )
    atomic_write(path, lambda tmp: tmp.write_text(page, encoding="utf-8"))
