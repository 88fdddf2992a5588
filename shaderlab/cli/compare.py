"""`shaderlab compare`: two scenes, shaders or images rendered with the same options; PSNR or SSIM."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..base.errors import SceneError, UsageError
from ..scene.model import Scene
from .options import (
    finite,
    fps_option,
    frames_option,
    json_option,
    lab_options,
    scene_options,
    target_option,
    time_option,
)
from .output import check_output

__all__ = ["add_parsers"]


def add_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("compare", help="render two scenes or shaders with the same options; PSNR or SSIM")
    p.add_argument("a", metavar="A", help="the reference: scene name, .toml, .glsl, .json, or an image (.png, .npy)")
    p.add_argument("b", metavar="B", help="the scene, shader or image measured against A")
    scene_options(p, positional=False)
    p.add_argument("--metric", choices=("psnr", "ssim"), default="psnr", help="psnr (dB, default) or ssim")
    p.add_argument(
        "--min",
        type=finite,
        metavar="VALUE",
        help="exit 1 below this value (default: 35 for psnr, 0.95 for ssim; SSIM lies in [-1, 1])",
    )
    p.add_argument("--diff", metavar="FILE.png", help="write the difference image |A - B| x 4 here")
    time_option(p)
    frames_option(p, "frames to render (default: A's)")
    fps_option(p)
    target_option(p, "compare")
    json_option(p)
    p.set_defaults(run=cmd_compare)


def cmd_compare(args: argparse.Namespace) -> int:
    import json
    import math

    from ..apps.compare import DEFAULT_MIN, compare

    if args.diff is not None:
        check_output(args.diff, "--diff", example="diff.png")
        if Path(args.diff).suffix.lower() != ".png":
            raise UsageError(f"--diff {args.diff}: the difference image is a .png file")
    if args.metric == "ssim" and args.min is not None and not -1.0 <= args.min <= 1.0:
        raise UsageError(
            f"--min {args.min:g}: SSIM lies in [-1, 1] (1: identical); give a minimum in that range such as 0.95"
        )
    from ..apps.compare import is_image_file, read_image
    from ..scene.loaders import load_scene

    # Each flag is checked against both scenes and named in the message; a parameter or preset one of
    # them lacks goes to the other (a student's extra knob), one that neither has is an error.
    # An image file (.png, .jpg, .npy) is compared as it is: a reference rendered once.
    sides = [
        read_image(s) if is_image_file(s) else load_scene(s, tuple(args.include_dirs), media=args.media)
        for s in (args.a, args.b)
    ]
    scenes = [s for s in sides if isinstance(s, Scene)]
    sets, preset = list(args.sets), args.preset
    for item in sets:
        name = item.partition("=")[0].strip()
        if "=" in item and not any(name in s.params for s in scenes):
            known = sorted({n for s in scenes for n in s.params})
            raise UsageError(
                f"--set {item}: neither scene declares a parameter '{name}'; they declare: "
                f"{', '.join(known) or '(none)'}"
            )
    if preset is not None and not any(preset in s.presets for s in scenes):
        raise UsageError(f"--preset {preset}: neither scene has this preset")
    chosen: list[Any] = []  # a Scene, or what compare() loads itself
    params: dict[str, Any] = {}
    common: dict[str, Any] = {}
    for key, side in zip((args.a, args.b), sides, strict=True):
        if not isinstance(side, Scene):
            chosen.append(side)
            continue
        args.scene, args.images = key, []
        args.sets = [i for i in sets if "=" not in i or i.partition("=")[0].strip() in side.params]
        args.preset = preset if preset in side.presets else None
        options = lab_options(args)
        params.update(options.pop("params"))
        options.pop("preset")
        chosen.append(options.pop("scene"))
        common = common or options
    common.update(params=params, preset=preset)
    try:
        result = compare(
            chosen[0],
            chosen[1],
            metric=args.metric,
            frames=args.frames,
            target=args.target,
            **common,
        )
    except SceneError as err:
        if "target" in str(err):
            raise UsageError(f"--target {args.target}: {err}") from None
        raise
    minimum = args.min if args.min is not None else DEFAULT_MIN[args.metric]
    passed = result.passes(minimum)
    if args.diff:
        result.save_diff(args.diff)
    if args.json:
        value = result.value if math.isfinite(result.value) else None
        print(json.dumps(dict(metric=args.metric, value=value, min=minimum, passed=passed, diff=args.diff)))
    else:
        verdict = "ok" if passed else "BELOW the minimum"
        print(f"{result} (min {minimum:g}): {verdict}" + (f"; difference image {args.diff}" if args.diff else ""))
    return 0 if passed else 1
