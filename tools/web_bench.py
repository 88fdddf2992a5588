#!/usr/bin/env python3
"""The web export measured: each scene's page size, and its frame time in Chromium (software WebGL2,
ANGLE on SwiftShader) against the lab (llvmpipe) on the same machine at the same size, the two
alternating, with the PSNR of the page's frame against `shaderlab render`.

    .venv/bin/python tools/web_bench.py [--size 160x90] [--frames 10] [--rounds 3] [SCENE ...]

Frame time: a fixed-step render of `--frames` frames finished by a read-back, divided by the frames
(the page: `window.shaderlab.render`; the lab: `Lab.step` then `Lab.read`), the median of the rounds.
"""

from __future__ import annotations

import argparse
import base64
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "web"))

from webpage_driver import RENDER_JS, pages, psnr  # noqa: E402

import shaderlab  # noqa: E402


def _sizes() -> list[tuple[str, int]]:
    out = []
    with tempfile.TemporaryDirectory() as folder:
        for path in shaderlab.list_scenes():
            page = Path(folder) / f"{path.stem}.html"
            try:
                shaderlab.export_html(path.stem, page)
                out.append((path.stem, page.stat().st_size))
            except shaderlab.ShaderlabError as err:
                out.append((f"{path.stem} (refused: {str(err).splitlines()[0]})", 0))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=["sdf_primitives", "smin_blend", "cartoon_cloud"])
    parser.add_argument("--size", default="160x90")
    parser.add_argument("--frames", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--no-sizes", dest="sizes", action="store_false")
    args = parser.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    if args.sizes:
        print("page sizes (scene's own size, shipped scenes):")
        for name, size in _sizes():
            print(f"  {name:34s} {size / 1024:8.0f} KB")
    print(f"frame time at {w}x{h}, {args.frames} frames a render, median of {args.rounds} (ms/frame):")
    print(f"  {'scene':24s} {'page':>9s} {'lab':>9s} {'page/lab':>9s} {'PSNR dB':>8s}")
    with tempfile.TemporaryDirectory() as folder, pages() as browser:
        for scene in args.scenes:
            path = shaderlab.export_html(scene, Path(folder) / "page.html", size=(w, h))
            page = browser.open(path)
            web_ms, lab_ms = [], []
            with shaderlab.open(scene, size=(w, h)) as lab:
                lab.step(1).read()  # compiled and warm, as the page is after loading
                for _ in range(args.rounds):
                    result = page.evaluate(RENDER_JS, {"time": 0.0, "frames": args.frames, "width": w, "height": h})
                    web_ms.append(result["msPerFrame"])
                    lab.reset()
                    started = time.perf_counter()
                    lab.step(args.frames).read()
                    lab_ms.append((time.perf_counter() - started) * 1000 / args.frames)
            web = np.frombuffer(base64.b64decode(result["pixels"]), "u1").reshape(h, w, 4)
            page.close()
            quality = psnr(web, shaderlab.render(scene, size=(w, h), frames=args.frames))
            page_med, lab_med = statistics.median(web_ms), statistics.median(lab_ms)
            print(f"  {scene:24s} {page_med:9.1f} {lab_med:9.1f} {page_med / lab_med:9.2f} {quality:8.1f}")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
