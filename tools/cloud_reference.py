#!/usr/bin/env python3
"""Ground truth for volumetric_clouds: its own density field path traced (scene volumetric_clouds_path,
every order of scattering, lit by the scene's sun and sky), and the PSNR of the scene's march modes
against it.

    .venv/bin/python tools/cloud_reference.py [--size 320x180] [--samples 1024] [--json FILE]

The reference is cached in out/cloud_reference/ (or the folder CLOUD_REFERENCE_CACHE names, which
several checkouts can share) by its settings (it takes a while at many samples).
Its own noise is reported as the PSNR between two independent halves (seeds); a PSNR against the
reference well below that floor measures the model, not the reference's noise. PSNR is of the
tone-mapped, sRGB-encoded frame (tools/cloud_metrics.py psnr, peak 1).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from cloud_metrics import psnr, shown_at  # noqa: E402

import shaderlab  # noqa: E402

CACHE = Path(os.environ.get("CLOUD_REFERENCE_CACHE") or ROOT / "out" / "cloud_reference")
FPS = 30.0
# Parameters of the march's approximations only: the path tracer ignores them (and the cache too).
MARCH_ONLY = {
    "march_mode",
    "view_steps",
    "light_steps",
    "step_growth",
    "fast_light_steps",
    "integrator",
    "use_powder",
    "darkness_threshold",
    "ambient_strength",
    "light_distance",
    "light_detail",
    "exposure",
    "ms_model",
    "ms_strength",
    "ms_decay",
    "ms_radius",
    "ms_escape",
    "ms_anisotropy",
    "ms_octaves",
    "ms_attenuation",
    "ms_contribution",
    "ms_eccentricity",
    "ms_thickness",
}
CONVERGED = {"march_mode": 0, "view_steps": 512, "light_steps": 24}


PATH_SCENE = "volumetric_clouds_path"


def path_reference(
    ctx, size, samples: int, time: float = 0.0, seed: int = 0, scene: str = PATH_SCENE, **sets
) -> np.ndarray:
    """Mean radiance (h, w, 4) of `samples` paths per pixel of the path-traced `scene`; the clouds at
    `time` (cached; the key names the scene when it is not volumetric_clouds_path, so the flat
    layer's references keep their keys)."""
    params = {k: str(v) for k, v in sorted(sets.items()) if k not in MARCH_ONLY}
    key = json.dumps([list(size), samples, time, seed, params] + ([scene] if scene != PATH_SCENE else []))
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / (hashlib.sha1(key.encode()).hexdigest()[:16] + ".npy")
    if path.exists():
        return np.load(path)
    lab = shaderlab.open(scene, size=size, params={**params, "cloud_time": str(time), "path_seed": str(seed)}, ctx=ctx)
    for frame in range(samples):
        lab.draw(shaderlab.FrameInputs(time=time, time_delta=1.0 / FPS, frame=frame))
    image = lab.read("radiance", "float32")
    lab.close()
    np.save(path, image)
    return image


def reference_pair(ctx, size, samples: int, time: float = 0.0, scene: str = PATH_SCENE, **sets):
    """Two independent half-sample estimates and their mean (the reference)."""
    a = path_reference(ctx, size, samples // 2, time, 0, scene, **sets)
    b = path_reference(ctx, size, samples // 2, time, 1, scene, **sets)
    return a, b, 0.5 * (a + b)


def march(ctx, scene: str, size, frames: int = 1, target: str = "radiance", still: bool = False, **sets) -> np.ndarray:
    """`target` after `frames` frames of `scene`; still: the clouds held at time 0 (no wind, nothing
    for a temporal scene to reproject) for every frame."""
    lab = shaderlab.open(scene, size=size, params={k: str(v) for k, v in sets.items()}, ctx=ctx)
    for frame in range(frames):
        time, delta = (0.0, 0.0) if still else (frame / FPS, 1.0 / FPS)
        lab.draw(shaderlab.FrameInputs(time=time, time_delta=delta, frame=frame))
    image = lab.read(target, "float32")
    lab.close()
    return image


def measure(ctx, size, samples: int, sets: dict) -> list[tuple[str, float]]:
    """PSNR of each mode against the path-traced reference (and the reference's own noise floor)."""
    a, b, ref = reference_pair(ctx, size, samples, **sets)
    # Two independent halves differ by twice the variance of one half, four times the mean's: the
    # mean's noise floor is 6 dB above the halves' PSNR.
    rows = [("reference noise floor (halves' PSNR + 6 dB)", psnr(a, b) + 6.02)]
    rows.append(("fast march (as set)", psnr(march(ctx, "volumetric_clouds", size, **sets), ref)))
    for steps in (48, 64):
        paper = march(ctx, "volumetric_clouds", size, **{**sets, "march_mode": 0, "view_steps": steps})
        rows.append((f"paper march, {steps} steps", psnr(paper, ref)))
    # Temporal steady state: 48 frames of wind-blown clouds, against the reference at that time.
    frames = 48
    history = march(ctx, "volumetric_clouds_temporal", size, frames=frames, target="history", **sets)
    _, _, ref_t = reference_pair(ctx, size, samples, time=(frames - 1) / FPS, **sets)
    rows.append((f"temporal, frame {frames - 1}", psnr(history, ref_t)))
    half = march(ctx, "volumetric_clouds_temporal_half", size, frames=frames, target="history", **sets)
    half_history = shown_at(half, size)
    rows.append((f"temporal at half resolution, frame {frames - 1}", psnr(half_history, ref_t)))
    # The march's own converged frame (512 equal steps, 24 light steps) at that time: how close each
    # mode comes to what its lighting model would give without any march error.
    converged = march(ctx, "volumetric_clouds", size, **{**sets, **CONVERGED})
    rows.append(("fast march vs the converged march", psnr(march(ctx, "volumetric_clouds", size, **sets), converged)))
    lab = shaderlab.open(
        "volumetric_clouds", size=size, params={k: str(v) for k, v in {**sets, **CONVERGED}.items()}, ctx=ctx
    )
    lab.draw(shaderlab.FrameInputs(time=(frames - 1) / FPS, time_delta=1.0 / FPS, frame=0))
    converged_t = lab.read("radiance", "float32")
    lab.close()
    rows.append((f"temporal, frame {frames - 1} vs the converged march", psnr(history, converged_t)))
    rows.append(
        (f"temporal at half resolution, frame {frames - 1} vs the converged march", psnr(half_history, converged_t))
    )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="320x180")
    parser.add_argument("--samples", type=int, default=1024)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    parser.add_argument("--json")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    sets = dict(item.split("=", 1) for item in args.set)
    ctx = shaderlab.headless()
    rows = measure(ctx, size, args.samples, sets)
    for name, value in rows:
        print(f"  {name:<48} {value:7.2f} dB")
    if args.json:
        Path(args.json).write_text(json.dumps(dict(rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
