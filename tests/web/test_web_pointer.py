"""The page's pointer and keyboard against the lab's own `Pointer` (lab/pointer.py): a drag on the
picture gives the iMouse and the orbited camera the live window and the notebook would give, a held
key is the JavaScript code the keyboard texture takes. One browser."""

from __future__ import annotations

import pytest
from webpage_driver import pages, skip_without_browser

import shaderlab
from shaderlab.lab.pointer import Pointer
from shaderlab.scene.keyboard import browser_to_js


@pytest.fixture(scope="module")
def browser():
    skip_without_browser()
    with pages() as opened:
        yield opened


def test_drag_gives_the_pointers_imouse_and_orbit(browser, tmp_path):
    size = (160, 90)
    page = browser.open(shaderlab.export_html("sdf_primitives", tmp_path / "p.html", size=size))
    try:
        box = page.locator("#view").bounding_box()

        def render_pixels(x: float, y: float) -> tuple[float, float]:  # CSS pixels -> render pixels, y up
            return (x - box["x"]) * size[0] / box["width"], (box["y"] + box["height"] - y) * size[1] / box["height"]

        start = (box["x"] + 0.25 * box["width"], box["y"] + 0.5 * box["height"])
        end = (start[0] + 0.2 * box["width"], start[1] - 0.1 * box["height"])
        page.mouse.move(*start)
        page.mouse.down()
        page.mouse.move(*end)
        page.keyboard.down("a")
        live = page.evaluate("() => window.shaderlab.live()")
        page.keyboard.up("a")
        page.mouse.up()
    finally:
        page.close()
    pointer = Pointer()
    pointer.press(*render_pixels(*start))
    pointer.frame_mouse()  # the page drew a frame on the press (it is paused): the click frame is over
    pointer.move(*render_pixels(*end))
    assert live["mouse"] == pytest.approx(list(pointer.frame_mouse()), abs=1e-3)
    camera = pointer.camera(shaderlab.load_scene("sdf_primitives").camera, live["time"])
    assert live["camera"] == pytest.approx(list(camera.position), abs=1e-4)
    assert pointer.camera_offset != (0.0, 0.0, 1.0)  # the drag did turn the camera
    assert live["keys"] == [browser_to_js("a")]
