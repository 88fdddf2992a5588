"""`shaderlab sweep` (a contact sheet of parameter values) and `shaderlab gallery` (every scene and preset)."""

from __future__ import annotations

import argparse

from ..base.errors import UsageError
from .options import (
    farm_options,
    for_workers,
    frames_option,
    include_option,
    jobs_option,
    lab_options,
    output_option,
    production_options,
    progress_option,
    quiet_option,
    scene_options,
    size_option,
    time_option,
    timeout_option,
    vary_value,
    wrote,
)
from .output import check_output
from .render import farm

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("sweep", help="render a grid of parameter values into a labelled contact sheet")
    scene_options(p)
    production_options(p)
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        type=vary_value,
        metavar="NAME=A:B:N|V1,V2,...",
        help="values of one parameter: N steps from A to B, or a list (vectors: ';' between values); "
        "NAME 'time' varies the frame time (a filmstrip); the first --vary runs along the columns, "
        "the others down the rows",
    )
    output_option(p, "the contact sheet (.png or .jpg)", default="sweep.png")
    time_option(p)
    frames_option(p, "frames per cell (default: the scene's)")
    jobs_option(p, "render cells in N processes")
    progress_option(p)
    farm_options(p, "frames each cell runs before its --frames (default 0)")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("gallery", help="render every scene and preset to PNG with a Markdown and HTML index")
    p.add_argument("scenes", metavar="SCENE", nargs="*", help="only these scenes (default: all of `shaderlab list`)")
    output_option(p, "the folder to write", default="gallery", metavar="DIR")
    size_option(p, "image size WIDTHxHEIGHT such as 256x144 (default: the scene's, at most 256 wide)")
    time_option(p)
    p.add_argument("--no-presets", dest="presets", action="store_false", help="only each scene's defaults")
    p.add_argument("--web", action="store_true", help="also a live WebGL2 page per entry (NAME.html), linked")
    quiet_option(p)
    include_option(p)
    progress_option(p)
    timeout_option(p)
    farm_options(p, "frames each entry runs before the scene's frames (default 0)")
    p.set_defaults(run=cmd_gallery)


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..apps.sweep import run_sweep
    from ..outputs.files import parse_output

    check_output(args.output, example="sweep.png")
    spec = parse_output(args.output)
    if spec.suffix not in (".png", ".jpg", ".jpeg") or spec.is_sequence:
        raise UsageError(f"-o {args.output}: a contact sheet is a .png or .jpg image")
    options = lab_options(args)
    start = options.pop("time")  # each cell's own clock: the sheet's start plus a 'time' --vary
    run_sweep(
        for_workers(options),
        args.vary,
        spec.path,
        time=start,
        frames=args.frames,
        jobs=args.jobs,
        progress=args.progress,
        warmup=args.warmup or 0,
        farm=farm(args),
        quiet=args.quiet,
    )
    return 0


def cmd_gallery(args: argparse.Namespace) -> int:
    from ..apps.gallery import build_gallery

    out = check_output(args.output, folder=True)
    chosen_farm = farm(args)
    out.mkdir(parents=True, exist_ok=True)
    entries = build_gallery(
        out,
        args.scenes or None,
        size=args.size,
        time=args.time,
        presets=args.presets,
        include_dirs=args.include_dirs,
        progress=args.progress,
        warmup=args.warmup or 0,
        farm=chosen_farm,
        web=args.web,
    )
    failed = [e for e in entries if e.error]
    wrote(
        args,
        f"wrote {len(entries) - len(failed)} image(s), {out / 'index.md'} and {out / 'index.html'}"
        + (f"; {len(failed)} failed" if failed else ""),
    )
    return 1 if failed else 0
