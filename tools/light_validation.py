#!/usr/bin/env python3
"""Error table of the cloud layer's lighting models against its path tracers: a row per scene, preset and
sun height, the energy ratio and PSNR of each multiple-scattering model of the cloud scenes.

    .venv/bin/python tools/light_validation.py [--scenes volumetric_clouds ...] [--size 160x90]
        [--samples 256] [--presets default bubbly storm] [--suns low noon scene] [--black-sky] [--markdown]

The reference of each scene is its path tracer with the same parameters (REFERENCES:
volumetric_clouds_path for the flat layer and its temporal scenes, volumetric_clouds_sky_path for
volumetric_clouds_sky; every order of scattering, the scene's sun and sky), from two independent seeds
of samples/2 paths per pixel each (cached in out/cloud_reference/ or CLOUD_REFERENCE_CACHE by
tools/cloud_reference.py); its noise floor is the two halves' PSNR + 6 dB, and `paths cut` the share
of its paths the tracer's iteration budget dropped (a deck too deep to trace would show here).
What is measured of each scene (march_mode 1, the fast frame users see):
  volumetric_clouds, volumetric_clouds_sky   one frame
  volumetric_clouds_temporal, volumetric_clouds_temporal_half   the history after TEMPORAL_FRAMES
      frames of still clouds (time held at 0: every pixel marched three times, nothing to reproject),
      as the scene shows it
Models (MODELS: parameter overrides of the cloud scenes, a pair of columns each):
  single   ms_model 0: the sun scattered once, plus the ambient sky term
  octaves  ms_model 1: Wrenninge's fitted octaves (ms_octaves 4)
  kernel   ms_model 2 (the scenes' default): the sun's light of orders >= 2 gathered from points
           about each sample (glsl/volumetric/sunlight_kernel.glsl)
--black-sky sets both sky colours to black, so the sun is nearly the only light (the march's ambient
term goes; the path tracer's escaping paths still see the dim ground and the faint glow about the
sun): close to the error of the sun's lighting alone (the flat scenes only: the physical sky has no
such colours).
Sun heights keep the scene's sun azimuth: low (5 degrees above the horizon) and noon (70 degrees),
the default rows; `scene` is the scene's own sun_dir (17.4 degrees).
Energy ratio: mean linear radiance of the model over the pixels the clouds cover (view transmittance
below 0.95 in the scene's fast frame) over the reference's there. PSNR: of the
tone-mapped, sRGB-encoded frame (tools/cloud_metrics.py).
"""

from __future__ import annotations

import argparse
import datetime
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from cloud_metrics import parse_size, psnr, shown_at  # noqa: E402
from cloud_reference import march, reference_pair  # noqa: E402

import shaderlab  # noqa: E402

SCENE = "volumetric_clouds"
# Each cloud scene's path-traced reference.
REFERENCES = {
    "volumetric_clouds": "volumetric_clouds_path",
    "volumetric_clouds_temporal": "volumetric_clouds_path",
    "volumetric_clouds_temporal_half": "volumetric_clouds_path",
    "volumetric_clouds_sky": "volumetric_clouds_sky_path",
}
TEMPORAL = {"volumetric_clouds_temporal", "volumetric_clouds_temporal_half"}
TEMPORAL_FRAMES = 48  # three times through the 16-frame order: the history has settled
SUN_HEIGHTS = {"low": 5.0, "noon": 70.0}  # degrees above the horizon
MODELS = {"single": {"ms_model": 0}, "octaves": {"ms_model": 1}, "kernel": {"ms_model": 2}}
COVERED = 0.95  # view transmittance below which a pixel counts as cloud


def sun_at(height_degrees: float, default_sun) -> str:
    """The scene's sun azimuth at the given height, as a sun_dir value."""
    x, _, z = default_sun
    horizontal = math.hypot(x, z)
    h = math.radians(height_degrees)
    v = (x / horizontal * math.cos(h), math.sin(h), z / horizontal * math.cos(h))
    return ",".join(f"{c:.5f}" for c in v)


def luminance(image: np.ndarray) -> np.ndarray:
    return image[..., :3].astype("f8") @ np.array([0.2126, 0.7152, 0.0722])


BLACK_SKY = {"sky_zenith": "0,0,0", "sky_horizon": "0,0,0"}


def sun_height(sun) -> float:
    x, y, z = sun
    return math.degrees(math.atan2(y, math.hypot(x, z)))


def model_frame(ctx, scene: str, size, sets: dict) -> np.ndarray:
    """The linear radiance the scene shows at `size` with parameters `sets` (see the docstring)."""
    if scene in TEMPORAL:
        history = march(ctx, scene, size, frames=TEMPORAL_FRAMES, target="history", still=True, **sets)
        return shown_at(history, size)
    return march(ctx, scene, size, **sets)


def rows(ctx, size, samples: int, presets, suns=("low", "noon"), black_sky: bool = False, scenes=(SCENE,)):
    base = shaderlab.load_scene(SCENE)
    default_sun = base.params["sun_dir"].default
    heights = {**SUN_HEIGHTS, "scene": sun_height(default_sun)}
    for scene in scenes:
        presets_of = shaderlab.load_scene(scene).presets
        for preset in presets:
            # vectors as --set writes them (the numbers as before, so cached references keep their keys)
            preset_sets = {
                k: ",".join(map(str, v)) if isinstance(v, tuple) else v
                for k, v in ({} if preset == "default" else presets_of[preset]).items()
            }
            for height_name in suns:
                height = heights[height_name]
                sun = ",".join(map(str, default_sun)) if height_name == "scene" else sun_at(height, default_sun)
                sets = {**preset_sets, "sun_dir": sun, **(BLACK_SKY if black_sky else {})}
                a, b, reference = reference_pair(ctx, size, samples, scene=REFERENCES[scene], **sets)
                # The clouds' pixels, from the view transmittance of the scene's (or, for a temporal
                # scene, its base's) fast frame: the same for every lighting model.
                mask_scene = SCENE if scene in TEMPORAL else scene
                covered = march(ctx, mask_scene, size, **sets)[..., 3] < COVERED
                images = {name: model_frame(ctx, scene, size, {**sets, **model}) for name, model in MODELS.items()}
                ref_energy = luminance(reference)[covered].mean() if covered.any() else float("nan")
                row = {
                    "scene": scene,
                    "preset": preset + (", black sky" if black_sky else ""),
                    "sun": f"{height_name} ({height:.3g} deg)",
                    "cloud pixels": float(covered.mean()),
                    "noise floor": psnr(a, b) + 6.02,
                    "paths cut": 1.0 - float((a[..., 3] + b[..., 3]).mean()) / (2 * (samples // 2)),
                }
                for name, image in images.items():
                    row[f"{name} energy"] = luminance(image)[covered].mean() / ref_energy
                    row[f"{name} PSNR"] = psnr(image, reference)
                yield row


def format_table(table, markdown: bool) -> str:
    columns = list(table[0])

    def cell(value):
        if isinstance(value, float):
            return f"{value:.3f}" if abs(value) < 10 else f"{value:.1f}"
        return str(value)

    if markdown:
        lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
        lines += ["| " + " | ".join(cell(row[c]) for c in columns) + " |" for row in table]
    else:
        widths = [max(len(c), *(len(cell(row[c])) for row in table)) for c in columns]
        lines = ["  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True))]
        lines += ["  ".join(cell(row[c]).ljust(w) for c, w in zip(columns, widths, strict=True)) for row in table]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="160x90", help="WIDTHxHEIGHT (default 160x90)")
    parser.add_argument("--samples", type=int, default=256, help="reference paths per pixel, both seeds (default 256)")
    parser.add_argument(
        "--scenes",
        nargs="*",
        default=[SCENE],
        choices=list(REFERENCES),
        help="cloud scenes (default volumetric_clouds)",
    )
    parser.add_argument("--presets", nargs="*", default=["default", "bubbly"], help="presets of the scenes")
    parser.add_argument(
        "--suns", nargs="*", default=["low", "noon"], choices=["low", "noon", "scene"], help="sun heights (rows)"
    )
    parser.add_argument("--black-sky", action="store_true", help="no sky light: the sun's lighting alone")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args()
    size = parse_size(args.size, "160x90")
    if args.black_sky and "volumetric_clouds_sky" in args.scenes:
        sys.exit("error: --black-sky: volumetric_clouds_sky has a physical sky, no sky colours to set black")
    for scene in args.scenes:
        known = ["default", *shaderlab.load_scene(scene).presets]
        for preset in args.presets:
            if preset not in known:
                sys.exit(f"error: --presets: '{preset}' is no preset of {scene}; presets: {', '.join(known)}")
    ctx = shaderlab.headless()
    table = []
    for row in rows(ctx, size, args.samples, args.presets, args.suns, args.black_sky, args.scenes):
        table.append(row)
        # each row as it is measured (a long run that is stopped keeps what it measured)
        print(format_table([row], args.markdown).splitlines()[-1], file=sys.stderr, flush=True)
    scenes = ", ".join(args.scenes)
    print(f"{scenes} at {size[0]}x{size[1]}, reference {args.samples} paths per pixel, {datetime.date.today()}")
    print(format_table(table, args.markdown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
