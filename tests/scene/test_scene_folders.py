"""Scene folders as people make them: a copied folder whose .toml is named after the original is
found by the folder's name; `new` refuses a name a shipped scene has (it would be shadowed)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import shaderlab
from shaderlab.base.errors import SceneError
from shaderlab.scene.loaders import find_scene

ROOT = Path(__file__).resolve().parents[2]
TEACHING = ROOT / "tests" / "scenes" / "teaching"


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def copied_scene(folder: Path) -> Path:
    """A copy of the teaching `uniforms` scene (its .toml, shader and presets) in `folder`."""
    folder.mkdir(parents=True)
    for name in ("uniforms.toml", "uniforms.frag.glsl"):
        shutil.copy(TEACHING / name, folder / name)
    return folder


def test_a_copied_folder_is_found_by_its_own_name(tmp_path, monkeypatch):
    copied_scene(tmp_path / "myscene")
    (tmp_path / "myscene" / "uniforms.presets.toml").write_text("")  # presets are not a second scene
    monkeypatch.chdir(tmp_path)
    assert find_scene("myscene") == Path("myscene") / "uniforms.toml"
    assert find_scene("./myscene").name == "uniforms.toml"
    assert shaderlab.load_scene("myscene").title == shaderlab.load_scene(TEACHING / "uniforms.toml").title


def test_a_folder_of_several_scenes_asks_which(tmp_path, monkeypatch):
    copied_scene(tmp_path / "two")
    shutil.copy(tmp_path / "two" / "uniforms.toml", tmp_path / "two" / "other.toml")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError, match=r"2 scene files \(other.toml, uniforms.toml\)"):
        find_scene("two")


def test_check_opens_a_copied_folder(tmp_path):
    copied_scene(tmp_path / "myscene")
    proc = run("check", "myscene", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.startswith("ok:"), proc.stderr


def test_new_refuses_a_shipped_scene_name(tmp_path):
    shipped = sorted(p.stem for p in shaderlab.list_scenes())
    assert "sky" in shipped
    proc = run("new", "sky", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "shipped scene" in proc.stderr and "my_sky" in proc.stderr, proc.stderr
    assert not (tmp_path / "sky").exists()
    proc = run("new", "my_sky", cwd=tmp_path)
    assert proc.returncode == 0 and (tmp_path / "my_sky" / "my_sky.toml").is_file(), proc.stderr
