"""The notebook view's Python side without a browser, and `Lab.animate`.

The view is driven the way jupyter_rfb drives it (`_rfb_maybe_draw` when it would draw, the
`_frame_feedback` trait when the browser confirms a frame, events as the browser sends them); the
frames it produces are compared with `shaderlab.render` of the same inputs, the encodings with
Pillow's own sizes, the animations with frames rendered one by one.
"""

from __future__ import annotations

import base64
import io
import time

import numpy as np
import pytest

import shaderlab

pytest.importorskip("jupyter_rfb", reason="needs the notebook extra: pip install 'shaderlab[notebook]'")

SHADER = """uniform float k;
void mainImage(out vec4 c, in vec2 p) {
    vec2 m = iMouse.xy / iResolution.xy;
    c = vec4(p.x / iResolution.x * 0.5 + m.x * 0.5, p.y / iResolution.y * 0.5 + m.y * 0.5, k, 1.0);
}
"""

PARAMS = """
[params.k]
default = 0.25
range = [0.0, 1.0]
doc = "blue channel"
[params.gain]
default = 2.0
[params.count]
type = "int"
default = 3
range = [1, 8]
[params.steps]
type = "int"
default = 5
[params.on]
type = "bool"
default = true
[params.tint]
type = "color"
default = [1.0, 0.5, 0.0]
[params.dir]
type = "vec3"
default = [0.0, 0.5, 1.0]
range = [-1.0, 1.0]
doc = "a direction"
[params.offset]
type = "vec2"
default = [0.25, 0.75]
[presets.bright]
k = 0.9
count = 7
[[passes]]
kind = "fullscreen"
program = "view.glsl"
"""


@pytest.fixture
def scene_file(tmp_path):
    (tmp_path / "view.glsl").write_text(SHADER)
    path = tmp_path / "view.toml"
    path.write_text('title = "view"\nsize = [32, 18]\n' + PARAMS)
    return path


@pytest.fixture
def view(ctx, scene_file):
    import shaderlab.notebook

    v = shaderlab.notebook.view(scene_file, playing=False, scale=2, ctx=ctx)
    _capture(v)
    v.canvas._has_visible_views = True  # as when a browser shows it: the first frame goes out
    yield v
    v.close()


def _capture(view) -> None:
    sent: list[dict] = []
    view.canvas.send = lambda msg, buffers=None: sent.append(msg)  # no comm here: keep what would go out
    view.messages_sent = sent


def _confirm(view) -> None:
    """The browser confirms the last frame it got (what jupyter_rfb's JavaScript sends back)."""
    index = view.canvas._rfb_frame_index
    view.canvas._frame_feedback = {"index": index, "timestamp": time.time(), "localtime": time.time()}


def _expected(scene_file, **kw) -> np.ndarray:
    return shaderlab.render(scene_file, frames=1, **kw)[..., :3].astype(int)


# ------------------------------------------------------------------ encoding


def _pil_sizes(image: np.ndarray, quality: int) -> tuple[int, int]:
    from PIL import Image

    sizes = []
    for fmt, extra in (("PNG", {}), ("JPEG", {"quality": quality})):
        buffer = io.BytesIO()
        Image.fromarray(image[..., :3]).save(buffer, format=fmt, **extra)
        sizes.append(len(buffer.getvalue()))
    return sizes[0], sizes[1]


def test_format_is_the_smaller_encoding():
    from shaderlab.notebook.widgets import FormatChooser

    rng = np.random.default_rng(1)
    flat = np.full((90, 160, 3), 100, np.uint8)
    noise = rng.integers(0, 256, (90, 160, 3), dtype=np.uint8)
    chooser = FormatChooser(80)
    # Pillow says which is smaller (an encoder independent of jupyter_rfb's)
    assert _pil_sizes(flat, 80)[0] < _pil_sizes(flat, 80)[1]
    assert _pil_sizes(noise, 80)[1] < _pil_sizes(noise, 80)[0]
    assert chooser.choose(flat) == "png"
    assert chooser.widget_quality(noise[:45]) == 80  # a new size is measured again: JPEG
    assert chooser.format == "jpeg"
    png, jpeg = chooser.sizes
    assert jpeg < png


def test_format_measured_again_every_n_frames():
    from shaderlab.notebook.widgets import FormatChooser

    calls = []

    def measure(image, quality):
        calls.append(image.shape)
        return (1, 2)

    chooser = FormatChooser(80, measure=measure)
    image = np.zeros((4, 4, 3), np.uint8)
    for _ in range(2 * FormatChooser.every + 1):
        chooser.choose(image)
    assert len(calls) == 3  # frames 0, every, 2 * every


# ------------------------------------------------------------------ frames in flight


def test_first_frame_matches_render(view, scene_file):
    view._pump()
    assert view.rendered == 1 and len(view.messages_sent) == 1
    assert view.messages_sent[0]["type"] == "framebufferdata"
    assert np.abs(view.image.astype(int) - _expected(scene_file)).max() <= 0


def test_one_frame_in_flight_drops_intermediate_changes(view, scene_file):
    view._pump()
    assert view.rendered == 1 and view.in_flight() == 1
    for k in (0.1, 0.5, 0.9):  # three changes while the first frame is unconfirmed
        view.set(k=k)
        view._pump()
    assert view.rendered == 1 and len(view.messages_sent) == 1, "a frame was sent before the browser confirmed the last"
    _confirm(view)  # the confirmation sends the next frame
    view._pump()
    assert view.rendered == 2 and len(view.messages_sent) == 2, "after the confirmation exactly one new frame"
    assert np.abs(view.image.astype(int) - _expected(scene_file, params={"k": 0.9})).max() <= 0  # the latest value
    _confirm(view)
    view._pump()
    assert view.rendered == 2, "paused and nothing changed: no frame"


def test_playing_streams_one_frame_per_confirmation(view):
    view.play()
    for i in range(5):
        view._pump()
        view._pump()  # a second try before the confirmation draws nothing
        assert view.rendered == i + 1 and view.in_flight() == 1
        _confirm(view)  # ... and each confirmation sends the next
    assert view.rendered == 6 and view.frame == 6


def test_playing_renders_one_frame_ahead_never_more(ctx, scene_file):
    import asyncio

    import shaderlab.notebook

    async def run():
        view = shaderlab.notebook.view(scene_file, playing=False, ctx=ctx)  # in a loop, as in a kernel
        try:
            _capture(view)
            view.canvas._has_visible_views = True
            await asyncio.sleep(0)
            assert view.rendered == 1 and len(view.messages_sent) == 1
            view.play()
            _confirm(view)  # the second frame goes out ...
            for _ in range(5):  # ... and while it travels the third is rendered, no more
                await asyncio.sleep(0)
            assert view.rendered == 3 and len(view.messages_sent) == 2 and view._ahead is not None
            view.set(k=0.75)  # a change drops the frame ahead: the next frame shows the new value
            assert view._ahead is None
            _confirm(view)
            for _ in range(5):
                await asyncio.sleep(0)
            assert len(view.messages_sent) == 3 and view.rendered == 5  # sent a fresh one, rendered one ahead
            assert view.canvas._rfb_last_frame is not view._ahead
            assert np.abs(view.canvas._rfb_last_frame[..., 2].astype(int) - round(0.75 * 255)).max() <= 1
            ahead = view._ahead
            _confirm(view)
            await asyncio.sleep(0)
            assert view.canvas._rfb_last_frame is ahead  # the frame ahead went out
        finally:
            view.close()

    asyncio.run(run())


def test_widget_messages_from_another_thread_run_on_the_view_thread(ctx, scene_file):
    """JupyterLab 4 hands widget messages to a kernel subshell thread; GL must stay on the view's."""
    import asyncio
    import threading

    import shaderlab.notebook

    async def run():
        view = shaderlab.notebook.view(scene_file, playing=False, ctx=ctx)
        try:
            _capture(view)
            view.canvas._has_visible_views = True
            await asyncio.sleep(0)
            threads = []
            lab_set = view.lab.set
            view.lab.set = lambda **v: (threads.append(threading.get_ident()), lab_set(**v))[1]

            def subshell():  # a slider message and a pointer event, as a subshell thread receives them
                view.controls["k"].parts[0].value = 0.6
                view.canvas.handle_event({"type": "pointer_down", "x": 5, "y": 5, "button": 1, "buttons": (1,)})

            other = threading.Thread(target=subshell)
            other.start()
            other.join()
            assert threads == [] and view.pointer.pressed is False  # nothing ran on the caller's thread
            for _ in range(5):
                await asyncio.sleep(0)
            assert threads == [threading.get_ident()] and view.lab.params["k"] == 0.6
            assert view.pointer.pressed
        finally:
            view.close()

    asyncio.run(run())


# ------------------------------------------------------------------ controls


def test_controls_follow_parameter_metadata(view):
    import ipywidgets as w

    c = view.controls
    assert set(c) == {"k", "gain", "count", "steps", "on", "tint", "dir", "offset"}
    k = c["k"].parts[0]
    assert isinstance(k, w.FloatSlider) and (k.min, k.max, k.value) == (0.0, 1.0, 0.25)
    assert k.tooltip == "blue channel"
    assert isinstance(c["gain"].parts[0], w.FloatText) and c["gain"].parts[0].value == 2.0
    assert isinstance(c["count"].parts[0], w.IntSlider) and (c["count"].parts[0].min, c["count"].parts[0].max) == (1, 8)
    assert isinstance(c["steps"].parts[0], w.IntText)
    assert isinstance(c["on"].parts[0], w.Checkbox) and c["on"].parts[0].value is True
    assert isinstance(c["tint"].parts[0], w.ColorPicker) and c["tint"].parts[0].value == "#ff8000"
    parts = c["dir"].parts
    assert len(parts) == 3 and all(isinstance(p, w.FloatSlider) and (p.min, p.max) == (-1.0, 1.0) for p in parts)
    assert [p.value for p in parts] == [0.0, 0.5, 1.0]
    assert len(c["offset"].parts) == 2 and all(isinstance(p, w.FloatText) for p in c["offset"].parts)
    assert [label for label, _ in view.preset.options] == ["(defaults)", "bright"]


def test_changing_a_control_sets_the_parameter(view):
    view.controls["tint"].parts[0].value = "#336699"
    assert view.lab.params["tint"] == pytest.approx((0x33 / 255, 0x66 / 255, 0x99 / 255))
    view.controls["dir"].parts[1].value = -0.5
    assert view.lab.params["dir"] == (0.0, -0.5, 1.0)
    view.controls["on"].parts[0].value = False
    assert view.lab.params["on"] is False
    view.controls["gain"].parts[0].value = 3.5
    assert view.lab.params["gain"] == 3.5


def test_preset_drop_down_applies_and_shows_values(view):
    view.set(k=0.5)
    view.preset.value = "bright"
    assert view.lab.params["k"] == 0.9 and view.lab.params["count"] == 7
    assert view.controls["k"].parts[0].value == 0.9 and view.controls["count"].parts[0].value == 7
    view.preset.value = None
    assert view.lab.params["k"] == 0.25 and view.controls["k"].parts[0].value == 0.25


# ------------------------------------------------------------------ pointer, time, reload


def test_drag_sets_imouse_in_render_pixels(view, scene_file):
    view._pump()
    # the picture is 64x36 browser pixels (scale 2); a drag from (10, 30) to (40, 8), y down
    view._event({"type": "pointer_down", "x": 10, "y": 30, "button": 1, "buttons": (1,)})
    view._event({"type": "pointer_move", "x": 30, "y": 20, "button": 1, "buttons": (1,)})
    view._event({"type": "pointer_up", "x": 40, "y": 8, "button": 1, "buttons": ()})  # the last move came late
    view._event({"type": "pointer_move", "x": 60, "y": 2, "button": 0, "buttons": ()})  # no button: ignored
    _confirm(view)
    view._pump()
    mouse = (40 / 2, (36 - 8) / 2)
    assert view.pointer.mouse[:2] == list(mouse)
    assert np.abs(view.image.astype(int) - _expected(scene_file, mouse=mouse)).max() <= 0
    # the same orbit as the live window: 0.01 radian per render pixel of drag
    yaw, pitch, zoom = view.pointer.camera_offset
    assert yaw == pytest.approx(-(40 - 10) / 2 * 0.01) and pitch == pytest.approx(-((36 - 8) - (36 - 30)) / 2 * 0.01)


KEYS_SHADER = """void mainImage(out vec4 c, in vec2 p) {
    c = vec4(texelFetch(keys, ivec2(65, 0), 0).x, texelFetch(keys, ivec2(37, 0), 0).x, 0.0, 1.0);
}
"""


def test_keys_fill_the_shadertoy_keyboard(ctx, tmp_path):
    import shaderlab.notebook

    (tmp_path / "k.glsl").write_text(KEYS_SHADER)
    scene = tmp_path / "k.toml"
    scene.write_text(
        'size = [8, 8]\n[[targets]]\nname = "keys"\nkind = "keyboard"\n'
        '[[passes]]\nkind = "fullscreen"\nprogram = "k.glsl"\nreads = ["keys"]\n'
    )
    v = shaderlab.notebook.view(scene, playing=False, ctx=ctx)
    try:
        _capture(v)
        v.canvas._has_visible_views = True
        assert v.image[0, 0, :2].tolist() == [0, 0]
        v.canvas.handle_event({"type": "key_down", "key": "a", "modifiers": ()})  # JavaScript code 65
        v.canvas.handle_event({"type": "key_down", "key": "ArrowLeft", "modifiers": ()})  # 37
        _confirm(v)
        assert v.image[0, 0, :2].tolist() == [255, 255]
        v.canvas.handle_event({"type": "key_up", "key": "a", "modifiers": ()})
        _confirm(v)
        assert v.image[0, 0, :2].tolist() == [0, 255]
    finally:
        v.close()


def test_step_and_time_slider(view):
    view._pump()
    start = view.timer.time
    view.step(3)
    _confirm(view)
    view._pump()
    assert view.timer.time == pytest.approx(start + 3 / view.lab.fps)
    assert view.time_slider.value == pytest.approx(view.timer.time)
    view.time_slider.value = 4.25
    assert view.timer.time == 4.25


def test_broken_save_keeps_last_frame_and_shows_error(view, scene_file):
    view._pump()
    good = view.image.copy()
    glsl = scene_file.with_name("view.glsl")
    glsl.write_text(SHADER.replace("p.x / iResolution.x", "p.x / iResolution.q"))
    assert view.poll()
    assert "view.glsl:4:" in view.error.value
    _confirm(view)
    view._pump()
    assert np.array_equal(view.image, good), "a broken save must keep the last good program"
    glsl.write_text(SHADER.replace("k, 1.0)", "1.0 - k, 1.0)"))
    assert view.poll()
    assert view.error.value == ""
    _confirm(view)
    view._pump()
    assert np.abs(view.image.astype(int) - _expected(scene_file)).max() <= 0


def test_static_pages_get_the_frame_as_png(view, scene_file):
    from PIL import Image

    bundle = view._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    png = np.asarray(Image.open(io.BytesIO(bundle["image/png"])).convert("RGB"), int)
    assert np.abs(png - _expected(scene_file)).max() == 0


def test_lab_view_uses_the_lab(ctx, scene_file):
    with shaderlab.open(scene_file, ctx=ctx, params={"k": 0.75}) as lab:
        v = shaderlab.notebook.view(lab, playing=False)
        assert v.lab is lab and v.controls["k"].parts[0].value == 0.75
        v.close()
        assert lab.read() is not None  # the view does not close a lab it did not open
        with pytest.raises(shaderlab.UsageError, match="need a scene"):
            shaderlab.notebook.view(lab, size=(8, 8))


def test_view_without_the_extra_names_it(monkeypatch, scene_file):
    import sys

    import shaderlab.notebook

    monkeypatch.setitem(sys.modules, "shaderlab.notebook.viewer", None)
    with pytest.raises(shaderlab.UsageError, match=r"shaderlab\[notebook\]"):
        shaderlab.notebook.view(scene_file)


# ------------------------------------------------------------------ animate

TIME_SHADER = "void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, fract(iTime * 0.7), 1.0); }"


def test_animate_gif_frames_match_renders(ctx):
    from PIL import Image, ImageSequence

    scene = shaderlab.Scene.from_glsl(TIME_SHADER, name="clock", size=(24, 16))
    with shaderlab.open(scene, ctx=ctx, fps=10) as lab:
        lab.step(2)  # the clip starts at the next frame: t = 0.2
        clip = lab.animate(seconds=0.5, fps=8, format="gif")
        assert (clip.format, clip.frames, clip.size) == ("gif", 4, (24, 16))
        assert lab.time == pytest.approx(0.2 + 4 / 8 - 1 / 10)  # the lab goes on after the clip
    frames = [np.asarray(f.convert("RGB"), int) for f in ImageSequence.Iterator(Image.open(io.BytesIO(clip.data)))]
    assert len(frames) == 4
    for i, frame in enumerate(frames):
        expected = shaderlab.render(scene, time=0.2 + i / 8, frames=1, ctx=ctx)[..., :3].astype(int)
        assert np.abs(frame - expected).max() <= 8, f"frame {i}"  # GIF: a 255-colour palette
    html = clip._repr_html_()
    assert html.startswith("<img") and base64.b64decode(html.split("base64,")[1].split('"')[0]) == clip.data


def test_animate_mp4_plays_the_frames(ctx, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    scene = shaderlab.Scene.from_glsl(TIME_SHADER, name="clock", size=(32, 18))
    with shaderlab.open(scene, ctx=ctx) as lab:
        clip = lab.animate(seconds=1, fps=6)
    assert clip.format == "mp4" and clip.frames == 6 and clip.mimetype == "video/mp4"
    assert "<video" in clip._repr_html_() and "data:video/mp4;base64," in clip._repr_html_()
    path = clip.save(tmp_path / "clip.mp4")
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (32, 18)
    frames = [np.frombuffer(f, np.uint8).reshape(18, 32, 3).astype(int) for f in reader]
    assert len(frames) == 6
    for i, frame in enumerate(frames):
        expected = shaderlab.render(scene, time=i / 6, frames=1, ctx=ctx)[..., :3].astype(int)
        assert np.abs(frame - expected).mean() < 4, f"frame {i}"  # H.264, 4:2:0: lossy
    with pytest.raises(shaderlab.UsageError, match=r"\.mp4"):
        clip.save(tmp_path / "clip.gif")
