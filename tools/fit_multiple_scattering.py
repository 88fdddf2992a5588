#!/usr/bin/env python3
"""Fit the octave multiple-scattering model (ms_octaves) of the ray marchers against full
multiple scattering, and print the error table of docs/techniques.md.

    .venv/bin/python tools/fit_multiple_scattering.py [--octaves 2 3 4 6 8] [--json FILE] [--table-only]

Ground truth: the Mitsuba 3 volpath references of tools/mitsuba_reference.py (tests/data/ms/*.npz,
mean of two seeds), which the GLSL path tracer density_grid_path matches (tests/test_path_tracer.py).
The model: `density_grid` at the same size and camera, rendered in-process with other parameters.
Metrics per case: energy = sum(model) / sum(reference); error = mean |bin(model) - bin(reference)|
over 4x4-pixel bins, divided by the mean of bin(reference) (so 0.15 = 15 % of the mean brightness).
Fitted on TRAIN, reported on all cases; HELD_OUT (one per grid and one per lighting) never enter the
fit. The search: every octave count, then a coarse grid over (a, b, c) refined twice around the best.
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from mitsuba_reference import CAMERA, CASES, DATA  # noqa: E402

HELD_OUT = ("cumulus_side", "puffs_back", "wisps_front")
TRAIN = tuple(name for name in CASES if name not in HELD_OUT)
SIZE = 48


def bin4(image: np.ndarray) -> np.ndarray:
    h, w = image.shape
    return image.reshape(h // 4, 4, w // 4, 4).mean(axis=(1, 3))


def metrics(model: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    energy = float(model.sum() / reference.sum())
    error = float(np.abs(bin4(model) - bin4(reference)).mean() / bin4(reference).mean())
    return energy, error


def load_reference(name: str) -> tuple[dict, np.ndarray, np.ndarray]:
    with np.load(DATA / f"{name}.npz") as z:
        params = json.loads(str(z["params"]))
        return params, (z["single_0"] + z["single_1"]) / 2.0, (z["multi_0"] + z["multi_1"]) / 2.0


class MarcherCases:
    """One density_grid renderer per grid, re-rendered with each case's lighting and the model's params."""

    def __init__(self, ctx, names):
        import shaderlab

        self.ctx = ctx
        self.cases = {name: load_reference(name) for name in names}
        self.renderers = {}
        for params, _, _ in self.cases.values():
            grid = params["grid"]
            if grid in self.renderers:
                continue
            lab = shaderlab.open("density_grid", size=(SIZE, SIZE), camera=CAMERA, ctx=ctx,
                                 textures={"density": DATA / "grids" / f"{grid}.npy"})
            self.renderers[grid] = (lab, dict(lab.params))

    def render(self, name: str, **model) -> np.ndarray:
        params, _, _ = self.cases[name]
        renderer, defaults = self.renderers[params["grid"]]
        renderer.set(**{**defaults, "sigma_t": params["sigma_t"], "albedo": params["albedo"], "g": params["g"],
                        "sun_dir": tuple(params["sun_dir"]), "sun_irradiance": params["sun_irradiance"], **model})
        renderer.goto(0).step()
        self.ctx.finish()
        return renderer.read("radiance", "float32")[..., 0].astype("f8")

    def score(self, names, **model) -> float:
        """Fit objective: mean over cases of the binned error plus |log energy|."""
        total = 0.0
        for name in names:
            energy, error = metrics(self.render(name, **model), self.cases[name][2])
            total += error + abs(np.log(max(energy, 1e-6)))
        return total / len(names)


def fit(cases: MarcherCases, octave_counts) -> dict:
    best = None
    for octaves in octave_counts:
        centre, span = (0.5, 0.5, 0.5), 0.4
        for _ in range(3):
            axes = [np.clip(np.linspace(c - span, c + span, 5), 0.02, 0.98) for c in centre]
            for a, b, c in itertools.product(*axes):
                if b > a + 1e-9:
                    continue  # b <= a keeps the octave sum bounded
                model = dict(ms_octaves=octaves, ms_attenuation=float(a), ms_contribution=float(b),
                             ms_eccentricity=float(c))
                s = cases.score(TRAIN, **model)
                if best is None or s < best[0]:
                    best = (s, model)
            centre, span = (best[1]["ms_attenuation"], best[1]["ms_contribution"], best[1]["ms_eccentricity"]), span / 3
        print(f"  up to {octaves} octaves: best objective {best[0]:.4f} {best[1]}", flush=True)
    return best[1]


def table(cases: MarcherCases, model: dict) -> list[dict]:
    rows = []
    for name in CASES:
        params, single_ref, multi_ref = cases.cases[name]
        single = cases.render(name, ms_octaves=1)
        octave = cases.render(name, **model)
        rows.append({"case": name, "held_out": name in HELD_OUT, "sigma_t": params["sigma_t"],
                     "single_energy": metrics(single, multi_ref)[0], "single_error": metrics(single, multi_ref)[1],
                     "octave_energy": metrics(octave, multi_ref)[0], "octave_error": metrics(octave, multi_ref)[1],
                     "single_vs_mitsuba_single": metrics(single, single_ref)})
    return rows


def print_table(rows, model) -> None:
    print(f"\nmodel: {model}\n")
    print("| case (sigma_t) | fit | single: energy | single: error | octaves: energy | octaves: error |")
    print("| --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['case']} ({r['sigma_t']:g}) | {'held out' if r['held_out'] else 'train'} | "
              f"{r['single_energy']:.3f} | {100 * r['single_error']:.1f} % | "
              f"{r['octave_energy']:.3f} | {100 * r['octave_error']:.1f} % |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--octaves", type=int, nargs="*", default=[2, 3, 4, 6, 8], help="octave counts to try")
    parser.add_argument("--model", default=None, help="skip the fit: JSON of ms_* values")
    parser.add_argument("--json", default=None, help="write the model and table to this file")
    args = parser.parse_args()
    import shaderlab

    cases = MarcherCases(shaderlab.headless(), list(CASES))
    model = json.loads(args.model) if args.model else fit(cases, args.octaves)
    rows = table(cases, model)
    print_table(rows, model)
    if args.json:
        Path(args.json).write_text(json.dumps({"model": model, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
