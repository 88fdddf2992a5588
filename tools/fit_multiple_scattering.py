#!/usr/bin/env python3
"""Fit the multiple-scattering models of density_grid (the octaves, ms_octaves; the light field,
ms_model 2) against full multiple scattering, and print the error table of docs/techniques.md.

    .venv/bin/python tools/fit_multiple_scattering.py [--octaves 2 3 4 6 8] [--field-only] [--json FILE]

Ground truth: the Mitsuba 3 volpath references of tools/mitsuba_reference.py (tests/data/ms/*.npz,
mean of two seeds), which the GLSL path tracer density_grid_path matches (tests/test_path_tracer.py).
The model: `density_grid` at the same size and camera, rendered in-process with other parameters.
Metrics per case: energy = sum(model) / sum(reference); error = mean |bin(model) - bin(reference)|
over 4x4-pixel bins, divided by the mean of bin(reference) (so 0.15 = 15 % of the mean brightness).
Fitted on TRAIN, reported on all cases; HELD_OUT (one per grid and one per lighting) never enter the
fit. The search: for every octave count, coordinate descent over (a, b, c), then over (a, b, c,
ms_thickness); both fits are reported side by side (Wrenninge's octaves as published, and with the
escape correction). The light field (ms_model 2) has two view-side constants, ms_beam_g and ms_tail,
fitted the same way.
"""

from __future__ import annotations

import argparse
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
    """One density_grid renderer per case (its lighting set once, so the multiple-scattering bakes of
    ms_model 1 and 2 run once per case and model), re-rendered with the model's params."""

    def __init__(self, ctx, names):
        import shaderlab

        self.ctx = ctx
        self.cases = {name: load_reference(name) for name in names}
        self.renderers = {}
        for name, (params, _, _) in self.cases.items():
            lab = shaderlab.open(
                "density_grid",
                size=(SIZE, SIZE),
                camera=CAMERA,
                ctx=ctx,
                textures={"density": DATA / "grids" / f"{params['grid']}.npy"},
            )
            self.renderers[name] = (lab, dict(lab.params))

    def render(self, name: str, **model) -> np.ndarray:
        params, _, _ = self.cases[name]
        renderer, defaults = self.renderers[name]
        # Lab.set re-runs a `once` bake only when a parameter it reads changes
        renderer.set(
            **{
                **defaults,
                "sigma_t": params["sigma_t"],
                "albedo": params["albedo"],
                "g": params["g"],
                "sun_dir": tuple(params["sun_dir"]),
                "sun_irradiance": params["sun_irradiance"],
                "ms_model": 0,  # single scattering or the octaves, unless the model names another
                **model,
            }
        )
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


PARAMETERS = {  # name: (start, lowest, highest, first step)
    "ms_attenuation": (0.5, 0.02, 1.0, 0.2),
    "ms_contribution": (0.5, 0.02, 1.0, 0.2),
    "ms_eccentricity": (0.5, 0.0, 1.0, 0.2),
    "ms_thickness": (5.0, 0.0, 40.0, 2.0),
}
FIELD_PARAMETERS = {  # ms_model 2 (the baked light field): its two fitted view-side constants
    "ms_beam_g": (1.0, 0.0, 1.0, 0.1),
    "ms_tail": (0.9, 0.0, 0.99, 0.1),
}


def descend(cases: MarcherCases, model: dict, parameters: dict, free) -> tuple[float, dict]:
    """Coordinate descent: try each free parameter one step up and down, keep what lowers the
    objective, halve the steps when nothing does (six times)."""
    steps = {k: parameters[k][3] for k in free}
    score = cases.score(TRAIN, **model)
    for _ in range(6):
        improved = True
        while improved:
            improved = False
            for name in free:
                for sign in (1.0, -1.0):
                    low, high = parameters[name][1:3]
                    trial = {**model, name: float(np.clip(model[name] + sign * steps[name], low, high))}
                    trial_score = cases.score(TRAIN, **trial)
                    if trial_score < score - 1e-5:
                        model, score, improved = trial, trial_score, True
        steps = {k: v / 2.0 for k, v in steps.items()}
    return score, model


def fit_field(cases: MarcherCases) -> dict:
    """ms_model 2: fit ms_beam_g and ms_tail (the bakes do not read them, so they run once per case)."""
    model = {"ms_model": 2, **{k: v[0] for k, v in FIELD_PARAMETERS.items()}}
    score, model = descend(cases, model, FIELD_PARAMETERS, tuple(FIELD_PARAMETERS))
    print(f"  light field (ms_model 2): objective {score:.4f} {model}", flush=True)
    return model


def fit(cases: MarcherCases, octave_counts, free=tuple(PARAMETERS)) -> dict:
    """Coordinate descent per octave count; parameters not in `free` stay at their off value
    (ms_thickness = 0: Wrenninge's octaves as published)."""
    best = None
    for octaves in octave_counts:
        model = {"ms_octaves": octaves, **{k: (v[0] if k in free else 0.0) for k, v in PARAMETERS.items()}}
        score, model = descend(cases, model, PARAMETERS, free)
        print(f"  {octaves} octaves, free {', '.join(free)}: objective {score:.4f} {model}", flush=True)
        if best is None or score < best[0]:
            best = (score, model)
    return best[1]


def table(cases: MarcherCases, octave: dict, corrected: dict, field: dict) -> list[dict]:
    rows = []
    for name in CASES:
        params, single_ref, multi_ref = cases.cases[name]
        row = {"case": name, "held_out": name in HELD_OUT, "sigma_t": params["sigma_t"], "light": params["light"]}
        for label, model in (
            ("single", {"ms_octaves": 1}),
            ("octave", octave),
            ("corrected", corrected),
            ("grid", {"ms_model": 1}),
            ("field", field),
        ):
            row[f"{label}_energy"], row[f"{label}_error"] = metrics(cases.render(name, **model), multi_ref)
        row["single_vs_mitsuba_single"] = metrics(cases.render(name, ms_octaves=1), single_ref)
        rows.append(row)
    return rows


MODELS = ("single", "octave", "corrected", "grid", "field")


def print_table(rows, octave, corrected, field) -> None:
    print(f"\noctaves: {octave}\nwith escape correction: {corrected}\nlight field: {field}\n")
    print(
        "| case (sigma_t) | fit | single: energy, error | octaves: energy, error | octaves + escape: energy, error "
        "| grid (ms_model 1, not fitted): energy, error | light field (ms_model 2): energy, error |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        cells = " | ".join(f"{r[f'{k}_energy']:.2f}, {100 * r[f'{k}_error']:.0f} %" for k in MODELS)
        print(f"| {r['case']} ({r['sigma_t']:g}) | {'held out' if r['held_out'] else 'train'} | {cells} |")
    for subset, label in ((TRAIN, "train"), (HELD_OUT, "held out"), (tuple(CASES), "all")):
        picked = [r for r in rows if r["case"] in subset]
        cells = " | ".join(
            f"{np.mean([abs(r[f'{k}_energy'] - 1) for r in picked]) * 100:.0f} %, {np.mean([r[f'{k}_error'] for r in picked]) * 100:.0f} %"
            for k in MODELS
        )
        print(f"| mean {label}: abs(energy - 1), error | | {cells} |")
    cells = " | ".join(
        f"{max(abs(r[f'{k}_energy'] - 1) for r in rows) * 100:.0f} %, {max(r[f'{k}_error'] for r in rows) * 100:.0f} %"
        for k in MODELS
    )
    print(f"| worst of all: abs(energy - 1), error | | {cells} |")


FIGURE_ROWS = ("cumulus_front", "cumulus_side", "puffs_back")


def figure(cases: MarcherCases, octave: dict, path: Path, scale: int = 2) -> None:
    """docs/multiple_scattering.png: per row (FIGURE_ROWS), single scattering, the octaves, the grid
    model, the light field, density_grid_path (1,024 paths per pixel) and Mitsuba, one exposure per row
    (the Mitsuba image's 99th percentile maps to white, then gamma 2.2)."""
    from PIL import Image

    import shaderlab

    rows = []
    for name in FIGURE_ROWS:
        params, _, truth = cases.cases[name]
        images = [cases.render(name, **m) for m in ({"ms_octaves": 1}, octave, {"ms_model": 1}, {"ms_model": 2})]
        lab = shaderlab.open(
            "density_grid_path",
            size=(SIZE, SIZE),
            camera=CAMERA,
            ctx=cases.ctx,
            textures={"density": DATA / "grids" / f"{params['grid']}.npy"},
        )
        lab.set(
            sigma_t=params["sigma_t"],
            albedo=params["albedo"],
            g=params["g"],
            sun_dir=tuple(params["sun_dir"]),
            sun_irradiance=params["sun_irradiance"],
            samples_per_frame=32,
        )
        for frame in range(32):
            lab.goto(frame).step()
        cases.ctx.finish()
        images.append(lab.read("radiance", "float32")[..., 0].astype("f8"))
        lab.close()
        images.append(truth)
        white = np.percentile(truth, 99)
        rows.append(np.concatenate([np.clip(i / white, 0, 1) ** (1 / 2.2) for i in images], axis=1))
    picture = (np.concatenate(rows, axis=0) * 255 + 0.5).astype("u1")
    h, w = picture.shape
    Image.fromarray(picture).resize((w * scale, h * scale), Image.NEAREST).save(path)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--octaves", type=int, nargs="*", default=[2, 3, 4, 6, 8], help="octave counts to try")
    parser.add_argument(
        "--models", default=None, help="skip the fit: JSON [octave model, corrected model, light-field model]"
    )
    parser.add_argument(
        "--field-only", action="store_true", help="fit only the light field; the octaves from tests/data/ms/fit.json"
    )
    parser.add_argument(
        "--figure", default=None, help="also write the comparison figure (docs/multiple_scattering.png)"
    )
    parser.add_argument("--json", default=None, help="write the model and table to this file")
    args = parser.parse_args()
    import shaderlab

    cases = MarcherCases(shaderlab.headless(), list(CASES))
    if args.models:
        octave, corrected, field = json.loads(args.models)
    elif args.field_only:
        saved = json.loads((DATA / "fit.json").read_text())
        octave, corrected, field = saved["octave"], saved["corrected"], fit_field(cases)
    else:
        field = fit_field(cases)
        octave = fit(cases, args.octaves, free=("ms_attenuation", "ms_contribution", "ms_eccentricity"))
        corrected = fit(cases, args.octaves)
    rows = table(cases, octave, corrected, field)
    print_table(rows, octave, corrected, field)
    if args.figure:
        figure(cases, octave, Path(args.figure))
    if args.json:
        Path(args.json).write_text(
            json.dumps({"octave": octave, "corrected": corrected, "field": field, "rows": rows}, indent=1)
        )


if __name__ == "__main__":
    main()
