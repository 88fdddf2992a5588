#!/usr/bin/env python3
"""shaderlab's benchmark suite: one table (and --json) of times and ratios, each ratio measured
against its baseline in the same process and run.

    .venv/bin/python tools/bench.py [--quick] [--json out.json] [--only NAME ...]

Sections: overhead (runner vs hand-written moderngl loop), sequence (120 PNG frames),
startup (whole `shaderlab render` process), reload (watch: file write -> image on disk),
worley (128^3 bake vs vectorised numpy), volumetric (paper march vs optimised vs temporal,
with PSNR against a 512-step reference), scale (ms/frame against pixels and steps).
Numbers are medians of several runs. Tests never assert on these times.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from shaderlab._bench import bench_renderer, summary  # noqa: E402
from shaderlab._context import headless_context  # noqa: E402
from shaderlab._renderer import FULLSCREEN_VERTEX, Renderer  # noqa: E402
from shaderlab._scene import shadertoy_scene  # noqa: E402

TRIVIAL = ROOT / "tests" / "scenes" / "core" / "gradient.glsl"
RESULTS: list[dict] = []


def record(section: str, name: str, value: float, unit: str, target: str = "", **extra) -> None:
    row = {"section": section, "name": name, "value": value, "unit": unit, "target": target, **extra}
    RESULTS.append(row)
    print(f"  {name:<52} {value:10.3f} {unit:<6} {target}", flush=True)


def median_of(fn, runs: int) -> float:
    return statistics.median(fn() for _ in range(runs))


# ----------------------------------------------------------------------------- 1. overhead

def bench_overhead(ctx, quick: bool) -> None:
    print("overhead: trivial full-screen shader at 512x512, draw + readback per frame")
    size = (512, 512)
    frames = 100 if quick else 400
    renderer = Renderer(ctx, shadertoy_scene(TRIVIAL), size)
    program_text = renderer._programs[0].expanded["fragment"]
    fragment = renderer._stage_text(renderer.scene.passes[0], "fragment", TRIVIAL)[0]
    del program_text
    prog = ctx.program(vertex_shader=FULLSCREEN_VERTEX, fragment_shader=fragment)
    vao = ctx.vertex_array(prog, [])
    texture = ctx.texture(size, 4)
    fbo = ctx.framebuffer(color_attachments=[texture])
    buffer = bytearray(size[0] * size[1] * 4)

    def hand_written() -> float:
        t0 = time.perf_counter()
        for i in range(frames):
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 1.0)
            prog["iResolution"].value = (512.0, 512.0, 1.0)
            prog["iTime"].value = i / 60.0
            vao.render(vertices=3)
            fbo.read_into(buffer, components=4)
        return (time.perf_counter() - t0) / frames

    def runner() -> float:
        return sum(bench_renderer(renderer, frames, warmup=0)) / frames

    hand_written(), runner()  # warm both
    pairs = [(hand_written(), runner()) for _ in range(5 if quick else 9)]
    base = statistics.median(p[0] for p in pairs)
    ours = statistics.median(p[1] for p in pairs)
    ratio = statistics.median(p[1] / p[0] for p in pairs)
    record("overhead", "hand-written moderngl loop", base * 1e3, "ms")
    record("overhead", "shaderlab Renderer", ours * 1e3, "ms")
    record("overhead", "ratio shaderlab / hand-written", ratio, "x", "<= 1.05")
    for obj in (vao, prog, fbo, texture):
        obj.release()
    renderer.release()


# ----------------------------------------------------------------------------- 4. sequences

def bench_sequence(quick: bool) -> None:
    print("sequence: 120 frames of a trivial shader at 512x512 to PNG files")
    runs = []
    for _ in range(3 if quick else 5):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "shaderlab", "render", str(TRIVIAL), "--size", "512x512",
                            "--frames", "120", "-o", os.path.join(tmp, "f%04d.png")], check=True, cwd=ROOT)
            total = time.perf_counter() - t0
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "shaderlab", "render", str(TRIVIAL), "--size", "512x512",
                            "-o", os.path.join(tmp, "one.png")], check=True, cwd=ROOT)
            single = time.perf_counter() - t0
        runs.append(((total - single) / 119, total / 120))
    record("sequence", "ms per frame (whole process / 120)", statistics.median(r[1] for r in runs) * 1e3, "ms")
    record("sequence", "ms per extra frame (minus a 1-frame run)", statistics.median(r[0] for r in runs) * 1e3,
           "ms", "<= 5")


# ----------------------------------------------------------------------------- 5. start-up

def bench_startup(quick: bool) -> None:
    print("startup: `shaderlab render FILE.glsl -o a.png` at 512x512, whole process")
    with tempfile.TemporaryDirectory() as tmp:
        def once() -> float:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "shaderlab", "render", str(TRIVIAL), "--size", "512x512",
                            "-o", os.path.join(tmp, "a.png")], check=True)
            return time.perf_counter() - t0

        def python_only() -> float:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True)
            return time.perf_counter() - t0

        once()
        runs = 5 if quick else 11
        record("startup", "bare python interpreter", median_of(python_only, runs), "s")
        record("startup", "shaderlab render, whole process", median_of(once, runs), "s", "< 0.3")


# ----------------------------------------------------------------------------- 6. hot reload

def bench_reload(ctx, quick: bool) -> None:
    print("reload: watch mode, source write -> new image on disk")
    with tempfile.TemporaryDirectory() as tmp:
        shader = Path(tmp) / "live.glsl"
        out = Path(tmp) / "out.png"
        text = "void mainImage(out vec4 c, in vec2 p) {{ c = vec4({v}, p / iResolution.xy, 1.0); }}\n"
        shader.write_text(text.format(v="0.0"))
        proc = subprocess.Popen([sys.executable, "-m", "shaderlab", "watch", str(shader), "--size", "512x512",
                                 "-o", str(out)], stderr=subprocess.DEVNULL)
        try:
            while not out.exists():
                time.sleep(0.01)
            latencies = []
            for i in range(1, (6 if quick else 16) + 1):
                before = out.stat().st_mtime_ns
                time.sleep(0.2)
                t0 = time.perf_counter()
                shader.write_text(text.format(v=f"{i / 20:.3f}"))
                while True:
                    try:
                        if out.stat().st_mtime_ns != before:
                            break
                    except FileNotFoundError:
                        pass
                    time.sleep(0.001)
                latencies.append(time.perf_counter() - t0)
        finally:
            proc.terminate()
            proc.wait()
        # Compile time of the same program in this process: preprocess + compile + link.
        renderer = Renderer(ctx, shadertoy_scene(shader), (512, 512))
        p = renderer.scene.passes[0]

        def compile_once() -> float:
            t0 = time.perf_counter()
            prog = renderer._compile(p, ("bench", time.perf_counter()))
            prog.release()
            return time.perf_counter() - t0

        compile_s = median_of(compile_once, 7)
        renderer.release()
    latency = statistics.median(latencies)
    record("reload", "compile + link of the shader", compile_s * 1e3, "ms")
    record("reload", "write -> image on disk (median)", latency * 1e3, "ms")
    record("reload", "latency minus compile", (latency - compile_s) * 1e3, "ms", "<= 50")


SECTIONS = {"overhead": bench_overhead, "sequence": bench_sequence, "startup": bench_startup,
            "reload": bench_reload}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer runs")
    parser.add_argument("--json", help="also write the results as JSON to this file")
    parser.add_argument("--only", nargs="*", choices=sorted(SECTIONS), help="run only these sections")
    args = parser.parse_args()
    ctx = headless_context()
    print(f"renderer: {ctx.info['GL_RENDERER']}, {os.cpu_count()} CPUs")
    for name, fn in SECTIONS.items():
        if args.only and name not in args.only:
            continue
        needs_ctx = fn.__code__.co_varnames[:1] == ("ctx",)
        fn(ctx, args.quick) if needs_ctx else fn(args.quick)
    if args.json:
        Path(args.json).write_text(json.dumps({"renderer": ctx.info["GL_RENDERER"], "results": RESULTS}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
