"""`shaderlab live` (a window with hot reload) and `shaderlab watch` (headless re-renders on each change)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..base.errors import ShaderlabError, error_prefixed
from .options import (
    fps_option,
    frames_option,
    lab_options,
    open_lab,
    output_option,
    positive,
    scene_options,
    time_option,
    wrote,
)
from .output import check_output

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("live", help="run a scene in a window with hot reload")
    scene_options(p, headless=False)
    frames_option(p, "quit after this many frames")
    p.add_argument(
        "--screenshot",
        metavar="FILE.png",
        help="save the last frame the window shows here (after --frames, or on quit)",
    )
    p.add_argument(
        "--fixed-fps", type=positive(float), metavar="FPS", help="advance time by 1/FPS per frame (deterministic)"
    )
    p.add_argument("--max-fps", type=positive(float), metavar="FPS", help="draw at most FPS frames a second")
    p.add_argument("--no-vsync", dest="vsync", action="store_false", help="do not wait for the display's refresh")
    p.add_argument(
        "--record",
        metavar="SESSION.toml",
        help="save what you do (time, mouse, keys, parameters, camera) for `render --replay`",
    )
    p.set_defaults(run=cmd_live)

    p = sub.add_parser("watch", help="re-render an image each time a source changes (headless)")
    scene_options(p)
    output_option(p, "out.png, frames/%%04d.png, .gif/.webp/.apng, .mp4, .npy", default="out.png")
    time_option(p)
    frames_option(p, "frames per render (default: the scene's)")
    fps_option(p)
    p.add_argument(
        "--interval", type=positive(float), default=0.01, metavar="SECONDS", help="polling interval in seconds"
    )
    p.set_defaults(run=cmd_watch)


def cmd_watch(args: argparse.Namespace) -> int:
    import time

    from ..jobs.render import render_to
    from ..outputs.files import animation_fps, describe, parse_output
    from ..outputs.video import require_ffmpeg

    check_output(args.output)
    spec = parse_output(args.output)
    if spec.is_video:
        require_ffmpeg()
    options = lab_options(args)
    if args.fps is None:
        options["fps"] = animation_fps(spec, options["scene"])
    lab = open_lab(options, strict=False)
    frames = args.frames or lab.scene.frames
    print(
        f"watching {len(lab.dependencies)} files; writing {args.output} on each change (Ctrl-C stops)", file=sys.stderr
    )
    for text in lab.errors:
        print(error_prefixed(text), file=sys.stderr)

    def draw() -> None:
        """Render and write, or, while a source is broken, say so and leave the last good output as it is."""
        if lab.errors:
            # the lab would draw its last good programs: writing that would look like a fresh render
            kept = f"{args.output} keeps the last good render" if Path(args.output).exists() else "nothing written"
            print(f"error: {len(lab.errors)} error(s) above; {kept}", file=sys.stderr)
            return
        # every render starts over: frame 0, feedback buffers as on the first frame
        render_to(lab.reset(), spec, frames=frames, progress=False)
        wrote(args, describe(spec, lab.size, frames))

    write_failed = False
    try:
        draw()
        while True:
            time.sleep(args.interval)
            if lab.poll():
                try:
                    draw()
                    write_failed = False
                except ShaderlabError as err:  # e.g. the output folder went away: report, keep watching
                    write_failed = True
                    print(f"error: {err}", file=sys.stderr)
    except KeyboardInterrupt:
        # the lab's errors are the sources' state now, whatever line the interrupt came on
        if lab.errors or write_failed:
            print("error: stopped while the last change does not render (see the errors above)", file=sys.stderr)
            return 1
        return 0
    finally:
        lab.close()


def cmd_live(args: argparse.Namespace) -> int:
    from ..live.window import run_live

    if args.record:
        check_output(args.record, "--record", example="session.toml")
    if args.screenshot:
        check_output(args.screenshot, "--screenshot")
    options = lab_options(args)
    if options.get("audio") is not None:
        options["play_audio"] = True  # the window plays the track in step with its frames
    return run_live(
        options,
        frames=args.frames,
        screenshot=args.screenshot,
        fixed_fps=args.fixed_fps,
        vsync=args.vsync,
        max_fps=args.max_fps,
        record=args.record,
        quiet=args.quiet,
    )
