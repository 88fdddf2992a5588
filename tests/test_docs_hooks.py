"""The docs site's generated pages (tools/docs_hooks.py): the command line reference holds what
argparse's own `--help` prints for every command, the parser is found under a new builder name,
and the uniforms table holds every declaration the planner would emit."""

from __future__ import annotations

import argparse
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "tools" / "docs_hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _help(*args: str) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "shaderlab", *args, "--help"], capture_output=True, text=True, cwd=ROOT, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def _sections(reference: str) -> dict[str, str]:
    parts = re.split(r"^## (\S+)$", reference, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def test_reference_lists_every_command_and_option_that_help_prints(hooks):
    reference = hooks.cli_reference()
    sections = _sections(reference)
    # argparse lists each subcommand indented by four spaces under the COMMAND metavar
    commands = re.findall(r"^    ([a-z][a-z-]*)(?:\s{2,}|$)", _help(), flags=re.M)
    assert len(commands) >= 10
    assert set(commands) <= set(sections), f"missing: {set(commands) - set(sections)}"
    for command in commands:
        # an option's line in --help starts with its flags, then two spaces and its help
        invocations = re.findall(r"^  (-\S.*?)(?:\s{2,}|$)", _help(command), flags=re.M)
        flags = {flag for text in invocations for flag in re.findall(r"(?<![\w-])(--?[a-zA-Z][\w-]*)", text)}
        flags.discard("-h")
        flags.discard("--help")
        missing = {flag for flag in flags if f"`{flag}" not in sections[command]}
        assert not missing, f"{command}: {sorted(missing)}"


def test_parser_is_found_under_build_parser(hooks, monkeypatch):
    import shaderlab.cli

    def build_parser() -> argparse.ArgumentParser:
        parser = argparse.ArgumentParser(prog="shaderlab")
        sub = parser.add_subparsers(dest="command")
        sub.add_parser("paint", help="a command only this parser has").add_argument("--brush", help="brush size")
        return parser

    monkeypatch.setattr(shaderlab.cli, "build_parser", build_parser, raising=False)
    sections = _sections(hooks.cli_reference())
    assert "a command only this parser has" in sections["paint"]
    assert "`--brush BRUSH` | brush size |" in sections["paint"]


def test_uniforms_table_holds_every_declared_uniform_with_its_type(hooks):
    from shaderlab.base.uniforms import declarations_for

    table = hooks.uniforms_table()
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(\w+)` \| `([\w\[\]0-9]+)` \|", table, flags=re.M)}
    for kind in ("fullscreen", "compute", "mesh"):
        for name, declaration in declarations_for(kind):
            glsl_type, declared_name = re.fullmatch(r"uniform (\w+) (\w+(?:\[\d+\])?);", declaration).groups()
            array = re.search(r"\[(\d+)\]", declared_name)
            expected = f"{glsl_type}[{array.group(1)}]" if array else glsl_type
            assert rows.get(name) == expected, f"{name}: table {rows.get(name)!r}, declaration {declaration!r}"
