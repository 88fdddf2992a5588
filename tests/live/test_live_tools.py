"""The live window as an instrument, under a display (Xvfb in the test command): recorded sessions that
replay offline to the same frames, resizing, feedback resets, the target viewer, the NaN/Inf highlight,
the pixel inspector, compile errors on screen, per-pass timings and presets.

Expected values come from the scenes' definitions (a shader that writes a known function of its
inputs) or, for replay, from the live run itself: the replay must give the frames the window gave.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

HERE = Path(__file__).resolve().parent.parent
LIVE = HERE / "scenes" / "live"
TEACHING = HERE / "scenes" / "teaching"
pytestmark = [
    pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="needs a display (run under xvfb-run)"),
    pytest.mark.window_in_process,
]
pytest.importorskip("imgui_bundle", reason="the panel needs the `live` extra (imgui-bundle)")


def live_app(scene, size, **kwargs):
    from shaderlab.live.window import LiveApp

    return LiveApp({"scene": str(scene), "size": size}, fixed_fps=60, **kwargs)


def shot(app, path: Path) -> np.ndarray:
    app.step()
    app.screenshot(path)
    return np.asarray(Image.open(path)).astype(int)


def run_cli(*args, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "shaderlab", *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


# ------------------------------------------------------------------------------------------- record / replay


def test_a_recorded_session_replays_to_the_same_frames(tmp_path):
    """Drive the live loop like a user (mouse drag, a key, a parameter, a preset, a reset of the feedback
    buffer) with --record, then `render --replay` at the same size: every frame equals the window's."""
    session = tmp_path / "session.toml"
    app = live_app(LIVE / "session.toml", (48, 32), record=session)
    glfw, handle = app.glfw, app.window.handle
    live_frames, history = [], []
    try:
        for i in range(14):
            if i == 2:  # press at window (12, 8) = pixel (12, 24) with y up, then drag
                app._on_cursor(handle, 12.0, 8.0)
                app._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
            if i == 4:
                app._on_cursor(handle, 36.0, 20.0)
            if i == 5:
                app._on_key(handle, glfw.KEY_A, 0, glfw.PRESS, 0)
            if i == 6:
                app._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
                app.panel.set_value("gain", 0.75)
            if i == 8:
                app._on_key(handle, glfw.KEY_A, 0, glfw.RELEASE, 0)
                app.panel.apply_preset("dim")
            if i == 10:
                app._on_key(handle, glfw.KEY_B, 0, glfw.PRESS, 0)  # feedback buffer back to zero
            app.step()
            live_frames.append(app.lab.read("screen", "uint8")[0, 0].astype(int))
            history.append(app.lab.read("history")[0, 0].copy())
            if i == 4:
                # the shader writes iMouse.xy / iResolution.xy into red and green (a 0.5 blend with history)
                assert history[-1][0] == pytest.approx(0.5 * 36 / 48 + 0.5 * history[-2][0], abs=1e-6)
                assert history[-1][1] == pytest.approx(0.5 * 12 / 32 + 0.5 * history[-2][1], abs=1e-6)
            if i == 10:
                assert history[-1][3] == pytest.approx(0.5 * 0.1, abs=1e-6)  # preset dim after the reset
    finally:
        app.close()
    assert session.is_file()
    out = tmp_path / "replay"
    proc = run_cli("render", LIVE / "session.toml", "--replay", session, "--size", "48x32", "-o", out / "%04d.npy")
    # a pattern is for PNG sequences: the float check below reads PNGs
    assert proc.returncode == 2 and "%d pattern" in proc.stderr
    proc = run_cli("render", LIVE / "session.toml", "--replay", session, "--size", "48x32", "-o", out / "%04d.png")
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"wrote .*0000\.png \.\. 0013\.png \(48x32, 14 frames\)", proc.stderr)
    for i, live in enumerate(live_frames):
        replayed = np.asarray(Image.open(out / f"{i:04d}.png")).astype(int)
        assert np.all(replayed == replayed[0, 0])  # the scene is one colour
        assert np.abs(replayed[0, 0] - live).max() <= 1, f"frame {i}"
    assert len({tuple(f) for f in live_frames}) > 8  # the inputs really changed the picture
    # at another size the gestures land at the same place: the colour (mouse / resolution) is the same
    big = tmp_path / "big.png"
    proc = run_cli("render", LIVE / "session.toml", "--replay", session, "--size", "96x64", "-o", big)
    assert proc.returncode == 0, proc.stderr
    assert np.abs(np.asarray(Image.open(big)).astype(int)[5, 7] - live_frames[-1]).max() <= 1


def test_the_session_file_records_events_with_their_frames(tmp_path):
    import tomllib

    session = tmp_path / "s.toml"
    app = live_app(LIVE / "session.toml", (48, 32), record=session)
    try:
        app.step()
        app.panel.set_value("gain", 0.5)
        app.step()
        app.step()
    finally:
        app.close()
    doc = tomllib.loads(session.read_text())
    assert doc["frames"] == 3 and doc["size"] == [48, 32]
    assert doc["clock"] == pytest.approx([0.0, 1 / 60, 2 / 60])  # fixed-fps run: clock = frame / fps
    assert [e["frame"] for e in doc["events"]] == [0, 1]  # the start state, then the change
    assert doc["events"][1]["params"] == {"gain": 0.5}


# ------------------------------------------------------------------------------------------- window


def test_resizing_the_window_renders_at_the_new_size(tmp_path):
    app = live_app(HERE / "scenes" / "core" / "gradient.glsl", (40, 20))
    try:
        app.step()
        app.glfw.set_window_size(app.window.handle, 80, 30)
        for _ in range(20):
            app.glfw.poll_events()
            if tuple(app.window.framebuffer_size) == (80, 30):
                break
        app.step()
        app.glfw.swap_buffers(app.window.handle)  # Mesa resizes the window's buffers on a swap, as the loop does
        image = shot(app, tmp_path / "resized.png")
        assert app.lab.size == (80, 30) and image.shape[:2] == (30, 80)
        # gradient.glsl: red = x / width, green = y / height at pixel centres: no stretched 40x20 picture
        cols = (np.arange(80) + 0.5) / 80
        rows = (np.arange(30)[::-1] + 0.5) / 30
        assert np.abs(image[0, :, 0] - np.rint(cols * 255)).max() <= 1
        assert np.abs(image[:, 0, 1] - np.rint(rows * 255)).max() <= 1
    finally:
        app.close()


def test_b_resets_the_feedback_buffers_and_r_the_time(tmp_path):
    app = live_app("feedback", (8, 8))
    glfw, handle = app.glfw, app.window.handle
    try:
        for _ in range(3):
            app.step()
        assert app.lab.read("accum", "float32")[0, 0, 0] == pytest.approx(3 * 0.125)  # 3 increments
        app._on_key(handle, glfw.KEY_B, 0, glfw.PRESS, 0)
        app.step()
        assert app.lab.read("accum", "float32")[0, 0, 0] == pytest.approx(0.125)  # one increment from zero
        assert app.frame == 4  # B keeps the frame counter
        app._on_key(handle, glfw.KEY_R, 0, glfw.PRESS, 0)
        app.step()
        assert app.frame == 1 and app.lab.read("accum", "float32")[0, 0, 0] == pytest.approx(0.125)
    finally:
        app.close()


def test_screenshot_without_frames_is_written_when_the_window_closes(tmp_path):
    app = live_app(TEACHING / "uniforms.toml", (32, 24))
    shot_path = tmp_path / "quit.png"

    def close_after_three(app):
        if app.frame >= 3:
            app.glfw.set_window_should_close(app.window.handle, True)

    app.overlays.append(close_after_three)
    try:
        assert app.run(frames=None, screenshot=str(shot_path)) == 0
    finally:
        app.close()
    image = np.asarray(Image.open(shot_path)).astype(int)
    # uniforms.toml defaults: level 0.25, tint.g 0.5, count 2 -> (64, 128, 51)
    assert np.all(np.abs(image[..., :3] - [64, 128, 51]) <= 1)


def test_the_window_starts_with_the_panel_closed_at_the_render_size():
    app = live_app(TEACHING / "uniforms.toml", (32, 24))
    try:
        assert app.panel is not None and not app.panel.visible
        assert app.window.framebuffer_size == (32, 24)  # the picture at its render size, not scaled up
    finally:
        app.close()


def test_the_panel_fits_its_longest_label(tmp_path):
    app = live_app(LIVE / "long_names.toml", (640, 360))
    try:
        app.panel.visible = True
        for _ in range(3):
            app.step()
        x, y, w, h = app.panel.rect
        assert app.panel.widest_item > 300  # the long label was laid out beside its slider
        assert app.panel.widest_item <= x + w  # and ends inside the panel
    finally:
        app.close()


# ------------------------------------------------------------------------------------------- target viewer


def test_nan_and_inf_are_highlighted_in_the_target_view(tmp_path):
    """special.toml: quarters of `values` hold NaN, +Inf, -Inf and 0.5 (green 0.25, blue 0.5)."""
    app = live_app(LIVE / "special.toml", (64, 32))
    try:
        screen = shot(app, tmp_path / "screen.png")
        assert np.all(np.abs(screen[..., :3] - [0, 64, 128]) <= 1)  # the screen shows no special value
        app.show_target("values")
        app._on_key(app.window.handle, app.glfw.KEY_N, 0, app.glfw.PRESS, 0)
        image = shot(app, tmp_path / "highlight.png")
        quarters = [image[:, q * 16 : (q + 1) * 16, :3] for q in range(4)]
        assert np.all(quarters[0] == [0, 255, 255])  # NaN: cyan
        assert np.all(quarters[1] == [255, 255, 0])  # +Inf: yellow
        assert np.all(quarters[2] == [255, 255, 0])  # -Inf: yellow
        assert np.all(np.abs(quarters[3] - [128, 64, 128]) <= 1)  # the finite value itself
    finally:
        app.close()


def test_target_view_of_a_3d_slice_with_channel_and_exposure(tmp_path):
    """compute3d.toml bakes volume(x, y, z) = (x/2, y*z, sin(x + 2y), x + 7y + 13z) into 9x6x5 texels."""
    app = live_app(HERE / "scenes" / "core" / "compute3d.toml", (36, 24))
    glfw, handle = app.glfw, app.window.handle
    try:
        app.step()
        assert app.cycle_target() == "volume"
        view = app.view
        view.depth = 0.5  # slice z = int(0.5 * 5) = 2
        app._on_key(handle, glfw.KEY_C, 0, glfw.PRESS, 0)
        app._on_key(handle, glfw.KEY_C, 0, glfw.PRESS, 0)  # rgb -> r -> g
        for _ in range(8):
            app._on_key(handle, glfw.KEY_MINUS, 0, glfw.PRESS, 0)  # -4 stops: x 1/16
        assert view.channel == 1 and view.exposure == -4.0
        image = shot(app, tmp_path / "slice.png")
        rows, cols = np.mgrid[0:24, 0:36]
        x, y = cols * 9 // 36, (23 - rows) * 6 // 24
        expected = np.rint(np.clip(y * 2 / 16, 0, 1) * 255)  # green = y * z at z = 2
        assert np.abs(image[..., 0] - expected).max() <= 1 and np.all(image[..., 0] == image[..., 2])
        assert x.max() == 8
    finally:
        app.close()


def test_ping_pong_front_and_back_buffers(tmp_path):
    app = live_app("feedback", (8, 8))
    try:
        for _ in range(4):
            app.step()
        app.show_target("accum")
        front = shot(app, tmp_path / "front.png")  # the 5th frame: 5 increments of 0.125
        app.view.back = True
        app.present()
        app.screenshot(tmp_path / "back.png")
        back = np.asarray(Image.open(tmp_path / "back.png")).astype(int)
        assert np.all(np.abs(front[..., :3] - round(255 * 5 * 0.125)) <= 1)
        assert np.all(np.abs(back[..., :3] - round(255 * 4 * 0.125)) <= 1)
        rows = {t["name"]: t for t in app.targets()}
        assert rows["accum"]["ping_pong"] and rows["accum"]["format"] == "rgba32f"
        assert rows["accum"]["bytes"] == 2 * 8 * 8 * 16  # two rgba32f textures of 8x8
    finally:
        app.close()


def test_pixel_inspector_reads_the_texel_under_the_cursor(tmp_path, capsys):
    app = live_app(LIVE / "special.toml", (64, 32))
    glfw, handle, panel = app.glfw, app.window.handle, app.panel
    try:
        app.step()
        app.show_target("values")
        panel._on_cursor(handle, 52.5, 10.5)  # the finite quarter, the centre of the 11th row from the top
        app._on_key(handle, glfw.KEY_I, 0, glfw.PRESS, 0)
        app.step()
        probe = app.probe
        assert probe["target"] == "values" and (probe["x"], probe["y"]) == (52, 21)
        assert probe["value"] == pytest.approx((0.5, 0.25, 0.5, 1.0))
        assert probe["written_by"] == "pass 1 (special.frag.glsl)"
        assert panel.probe_text is not None and "0.5" in panel.probe_text
        panel._on_cursor(handle, 3.5, 3.5)
        panel._on_button(handle, glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)  # a click while I is held prints it
        assert not app.pressed  # and does not orbit
        assert re.search(r"values \(3, 28\) rgba32f: \(NaN, 0\.25, 0\.5, 1\)", capsys.readouterr().err)
        app._on_key(handle, glfw.KEY_I, 0, glfw.RELEASE, 0)
        app.step()
        assert app.probe is None and panel.probe_text is None
    finally:
        app.close()


def test_compile_errors_show_over_the_last_good_frame(tmp_path):
    for name in ("uniforms.toml", "uniforms.frag.glsl"):
        shutil.copy(TEACHING / name, tmp_path / name)
    app = live_app(tmp_path / "uniforms.toml", (320, 200))
    try:
        good = shot(app, tmp_path / "good.png")
        assert app.panel.error_rect is None
        (tmp_path / "uniforms.frag.glsl").write_text("void main() {\n    fragColor = vec4(no_such_name);\n}\n")
        app.step()  # ImGui sizes a new window to its contents in its first frame
        bad = shot(app, tmp_path / "bad.png")
        assert app.lab.errors and re.search(r"uniforms\.frag\.glsl:2\b", app.lab.errors[-1])
        x, y, w, h = app.panel.error_rect
        assert w > 100 and h > 10 and y + h > 180  # a box along the bottom of the window
        inside = np.zeros(good.shape[:2], bool)
        inside[y : y + h, x : x + w] = True
        changed = np.any(bad != good, axis=2)
        assert changed[inside].mean() > 0.3  # the message is drawn there
        assert not changed[~inside].any()  # over the last good frame, which stays as it was
    finally:
        app.close()


def test_live_exits_1_on_a_file_that_does_not_compile(tmp_path):
    broken = tmp_path / "broken.glsl"
    broken.write_text("void mainImage(out vec4 c, in vec2 p) {\n    c = vec4(missing);\n}\n")
    proc = run_cli("live", broken, "--frames", "2", "--fixed-fps", "60", "--screenshot", tmp_path / "x.png")
    assert proc.returncode == 1
    assert re.search(r"broken\.glsl:2\b.*missing", proc.stderr)


# ------------------------------------------------------------------------------------------- panel


def test_copy_as_set_copies_only_what_changed_and_presets_save_beside_the_scene(tmp_path):
    import shaderlab

    for name in ("uniforms.toml", "uniforms.frag.glsl"):
        shutil.copy(TEACHING / name, tmp_path / name)
    scene_file = tmp_path / "uniforms.toml"
    before = scene_file.read_bytes()
    app = live_app(scene_file, (32, 24))
    try:
        app.step()
        app.panel.set_value("level", 0.75)
        assert app.panel.copy_as_set() == "--set level=0.75"
        app.panel.apply_preset("bright")  # level 1.0, count 10
        app.panel.set_value("tint", (0.0, 0.25, 0.0))
        assert app.panel.copy_as_set() == "--preset bright --set tint=0,0.25,0"
        path = Path(app.panel.save_preset("mine"))
        assert path == tmp_path / "uniforms.presets.toml" and scene_file.read_bytes() == before
        assert app.panel.preset == "mine" and "mine" in app.lab.scene.presets
    finally:
        app.close()
    scene = shaderlab.load_scene(scene_file)
    assert scene.presets["mine"] == {"level": 1.0, "tint": (0.0, 0.25, 0.0), "count": 10}
    assert scene.presets["bright"] == {"level": 1.0, "count": 10}  # the scene's own preset is still there
    out = tmp_path / "mine.png"
    proc = run_cli("render", scene_file, "--preset", "mine", "-o", out)
    assert proc.returncode == 0, proc.stderr
    # level 1 -> red 255, tint.g 0.25 -> green 64, count 10 -> blue 255
    assert np.all(np.abs(np.asarray(Image.open(out)).astype(int)[..., :3] - [255, 64, 255]) <= 1)


def test_pass_timings_in_the_panel(tmp_path):
    app = live_app(LIVE / "special.toml", (64, 32))
    try:
        app.panel.visible = True
        app.panel.open_timings = True
        for _ in range(4):
            app.step()
        assert app.lab.executor.time_passes
        assert set(app.lab.executor.pass_ms) == {0, 1}  # both passes of special.toml, each timed
        assert all(ms > 0 for ms in app.lab.executor.pass_ms.values())
        assert all(len(h) >= 2 for h in app.panel.timings.values())  # the plots' history grows
    finally:
        app.close()
