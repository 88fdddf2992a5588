"""The lesson notebooks in docs/notebooks/ run top to bottom in a fresh kernel (nbclient), and what
each measured from its renders agrees with the closed form it states.

Every notebook asserts its own comparisons in its cells and ends by printing `CHECKS {json}`; this
test checks that no cell raised, that each expected measurement is there, and bounds it again. The
committed copies keep their outputs (they are read on a code host), so the test also checks that
they were saved after a run.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent.parent / "docs" / "notebooks"

# notebook -> {measurement: bound on it}; each value is |measured - closed form| (or a level count)
EXPECTED = {
    "01_sphere_tracing_smooth_min": {"dip_max_error": 1e-5, "neck_max_error": 1e-3},
    "02_phantom_history_buffer": {
        "harmonic_weight_error": 2e-3,
        "harmonic_levels": 1.0,
        "ema_levels": 1.5,
        "still_levels": 0.5 + 1e-6,
    },
    "03_beer_lambert_henyey_greenstein": {
        "box_transmittance_rel_error": 5e-3,
        "grid_transmittance_rel_error": 5e-3,
        "hg_norm_error": 1e-4,
        "hg_mean_cosine_error": 1e-4,
        "hg_render_rel_error": 1e-3,
    },
    "04_volumetric_cloud_layer": {},
}


def _checks(nb) -> dict:
    for cell in reversed(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream" and "CHECKS " in out.get("text", ""):
                line = next(x for x in out["text"].splitlines() if x.startswith("CHECKS "))
                return json.loads(line.removeprefix("CHECKS "))
    raise AssertionError("the notebook printed no CHECKS line")


def test_every_lesson_is_listed():
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_committed_notebook_keeps_its_outputs(name):
    nbformat = pytest.importorskip("nbformat", reason="nbformat (test extra) is not installed")
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code), "saved without running every cell"
    assert not [o for c in code for o in c.outputs if o.get("output_type") == "error"]
    assert any("image/png" in o.get("data", {}) for c in code for o in c.outputs), "no figure in the outputs"
    assert set(EXPECTED[name]) <= set(_checks(nb))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_runs_and_its_measurements_hold(name):
    nbformat = pytest.importorskip("nbformat", reason="nbformat (test extra) is not installed")
    nbclient = pytest.importorskip("nbclient", reason="nbclient (test extra) is not installed")
    pytest.importorskip("ipykernel", reason="ipykernel (test extra) is not installed")
    pytest.importorskip("matplotlib", reason="matplotlib (test extra) is not installed")
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
    with tempfile.TemporaryDirectory() as folder:  # the notebooks write nothing into the repository
        client = nbclient.NotebookClient(
            nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": folder}}
        )
        client.execute()  # raises CellExecutionError, with the cell and its traceback, if a cell fails
    checks = _checks(nb)
    for key, bound in EXPECTED[name].items():
        assert key in checks, f"{name}: no measurement '{key}'"
        assert abs(checks[key]) <= bound, f"{name}: {key} = {checks[key]} (bound {bound})"
    if name == "01_sphere_tracing_smooth_min":
        # shaderlab.compare: a correct student smin matches the library's; the misprinted eq. 3 does not
        assert checks["student_psnr"] == "inf" or checks["student_psnr"] >= 40
        assert checks["misprint_psnr"] < 25
    if name == "03_beer_lambert_henyey_greenstein":
        ratios = checks["energy_ratios"]
        # single scattering misses most of the light of this bright medium; every model adds some back
        assert ratios["single scattering"] < 0.3 < ratios["4 octaves"]
        assert abs(checks["single_bounce_agreement"] - 1) < 0.03  # path tracer, 1 bounce vs the march
    if name == "04_volumetric_cloud_layer":
        import numpy as np

        opacity = np.array(checks["opacity_grid"])
        assert opacity.shape == (4, 3)
        assert np.all(np.diff(opacity, axis=0) > 0) and np.all(np.diff(opacity, axis=1) < 0)
        assert np.all(np.diff(checks["absorption_brightness"]) < 0)
