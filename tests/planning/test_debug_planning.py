"""The text side of printf and assert, without GL: which calls are rewritten, where they are (file and
line through #include), line numbers kept, and records decoded from words numpy made."""

from __future__ import annotations

import re

import numpy as np
import pytest

from shaderlab import Scene, plan
from shaderlab.base.errors import CompileError
from shaderlab.planning.debug import SLOT, decode, failures


def _fragment(text: str, folder=None, **files):
    """The plan of a one-pass scene from `text`, with `files` written into `folder` beside it."""
    for name, body in files.items():
        (folder / name).write_text(body)
    p = plan(Scene.from_glsl(text, size=(8, 8), base_dir=folder)).passes[0]
    if p.error:
        raise CompileError(p.error)
    return p


def test_calls_in_comments_strings_and_macros_are_left_alone_and_lines_are_kept(monkeypatch):
    text = (
        '#include "shaderlab/debug.glsl"\n'
        '// printf("in a comment %d", 1);\n'
        "/* assert(false); */\n"
        '#define SHOW(x) printf("%f", x)\n'
        "void mainImage(out vec4 c, in vec2 fc) {\n"
        '    printf("a=%f b=%v2f",\n'
        "           fc.x, // the column\n"
        "           fc);\n"
        "    c = vec4(0.0);\n"
        "}\n"
    )
    p = _fragment(text)
    (call,) = p.debug
    assert (call.kind, call.file, call.line) == ("printf", "shader.glsl", 6)
    stage = p.stages[-1]
    from shaderlab.planning import plan as planner

    monkeypatch.setattr(planner, "instrument", lambda expanded, *args: (expanded.body, ()))
    untouched = _fragment(text).stages[-1].text
    assert stage.text.count("\n") == untouched.count("\n")  # driver messages keep their line numbers
    assert '// printf("in a comment %d", 1);' in stage.text and "/* assert(false); */" in stage.text
    assert '#define SHOW(x) printf("%f", x)' in stage.text
    lines = stage.text.split("\n")
    call_line = next(i for i, line in enumerate(lines) if f"shaderlab_printf_{call.id}(fc.x" in line)
    assert lines[call_line + 1].strip() == "" and lines[call_line + 2].strip() == ";"  # the call's three lines


def test_a_call_in_an_included_file_names_that_file_and_line(tmp_path):
    helper = 'float twice(float x) {\n    float y = 2.0 * x;\n    printf("y=%.3f", y);\n    return y;\n}\n'
    text = (
        '#include "shaderlab/debug.glsl"\n#include "helper.glsl"\n'
        "void mainImage(out vec4 c, in vec2 fc) {\n    assert(twice(fc.x) > 0.0);\n    c = vec4(0.0);\n}\n"
    )
    p = _fragment(text, tmp_path, **{"helper.glsl": helper})
    printf, check = p.debug
    assert (printf.file, printf.line, printf.kind) == ("helper.glsl", 3, "printf")
    assert (check.file, check.line, check.condition) == ("shader.glsl", 4, "twice(fc.x) > 0.0")


def test_words_decode_to_the_values_numpy_encoded():
    text = (
        '#include "shaderlab/debug.glsl"\n'
        "void mainImage(out vec4 c, in vec2 fc) {\n"
        '    printf("f=%.3f i=%d u=%u b=%b v=%v2f iv=%v3d x=%x", 1.0, -3, 7u, true, fc, ivec3(1), 255u);\n'
        "    c = vec4(0.0);\n"
        "}\n"
    )
    (call,) = _fragment(text).debug
    typed = [(-2.71828, "f4"), (-5, "i4"), (4000000000, "u4"), (1, "u4"), (0.1, "f4"), (1e-8, "f4")]
    typed += [(-1, "i4"), (0, "i4"), (2**31 - 1, "i4"), (255, "u4")]
    words = np.array([np.array([v], dtype).view(np.uint32)[0] for v, dtype in typed], np.uint32)
    row = np.zeros((1, SLOT), np.uint32)
    row[0, :5] = [call.id, call.words, 3, 4, 0]
    row[0, 5 : 5 + len(words)] = words
    (record,) = decode((call,), 1, row)
    f, i, u, b, v, iv, x = record.values
    assert f == float(np.float32(-2.71828)) and i == -5 and u == 4000000000 and b is True
    assert v == (float(np.float32(0.1)), float(np.float32(1e-8))) and iv == (-1, 0, 2**31 - 1) and x == 255
    assert record.text() == (
        f"shader.glsl:3: (3, 4) f={float(np.float32(-2.71828)):.3f} i=-5 u=4000000000 b=true "
        f"v=({float(np.float32(0.1)):.6g}, {float(np.float32(1e-8)):.6g}) iv=(-1, 0, 2147483647) x=ff"
    )


def test_failures_count_per_call_and_sort_the_first_coordinates():
    text = (
        '#include "shaderlab/debug.glsl"\n'
        "void mainImage(out vec4 c, in vec2 fc) {\n    assert(fc.x < 4.0);\n    assert(fc.y < 4.0);\n"
        "    c = vec4(0.0);\n}\n"
    )
    first, second = _fragment(text).debug
    counters = np.zeros(512, np.uint32)
    counters[first.id], counters[second.id] = 3, 1
    rows = np.array([[first.id, 5, 2, 0], [second.id, 1, 6, 0], [first.id, 7, 1, 0], [first.id, 4, 1, 0]], np.uint32)
    a, b = failures((first, second), counters, len(rows), rows)
    assert (a.count, a.first) == (3, ((4, 1, 0), (7, 1, 0), (5, 2, 0)))
    assert (b.count, b.first) == (1, ((1, 6, 0),))


@pytest.mark.parametrize(
    "call, message",
    [
        ("printf(fc.x);", "printf: the first argument is the format, a string in double quotes"),
        ('printf("%d %d", 1);', "printf: the format has 2 conversion(s) and the call gives 1 value(s)"),
        ('printf("%y", 1);', "printf: unknown conversion '%y'"),
        ("assert(fc.x > 1.0, fc.y > 1.0);", "assert takes one condition, found 2 argument(s)"),
        (
            'printf("%v4f %v4f %v4f %v4f %v4f %v4f %v4f %v4f", v, v, v, v, v, v, v, v);',
            "printf: 32 value words; a record holds at most 31",
        ),
    ],
)
def test_bad_calls_name_the_file_and_line(call, message):
    text = (
        '#include "shaderlab/debug.glsl"\n'
        "void mainImage(out vec4 c, in vec2 fc) {\n    vec4 v = vec4(1.0);\n"
        f"    {call}\n    c = vec4(0.0);\n}}\n"
    )
    with pytest.raises(CompileError, match=re.escape("shader.glsl:4: " + message)):
        _fragment(text)


def test_a_call_before_the_include_says_so():
    text = (
        'float f(float x) {\n    printf("x=%f", x);\n    return x;\n}\n#include "shaderlab/debug.glsl"\n'
        "void mainImage(out vec4 c, in vec2 fc) { c = vec4(f(fc.x)); }\n"
    )
    with pytest.raises(CompileError, match=re.escape('shader.glsl:2: printf before #include "shaderlab/debug.glsl"')):
        _fragment(text)
