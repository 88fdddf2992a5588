"""`art = true` on a parameter: an art-directed term with a physical default. Scene.info lists the
art terms and the presets that set any of them away from its default; the key is checked like any
other. Independent source: the scene text itself (read with tomllib, not the scene reader)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from shaderlab.base.errors import SceneError
from shaderlab.scene.loaders import load_scene
from shaderlab.scene.model import Scene

PASS = '[[passes]]\nkind = "fullscreen"\nprogram = "p.glsl"\n'
TEXT = """
[params.powder]
default = true
art = true
[params.darkness]
default = 0.0
art = true
[params.extinction]
default = 36.0
[presets.physical]
darkness = 0.0
extinction = 50.0
[presets.moody]
darkness = 0.4
powder = false
[presets.thick]
extinction = 90.0
"""


def scene_from(tmp_path, text):
    (tmp_path / "p.glsl").write_text("void mainImage(out vec4 c, in vec2 p) { c = vec4(1.0); }\n")
    return Scene.from_toml(text + PASS, base_dir=tmp_path)


def test_info_lists_art_terms_and_the_presets_that_move_them(tmp_path):
    info = scene_from(tmp_path, TEXT).info()
    assert info["art_terms"] == ["powder", "darkness"]
    # `physical` sets an art term to its default and `thick` only a physical one: neither uses art terms
    assert info["art_presets"] == {"moody": ["darkness", "powder"]}
    assert {q["name"]: q["art"] for q in info["params"]} == {"powder": True, "darkness": True, "extinction": False}


def test_art_must_be_true_or_false(tmp_path):
    with pytest.raises(SceneError, match=r"\[params\.darkness\].*'art'"):
        scene_from(tmp_path, '[params.darkness]\ndefault = 0.0\nart = "yes"\n')


def test_cloud_scenes_mark_their_art_terms_and_the_presets_using_them():
    path = Path(__file__).resolve().parents[2] / "scenes" / "volumetric_clouds.toml"
    doc = tomllib.loads(path.read_text())
    art = [name for name, body in doc["params"].items() if body.get("art")]
    assert sorted(art) == ["ambient_strength", "back_scatter", "darkness_threshold", "use_powder"]
    expected = {
        preset: [k for k, v in values.items() if k in art and v != doc["params"][k]["default"]]
        for preset, values in doc["presets"].items()
    }
    expected = {k: v for k, v in expected.items() if v}
    assert "storm" in expected
    for name in ("volumetric_clouds", "volumetric_clouds_path"):
        info = load_scene(name).info()
        assert sorted(info["art_terms"]) == sorted(art)
        assert info["art_presets"] == expected
