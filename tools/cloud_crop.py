#!/usr/bin/env python3
"""The cloudscape's path tracer checked at cloud scale against Mitsuba 3: a crop of volumetric_clouds'
density (the default preset, cloudDensity with detail at time 0) baked through the GL pipeline into
a grid, rendered by density_grid_path (the delta and ratio tracking of lib/path_volume.glsl that
volumetric_clouds_path traces the layer with) and by Mitsuba's volpath, the same medium in both.

    .venv/bin/python tools/cloud_crop.py [--spp 512] [--size 64x32] [--stats]

Writes tests/data/light/cloud_crop.npz: the Mitsuba radiance (height, width) of two sampler seeds
(`mitsuba_0`, `mitsuba_1`), the case's parameters, and the grid's checks (its sum and optical
depths): the grid itself (256x64x256 texels, 16 MB) is not stored; tests/light/test_cloud_crop.py
bakes it again with bake_crop (deterministic: the noise is baked from `seed`). --stats prints the
crop's optical depths and exits.

The crop: CROP_MIN..CROP_MAX km of the layer (16 x 2.5 x 16 km, 62.5 by 39 m texels) ahead of the
scene's camera, seen from the scene's camera position (below the clouds; in the crop's frame: the
box centred on the origin, units km, sigma_t = the scene's extinction per km), lit by the scene's
sun; optical depths through it up to 156 along z (its 90th percentile 49) and 128 along x.
The phase is one HG lobe of the scene's forward asymmetry (density_grid_path's phase; the dual
lobe is sampled by the same sampleHG), the albedo the scene's, black background.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from cloud_metrics import parse_size  # noqa: E402

import shaderlab  # noqa: E402

DATA = ROOT / "tests" / "data" / "light" / "cloud_crop.npz"
GRID = (256, 64, 256)  # texels along x, y, z
CROP_MIN, CROP_MAX = (-8.0, 1.5, -20.0), (8.0, 4.0, -4.0)  # km, world
SCENE_CAMERA = (0.0, 0.3, 0.0)  # volumetric_clouds' camera position, km
CENTRE = tuple((a + b) / 2 for a, b in zip(CROP_MIN, CROP_MAX, strict=True))
BOX_SIZE = tuple((b - a) / 2 for a, b in zip(CROP_MIN, CROP_MAX, strict=True))
# From the scene's camera position toward the crop, 23 degrees up, the fov spanning the crop's
# elevations (3.4 degrees at its far base to 43 at its near top); in the crop's frame.
CAMERA = {
    "position": tuple(p - c for p, c in zip(SCENE_CAMERA, CENTRE, strict=True)),
    "target": tuple(p - c for p, c in zip((0.0, 5.4, -12.0), CENTRE, strict=True)),
    "fov": 42.0,
}

CROP_SCENE = f"""
extends = "volumetric_clouds"
title = "A crop of the cloud layer's density"

[params.crop_min]
default = {list(CROP_MIN)}
doc = "Lowest corner of the crop, km."

[params.crop_max]
default = {list(CROP_MAX)}
doc = "Highest corner of the crop, km."

[[targets]]
name = "crop"
kind = "3d"
size = {list(GRID)}
format = "r32f"
filter = "nearest"
wrap = "clamp"

{
    "".join(
        f'[[targets]]{chr(10)}name = "{t}"{chr(10)}remove = true{chr(10)}{chr(10)}'
        for t in ("sun_depth", "clouds_low", "cloud_span")
    )
}
{
    "".join(
        f'[[passes]]{chr(10)}name = "{p}"{chr(10)}remove = true{chr(10)}{chr(10)}'
        for p in (
            "find the clouds at quarter resolution",
            "bake the light toward the sun",
            "march at half resolution",
            "march at half resolution, light marched",
            "paper's march",
            "upsample and sky",
            "tone map",
        )
    )
}
[[passes]]
name = "bake the crop"
kind = "compute"
program = "volumetric/bake_density_crop.comp.glsl"
reads = ["shape", "detail", "weather"]
writes = "crop"
when = "once"
"""


def bake_crop(ctx, **sets) -> np.ndarray:
    """The crop's density, float32 (nz, ny, nx) as density_grid reads a grid, x and y growing with
    the index (the grid's first texel at CROP_MIN)."""
    scene = shaderlab.Scene.from_toml(CROP_SCENE, base_dir=ROOT / "scenes", name="cloud_crop")
    lab = shaderlab.open(scene, params={k: str(v) for k, v in sets.items()}, ctx=ctx)
    lab.draw(shaderlab.FrameInputs(time=0.0, time_delta=0.0, frame=0))
    grid = lab.read("crop", "float32")[..., 0]
    lab.close()
    return np.ascontiguousarray(grid)


def case_params() -> dict:
    """The medium and light, from volumetric_clouds' defaults."""
    scene = shaderlab.load_scene("volumetric_clouds")
    p = {name: scene.params[name].default for name in ("extinction", "albedo", "g_forward", "sun_dir")}
    sun = np.asarray(p["sun_dir"], "f8")
    return {
        "sigma_t": p["extinction"],
        "albedo": p["albedo"],
        "g": p["g_forward"],
        "sun_dir": (sun / np.linalg.norm(sun)).tolist(),
        "sun_irradiance": 1.0,
        "box_size": list(BOX_SIZE),
        "camera": {k: list(v) if isinstance(v, tuple) else v for k, v in CAMERA.items()},
    }


def optical_depths(grid: np.ndarray, sigma_t: float) -> dict:
    """Optical depth through the crop: vertical (mean and largest over the columns) and along x
    (largest over the rows), from the texel sums (midpoint rule)."""
    dy = (CROP_MAX[1] - CROP_MIN[1]) / GRID[1]
    dx = (CROP_MAX[0] - CROP_MIN[0]) / GRID[0]
    vertical = grid.sum(axis=1) * dy * sigma_t
    across = grid.sum(axis=2) * dx * sigma_t
    along = grid.sum(axis=0) * (CROP_MAX[2] - CROP_MIN[2]) / GRID[2] * sigma_t
    return {
        "vertical_mean": float(vertical.mean()),
        "vertical_max": float(vertical.max()),
        "across_x_max": float(across.max()),
        "along_z_max": float(along.max()),
        "along_z_p90": float(np.percentile(along, 90)),
        "cover": float((vertical > 1.0).mean()),
    }


def grid_checks(grid: np.ndarray, sigma_t: float) -> dict:
    return {"sum": float(grid.astype("f8").sum()), "max": float(grid.max()), **optical_depths(grid, sigma_t)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=512, help="samples per pixel per seed (default 512)")
    parser.add_argument("--size", default="64x32", help="WIDTHxHEIGHT (default 64x32)")
    parser.add_argument("--variant", default="scalar_rgb", help="Mitsuba variant (default scalar_rgb)")
    parser.add_argument("--stats", action="store_true", help="print the crop's optical depths and exit")
    args = parser.parse_args()
    size = parse_size(args.size, "64x32")
    params = case_params()
    grid = bake_crop(shaderlab.headless())
    checks = grid_checks(grid, params["sigma_t"])
    print("crop " + ", ".join(f"{k} {v:.4g}" for k, v in checks.items()), flush=True)
    if args.stats:
        return 0
    try:
        import mitsuba as mi
    except ImportError:
        sys.exit("error: tools/cloud_crop.py needs Mitsuba 3: pip install -e '.[mitsuba]'")
    from mitsuba_reference import render_mitsuba

    mi.set_variant(args.variant)
    images = {}
    for seed in (0, 1):
        t0 = time.perf_counter()
        images[f"mitsuba_{seed}"] = render_mitsuba(
            mi, grid, params, size, args.spp, -1, seed, camera=CAMERA, box_size=BOX_SIZE, rr_depth=5
        ).astype("f4")
        print(
            f"seed {seed}: energy {images[f'mitsuba_{seed}'].sum():.4f} ({time.perf_counter() - t0:.1f} s)", flush=True
        )
    DATA.parent.mkdir(parents=True, exist_ok=True)
    meta = {**params, "spp": args.spp, "grid": list(GRID), "crop_min": CROP_MIN, "crop_max": CROP_MAX, "checks": checks}
    np.savez_compressed(DATA, **images, params=json.dumps(meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
