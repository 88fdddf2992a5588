#!/usr/bin/env python3
"""Path-traced reference of volumetric_clouds for tests/light/test_cloud_multiple_scattering.py: the
scene's density field with every order of scattering (volumetric_clouds_path) at a small size, as two
independent halves (seeds) so the test can measure the reference's own noise.

    .venv/bin/python tools/cloud_test_reference.py [--size 80x45] [--samples 512]

Writes tests/data/light/clouds_<case>.npz: `a` and `b` (each samples/2 paths per pixel, linear RGB,
float16, top row first) and `params` (JSON: size, samples and the parameters set). The renders are
cached as tools/cloud_reference.py caches its own (CLOUD_REFERENCE_CACHE).
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from cloud_reference import reference_pair  # noqa: E402
from light_validation import SUN_HEIGHTS, sun_at  # noqa: E402

import shaderlab  # noqa: E402
from shaderlab.base.files import atomic_write  # noqa: E402

OUT = ROOT / "tests" / "data" / "light"


def cases(scene) -> dict[str, dict[str, str]]:
    """The test's cases: the default clouds with a low and a high sun (the scene's azimuth)."""
    default_sun = scene.params["sun_dir"].default
    return {f"{name}_sun": {"sun_dir": sun_at(SUN_HEIGHTS[name], default_sun)} for name in ("low", "noon")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="80x45", help="WIDTHxHEIGHT (default 80x45)")
    parser.add_argument("--samples", type=int, default=512, help="paths per pixel, both halves (default 512)")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.lower().split("x"))
    ctx = shaderlab.headless()
    for name, sets in cases(shaderlab.load_scene("volumetric_clouds")).items():
        a, b, _ = reference_pair(ctx, size, args.samples, **sets)
        buffer = io.BytesIO()
        params = json.dumps({"size": list(size), "samples": args.samples, "sets": sets})
        np.savez_compressed(buffer, a=a[..., :3].astype("f2"), b=b[..., :3].astype("f2"), params=params)
        path = OUT / f"clouds_{name}.npz"
        data = buffer.getvalue()
        atomic_write(path, lambda tmp, data=data: tmp.write_bytes(data))
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
