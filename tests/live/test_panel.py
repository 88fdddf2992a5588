"""The live parameter panel (ImGui over the scene) under a display (Xvfb in the test command).

The test scene writes its parameters into the pixel colour (red = level, green =
tint.g, blue = count / 10, black when lit is false), so the expected pixel of
every value is known without the program: round(255 * value).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
SCENE = HERE / "scenes" / "teaching" / "uniforms.toml"
pytestmark = [
    pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs a display (run under xvfb-run)"),
    pytest.mark.window_in_process,
]
pytest.importorskip("imgui_bundle", reason="the panel needs the `live` extra (imgui-bundle)")


@pytest.fixture
def app():
    from shaderlab.live.window import LiveApp

    live = LiveApp({"scene": str(SCENE), "size": (480, 360)}, fixed_fps=60, visible=True)
    yield live
    live.close()


def shot(app, path: Path) -> np.ndarray:
    app.step()
    app.screenshot(path)
    return np.asarray(Image.open(path)).astype(int)


def expected(level, green, count, lit=True):
    return np.array([round(255 * level), round(255 * green), round(255 * count / 10), 255]) * (
        1 if lit else np.array([0, 0, 0, 1])
    )


def show(app) -> None:
    app.panel.visible = True
    for _ in range(2):  # ImGui measures a new window's contents in its first frame, then fits its height
        app.step()


def outside_panel(app) -> tuple[int, int]:
    x, y, w, h = app.panel.rect
    return y + h + 5, x + w + 5  # (row, column) of a scene pixel right of and below the panel


def test_panel_changes_only_the_pixels_under_it(app, tmp_path):
    assert app.panel is not None and not app.panel.visible
    hidden = shot(app, tmp_path / "hidden.png")
    assert np.all(np.abs(hidden - expected(0.25, 0.5, 2)) <= 1)
    app.panel.toggle()
    app.step()  # ImGui measures a new window's contents in its first frame, then fits its height
    shown = shot(app, tmp_path / "shown.png")
    x, y, w, h = app.panel.rect
    assert w > 100 and h > 100  # a real panel, not a speck
    inside = np.zeros(hidden.shape[:2], bool)
    inside[y : y + h, x : x + w] = True
    changed = np.any(shown != hidden, axis=2)
    assert changed[inside].mean() > 0.5  # the panel covers its rectangle
    assert not changed[~inside].any()  # and nothing else


def test_setting_values_through_the_panel_changes_the_uniforms(app, tmp_path):
    show(app)
    row, col = outside_panel(app)
    app.panel.set_value("level", 0.75)
    app.panel.set_value("tint", (0.2, 1.0, 0.1))
    app.panel.set_value("count", 7)
    image = shot(app, tmp_path / "a.png")
    assert np.all(np.abs(image[row, col] - expected(0.75, 1.0, 7)) <= 1)
    app.panel.set_value("level", 3.0)  # a slider stops at the declared range [0, 1]
    app.panel.set_value("lit", False)
    image = shot(app, tmp_path / "b.png")
    assert app.lab.params["level"] == 1.0
    assert np.all(image[row, col] == expected(1.0, 1.0, 7, lit=False))


def test_preset_selector_and_copy_as_set(app, tmp_path, capsys):
    import shaderlab

    show(app)
    row, col = outside_panel(app)
    app.panel.apply_preset("bright")  # scene file: level = 1.0, count = 10
    image = shot(app, tmp_path / "preset.png")
    assert np.all(np.abs(image[row, col] - expected(1.0, 0.5, 10)) <= 1)
    app.panel.set_value("tint", (0.0, 0.25, 0.0))
    text = app.panel.copy_as_set()
    assert text in capsys.readouterr().err
    assert app.glfw.get_clipboard_string(None).decode() == text
    # Only what differs from the preset is copied; given back to the command line, it reproduces the values.
    args = text.split()
    assert args[0::2] == ["--preset", "--set"] and args[1] == "bright"
    scene = shaderlab.load_scene(SCENE)
    sets = {n: scene.check_param(n, v) for n, v in (a.split("=", 1) for a in args[3::2])}
    assert {**scene.param_values(args[1]), **sets} == app.lab.params


def test_tab_toggles_and_input_over_the_panel_goes_to_imgui(app):
    glfw, panel, handle = app.glfw, app.panel, app.window.handle
    panel._on_key(handle, glfw.KEY_TAB, 0, glfw.PRESS, 0)
    assert panel.visible
    show(app)
    x, y, w, h = panel.rect
    panel._on_cursor(handle, x + w / 2, y + h / 2)
    app.step()  # ImGui learns that the mouse hovers its window
    panel._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    assert not app.pressed  # the click went to the panel, not to the camera orbit
    panel._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    panel._on_cursor(handle, 470, 350)
    for _ in range(3):  # ImGui's input queue trickles: one press or release per frame
        app.step()
    panel._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    assert app.pressed  # over the scene the window's own handler gets it
    panel._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    panel._on_key(handle, glfw.KEY_TAB, 0, glfw.PRESS, 0)
    assert not panel.visible


def test_panel_values_survive_a_hot_reload(tmp_path):
    from shaderlab.live.window import LiveApp

    for name in ("uniforms.toml", "uniforms.frag.glsl"):
        shutil.copy(SCENE.parent / name, tmp_path / name)
    scene = tmp_path / "uniforms.toml"
    app = LiveApp({"scene": str(scene), "size": (160, 120)}, fixed_fps=60, visible=True)
    try:
        app.step()
        app.panel.set_value("level", 0.75)
        app.panel.set_value("count", 4)
        # The edit drops `count` and changes the default of `level`; the shader stops using count.
        text = scene.read_text()
        start, end = text.index("[params.count]"), text.index("[params.lit]")
        text = (text[:start] + text[end:]).replace("default = 0.25", "default = 0.5").replace("count = 10\n", "")
        scene.write_text(text)
        frag = tmp_path / "uniforms.frag.glsl"
        frag.write_text(frag.read_text().replace("float(count) / 10.0", "0.0"))
        image = shot(app, tmp_path / "after.png")
        assert app.lab.reloads >= 1 and not app.lab.errors
        assert "count" not in app.lab.params
        assert app.lab.params["level"] == 0.75  # the panel's value, not the new default
        assert np.all(np.abs(image[-1, -1] - expected(0.75, 0.5, 0)) <= 1)
        # A bad save: the panel shows the compile error with its file and line; the values stay.
        frag.write_text("void main() {\n    fragColor = vec4(no_such_name);\n}\n")
        app.panel.visible = True
        app.step()
        assert app.panel.shown_error is not None
        assert re.search(r"uniforms\.frag\.glsl:2\b.*no_such_name", app.panel.shown_error)
        assert app.lab.params["level"] == 0.75
    finally:
        app.close()


def test_a_parameter_of_a_once_pass_rebakes_it(tmp_path):
    from shaderlab.live.window import LiveApp

    app = LiveApp({"scene": str(SCENE.parent / "baked.toml"), "size": (64, 48)}, fixed_fps=60, visible=True)
    try:
        first = shot(app, tmp_path / "a.png")
        assert np.all(np.abs(first[..., :3] - round(255 * 0.25)) <= 1)
        app.panel.set_value("level", 0.75)
        image = shot(app, tmp_path / "b.png")
        assert np.all(np.abs(image[..., :3] - round(255 * 0.75)) <= 1)
    finally:
        app.close()


def test_panel_of_a_single_file_with_param_annotations(tmp_path):
    from shaderlab.live.window import LiveApp

    shader = tmp_path / "annotated.glsl"
    shader.write_text(
        'uniform float level; // @param 0..0.5 = 0.25 "red"\n'
        "uniform vec4 tint; // @color = 0.2, 0.4, 0.6, 1\n"
        "void mainImage(out vec4 c, in vec2 p) { c = vec4(level, tint.g, tint.b, 1.0); }\n"
    )
    app = LiveApp({"scene": str(shader), "size": (160, 120)}, fixed_fps=60, visible=True)
    try:
        show(app)  # draws a slider and a colour picker (vec4) from the annotations
        assert app.panel.scene.params["tint"].type == "color4"
        app.panel.set_value("level", 0.9)  # the annotation's range stops the slider at 0.5
        app.panel.set_value("tint", (0.0, 1.0, 0.2, 1.0))
        app.panel.visible = False
        image = shot(app, tmp_path / "a.png")
        assert app.lab.params["level"] == 0.5
        assert np.all(np.abs(image[-1, -1, :3] - np.array([round(255 * 0.5), 255, round(255 * 0.2)])) <= 1)
    finally:
        app.close()
