"""Errors in a Shadertoy JSON rendered directly name the JSON and the pass with the line of the
pass's own code (`x.json [Buffer A]:7`), never the temporary files the import wrote; the lines
are where each test put its mistake."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

GOOD = "void mainImage(out vec4 c, in vec2 f) { c = vec4(helper()); }"
BAD = "void mainImage(out vec4 c, in vec2 f) { c = vec4(nope); }"


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def export(path, buffer: list[str], image: list[str], common: list[str]):
    image_inputs = [{"id": "4dXGR8", "type": "buffer", "channel": 0}]
    passes = [
        {"name": "Buffer A", "type": "buffer", "code": "\n".join(buffer), "inputs": [], "outputs": [{"id": "4dXGR8"}]},
        {"name": "Common", "type": "common", "code": "\n".join(common), "inputs": [], "outputs": []},
        {"name": "Image", "type": "image", "code": "\n".join(image), "inputs": image_inputs, "outputs": []},
    ]
    path.write_text(
        json.dumps({"Shader": {"info": {"id": "t1", "name": "Broken", "username": "t"}, "renderpass": passes}})
    )


HELPER = "float helper() { return 0.5; }"


@pytest.mark.parametrize(
    "where, line, passes",
    [
        ("Buffer A", 7, dict(buffer=["// a"] * 6 + [BAD], image=[GOOD], common=[HELPER])),
        ("Image", 1, dict(buffer=[GOOD], image=[BAD], common=[HELPER])),
        ("Common", 2, dict(buffer=[GOOD], image=[GOOD], common=[HELPER, "float broken() { return nope; }"])),
    ],
)
def test_errors_name_the_json_and_the_pass(tmp_path, where, line, passes):
    export(tmp_path / "x.json", **passes)
    proc = run("render", "x.json", "--size", "8x8", "-o", "o.png", cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert f"x.json [{where}]:{line}: error:" in proc.stderr, proc.stderr
    assert "shaderlab-import" not in proc.stderr and ".glsl" not in proc.stderr, proc.stderr


def test_info_names_the_json_and_the_title(tmp_path):
    export(tmp_path / "x.json", buffer=[GOOD], image=[GOOD], common=[HELPER])
    proc = run("info", "x.json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0].split() == ["Broken", "(x.json)"]
