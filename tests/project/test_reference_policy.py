"""The reference-image policy of tests/imaging.py: exact on the renderer that made the references,
the test's stated tolerance elsewhere, a missing reference fails under CI."""

from __future__ import annotations

import imaging
import numpy as np
import pytest


def test_reference_renderer_is_recorded():
    assert imaging.reference_renderer(), f"{imaging.RENDERER_FILE} names the renderer of the references"


def test_same_renderer_is_exact_up_to_one_level():
    made_by = imaging.reference_renderer()
    assert imaging.reference_tolerance(1.5, 64, made_by)[:2] == (1.0, 1.0)
    assert imaging.reference_tolerance(1.5, 64, made_by + " (other build)")[:2] == (1.5, 64)


def test_a_two_level_change_fails_on_the_reference_renderer(monkeypatch):
    from PIL import Image

    reference = np.asarray(Image.open(imaging.REFERENCES / "homogeneous_box.png").convert("RGBA")).copy()
    monkeypatch.setattr(imaging, "current_renderer", imaging.reference_renderer())
    imaging.assert_matches_reference(reference, "homogeneous_box", False, mean_tol=1.0, max_tol=24)
    changed = reference.copy()
    changed[5, 7, 1] = np.clip(int(changed[5, 7, 1]) + 2, 0, 255) if changed[5, 7, 1] < 250 else changed[5, 7, 1] - 2
    with pytest.raises(pytest.fail.Exception, match="max 2 .tolerance 1.0; same renderer"):
        imaging.assert_matches_reference(changed, "homogeneous_box", False, mean_tol=1.0, max_tol=24)
    monkeypatch.setattr(imaging, "current_renderer", "some other driver")
    imaging.assert_matches_reference(changed, "homogeneous_box", False, mean_tol=1.0, max_tol=24)


def test_missing_reference_fails_under_ci_and_skips_elsewhere(monkeypatch):
    image = np.zeros((4, 4, 4), "u1")
    monkeypatch.setenv("CI", "1")
    with pytest.raises(pytest.fail.Exception, match="missing reference image"):
        imaging.assert_matches_reference(image, "no_such_reference", False, mean_tol=1.0)
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="no_such_reference.png"):
        imaging.assert_matches_reference(image, "no_such_reference", False, mean_tol=1.0)


def test_regeneration_summary_lists_changes(tmp_path, monkeypatch):
    from PIL import Image

    monkeypatch.setattr(imaging, "REFERENCES", tmp_path)
    monkeypatch.setattr(imaging, "RENDERER_FILE", tmp_path / "RENDERER.txt")
    monkeypatch.setattr(imaging, "FAILURES", tmp_path / "failures")
    monkeypatch.setattr(imaging, "REGEN_SUMMARY", tmp_path / "failures" / "summary.md")
    monkeypatch.setattr(imaging, "regen_records", [])
    monkeypatch.setattr(imaging, "current_renderer", "test renderer")
    old = np.full((8, 8, 4), 100, "u1")
    Image.fromarray(old, "RGBA").save(tmp_path / "a.png")
    new = old.copy()
    new[:2, :, 0] = 110  # a quarter of the pixels, by 10 levels
    imaging.assert_matches_reference(new, "a", True, mean_tol=1.0)
    imaging.assert_matches_reference(new, "b", True, mean_tol=1.0)
    text = imaging.write_regen_summary().read_text()
    assert "| a | CHANGED | 0.833 | 10 | 25.00 % |" in text
    assert "| b | new |" in text
    assert (tmp_path / "RENDERER.txt").read_text().strip() == "test renderer"
