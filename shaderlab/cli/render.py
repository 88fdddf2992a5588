"""`shaderlab render`: a scene headless to PNG, a frame sequence, an animation, EXR or .npy (here, in workers or on a farm)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import SceneError, UsageError
from . import debug_options
from .options import (
    farm_options,
    finite,
    for_workers,
    fps_option,
    frames_option,
    frames_value,
    jobs_option,
    lab_options,
    open_lab,
    output_option,
    positive,
    production_options,
    progress_option,
    scene_options,
    target_option,
    time_option,
    wrote,
)
from .output import check_output

if TYPE_CHECKING:
    from ..jobs.farm import Farm
    from ..lab.lab import Lab
    from ..outputs.files import OutputSpec

__all__ = ["add_parsers", "farm", "check_target"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("render", help="render headless to PNG, a frame sequence, an animation, EXR or .npy")
    scene_options(p)
    production_options(p)
    p.add_argument("--bit-depth", type=int, choices=(8, 16), default=8, help="bits per channel of a PNG: 8 or 16")
    p.add_argument(
        "--tonemap",
        choices=("clip", "reinhard", "aces"),
        help="a float target to PNG/GIF/MP4: tone curve and sRGB encoding (default: values clipped as they are)",
    )
    p.add_argument(
        "--exposure", type=finite, default=1.0, metavar="SCALE", help="with --tonemap: scale linear light first"
    )
    p.add_argument("--exr", choices=("half", "float"), default="half", help="EXR pixel type (default half)")
    p.add_argument(
        "--png-level",
        type=int,
        choices=range(10),
        metavar="0-9",
        help="PNG deflate effort: 0 none, 9 smallest (default 6 for one image, 1 for a sequence's frames)",
    )
    output_option(
        p,
        "out.png, frames/%%04d.png, .gif/.webp/.apng, .mp4 (the `video` extra), .exr (the `exr` extra), .npy",
        default="out.png",
    )
    time_option(p)
    frames_option(
        p,
        "number of frames (default: the scene's, usually 1), or frames A to B-1 of the whole render",
        type=frames_value,
    )
    p.add_argument(
        "--duration",
        type=positive(float),
        metavar="SECONDS",
        help="render this many seconds at --fps (instead of --frames)",
    )
    jobs_option(p, "render frames in N processes (stateless scenes; ping-pong scenes render in order)")
    fps_option(p)
    target_option(p, "write")
    progress_option(p)
    farm_options(p, "stateful scenes: frames re-run before a chunk or slice (default: the scene's 'warmup' key)")
    p.add_argument(
        "--farm-output", metavar="DIR", help="with --farm and a %%d sequence: workers write the frames into DIR"
    )
    p.add_argument(
        "--replay",
        metavar="SESSION.toml",
        help="render a session recorded by `live --record` (at --fps, default the session's)",
    )
    debug_options.add_options(p)
    p.set_defaults(run=cmd_render)


def farm(args: argparse.Namespace, pattern: str | None = None) -> Farm | None:
    """The `Farm` the flags ask for, or None (the farm flags without --farm are a usage error)."""
    address = getattr(args, "farm", None)
    if address is None:
        for flag in ("farm_workers", "farm_gpus_per_worker", "farm_output"):
            if getattr(args, flag, None) is not None:
                raise UsageError(f"--{flag.replace('_', '-')} needs --farm (ray, HOST:PORT or ray://HOST:PORT)")
        return None
    from ..jobs.farm import Farm

    out = getattr(args, "farm_output", None)
    if out is not None:
        if pattern is None:
            raise UsageError(f"--farm-output {out}: workers write PNG frame sequences; give -o like frames/%04d.png")
        if not Path(out).is_dir():
            raise UsageError(f"--farm-output {out}: folder does not exist (it should be storage every worker sees)")
    try:
        return Farm(
            address,
            workers=args.farm_workers,
            cpus_per_worker=args.farm_cpus_per_worker,
            gpus_per_worker=args.farm_gpus_per_worker or 0,
            output=out,
            pattern=pattern,
            progress=args.progress,
        )
    except UsageError as err:
        raise UsageError(f"--farm {address}: {str(err).removeprefix('farm: ')}") from None


def check_target(lab: Lab, target: str) -> None:
    try:
        lab.read_check(target)
    except SceneError as err:
        raise UsageError(f"--target {target}: {err}") from None


def cmd_render(args: argparse.Namespace) -> int:
    from ..jobs.render import render_to
    from ..outputs.files import animation_fps, describe, parse_output
    from ..outputs.video import frame_count

    check_output(args.output)
    spec = parse_output(args.output)
    if spec.is_stdout and sys.stdout.isatty():
        raise UsageError("-o -: raw frames go to standard output, which is a terminal; pipe them into a program")
    count, first, end = args.frames, 0, None
    if isinstance(args.frames, tuple):
        count, (first, end) = None, args.frames
    if args.duration is not None and count is not None:
        raise UsageError("render: give --frames or --duration, not both")
    chosen_farm = farm(args, spec.path.name if spec.is_sequence else None)
    options = lab_options(args)
    if args.fps is None and not args.replay:
        options["fps"] = animation_fps(spec, options["scene"])
    if args.replay:
        if chosen_farm is not None or first:
            raise UsageError("--replay: a session renders in order in one process; leave out --farm and A:B")
        return _replay(args, options, spec)
    from ..outputs.video import Encoding

    if args.bit_depth == 16 and spec.suffix != ".png":
        raise UsageError(f"--bit-depth 16: {args.output} is not a PNG (EXR holds half or float: --exr)")
    encoding = Encoding(
        bit_depth=args.bit_depth,
        tonemap=args.tonemap,
        exposure=args.exposure,
        exr_half=args.exr == "half",
        png_level=args.png_level,
    )
    if args.exposure != 1.0 and args.tonemap is None:
        raise UsageError("--exposure: scales linear light before a tone curve; give --tonemap too")
    if (chosen_farm is not None or args.jobs > 1) and debug_options.in_process_only(args):
        raise UsageError(f"{debug_options.in_process_only(args)}: renders in this process; leave out --jobs and --farm")
    with open_lab(options) as lab:
        check_target(lab, args.target)
        debug_options.before(args, lab)
        from ..base.color import is_8bit

        if args.tonemap is not None and is_8bit(lab.plan.targets[args.target].target.format):
            print(
                f"note: --tonemap is for float targets; '{args.target}' holds display (sRGB) values already",
                file=sys.stderr,
            )
        fps = lab.fps
        frames = frame_count(args.duration, fps) if args.duration is not None else count or lab.scene.frames
        if end is not None:
            frames = end
        if first >= frames:
            raise UsageError(f"--frames {first}:{end or ''}: the render has {frames} frame(s) (0 to {frames - 1})")
        if args.resume:  # the frames after the saved ones, numbered on from them
            first, frames = lab.frame, lab.frame + frames
        worker_options = {**for_workers(options), "time": args.time, "fps": fps}
        if chosen_farm is not None:
            worker_options = {**options, "time": args.time, "fps": fps}
        render_to(
            lab,
            spec,
            frames=frames,
            target=args.target,
            jobs=args.jobs,
            options=worker_options,
            progress=args.progress,
            encoding=encoding,
            first=first,
            warmup=args.warmup,
            farm=chosen_farm,
            draw=(lambda i: lab.step()) if args.resume else None,  # go on from the state, not from frame 0
        )
        size = lab.size if args.target == "screen" else lab.target_size(args.target)
        code = debug_options.after(args, lab)
    if chosen_farm is not None and chosen_farm.output is not None:  # the workers wrote the frames there
        spec = parse_output(str(Path(chosen_farm.output) / spec.path.name))
    wrote(args, describe(spec, size, frames - first, first))
    return code


def _replay(args: argparse.Namespace, options: dict[str, Any], spec: OutputSpec) -> int:
    """render --replay: the recorded session's frames at --fps through the lab (one process: order matters)."""
    from ..jobs.render import render_to
    from ..lab.session import load_session, replay_frames
    from ..outputs.files import describe

    if args.frames is not None or args.duration is not None:
        raise UsageError("--replay: the session sets the frames; leave out --frames and --duration")
    try:
        session = load_session(args.replay)
    except SceneError as err:
        raise UsageError(f"--replay {args.replay}: {err}") from None
    fps = args.fps or session.fps
    if session.scene and Path(session.scene).stem != options["scene"].name:
        print(f"note: {args.replay} was recorded with scene '{session.scene}'", file=sys.stderr)
    with open_lab(options, fps=fps) as lab:
        check_target(lab, args.target)
        frames = session.frame_count(fps)
        debug_options.before(args, lab)
        driver = replay_frames(session, lab, fps)
        render_to(lab, spec, frames=frames, target=args.target, progress=args.progress, draw=lambda i: next(driver))
        size = lab.size if args.target == "screen" else lab.target_size(args.target)
        code = debug_options.after(args, lab)
    wrote(args, describe(spec, size, frames))
    return code
