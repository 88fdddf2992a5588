"""Preprocessor: includes, include-once, cycles, #line mapping of real Mesa errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderlab.base.errors import CompileError
from shaderlab.planning.plan import glsl_version
from shaderlab.source.assemble import LINE_STRIDE, assemble, diagnostics, expand, format_diagnostics


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_include_relative_then_search_path(tmp_path):
    lib = tmp_path / "lib"
    write(lib, "b.glsl", "float b() { return 2.0; }\n")
    write(tmp_path / "src", "near.glsl", "float near() { return 1.0; }\n")
    root = write(tmp_path / "src", "main.glsl", '#include "near.glsl"\n#include "b.glsl"\nvoid main() {}\n')
    e = expand(root, [lib])
    assert [p.name for p in e.files] == ["main.glsl", "near.glsl", "b.glsl"]
    assert "float near()" in e.body and "float b()" in e.body


def test_each_file_included_once(tmp_path):
    write(tmp_path, "common.glsl", "float shared_value() { return 1.0; }\n")
    write(tmp_path, "a.glsl", '#include "common.glsl"\nfloat a() { return shared_value(); }\n')
    root = write(tmp_path, "main.glsl", '#include "common.glsl"\n#include "a.glsl"\nvoid main() {}\n')
    e = expand(root, [])
    assert e.body.count("float shared_value()") == 1


def test_cycle_is_an_error_with_the_chain(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "a.glsl", '#include "b.glsl"\n')
    write(tmp_path, "b.glsl", '#include "a.glsl"\n')
    root = write(tmp_path, "main.glsl", '#include "a.glsl"\nvoid main() {}\n')
    with pytest.raises(CompileError) as err:
        expand(root, [])
    message = str(err.value)
    assert "include cycle" in message
    assert message == "b.glsl:1: include cycle: main.glsl -> a.glsl -> b.glsl -> a.glsl"


def test_missing_include_names_file_and_line(tmp_path):
    root = write(tmp_path, "main.glsl", 'void f() {}\n#include "nowhere.glsl"\n')
    with pytest.raises(CompileError, match=r'main\.glsl:2: cannot find include "nowhere\.glsl"'):
        expand(root, [])


def test_error_in_included_file_maps_to_its_line(ctx, tmp_path, monkeypatch):
    """A real Mesa compile: the error is reported at the include's own file and line."""
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "lib/helpers.glsl", "// helpers\n\nfloat helper() {\n    return missing_name;\n}\n")
    root = write(
        tmp_path, "main.glsl", '#include "lib/helpers.glsl"\nout vec4 color;\nvoid main() { color = vec4(helper()); }\n'
    )
    version = glsl_version(ctx.version_code)  # 430, or 410 on a 4.1 context
    e = expand(root, [], version=version)
    text = assemble(e, "fragment", [], [("iTime", "uniform float iTime;")])
    import moderngl

    vertex = f"#version {version} core\nvoid main() {{ gl_Position = vec4(0.0); }}\n"
    with pytest.raises(moderngl.Error) as err:
        ctx.program(vertex_shader=vertex, fragment_shader=text)
    diags = diagnostics(str(err.value).split("fragment_shader")[-1], e)
    # Pinned format: path:LINE: severity: message, then the source line indented by four spaces.
    assert format_diagnostics(diags).splitlines()[:2] == [
        "lib/helpers.glsl:4: error: `missing_name' undeclared",
        "    return missing_name;",
    ]


def test_error_in_root_after_include_keeps_line_numbers(ctx, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "inc.glsl", "float a() { return 1.0; }\nfloat b() { return 2.0; }\n")
    root = write(
        tmp_path,
        "root.glsl",
        '#version 330\n#include "inc.glsl"\nout vec4 c;\nvoid main() {\n    c = vec4(undefined_here);\n}\n',
    )
    version = glsl_version(ctx.version_code)
    e = expand(root, [], version=version)
    text = assemble(e, "fragment", [("A", "1")], [])
    import moderngl

    vertex = f"#version {version} core\nvoid main() {{ gl_Position = vec4(0); }}\n"
    with pytest.raises(moderngl.Error) as err:
        ctx.program(vertex_shader=vertex, fragment_shader=text)
    diags = diagnostics(str(err.value).split("fragment_shader")[-1], e)
    assert (diags[0].path.name, diags[0].line) == ("root.glsl", 5)
    assert diags[0].source_line.strip() == "c = vec4(undefined_here);"


@pytest.mark.parametrize(
    "log",
    [
        '0(3) : error C1008: undefined variable "q"',  # NVIDIA
        "ERROR: 0:3: 'q' : undeclared identifier",  # AMD / ANGLE / Apple
        "0:3(5): error: `q' undeclared",  # Mesa, plain line numbers
    ],
)
def test_other_driver_formats(tmp_path, log):
    root = write(tmp_path, "x.glsl", "void main() {\n  float a = 1.0;\n  a = q;\n}\n")
    e = expand(root, [])
    # Lines without our stride encoding name the source string; source 1 is the root file.
    log = log.replace("0(3)", "1(3)").replace("0:3", "1:3")
    (d,) = diagnostics(log, e)
    assert (d.path.name, d.line, d.severity) == ("x.glsl", 3, "error")
    assert d.source_line.strip() == "a = q;"


def test_stride_encoded_line_from_any_driver(tmp_path):
    write(tmp_path, "inc.glsl", "float one;\nfloat two;\n")
    root = write(tmp_path, "r.glsl", '#include "inc.glsl"\nvoid main() {}\n')
    e = expand(root, [])
    (d,) = diagnostics(f"ERROR: 0:{2 * LINE_STRIDE + 2}: bad", e)
    assert (d.path.name, d.line, d.source_line) == ("inc.glsl", 2, "float two;")


def test_binary_and_empty_files(tmp_path):
    (tmp_path / "bin.glsl").write_bytes(b"\x00\x01\x02")
    (tmp_path / "empty.glsl").write_text("  \n")
    with pytest.raises(CompileError, match="not a text file"):
        expand(tmp_path / "bin.glsl", [])
    with pytest.raises(CompileError, match="empty"):
        expand(tmp_path / "empty.glsl", [])
