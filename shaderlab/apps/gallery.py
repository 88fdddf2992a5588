"""`shaderlab gallery`: every scene and preset rendered to PNG, with a Markdown and an HTML index.

Each entry shows the image, the scene's title, description and parameters (the
preset's values where they differ from the defaults). Images are written at
`--size`, or at the scene's own size scaled down to at most `max_width` pixels
wide, so the committed docs pictures stay small. A scene that fails is listed
with its error and the others still render; the command then exits 1.
"""

from __future__ import annotations

import html
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ..base.errors import ShaderlabError
from ..jobs.cells import lab_files

if TYPE_CHECKING:
    from ..jobs.farm import Farm

__all__ = ["Entry", "gallery_size", "build_gallery", "write_index", "table_cell"]


@dataclass
class Entry:
    scene: Any  # the Scene, or None when it failed to load
    name: str  # scene name (file stem)
    preset: str | None = None
    image: str | None = None  # file name inside the gallery folder
    params: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    page: str | None = None  # the live WebGL2 page (`--web`), a file name inside the gallery folder
    page_error: str | None = None  # why the scene has no page (what WebGL2 cannot run)

    @property
    def heading(self) -> str:
        title = self.scene.title if self.scene is not None else self.name
        return f"{title} — preset {self.preset}" if self.preset else title


def gallery_size(scene_size: tuple[int, int], size: tuple[int, int] | None, max_width: int) -> tuple[int, int]:
    """`size` when given, else the scene's size scaled (aspect kept) to at most max_width wide."""
    if size:
        return size
    w, h = scene_size
    if w <= max_width:
        return w, h
    return max_width, max(1, round(h * max_width / w))


def build_gallery(
    out_dir: Path,
    scenes: list[str] | None = None,
    *,
    size: tuple[int, int] | None = None,
    time: float = 0.0,
    max_width: int = 256,
    presets: bool = True,
    include_dirs: tuple[str, ...] = (),
    progress: bool | None = None,
    ctx: Any = None,
    warmup: int = 0,
    farm: Farm | None = None,
    web: bool = False,
) -> list[Entry]:
    """Render every scene (or the named ones) and each of its presets into out_dir; write the indexes.

    `warmup`: frames each entry runs before the scene's `frames`; `farm` (a `shaderlab._farm.Farm`):
    the entries render on Ray workers after every program compiled here. `web`: each entry also
    gets a self-contained WebGL2 page (`shaderlab.export_html`), linked from the indexes."""
    from ..jobs.progress import Progress
    from ..lab.lab import Lab, headless
    from ..outputs.files import write_png
    from ..scene.loaders import find_scene, list_scenes, load_scene

    paths = [find_scene(s) for s in scenes] if scenes else list_scenes()
    ctx = ctx or headless()
    jobs: list[Entry] = []
    for path in paths:
        try:
            scene = load_scene(path, tuple(include_dirs))
        except ShaderlabError as err:
            jobs.append(Entry(None, path.stem, error=str(err)))
            continue
        for preset in [None, *scene.presets] if presets else [None]:
            jobs.append(Entry(scene, path.stem, preset, params=scene.param_values(preset)))
    if farm is not None:
        _farm_gallery(farm, out_dir, jobs, size, time, max_width, include_dirs, ctx, warmup)
        if web:
            _web_pages(out_dir, jobs, size, max_width, include_dirs)
        write_index(out_dir, jobs)
        return jobs
    bar = Progress(len(jobs), "gallery", progress)
    for k, entry in enumerate(jobs, 1):
        if entry.error is None:
            scene = entry.scene
            name = entry.name + (f"--{entry.preset}" if entry.preset else "")
            try:
                with Lab(
                    scene,
                    size=gallery_size(scene.size, size, max_width),
                    time=time,
                    preset=entry.preset,
                    include_dirs=include_dirs,
                    ctx=ctx,
                ) as lab:
                    write_png(out_dir / f"{name}.png", lab.step(scene.frames + warmup).read("screen", "uint8"))
                entry.image = f"{name}.png"
            except ShaderlabError as err:
                entry.error = str(err)
        if entry.error:
            print(f"error: {entry.name}: {entry.error.splitlines()[0]}", file=sys.stderr)
        bar.update(k)
    if web:
        _web_pages(out_dir, jobs, size, max_width, include_dirs)
    write_index(out_dir, jobs)
    return jobs


def _web_pages(
    out_dir: Path, jobs: list[Entry], size: tuple[int, int] | None, max_width: int, include_dirs: tuple[str, ...]
) -> None:
    """A live page beside each rendered entry; a scene WebGL2 cannot run keeps its picture alone."""
    from .web import export_html

    for entry in jobs:
        if entry.error is not None:
            continue
        name = entry.name + (f"--{entry.preset}" if entry.preset else "")
        try:
            export_html(
                entry.scene,
                out_dir / f"{name}.html",
                size=gallery_size(entry.scene.size, size, max_width),
                preset=entry.preset,
                include_dirs=tuple(include_dirs),
            )
            entry.page = f"{name}.html"
        except ShaderlabError as err:
            entry.page_error = str(err).splitlines()[0]
            print(f"note: {entry.name}: no web page: {entry.page_error}", file=sys.stderr)


def _farm_gallery(
    farm: Farm,
    out_dir: Path,
    jobs: list[Entry],
    size: tuple[int, int] | None,
    time: float,
    max_width: int,
    include_dirs: tuple[str, ...],
    ctx: Any,
    warmup: int,
) -> None:
    """Compile every entry here (a failing one is listed with its error, as locally), render the rest
    on the farm, write each image as it arrives (in order)."""
    from ..lab.lab import Lab
    from ..lab.options import RenderOptions
    from ..outputs.files import write_png

    todo, files = [], set()
    for entry in jobs:
        if entry.error is not None:
            continue
        options = RenderOptions(
            size=gallery_size(entry.scene.size, size, max_width),
            time=time,
            preset=entry.preset,
            include_dirs=include_dirs,
        )
        try:
            with Lab(entry.scene, options, ctx=ctx, watch=False) as lab:
                files |= lab_files(lab)
        except ShaderlabError as err:
            entry.error = str(err)
            print(f"error: {entry.name}: {entry.error.splitlines()[0]}", file=sys.stderr)
            continue
        todo.append((entry, dict(scene=entry.scene, options=options, frames=entry.scene.frames + warmup)))
    for k, result in farm.entries([item for _, item in todo], files):
        entry = todo[k][0]
        if isinstance(result, str):
            entry.error = result
            print(f"error: {entry.name}: {result.splitlines()[0]}", file=sys.stderr)
            continue
        name = entry.name + (f"--{entry.preset}" if entry.preset else "")
        write_png(out_dir / f"{name}.png", result)
        entry.image = f"{name}.png"


def _param_rows(entry: Entry) -> list[tuple[str, str, str, str, str]]:
    """(name, type, value, range, doc) per parameter; value is the entry's (its preset's) value."""
    rows = []
    for name, p in entry.scene.params.items():
        rng = f"{p.range[0]:g} … {p.range[1]:g}" if p.range else ""
        value = p.format(entry.params.get(name, p.default))
        rows.append((name, p.type, value, rng, p.doc))
    return rows


def _description(entry: Entry) -> str:
    return " ".join(entry.scene.description.split()) if entry.scene is not None else ""


def table_cell(text: str) -> str:
    """Text as one cell of a Markdown table: a pipe escaped (`|x|` stays `|x|` when rendered, code
    spans included), line breaks as spaces."""
    return " ".join(str(text).split()).replace("|", "\\|")


def write_index(out_dir: Path, entries: list[Entry]) -> None:
    from ..base.files import atomic_write

    md = [
        "# shaderlab gallery",
        "",
        "Every scene and preset, rendered by `shaderlab gallery`. Parameters show the values used for each picture.",
        "",
    ]
    for e in entries:
        md.append(f"## {e.heading}")
        md.append("")
        if e.error:
            md += [f"Failed: `{e.error.splitlines()[0]}`", ""]
            continue
        md.append(f"![{e.heading}]({e.image})")
        md.append("")
        if e.page:
            md += [f"[Live page (WebGL2)]({e.page})", ""]
        if _description(e):
            md += [_description(e), ""]
        md.append(f"`shaderlab render {e.name}" + (f" --preset {e.preset}" if e.preset else "") + "`")
        md.append("")
        rows = _param_rows(e)
        if rows:
            md += ["| parameter | type | value | range | what it changes |", "|---|---|---|---|---|"]
            md += ["| " + " | ".join(map(table_cell, (f"`{n}`", t, v, r, d))) + " |" for n, t, v, r, d in rows]
            md.append("")
    text = "\n".join(md)
    atomic_write(out_dir / "index.md", lambda tmp: tmp.write_text(text, encoding="utf-8"))

    esc = html.escape
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8"><title>shaderlab gallery</title>',
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
        "section{display:inline-block;vertical-align:top;width:330px;margin:0 1em 2em 0}"
        "img{max-width:320px;image-rendering:pixelated;border:1px solid #ccc}"
        "table{border-collapse:collapse;font-size:12px}td,th{border-top:1px solid #ddd;padding:2px 4px;"
        "text-align:left;vertical-align:top}code{font-size:12px}.err{color:#a00}</style></head><body>",
        "<h1>shaderlab gallery</h1>",
    ]
    for e in entries:
        parts.append(f"<section><h2>{esc(e.heading)}</h2>")
        if e.error:
            parts.append(f'<p class="err">Failed: {esc(e.error.splitlines()[0])}</p></section>')
            continue
        parts.append(f'<img src="{esc(cast(str, e.image))}" alt="{esc(e.heading)}">')
        if e.page:
            parts.append(f'<p><a href="{esc(e.page)}">Live page (WebGL2)</a></p>')
        if _description(e):
            parts.append(f"<p>{esc(_description(e))}</p>")
        cmd = f"shaderlab render {e.name}" + (f" --preset {e.preset}" if e.preset else "")
        parts.append(f"<p><code>{esc(cmd)}</code></p>")
        rows = _param_rows(e)
        if rows:
            parts.append("<table><tr><th>parameter</th><th>value</th><th>range</th><th>what it changes</th></tr>")
            parts += [
                f"<tr><td><code>{esc(n)}</code> <small>{esc(t)}</small></td><td>{esc(v)}</td>"
                f"<td>{esc(r)}</td><td>{esc(d)}</td></tr>"
                for n, t, v, r, d in rows
            ]
            parts.append("</table>")
        parts.append("</section>")
    parts.append("</body></html>")
    page = "\n".join(parts)
    atomic_write(out_dir / "index.html", lambda tmp: tmp.write_text(page, encoding="utf-8"))
