#!/usr/bin/env python3
"""shaderlab's benchmark suite: one table (and --json) of times and ratios, each ratio measured
against its baseline in the same process and run.

    .venv/bin/python tools/bench.py [--quick] [--json out.json] [--only NAME ...]

Sections: overhead (runner vs hand-written moderngl loop), sequence (120 PNG frames),
startup (whole `shaderlab render` process), reload (watch: file write -> image on disk),
worley (128^3 bake vs vectorised numpy), volumetric (paper march vs optimised vs temporal,
with PSNR against a 512-step reference), scale (ms/frame against pixels and steps),
multiscatter (octave multiple scattering vs single scattering, path tracer ms per sample),
notebook (frames/s the live notebook view delivers to headless Chromium vs the lab alone, and
slider-change-to-frame latency; needs Chromium, Voila and Playwright),
instruments (per-pass timer queries on vs off, session replay vs plain frames),
compare (shaderlab.compare vs the two renders; numpy SSIM vs scikit-image),
production (--ssaa 4 against one sample, peak memory of a tiled 8192x8192 poster),
farm (volumetric_clouds on a local Ray cluster, 1 and 2 workers, against local --jobs 1 and 2),
cloudref (PSNR of the march modes against the path-traced clouds, tools/cloud_reference.py),
png (encode time and file size by PNG encoder, filter and level),
warm (a warm shaderlab.render() call vs hand-written moderngl).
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
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
# the checkout this script is in, unless SHADERLAB_TREE names another one to measure (A/B across versions)
sys.path.insert(0, os.environ.get("SHADERLAB_TREE", str(ROOT)))

from cloud_metrics import psnr, shown_at  # noqa: E402

import shaderlab  # noqa: E402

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
    renderer = shaderlab.open(TRIVIAL, size=size, ctx=ctx)
    # the very program text the lab compiles, from the public planner
    vertex, fragment = (stage.text for stage in shaderlab.plan(renderer.scene, size).passes[0].stages)
    prog = ctx.program(vertex_shader=vertex, fragment_shader=fragment)
    vao = ctx.vertex_array(prog, [])
    texture = ctx.texture(size, 4)
    fbo = ctx.framebuffer(color_attachments=[texture])
    buffer = bytearray(size[0] * size[1] * 4)
    if "uUVTransform" in prog:  # the full-screen vertex stage's vUV transform (identity for a whole frame)
        prog["uUVTransform"].value = (1.0, 1.0, 0.0, 0.0)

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
        t0 = time.perf_counter()
        for _ in range(frames):  # the lab's own frame loop, reading the screen back like the hand-written one
            renderer.step()
            renderer.executor.read_raw()
        return (time.perf_counter() - t0) / frames

    hand_written(), runner()  # warm both
    pairs = [(hand_written(), runner()) for _ in range(5 if quick else 9)]
    base = statistics.median(p[0] for p in pairs)
    ours = statistics.median(p[1] for p in pairs)
    ratio = statistics.median(p[1] / p[0] for p in pairs)
    record("overhead", "hand-written moderngl loop", base * 1e3, "ms")
    record("overhead", "shaderlab Lab.step + readback", ours * 1e3, "ms")
    record("overhead", "ratio shaderlab / hand-written", ratio, "x", "<= 1.05")
    for obj in (vao, prog, fbo, texture):
        obj.release()
    renderer.close()


def _render_seconds(*args: str, env: dict | None = None, quiet: bool = False) -> float:
    """Wall-clock seconds of one whole `shaderlab render ARGS...` process (start-up included)."""
    t0 = time.perf_counter()
    out = subprocess.DEVNULL if quiet else None
    subprocess.run(
        [sys.executable, "-m", "shaderlab", "render", *args], check=True, cwd=ROOT, env=env, stdout=out, stderr=out
    )
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- 4. sequences


def bench_sequence(quick: bool) -> None:
    print("sequence: 120 frames of a trivial shader at 512x512 to PNG files")
    runs = []
    for _ in range(3 if quick else 5):
        with tempfile.TemporaryDirectory() as tmp:
            total = _render_seconds(
                str(TRIVIAL), "--size", "512x512", "--frames", "120", "-o", os.path.join(tmp, "f%04d.png")
            )
            single = _render_seconds(str(TRIVIAL), "--size", "512x512", "-o", os.path.join(tmp, "one.png"))
        runs.append(((total - single) / 119, total / 120))
    record("sequence", "ms per frame (whole process / 120)", statistics.median(r[1] for r in runs) * 1e3, "ms")
    record(
        "sequence",
        "ms per extra frame (minus a 1-frame run)",
        statistics.median(r[0] for r in runs) * 1e3,
        "ms",
        "<= 5",
    )


# ----------------------------------------------------------------------------- 5. start-up


def _process_stats(argv: list[str], cwd: Path = ROOT, env: dict | None = None) -> tuple[float, float, float]:
    """(wall seconds, CPU seconds, peak resident MiB) of one whole process, from its own rusage."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed with exit code {proc.returncode}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def bench_startup(quick: bool) -> None:
    """A whole `shaderlab render FILE.glsl -o a.png` process (of SHADERLAB_TREE's checkout, if set)
    beside the naive Python floor (tools/raw_moderngl_png.py: moderngl, numpy, Pillow, the same
    shader and size), alternating round by round; medians of wall time, CPU time and peak memory,
    and their ratios. Python's bytecode is cached (in a temporary folder, whatever
    PYTHONDONTWRITEBYTECODE says), as an installed package has it: otherwise the figures would
    time the compiling of shaderlab's sources at every start. The interpreter is this script's:
    run the script with a plain install's Python to leave an editable install's import hook out."""
    tree = Path(os.environ.get("SHADERLAB_TREE", ROOT)).resolve()
    print(
        f"startup: `shaderlab render FILE.glsl -o a.png` at 512x512 ({tree}) vs a raw moderngl script, whole processes"
    )
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONPYCACHEPREFIX=f"{tmp}/bytecode")
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        ours = [sys.executable, "-m", "shaderlab", "render", str(TRIVIAL), "--size", "512x512", "-o", f"{tmp}/a.png"]
        raw = [sys.executable, str(ROOT / "tools" / "raw_moderngl_png.py"), str(TRIVIAL), "512x512", f"{tmp}/b.png"]
        bare = [sys.executable, "-c", "pass"]
        where = {"ours": tree, "raw": ROOT, "bare": ROOT}
        for name, argv in (("ours", ours), ("raw", raw)):  # warm the file cache, write the bytecode
            _process_stats(argv, where[name], env)
        rounds: dict[str, list[tuple[float, float, float]]] = {"ours": [], "raw": [], "bare": []}
        for _ in range(5 if quick else 11):
            for name, argv in (("ours", ours), ("raw", raw), ("bare", bare)):
                rounds[name].append(_process_stats(argv, where[name], env))

    def med(name: str, i: int) -> float:
        return statistics.median(r[i] for r in rounds[name])

    record("startup", "bare python interpreter", med("bare", 0), "s")
    record("startup", "raw moderngl script, whole process", med("raw", 0), "s")
    record("startup", "shaderlab render, whole process", med("ours", 0), "s", "< 0.3")

    def ratio(i: int) -> float:
        return statistics.median(o[i] / r[i] for o, r in zip(rounds["ours"], rounds["raw"], strict=True))

    record("startup", "ratio shaderlab / raw script (wall)", ratio(0), "x", "<= 0.83")
    record("startup", "CPU time, shaderlab", med("ours", 1), "s", "<= 0.192")
    record("startup", "CPU time, raw script", med("raw", 1), "s")
    record("startup", "ratio shaderlab / raw script (CPU)", ratio(1), "x")
    record("startup", "peak memory, shaderlab", med("ours", 2), "MiB", "<= 98")
    record("startup", "peak memory, raw script", med("raw", 2), "MiB")


# ----------------------------------------------------------------------------- 6. hot reload


def bench_reload(ctx, quick: bool) -> None:
    print("reload: watch mode, source write -> new image on disk")
    with tempfile.TemporaryDirectory() as tmp:
        shader = Path(tmp) / "live.glsl"
        out = Path(tmp) / "out.png"
        text = "void mainImage(out vec4 c, in vec2 p) {{ c = vec4({v}, p / iResolution.xy, 1.0); }}\n"
        shader.write_text(text.format(v="0.0"))
        proc = subprocess.Popen(
            [sys.executable, "-m", "shaderlab", "watch", str(shader), "--size", "512x512", "-o", str(out)],
            stderr=subprocess.DEVNULL,
        )
        try:
            while not out.exists():
                time.sleep(0.01)
            latencies = []
            for i in range(1, (6 if quick else 16) + 1):
                time.sleep(0.2)
                expected = round(i / 20 * 255)
                t0 = time.perf_counter()
                shader.write_text(text.format(v=f"{i / 20:.3f}"))
                while True:  # the new image, recognised by its pixels (not just a new mtime)
                    try:
                        if abs(int(np.asarray(Image.open(out))[0, 0, 0]) - expected) <= 1:
                            break
                    except (OSError, SyntaxError):
                        pass
                    time.sleep(0.0005)
                latencies.append(time.perf_counter() - t0)
        finally:
            proc.terminate()
            proc.wait()
        # Compile time of the same program in this process: preprocess + compile + link.
        scene = shaderlab.load_scene(shader)

        def compile_once() -> float:
            # a new comment each time, so the driver's shader cache cannot answer (a real edit misses it too)
            shader.write_text(text.format(v="0.5") + f"// {time.perf_counter_ns()}\n")
            t0 = time.perf_counter()
            vertex, fragment = (stage.text for stage in shaderlab.plan(scene, (512, 512)).passes[0].stages)
            ctx.program(vertex_shader=vertex, fragment_shader=fragment).release()
            return time.perf_counter() - t0

        compile_s = median_of(compile_once, 7)
    latency = statistics.median(latencies)
    record("reload", "compile + link of the shader", compile_s * 1e3, "ms")
    record("reload", "write -> image on disk (median)", latency * 1e3, "ms")
    record("reload", "latency minus compile", (latency - compile_s) * 1e3, "ms", "<= 50")


# ----------------------------------------------------------------------------- volumetric helpers


def _clouds_renderer(ctx, scene: str, size, **sets) -> "shaderlab.Lab":
    return shaderlab.open(scene, size=size, params={k: str(v) for k, v in sets.items()}, ctx=ctx)


def _clouds_frame(renderer: "shaderlab.Lab", frame: int, fps: float = 30.0) -> float:
    """Seconds for one frame, GL work finished (no readback: the targets are compared in float)."""
    t0 = time.perf_counter()
    renderer.draw(shaderlab.FrameInputs(time=frame / fps, time_delta=1.0 / fps, frame=frame))
    renderer.ctx.finish()
    return time.perf_counter() - t0


# The paper's march (sec. 3.1.6, eqs. 15-17): fixed view and light step counts, full density at every
# sample, no early exit; as the scene ships it (48 view / 6 light steps: `--set march_mode=0`), not
# 64 view steps, which is slower and would flatter the fast march.
PAPER_MARCH = {"march_mode": 0}
REFERENCE_MARCH = {"march_mode": 0, "view_steps": 512, "light_steps": 24}


# ----------------------------------------------------------------------------- 7. Worley bake

WORLEY_SCENE = """title = "Worley bake benchmark"
size = [8, 8]
[params.seed]
type = "int"
default = 1
[[targets]]
name = "worley"
kind = "3d"
size = [{n}, {n}, {n}]
format = "{fmt}"
[[passes]]
kind = "compute"
program = "volumetric/bake_noise.comp.glsl"
writes = "worley"
defines = {{ NOISE_TARGET = "worley", BASE_CELLS = {cells} }}
"""


def _lowbias32(x: np.ndarray) -> np.ndarray:
    x = x ^ (x >> np.uint32(16))
    x = x * np.uint32(0x7FEB352D)
    x = x ^ (x >> np.uint32(15))
    x = x * np.uint32(0x846CA68B)
    return x ^ (x >> np.uint32(16))


def _feature_points(cells: int, salt: int) -> np.ndarray:
    """Feature point offsets in [0, 1)^3 of every cell, (cells, cells, cells, 3) indexed [z, y, x]
    (lib/worley.glsl worleyFeatureOffset)."""
    with np.errstate(over="ignore"):
        base = _lowbias32(np.array([salt], np.uint32) * np.uint32(0x9E3779B9) + np.uint32(cells))
        index = np.arange(cells**3, dtype=np.uint32)
        h = base + np.uint32(3) * index
        units = [(_lowbias32(h + np.uint32(k)) >> np.uint32(8)).astype("f4") / 16777216.0 for k in range(3)]
    return np.stack(units, axis=-1).reshape(cells, cells, cells, 3)


def worley_f1_numpy(n: int, cells: int, salt: int) -> np.ndarray:
    """Vectorised F1 (cell units) at the texel centres of an n^3 texture, (n, n, n) indexed [z, y, x]:
    the 27 neighbouring cells of each texel's cell, as lib/worley.glsl worleyF1."""
    q = (np.arange(n, dtype="f4") + 0.5) / n * cells
    home = np.floor(q).astype(np.int64)
    local = q - home
    points = _feature_points(cells, salt)
    best = np.full((n, n, n), np.inf, "f4")
    for oz in (-1, 0, 1):
        cz = (home + oz) % cells
        for oy in (-1, 0, 1):
            cy = (home + oy) % cells
            for ox in (-1, 0, 1):
                cx = (home + ox) % cells
                f = points[cz[:, None, None], cy[None, :, None], cx[None, None, :]]  # (n, n, n, 3)
                dx = ox + f[..., 0] - local[None, None, :]
                dy = oy + f[..., 1] - local[None, :, None]
                dz = oz + f[..., 2] - local[:, None, None]
                np.minimum(best, dx * dx + dy * dy + dz * dz, out=best)
    return np.sqrt(best)


def worley_detail_numpy(n: int, base_cells: int, seed: int) -> np.ndarray:
    """The detail bake (bake_noise.comp.glsl without SHAPE): RGBA = Worley fbm at base, 2x, 4x, 8x cells."""
    channels = []
    for c in range(4):
        cells, salt = base_cells << c, seed * 64 + c * 8
        inverted = [np.clip(1.0 - worley_f1_numpy(n, cells << o, salt + o), 0.0, 1.0) for o in range(3)]
        channels.append(0.625 * inverted[0] + 0.25 * inverted[1] + 0.125 * inverted[2])
    return np.stack(channels, axis=-1)


def bench_worley(ctx, quick: bool) -> None:
    print("worley: bake of a 128^3 RGBA texture (4 channels x 3 octaves of Worley F1), GPU vs numpy")

    n, cells, seed = 128, 2, 1
    with tempfile.TemporaryDirectory() as tmp:
        renderers = {}
        for fmt in ("rgba8", "rgba32f"):
            path = Path(tmp) / f"worley_{fmt}.toml"
            path.write_text(WORLEY_SCENE.format(n=n, fmt=fmt, cells=cells))
            renderers[fmt] = shaderlab.open(path, size=(8, 8), params={"seed": seed}, ctx=ctx)
    gpu = renderers["rgba8"]
    _clouds_frame(gpu, 0)
    gpu_s = median_of(lambda: _clouds_frame(gpu, 0), 3 if quick else 7)
    _clouds_frame(renderers["rgba32f"], 0)
    baked = renderers["rgba32f"].read("worley")
    numpy_runs = []
    for _ in range(1 if quick else 3):
        t0 = time.perf_counter()
        expected = worley_detail_numpy(n, cells, seed)
        numpy_runs.append(time.perf_counter() - t0)
    numpy_s = statistics.median(numpy_runs)
    error = float(np.abs(baked - expected).max())
    record("worley", "GPU bake 128^3 rgba8 (compute pass)", gpu_s * 1e3, "ms")
    record("worley", "vectorised numpy, same noise (float32)", numpy_s * 1e3, "ms")
    record("worley", "speed-up GPU / numpy", numpy_s / gpu_s, "x")
    record("worley", "max |GPU rgba32f - numpy| over all texels", error * 1e6, "1e-6", "< 100")
    for r in renderers.values():
        r.close()


# ----------------------------------------------------------------------------- 2./3. volumetric


def bench_volumetric(ctx, quick: bool) -> None:
    print("volumetric: volumetric_clouds at 640x360, paper's fixed-step march vs fast march vs temporal;")
    print("  PSNR of the tone-mapped frame (peak 1) against a 512-step, 24-light-step reference of the same frame")
    size = (640, 360)
    runs = 5 if quick else 9
    paper = _clouds_renderer(ctx, "volumetric_clouds", size, **PAPER_MARCH)
    fast = _clouds_renderer(ctx, "volumetric_clouds", size)
    reference = _clouds_renderer(ctx, "volumetric_clouds", size, **REFERENCE_MARCH)
    _clouds_frame(reference, 0)
    still_reference = reference.read("radiance", "float32")
    _clouds_frame(paper, 0), _clouds_frame(fast, 0)
    pairs = [(_clouds_frame(paper, 0), _clouds_frame(fast, 0)) for _ in range(runs)]
    paper_s = statistics.median(p[0] for p in pairs)
    record(
        "volumetric",
        "paper march (mode 0 as shipped, 48 view / 6 light steps)",
        paper_s * 1e3,
        "ms",
        psnr=psnr(paper.read("radiance", "float32"), still_reference),
    )
    record("volumetric", "  its PSNR", RESULTS[-1]["psnr"], "dB")
    record("volumetric", "fast march (default, mode 1)", statistics.median(p[1] for p in pairs) * 1e3, "ms")
    record("volumetric", "  speed-up paper / fast", statistics.median(p[0] / p[1] for p in pairs), "x", ">= 8")
    record(
        "volumetric", "  PSNR fast vs reference", psnr(fast.read("radiance", "float32"), still_reference), "dB", ">= 35"
    )

    # Temporal: the clouds move with the wind, the camera is still. Steady state = after the first
    # 16 frames every pixel has been marched at least once; timed frames come after 2 full cycles.
    # Both temporal scenes: the full-resolution history (1 pixel in 16 marched a frame) and the
    # half-resolution one (1 in 64, upsampled by the tone map).
    for scene, label in (
        ("volumetric_clouds_temporal", "temporal (1 of 16 pixels/frame)"),
        ("volumetric_clouds_temporal_half", "temporal at half resolution (1 of 64 pixels/frame)"),
    ):
        temporal = _clouds_renderer(ctx, scene, size)
        warm, timed = 32, 16 if quick else 32
        temporal_times, paper_times = [], []
        for frame in range(warm + timed):
            dt = _clouds_frame(temporal, frame)
            if frame >= warm:
                temporal_times.append(dt)
                if frame % 4 == 0:
                    paper_times.append(_clouds_frame(paper, 0))
        last = warm + timed - 1
        _clouds_frame(reference, last)
        moving = psnr(shown_at(temporal.read("history", "float32"), size), reference.read("radiance", "float32"))
        temporal_s = statistics.median(temporal_times)
        paper_s = statistics.median(paper_times)
        record("volumetric", f"{label}, steady state", temporal_s * 1e3, "ms")
        record("volumetric", "  paper march, same run", paper_s * 1e3, "ms")
        record("volumetric", "  speed-up paper / temporal", paper_s / temporal_s, "x", ">= 25")
        record("volumetric", f"  PSNR temporal frame {last} vs reference of frame {last}", moving, "dB", ">= 35")
        temporal.close()
    for r in (paper, fast, reference):
        r.close()


# ----------------------------------------------------------------------------- cloudref


def bench_cloudref(ctx, quick: bool) -> None:
    """PSNR of each march mode against the path-traced clouds (tools/cloud_reference.py, cached)."""
    sys.path.insert(0, str(ROOT / "tools"))
    from cloud_reference import measure

    size, samples = ((160, 90), 256) if quick else ((320, 180), 512)
    print(f"cloudref: volumetric_clouds {size[0]}x{size[1]} against its path-traced reference ({samples} paths/pixel)")
    for name, value in measure(ctx, size, samples, {}):
        record("cloudref", name, value, "dB")


# ----------------------------------------------------------------------------- scale


def _linear_fit(xs, ys):
    slope, intercept = np.polyfit(xs, ys, 1)
    predicted = slope * np.asarray(xs) + intercept
    ss_res = float(np.sum((np.asarray(ys) - predicted) ** 2))
    ss_tot = float(np.sum((np.asarray(ys) - np.mean(ys)) ** 2))
    return slope, intercept, 1.0 - ss_res / ss_tot


def bench_scale(ctx, quick: bool) -> None:
    print("scale: volumetric_clouds ms per frame against pixels (both modes) and view steps (mode 0)")
    runs = 3 if quick else 5
    sizes = [(320, 180), (640, 360), (1280, 720), (1920, 1080)]
    for mode, label in ((1, "fast"), (0, "paper")):
        sets = {"march_mode": mode} if mode else dict(PAPER_MARCH)
        pixels, ms = [], []
        for size in sizes:
            r = _clouds_renderer(ctx, "volumetric_clouds", size, **sets)
            _clouds_frame(r, 0)
            ms.append(median_of(lambda r=r: _clouds_frame(r, 0), runs) * 1e3)
            pixels.append(size[0] * size[1] / 1e6)
            r.close()
            record("scale", f"{label} {size[0]}x{size[1]}", ms[-1], "ms", f"{ms[-1] / pixels[-1]:.1f} ms/Mpx")
        slope, intercept, r2 = _linear_fit(pixels, ms)
        record("scale", f"{label}: fit ms = a + b * Mpx, b", slope, "ms/Mpx", f"a = {intercept:.1f} ms, R^2 = {r2:.4f}")
    steps, ms = [32, 64, 128, 256], []
    for n in steps:
        r = _clouds_renderer(ctx, "volumetric_clouds", (640, 360), march_mode=0, view_steps=n, light_steps=6)
        _clouds_frame(r, 0)
        ms.append(median_of(lambda r=r: _clouds_frame(r, 0), runs) * 1e3)
        r.close()
        record("scale", f"paper 640x360, {n} view steps", ms[-1], "ms", f"{ms[-1] / n:.2f} ms/step")
    slope, intercept, r2 = _linear_fit(steps, ms)
    record("scale", "paper: fit ms = a + b * steps, b", slope, "ms/step", f"a = {intercept:.1f} ms, R^2 = {r2:.4f}")


# ----------------------------------------------------------------------------- multiple scattering


def _preset_renderer(ctx, scene: str, size, preset=None, **sets) -> "shaderlab.Lab":
    return shaderlab.open(scene, size=size, preset=preset, params={k: str(v) for k, v in sets.items()}, ctx=ctx)


def bench_multiscatter(ctx, quick: bool) -> None:
    print("multiscatter: cost of the octave multiple-scattering term (preset multiple_scattering) against")
    print("  single scattering (ms_model = 0), frames interleaved in the same run; and the path tracer")
    runs = 5 if quick else 11
    for scene, size in (
        ("density_grid", (256, 256)),
        ("volumetric_clouds", (640, 360)),
        ("volumetric_clouds_temporal", (640, 360)),
    ):
        single = _preset_renderer(ctx, scene, size, ms_octaves=1, ms_model=0)
        octaves = _preset_renderer(ctx, scene, size, preset="multiple_scattering")
        for frame in range(2):
            _clouds_frame(single, frame), _clouds_frame(octaves, frame)
        pairs = [(_clouds_frame(single, 2 + i), _clouds_frame(octaves, 2 + i)) for i in range(runs)]
        n = octaves.params["ms_octaves"]
        record(
            "multiscatter",
            f"{scene} {size[0]}x{size[1]}, single scattering",
            statistics.median(p[0] for p in pairs) * 1e3,
            "ms",
        )
        record("multiscatter", f"  {n} octaves", statistics.median(p[1] for p in pairs) * 1e3, "ms")
        record(
            "multiscatter",
            "  cost ratio octaves / single",
            statistics.median(p[1] / p[0] for p in pairs),
            "x",
            "<= 1.3",
        )
        single.close(), octaves.close()
    single = _preset_renderer(ctx, "density_grid", (256, 256), ms_model=0)
    grid = _preset_renderer(ctx, "density_grid", (256, 256), ms_model=1)
    bake_s = _clouds_frame(grid, 0)  # first frame: the two grid bakes and a frame
    _clouds_frame(single, 0)
    pairs = [(_clouds_frame(single, 1 + i), _clouds_frame(grid, 1 + i)) for i in range(runs)]
    record(
        "multiscatter",
        "density_grid 256x256, ms_model 1 (grid), per frame",
        statistics.median(p[1] for p in pairs) * 1e3,
        "ms",
    )
    record("multiscatter", "  cost ratio grid / single", statistics.median(p[1] / p[0] for p in pairs), "x", "<= 1.3")
    record("multiscatter", "  first frame: both 32^3 grid bakes + a frame", bake_s * 1e3, "ms")
    single.close(), grid.close()
    single = _preset_renderer(ctx, "density_grid", (256, 256), ms_model=0)
    field = _preset_renderer(ctx, "density_grid", (256, 256), ms_model=2)
    _clouds_frame(field, 0), _clouds_frame(single, 0)
    pairs = [(_clouds_frame(single, 1 + i), _clouds_frame(field, 1 + i)) for i in range(runs)]
    record(
        "multiscatter",
        "density_grid 256x256, ms_model 2 (light field), per frame",
        statistics.median(p[1] for p in pairs) * 1e3,
        "ms",
    )
    record("multiscatter", "  cost ratio light field / single", statistics.median(p[1] / p[0] for p in pairs), "x")
    single.close(), field.close()

    # the bakes alone, re-run by a new sigma_t (every bake reads it) at 16x16, less a frame that bakes
    # nothing, the light field's interleaved with the grid model's in this process
    bakers = {model: _preset_renderer(ctx, "density_grid", (16, 16), ms_model=model) for model in (1, 2)}
    bakes = {1: [], 2: []}
    for lab in bakers.values():
        _clouds_frame(lab, 0)
    for i in range(runs):
        for model, lab in bakers.items():
            lab.set(sigma_t=8.0 + 0.001 * (i + 1))
            bakes[model].append(_clouds_frame(lab, 0) - _clouds_frame(lab, 0))
    record("multiscatter", "  light-field bakes (density_grid default grid)", statistics.median(bakes[2]) * 1e3, "ms")
    record("multiscatter", "  grid-model bakes", statistics.median(bakes[1]) * 1e3, "ms")
    record(
        "multiscatter",
        "  bake ratio light field / grid model",
        statistics.median(b / a for a, b in zip(bakes[1], bakes[2], strict=True)),
        "x",
    )
    for lab in bakers.values():
        lab.close()

    path = _preset_renderer(ctx, "density_grid_path", (128, 128))
    _clouds_frame(path, 0)
    frame_s = median_of(lambda: _clouds_frame(path, 1), runs)
    record(
        "multiscatter",
        "density_grid_path 128x128, one sample per pixel (default grid)",
        frame_s * 1e3,
        "ms",
        f"{128 * 128 / frame_s / 1e6:.2f} Mpaths/s",
    )
    path.close()


# ----------------------------------------------------------------------------- production renders


def _peak_rss_mib(args: list[str]) -> tuple[float, float]:
    """(peak resident MiB, seconds) of `shaderlab ARGS` in a process of its own (measured by a parent
    whose only child it is, so no earlier process's peak counts)."""
    probe = (
        "import resource, subprocess, sys, time\n"
        "t0 = time.perf_counter()\n"
        "subprocess.run([sys.executable, '-m', 'shaderlab', *sys.argv[1:]], check=True)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0, time.perf_counter() - t0)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe, *args], check=True, capture_output=True, text=True, cwd=ROOT)
    rss, seconds = out.stdout.split()
    return float(rss), float(seconds)


def bench_production(ctx, quick: bool) -> None:
    print("production: --ssaa 4 cost against one sample (fragment-bound), tiled poster memory")
    size = (320, 180)
    runs = 3 if quick else 5

    def frame_seconds(lab, frames: int) -> float:
        t0 = time.perf_counter()
        for _ in range(frames):
            lab.step()
            lab.read()
        return (time.perf_counter() - t0) / frames

    one = shaderlab.open("sdf_primitives", size=size, ctx=ctx)
    aa = shaderlab.open("sdf_primitives", size=size, ssaa=4, ctx=ctx)
    frame_seconds(one, 2), frame_seconds(aa, 1)  # warm-up: compile, first allocations
    t_one = median_of(lambda: frame_seconds(one, 8), runs)
    t_aa = median_of(lambda: frame_seconds(aa, 1), runs)
    one.close(), aa.close()
    record("production", "sdf_primitives 320x180, 1 sample (ms/frame)", t_one * 1e3, "ms")
    record("production", "sdf_primitives 320x180, --ssaa 4 (ms/frame)", t_aa * 1e3, "ms")
    record("production", "--ssaa 4 / 1 sample", t_aa / t_one, "x", "<= 17")
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "poster.png")
        rss, seconds = _peak_rss_mib(["render", "sdf_primitives", "--size", "8192x8192", "-o", out])
        record("production", "tiled 8192x8192 sdf_primitives: peak RSS", rss, "MiB", "< 1024")
        record("production", "tiled 8192x8192 sdf_primitives: wall time", seconds, "s")
        if not quick:
            rss_small, _ = _peak_rss_mib(["render", "sdf_primitives", "--size", "1024x1024", "-o", out])
            record("production", "1024x1024 sdf_primitives (one tile): peak RSS", rss_small, "MiB")


# ----------------------------------------------------------------------------- 9. render farm


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _ray_cluster(cpus: int):
    """A throw-away local Ray head (`ray start --head --block` on free ports); (address, stop)."""
    import shutil
    import signal

    env = {**os.environ, "RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0"}
    env["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # with --node-ip-address=127.0.0.1: loopback only
    temp = tempfile.mkdtemp(prefix="slray")
    client, gcs = _free_port(), _free_port()
    ports = [f"--port={gcs}"]
    ports += [f"--{flag}={_free_port()}" for flag in ("dashboard-agent-listen-port", "metrics-export-port")]
    ports += [f"--{flag}={_free_port()}" for flag in ("runtime-env-agent-port", "dashboard-port")]
    head = subprocess.Popen(
        [str(Path(sys.executable).with_name("ray")), "start", "--head", "--block", f"--ray-client-server-port={client}"]
        + ["--node-ip-address=127.0.0.1"]  # a Ray head runs any code sent to it: not on the network
        + ports
        + [f"--num-cpus={cpus}", "--object-store-memory=200000000", "--include-dashboard=false", f"--temp-dir={temp}"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )

    def stop() -> None:
        head.terminate()  # SIGINT may be ignored (a background job); what is left goes with killpg
        try:
            head.wait(timeout=10)
        except subprocess.TimeoutExpired:
            head.kill()
        try:
            os.killpg(head.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        shutil.rmtree(temp, ignore_errors=True)

    # joined as a Ray driver (`--farm HOST:PORT`): the frames go through the object store, not
    # through a Ray Client server that would re-send every frame on the same two cores
    address = f"127.0.0.1:{gcs}"
    probe = [sys.executable, "-c", f"import ray; ray.init({address!r}, logging_level='ERROR')"]
    deadline = time.time() + 120

    def listening() -> bool:  # Ray itself retries a closed port for minutes
        import socket

        try:
            socket.create_connection(("127.0.0.1", gcs), timeout=1).close()
            return True
        except OSError:
            return False

    while not listening() or subprocess.run(probe, env=env, capture_output=True).returncode != 0:
        if time.time() > deadline:
            stop()
            raise RuntimeError("the Ray head did not start")
        time.sleep(1)
    return address, env, stop


def bench_farm(quick: bool) -> None:
    """volumetric_clouds at 640x360 to a PNG sequence: local --jobs 1 / 2 against the farm with 1 / 2
    workers on a local Ray cluster (2 CPUs, one llvmpipe thread per farm worker). Whole processes."""
    frames = 16 if quick else 64
    runs = 1 if quick else 3
    print(f"farm: volumetric_clouds 640x360, {frames} frames to PNG, whole `shaderlab render` processes")
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        print("  (skipped: pip install 'shaderlab[farm]')")
        return
    os.environ.update({"RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0"})  # before Ray is imported
    address, env, stop = _ray_cluster(2)
    load = os.getloadavg()[0]
    try:
        configs = {
            "local --jobs 1": ["--jobs", "1"],
            "local --jobs 2": ["--jobs", "2"],
            "farm, 1 worker": ["--farm", address, "--farm-workers", "1"],
            "farm, 2 workers": ["--farm", address, "--farm-workers", "2"],
        }

        def once(extra, count=frames) -> float:
            with tempfile.TemporaryDirectory() as tmp:
                args = [
                    "volumetric_clouds",
                    "--size",
                    "640x360",
                    "--frames",
                    str(count),
                    "-o",
                    os.path.join(tmp, "f%04d.png"),
                ]
                return _render_seconds(*args, *extra, env=env, quiet=True)

        times: dict[str, list[float]] = {name: [] for name in configs}
        start: dict[str, list[float]] = {name: [] for name in configs}
        for _ in range(runs):  # interleaved, so a burst of load on the shared machine hits every config
            for name, extra in configs.items():
                times[name].append(once(extra))
                start[name].append(once(extra, 1))
        med = {name: statistics.median(v) for name, v in times.items()}
        per_frame = {name: (med[name] - statistics.median(start[name])) / (frames - 1) for name in configs}
        for name in configs:
            record("farm", f"{name}: frames per second (whole process)", frames / med[name], "fps")
        for name in configs:
            record("farm", f"{name}: ms per frame after start-up", per_frame[name] * 1e3, "ms")
        record(
            "farm",
            "farm start-up (1-frame run) minus local's",
            statistics.median(start["farm, 1 worker"]) - statistics.median(start["local --jobs 1"]),
            "s",
        )
        record("farm", "2 workers / 1 worker throughput", med["farm, 1 worker"] / med["farm, 2 workers"], "x", ">= 1.8")
        record(
            "farm",
            "farm 2 workers / local --jobs 2 throughput",
            med["local --jobs 2"] / med["farm, 2 workers"],
            "x",
            ">= 0.9",
        )
        # the same two ratios after start-up (each worker compiles and bakes once): what a long render sees
        record(
            "farm",
            "2 workers / 1 worker throughput after start-up",
            per_frame["farm, 1 worker"] / per_frame["farm, 2 workers"],
            "x",
            ">= 1.8",
        )
        record(
            "farm",
            "farm 2 workers / local --jobs 2 throughput after start-up",
            per_frame["local --jobs 2"] / per_frame["farm, 2 workers"],
            "x",
            ">= 0.9",
        )
        record(
            "farm",
            "farm overhead per frame, 1 worker vs local --jobs 1",
            (per_frame["farm, 1 worker"] - per_frame["local --jobs 1"]) * 1e3,
            "ms",
        )
        # the fixed cost per frame (a Ray task, the pixels through the object store) on a trivial shader:
        # whole `render -o -` processes of n frames and of 1 frame, start-up subtracted
        n = 256 if quick else 1024

        def raw(extra, count) -> float:
            args = [str(TRIVIAL), "--size", "256x256", "--frames", str(count), "-o", "-"]
            return _render_seconds(*args, *extra, env=env, quiet=True)

        def steady(extra) -> float:
            return (raw(extra, n) - raw(extra, 1)) / (n - 1)

        farm_one = ["--farm", address, "--farm-workers", "1"]
        pairs = [(steady([]), steady(farm_one)) for _ in range(runs + 2)]
        local_ms = statistics.median(p[0] for p in pairs) * 1e3
        farm_ms = statistics.median(p[1] for p in pairs) * 1e3
        record("farm", "trivial shader 256x256, steady state: local ms per frame", local_ms, "ms")
        record("farm", "trivial shader 256x256, steady state: farm (1 worker) ms per frame", farm_ms, "ms")
        record("farm", "farm overhead per frame (trivial shader, steady state)", farm_ms - local_ms, "ms")
        # the machine is shared: the 1-minute load average before and after says how much CPU the runs had
        record("farm", "load average before / after (2 CPUs)", load, "", f"after {os.getloadavg()[0]:.1f}")
    finally:
        stop()


# ----------------------------------------------------------------------------- notebook view in a browser

_COUNTER_JS = """() => {
    const img = document.querySelector('.shaderlab-view-canvas img');
    window.__loads = [];
    img.addEventListener('load', () => window.__loads.push(performance.now()));
    window.__keys = [];
    document.addEventListener('keydown', () => window.__keys.push(performance.now()), true);
    return true;
}"""


def bench_notebook(quick: bool) -> None:
    """The view streaming sdf_primitives at 480x270 to headless Chromium (Voila serves the notebook).

    Delivered frames are counted in the page ('load' events of the picture); the lab alone is the
    same frame loop (draw + read back) in this process, measured while the view is paused, runs
    interleaved. Latency: a key press on a parameter slider (capture-phase timestamp) to the
    'load' of the next frame, with the view paused (one frame per change).
    """
    import shutil
    import socket

    print("notebook: live view of sdf_primitives at 480x270 in headless Chromium vs the lab alone")
    chromium = os.environ.get("SHADERLAB_CHROMIUM") or shutil.which("chromium")
    try:
        import voila  # noqa: F401
        from playwright.sync_api import sync_playwright
    except ImportError:
        chromium = None
    if chromium is None:
        print("  skipped: needs chromium, voila and playwright (the test extra)")
        return
    size = (480, 270)
    runs = 3 if quick else 5
    folder = Path(tempfile.mkdtemp(prefix="shaderlab-bench-nb-"))
    code = "import shaderlab.notebook\nv = shaderlab.notebook.view('sdf_primitives', size=(480, 270), scale=1)\nv"
    notebook = {
        "cells": [{"cell_type": "code", "execution_count": None, "metadata": {}, "outputs": [], "source": code}],
        "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    (folder / "bench.ipynb").write_text(json.dumps(notebook))
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    token = os.urandom(12).hex()
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    server = subprocess.Popen(
        [sys.executable, "-m", "voila", "bench.ipynb", "--no-browser", f"--port={port}", "--Voila.ip=127.0.0.1"]
        + [f"--token={token}"],
        cwd=folder,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    lab = shaderlab.open("sdf_primitives", size=size)
    lab.step(3)

    def lab_fps(frames: int = 15) -> float:
        t0 = time.perf_counter()
        for _ in range(frames):
            lab.step()
            lab.executor.read_raw()
        return frames / (time.perf_counter() - t0)

    try:
        for _ in range(150):
            try:
                socket.create_connection(("127.0.0.1", port), 0.2).close()
                break
            except OSError:
                time.sleep(0.2)
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu"])
            page = browser.new_page(viewport={"width": 1000, "height": 900})
            page.goto(f"http://127.0.0.1:{port}/?token={token}", timeout=90000)
            page.wait_for_selector(".shaderlab-view-canvas img", timeout=90000)
            page.evaluate(_COUNTER_JS)
            play = page.locator(".shaderlab-view-play")
            view_rates, lab_rates, kernel_ms = [], [], []
            window = 3.0 if quick else 5.0
            for _ in range(runs):
                play.click()  # pause
                page.wait_for_timeout(400)
                lab_rates.append(lab_fps())
                play.click()  # play
                page.wait_for_timeout(1000)
                n0 = page.evaluate("window.__loads.length")
                for _ in range(int(window / 0.5)):
                    page.wait_for_timeout(500)
                    status = page.locator(".shaderlab-view-status").inner_text()  # "frame N · X ms (F fps)"
                    kernel_ms.append(float(status.split("·")[1].split("ms")[0]))
                view_rates.append((page.evaluate("window.__loads.length") - n0) / window)
            lab_rate, view_rate = statistics.median(lab_rates), statistics.median(view_rates)
            record("notebook", "lab alone, sdf_primitives 480x270", lab_rate, "fps")
            record(
                "notebook",
                "view delivered to the browser",
                view_rate,
                "fps",
                f"{view_rate / lab_rate:.2f}x (target >= 0.8x)",
            )
            record(
                "notebook",
                "the view's own render + read-back while streaming",
                statistics.median(kernel_ms),
                "ms",
                f"lab alone {1000.0 / lab_rate:.1f} ms",
            )
            play.click()  # pause for the latency runs
            page.wait_for_timeout(800)
            handle = page.locator(".shaderlab-view-params .widget-slider .noUi-handle").first
            handle.focus()
            delays = []
            for i in range(runs * 2):
                page.evaluate("window.__loads = []; window.__keys = []")
                page.keyboard.press("ArrowRight" if i % 2 == 0 else "ArrowLeft")
                page.wait_for_function("window.__loads.length > 0", timeout=10000)
                delays.append(page.evaluate("window.__loads[0] - window.__keys[0]"))
                page.wait_for_timeout(700)  # past the lossless redraw of the frame
            frame_ms = 1000.0 / lab_rate
            delay = statistics.median(delays)
            record(
                "notebook",
                "slider change -> new frame in the page",
                delay,
                "ms",
                f"target < {2 * frame_ms + 50:.0f} ms (2 frames + 50 ms)",
            )
            browser.close()
    finally:
        lab.close()
        server.terminate()
        server.wait(10)
        shutil.rmtree(folder, ignore_errors=True)


def bench_instruments(ctx, quick: bool) -> None:
    print("instruments: per-pass timer queries (bench --passes, the live panel) on vs off, interleaved frames;")
    print("  the passes' GPU time against the frame's wall time; replaying a recorded session vs plain frames")
    runs = 7 if quick else 21
    lab = shaderlab.open("volumetric_clouds", size=(320, 180), ctx=ctx)
    for frame in range(2):
        _clouds_frame(lab, frame)
    pairs, covered = [], []
    for i in range(runs):
        lab.executor.time_passes = False
        off = _clouds_frame(lab, 2 + 2 * i)
        lab.executor.time_passes = True
        on = _clouds_frame(lab, 3 + 2 * i)
        pairs.append((off, on))
        covered.append(sum(lab.executor.pass_ms.values()) / 1e3 / on)
    lab.executor.time_passes = False
    record(
        "instruments",
        "volumetric_clouds 320x180, frame without queries",
        statistics.median(p[0] for p in pairs) * 1e3,
        "ms",
    )
    record(
        "instruments",
        "  with a timer query per pass: cost ratio",
        statistics.median(p[1] / p[0] for p in pairs),
        "x",
        "<= 1.1",
    )
    record("instruments", "  passes' GPU time / frame wall time", statistics.median(covered), "", "report")
    lab.close()

    from shaderlab.session import Recorder, load_session, replay_frames

    frames = 120
    with tempfile.TemporaryDirectory() as tmp:
        rec = Recorder(scene="feedback", size=(256, 256), fps=60.0, date=(2026.0, 0.0, 1.0, 0.0))
        for i in range(frames):
            mouse = (float(i), float(i), 0.0, 0.0)
            rec.frame(
                i / 60, i / 60, mouse=mouse, keys=(), camera=(0.0, 0.0, 1.0), params={"increment": 0.001 * (i % 7)}
            )
        rec.save(Path(tmp) / "s.toml")
        session = load_session(Path(tmp) / "s.toml")

        def plain() -> float:
            with shaderlab.open("feedback", size=(256, 256), ctx=ctx) as lab:
                t0 = time.perf_counter()
                lab.step(frames)
                lab.ctx.finish()
                return time.perf_counter() - t0

        def replay() -> float:
            with shaderlab.open("feedback", size=(256, 256), ctx=ctx) as lab:
                t0 = time.perf_counter()
                for _ in replay_frames(session, lab, 60.0):
                    pass
                lab.ctx.finish()
                return time.perf_counter() - t0

        ratios = []
        for _ in range(3 if quick else 7):
            base, replayed = plain(), replay()
            ratios.append(replayed / base)
        record(
            "instruments",
            f"replay of a {frames}-frame session (a change every frame) / plain frames",
            statistics.median(ratios),
            "x",
            "report",
        )


# ----------------------------------------------------------------------------- compare


def bench_compare(ctx, quick: bool) -> None:
    print("compare: shaderlab.compare of two scenes vs rendering them; numpy SSIM vs scikit-image")
    size, runs = (320, 180), 3 if quick else 7
    options = dict(size=size, ctx=ctx)

    def timed(fn) -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    renders = median_of(
        lambda: timed(
            lambda: (
                shaderlab.render("smin_blend", **options),
                shaderlab.render("smin_blend", params={"strength": 0.5}, **options),
            )
        ),
        runs,
    )
    compared = median_of(
        lambda: timed(lambda: shaderlab.compare("smin_blend", "smin_blend", params={"strength": 0.5}, **options)),
        runs,
    )
    record("compare", "two renders (smin_blend 320x180)", renders * 1e3, "ms")
    record("compare", "shaderlab.compare of the same two (psnr)", compared * 1e3, "ms", f"{compared / renders:.2f}x")
    result = shaderlab.compare(
        shaderlab.render("smin_blend", **options), shaderlab.render("smin_blend", params={"strength": 0.5}, **options)
    )
    ours = median_of(lambda: timed(lambda: result.ssim), runs)
    record("compare", "SSIM, numpy (Wang et al., 320x180 RGB)", ours * 1e3, "ms")
    try:
        from skimage.metrics import structural_similarity
    except ImportError:
        print("  (scikit-image not installed: no reference timing)")
        return
    a, b = result.a[..., :3], result.b[..., :3]
    kw = dict(channel_axis=2, data_range=255, gaussian_weights=True, sigma=1.5, use_sample_covariance=False)
    theirs = median_of(lambda: timed(lambda: structural_similarity(a, b, **kw)), runs)
    record("compare", "SSIM, scikit-image (same settings)", theirs * 1e3, "ms", f"numpy {ours / theirs:.2f}x")


def bench_png(ctx, quick: bool) -> None:
    """PNG encoders and levels on two kinds of frame: time to encode (median) and bytes written.

    shaderlab's encoder (`shaderlab.encode_png`: filters `sub` and `up`, deflate by zlib, zlib-ng or
    isal where installed, `shaderlab.png_encoders()`) beside Pillow's (adaptive filters, zlib), same pixels."""
    import io

    from PIL import Image

    from shaderlab import encode_png, png_encoders

    frames = {
        "gradient 512x512": shaderlab.render(str(TRIVIAL), size=(512, 512), ctx=ctx),
        "sdf_primitives 512x288": shaderlab.render("sdf_primitives", size=(512, 288), ctx=ctx),
    }
    runs = 3 if quick else 9
    print("png: encode time (median) and size of one frame, by encoder, filter and level")
    for name, image in frames.items():
        h, w, _ = image.shape
        raw = image[::-1].tobytes()
        for encoder in png_encoders():
            for filt in ("sub", "up"):
                for level in (1, 3, 6, 9):
                    settings = dict(bottom_up=True, level=level, filter=filt, encoder=encoder)
                    size = len(encode_png(raw, w, h, **settings))
                    ms = median_of(lambda raw=raw, w=w, h=h, settings=settings: encode_png(raw, w, h, **settings), runs)
                    record("png", f"{name}: {encoder} {filt} level {level}", ms * 1e3, "ms", f"{size / 1024:.1f} KiB")
        for level in (1, 6, 9):

            def pillow(image=image, level=level) -> bytes:
                out = io.BytesIO()
                Image.fromarray(image, "RGBA").save(out, format="PNG", compress_level=level)
                return out.getvalue()

            size = len(pillow())
            record(
                "png", f"{name}: Pillow level {level}", median_of(pillow, runs) * 1e3, "ms", f"{size / 1024:.1f} KiB"
            )


def bench_warm(ctx, quick: bool) -> None:
    """A warm `shaderlab.render()` call beside hand-written moderngl that compiles, draws, reads and
    releases each time (the same shader and size), alternating call by call."""
    import moderngl

    print("warm: shaderlab.render() in a warm process vs hand-written compile/draw/read/release, 512x512")
    source = TRIVIAL.read_text()
    vertex = "#version 330\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n"
    fragment = (
        "#version 330\nuniform vec3 iResolution;\nuniform float iTime;\nout vec4 o;\n"
        + source
        + "\nvoid main() { mainImage(o, gl_FragCoord.xy); }\n"
    )
    quad = np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes()

    def by_hand() -> None:
        prog = ctx.program(vertex_shader=vertex, fragment_shader=fragment)
        prog["iResolution"].value = (512.0, 512.0, 1.0)
        buf = ctx.buffer(quad)
        vao = ctx.vertex_array(prog, [(buf, "2f", "p")])
        fbo = ctx.simple_framebuffer((512, 512), components=4)
        fbo.use()
        vao.render(moderngl.TRIANGLE_STRIP)
        np.frombuffer(fbo.read(components=4), np.uint8).reshape(512, 512, 4)[::-1].copy()
        for obj in (vao, buf, fbo, prog):
            obj.release()

    def ours() -> None:
        shaderlab.render(str(TRIVIAL), size=(512, 512), ctx=ctx)

    for fn in (by_hand, ours, by_hand, ours):
        fn()
    hand, mine = [], []
    for _ in range(30 if quick else 100):
        for fn, out in ((by_hand, hand), (ours, mine)):
            t0 = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t0)
    record("warm", "hand-written compile/draw/read/release", statistics.median(hand) * 1e3, "ms")
    record("warm", "shaderlab.render()", statistics.median(mine) * 1e3, "ms")
    ratios = [m / h for m, h in zip(mine, hand, strict=True)]
    record("warm", "ratio shaderlab.render / hand-written", statistics.median(ratios), "x", "<= 1.2")


SECTIONS = {
    "overhead": bench_overhead,
    "sequence": bench_sequence,
    "startup": bench_startup,
    "reload": bench_reload,
    "worley": bench_worley,
    "volumetric": bench_volumetric,
    "cloudref": bench_cloudref,
    "scale": bench_scale,
    "multiscatter": bench_multiscatter,
    "farm": bench_farm,
    "notebook": bench_notebook,
    "instruments": bench_instruments,
    "compare": bench_compare,
    "production": bench_production,
    "png": bench_png,
    "warm": bench_warm,
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer runs")
    parser.add_argument("--json", help="also write the results as JSON to this file")
    parser.add_argument("--only", nargs="*", choices=sorted(SECTIONS), help="run only these sections")
    args = parser.parse_args()
    ctx = shaderlab.headless()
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
