"""Write a density volume for the density_grid scene: float32 .npy of shape (nz, ny, nx), x fastest.

The default is a soft cumulus-like blob (a few overlapping Gaussian puffs with a flat base),
deterministic for a given seed:  python tools/make_density.py scenes/data/density_default.npy
"""

from __future__ import annotations

import argparse

import numpy as np


def cumulus(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = (np.arange(n) + 0.5) / n * 2.0 - 1.0  # texel centres in the box [-1, 1]
    z, y, x = np.meshgrid(axis, axis, axis, indexing="ij")
    density = np.zeros((n, n, n))
    for _ in range(9):
        centre = rng.uniform([-0.45, -0.35, -0.45], [0.45, 0.25, 0.45])
        radius = rng.uniform(0.22, 0.4)
        r2 = ((x - centre[0]) ** 2 + (y - centre[1]) ** 2 + (z - centre[2]) ** 2) / radius**2
        density = np.maximum(density, np.exp(-2.0 * r2))
    density *= np.clip((y + 0.55) / 0.1, 0.0, 1.0)  # flat cloud base
    density = np.clip((density - 0.15) / 0.85, 0.0, 1.0)
    return density.astype("f4")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="path of the .npy to write")
    parser.add_argument("--size", type=int, default=48, help="texels per axis (default 48)")
    parser.add_argument("--seed", type=int, default=3, help="random seed (default 3)")
    args = parser.parse_args()
    np.save(args.output, cumulus(args.size, args.seed))


if __name__ == "__main__":
    main()
