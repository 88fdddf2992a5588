"""A shader the browser's compiler rejects: the page shows `file:line: message` over the picture, with
the original file (an include's own name and line, not the assembled program's). One browser."""

from __future__ import annotations

import pytest
from webpage_driver import pages, skip_without_browser

import shaderlab


@pytest.fixture(scope="module")
def browser():
    skip_without_browser()
    with pages() as opened:
        yield opened


def test_compile_error_names_the_original_file_and_line(browser, tmp_path):
    (tmp_path / "helpers.glsl").write_text("// helpers\nfloat shade(float x) {\n    return x * undefined_gain;\n}\n")
    (tmp_path / "broken.glsl").write_text(
        '#include "helpers.glsl"\n'
        "void mainImage(out vec4 color, in vec2 pixel) {\n"
        "    color = vec4(shade(pixel.x), 0.0, 0.0, 1.0);\n"
        "    color.g = missing_value;\n"
        "}\n"
    )
    page = browser.open(shaderlab.export_html(tmp_path / "broken.glsl", tmp_path / "broken.html"))
    try:
        errors = page.evaluate("() => window.shaderlab.errors()")
        shown = page.locator("#errors")
        assert shown.is_visible()
        text = shown.inner_text()
        assert any(e.startswith("helpers.glsl:3: ") and "undefined_gain" in e for e in errors), errors
        assert any(e.startswith("broken.glsl:4: ") and "missing_value" in e for e in errors), errors
        assert "helpers.glsl:3: " in text and "broken.glsl:4: " in text
        # the frame goes on (magenta where the pass has no program), the overlay stays over it
        box = page.locator("#view").bounding_box()
        overlay = shown.bounding_box()
        assert overlay["x"] == pytest.approx(box["x"]) and overlay["width"] == pytest.approx(box["width"])
        pixels, report = browser.render(page, time=0.0)
        assert report["errors"] == errors
        assert tuple(pixels[0, 0]) == (255, 0, 255, 255)
    finally:
        page.close()


def test_a_good_page_shows_no_errors(browser, tmp_path):
    page = browser.open(shaderlab.export_html("feedback", tmp_path / "good.html"))
    try:
        assert page.evaluate("() => window.shaderlab.errors()") == []
        assert not page.locator("#errors").is_visible()
    finally:
        page.close()
