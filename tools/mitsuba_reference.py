#!/usr/bin/env python3
"""Ground truth for the volume tests: Mitsuba 3 renders of shaderlab's density-grid medium.

    .venv/bin/pip install -e '.[mitsuba]'
    .venv/bin/python tools/mitsuba_reference.py [--spp 1024] [--size 48] [--only CASE ...] [--list]

For every case (a density grid made here, a lighting and a sigma_t) this writes
tests/data/ms/grids/GRID.npy (float32, (nz, ny, nx) over [-1, 1]^3, as density_grid reads) and
tests/data/ms/CASE.npz with four float32 (size, size) radiance images, row 0 at the top:
`single_0`, `single_1` (volpath max_depth = 2: single scattering) and `multi_0`, `multi_1`
(max_depth = -1: every order), each from an independent sampler seed, plus the case's parameters;
the ORDER_CASES write tests/data/light/CASE.npz, one pair of seeds per limit on the order of
scattering (ORDERS) and for every order.
Two seeds give the Monte Carlo noise of the references without knowing Mitsuba's internals; the
tests derive their tolerances from it.

The scene is shaderlab's convention in Mitsuba's terms: a `cube` ([-1, 1]^3, null BSDF) holding a
`heterogeneous` medium whose sigma_t is a trilinear, clamped `gridvolume` mapped onto the cube,
scaled by sigma_t, with the given albedo and an `hg` phase of asymmetry g (Mitsuba's g has the same
sign convention), lit by a `directional` emitter of the given irradiance travelling along -sun_dir;
a perspective camera with vertical fov and a box pixel filter; black background.
Mitsuba is only a tool dependency (the `mitsuba` extra); the tests read the committed files.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "ms"
GRID_SIZE = 32
CAMERA = {"position": (0.0, 0.0, 4.0), "target": (0.0, 0.0, 0.0), "fov": 40.0}


def _axis(n: int) -> np.ndarray:
    return (np.arange(n) + 0.5) / n * 2.0 - 1.0  # texel centres in [-1, 1]


def _value_noise(n: int, cells: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth tileable-free value noise on an n^3 grid: random values on a (cells+1)^3 lattice,
    trilinearly interpolated with a smoothstep fade."""
    lattice = rng.uniform(-1.0, 1.0, (cells + 1,) * 3)
    u = (np.arange(n) + 0.5) / n * cells
    i = np.minimum(u.astype(int), cells - 1)
    f = u - i
    f = f * f * (3.0 - 2.0 * f)
    result = np.zeros((n, n, n))
    for dz in (0, 1):
        for dy in (0, 1):
            for dx in (0, 1):
                wz = (f if dz else 1 - f)[:, None, None]
                wy = (f if dy else 1 - f)[None, :, None]
                wx = (f if dx else 1 - f)[None, None, :]
                result += wz * wy * wx * lattice[np.ix_(i + dz, i + dy, i + dx)]
    return result


def grid_cumulus(n: int = GRID_SIZE, seed: int = 1) -> np.ndarray:
    """A dense cauliflower cloud: a sphere of radius ~0.7 with a noise-displaced surface, flat base,
    density 1 inside and a soft shell."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(_axis(n), _axis(n), _axis(n), indexing="ij")
    r = np.sqrt(x * x + (1.3 * (y - 0.05)) ** 2 + z * z)
    bumps = 0.16 * _value_noise(n, 4, rng) + 0.08 * _value_noise(n, 8, rng)
    density = np.clip((0.72 + bumps - r) / 0.12, 0.0, 1.0)
    density *= np.clip((y + 0.45) / 0.08, 0.0, 1.0)
    return density.astype("f4")


def grid_puffs(n: int = GRID_SIZE, seed: int = 2) -> np.ndarray:
    """Several overlapping Gaussian puffs of varying density (a broken cumulus)."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(_axis(n), _axis(n), _axis(n), indexing="ij")
    density = np.zeros((n, n, n))
    for _ in range(7):
        centre = rng.uniform([-0.55, -0.3, -0.5], [0.55, 0.35, 0.5])
        radius = rng.uniform(0.2, 0.38)
        peak = rng.uniform(0.5, 1.0)
        r2 = ((x - centre[0]) ** 2 + (y - centre[1]) ** 2 + (z - centre[2]) ** 2) / radius**2
        density = np.maximum(density, peak * np.exp(-1.5 * r2))
    return np.clip((density - 0.1) / 0.9, 0.0, 1.0).astype("f4")


def grid_wisps(n: int = GRID_SIZE, seed: int = 3) -> np.ndarray:
    """Thin, stretched noise filaments filling much of the box (a stratus or fog bank)."""
    rng = np.random.default_rng(seed)
    _, y, _ = np.meshgrid(_axis(n), _axis(n), _axis(n), indexing="ij")
    noise = 0.6 * _value_noise(n, 3, rng) + 0.4 * _value_noise(n, 6, rng)
    layer = np.exp(-(((y + 0.1) / 0.45) ** 2))
    return np.clip(1.6 * (noise + 0.25) * layer, 0.0, 1.0).astype("f4")


GRIDS = {"cumulus": grid_cumulus, "puffs": grid_puffs, "wisps": grid_wisps}

# Lightings, as unit-ish vectors toward the sun (normalised below): behind the viewer (the cloud's
# lit face), from the side, and behind the cloud (forward scattering toward the camera).
LIGHTS = {"front": (0.35, 0.45, 0.82), "side": (1.0, 0.35, 0.0), "back": (-0.25, 0.3, -0.92)}

# name: (grid, light, sigma_t); albedo 0.99 and g 0.8 for every case, as the issue measured.
CASES = {
    f"{grid}_{light}": (grid, light, sigma)
    for grid, sigma in (("cumulus", 20.0), ("puffs", 12.0), ("wisps", 4.0))
    for light in LIGHTS
}
ALBEDO, G, IRRADIANCE = 0.99, 0.8, 3.0

# Cases by order of scattering (tests/light/), in octants the cases above leave out: name: (grid,
# vector toward the sun, sigma_t); albedo 0.95, g 0.7, irradiance 2. Each writes
# tests/data/light/CASE.npz with `order{N}_{seed}` for N in ORDERS (at most N scattering events:
# max_bounces N of density_grid_path, Mitsuba's max_depth N + 1) and `orderall_{seed}` (every order).
ORDER_CASES = {
    "puffs_backlit_right": ("puffs", (0.3, 0.2, -0.93), 12.0),
    "cumulus_from_below_left": ("cumulus", (-0.45, -0.35, 0.82), 10.0),
}
ORDERS = (1, 2, 4)
ORDER_ALBEDO, ORDER_G, ORDER_IRRADIANCE = 0.95, 0.7, 2.0
ORDER_DATA = ROOT / "tests" / "data" / "light"


def case_params(name: str) -> dict:
    if name in ORDER_CASES:
        grid, sun, sigma = ORDER_CASES[name]
        sun = np.asarray(sun, "f8")
        return {
            "grid": grid,
            "sigma_t": sigma,
            "albedo": ORDER_ALBEDO,
            "g": ORDER_G,
            "sun_dir": (sun / np.linalg.norm(sun)).tolist(),
            "sun_irradiance": ORDER_IRRADIANCE,
        }
    grid, light, sigma = CASES[name]
    sun = np.asarray(LIGHTS[light], "f8")
    return {
        "grid": grid,
        "light": light,
        "sigma_t": sigma,
        "albedo": ALBEDO,
        "g": G,
        "sun_dir": (sun / np.linalg.norm(sun)).tolist(),
        "sun_irradiance": IRRADIANCE,
    }


def render_mitsuba(
    mi,
    grid: np.ndarray,
    params: dict,
    size: int | tuple[int, int],
    spp: int,
    max_depth: int,
    seed: int,
    *,
    camera: dict = CAMERA,
    box_size=(1.0, 1.0, 1.0),
    rr_depth: int = 1000,
):
    """Radiance (height, width) of the grid filling the box -box_size..box_size; size: the square's
    side or (width, height). rr_depth: the depth from which Mitsuba plays Russian roulette."""
    T = mi.ScalarTransform4f
    sun = np.asarray(params["sun_dir"])
    width, height = (size, size) if isinstance(size, int) else size
    half = [float(v) for v in box_size]
    scene = mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "volpath", "max_depth": max_depth, "rr_depth": rr_depth},
            "sensor": {
                "type": "perspective",
                "fov": camera["fov"],
                "fov_axis": "y",
                "to_world": T().look_at(origin=list(camera["position"]), target=list(camera["target"]), up=[0, 1, 0]),
                "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}},
                "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
            },
            "sun": {"type": "directional", "direction": (-sun).tolist(), "irradiance": params["sun_irradiance"]},
            "medium_box": {
                "type": "cube",
                "to_world": T().scale(half),
                "bsdf": {"type": "null"},
                "interior": {
                    "type": "heterogeneous",
                    "albedo": params["albedo"],
                    "scale": params["sigma_t"],
                    "phase": {"type": "hg", "g": params["g"]},
                    "sigma_t": {
                        "type": "gridvolume",
                        "grid": mi.VolumeGrid(grid[..., None]),
                        "filter_type": "trilinear",
                        "wrap_mode": "clamp",
                        "to_world": T().translate([-v for v in half]) @ T().scale([2.0 * v for v in half]),
                    },
                },
            },
        }
    )
    image = np.asarray(mi.render(scene, spp=spp), dtype="f8")
    return image[..., 0] if image.ndim == 3 else image


def render_orders(mi, name: str, grid: np.ndarray, params: dict, args) -> None:
    """One of ORDER_CASES: two seeds of each order limit and of every order."""
    images = {}
    t0 = time.perf_counter()
    for label, depth in [*((str(n), n + 1) for n in ORDERS), ("all", -1)]:
        for seed in (0, 1):
            images[f"order{label}_{seed}"] = render_mitsuba(mi, grid, params, args.size, args.spp, depth, seed).astype(
                "f4"
            )
    np.savez_compressed(ORDER_DATA / f"{name}.npz", **images, params=json.dumps({**params, "spp": args.spp}))
    energies = "  ".join(
        f"{label} {(images[f'order{label}_0'] + images[f'order{label}_1']).sum() / 2:.2f}"
        for label in [*map(str, ORDERS), "all"]
    )
    print(f"{name:<24} energy by order limit: {energies}  ({time.perf_counter() - t0:.1f} s)", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=1024, help="samples per pixel per seed (default 1024)")
    parser.add_argument("--size", type=int, default=48, help="image size in pixels (default 48)")
    parser.add_argument("--only", nargs="*", default=None, help="cases to render (default: all)")
    parser.add_argument(
        "--variant",
        default="scalar_rgb",
        help="Mitsuba variant (default scalar_rgb; the llvm variants need an LLVM that Dr.Jit supports)",
    )
    parser.add_argument("--list", action="store_true", help="list the cases and exit")
    args = parser.parse_args()
    if args.list:
        for name in [*CASES, *ORDER_CASES]:
            print(name, json.dumps(case_params(name)))
        return
    try:
        import mitsuba as mi
    except ImportError:
        sys.exit("error: tools/mitsuba_reference.py needs Mitsuba 3: pip install -e '.[mitsuba]'")
    mi.set_variant(args.variant)
    (DATA / "grids").mkdir(parents=True, exist_ok=True)
    ORDER_DATA.mkdir(parents=True, exist_ok=True)
    for name in args.only or [*CASES, *ORDER_CASES]:
        if name not in CASES and name not in ORDER_CASES:
            sys.exit(f"error: unknown case '{name}'; cases: {', '.join([*CASES, *ORDER_CASES])}")
        params = case_params(name)
        grid = GRIDS[params["grid"]]()
        np.save(DATA / "grids" / f"{params['grid']}.npy", grid)
        if name in ORDER_CASES:
            render_orders(mi, name, grid, params, args)
            continue
        images = {}
        t0 = time.perf_counter()
        for kind, depth in (("single", 2), ("multi", -1)):
            for seed in (0, 1):
                images[f"{kind}_{seed}"] = render_mitsuba(mi, grid, params, args.size, args.spp, depth, seed).astype(
                    "f4"
                )
        np.savez_compressed(DATA / f"{name}.npz", **images, params=json.dumps({**params, "spp": args.spp}))
        single, multi = images["single_0"] + images["single_1"], images["multi_0"] + images["multi_1"]
        print(
            f"{name:<16} single/multi energy {single.sum() / multi.sum():.3f}  ({time.perf_counter() - t0:.1f} s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
