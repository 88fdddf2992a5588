"""The live notebook view: a `Lab` rendering in the kernel, its frames streamed to the browser.

`View` is an ipywidgets box: a toolbar (play/pause, step, reset, a time slider), the picture, the
last error under it, a preset drop-down and one control per parameter. The picture is a
jupyter_rfb `RemoteFrameBuffer` (an anywidget): the kernel sends each frame as a JPEG or PNG over
the widget's comm and the browser confirms it; the view sends a new frame only once the last one was confirmed (its own
loop, `View._pump`, with jupyter_rfb as the transport), so a slow connection drops frames instead
of queueing them, and each frame sent shows the latest parameters and pointer. JPEG or PNG:
whichever is smaller for this picture, measured again every `FormatChooser.every` frames (a
flat picture is smaller as PNG, a detailed one as JPEG); a JPEG frame is followed by a lossless
PNG of the same frame once the picture holds still (jupyter_rfb's own rule).

Every GL call runs on one thread, the one that made the view (the kernel's main thread, whose
event loop the view keeps): frames, parameter changes and the hot-reload poll (`Lab.poll()` every
`poll_interval` seconds) run there. Widget messages may arrive on another thread (JupyterLab 4
sends them to a kernel subshell, which ipykernel 7 runs on a thread of its own); every callback is
handed to the view's loop (`call_soon_threadsafe`) rather than run where it arrives. Pointer input goes through the same
`Pointer` as the live window (iMouse, camera orbit, wheel zoom), parameter values through the
same `control_value` as the live panel, the clock is the live window's `ClockTimer`.
"""

from __future__ import annotations

import asyncio
import datetime
import functools
import html
import math
import threading
import time
from typing import TYPE_CHECKING, Any, Callable

import ipywidgets as widgets
from jupyter_rfb import RemoteFrameBuffer

from ..base.uniforms import FrameInputs
from ..lab.controls import control_value
from ..lab.lab import Lab
from ..lab.pointer import Pointer
from ..lab.timer import ClockTimer
from .widgets import Control, FormatChooser, build_control

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["View", "ViewCanvas"]


class ViewCanvas(RemoteFrameBuffer):
    """The picture of a `View`. jupyter_rfb carries the frames and the events; the view pushes each
    frame (`send_frame`) from its own thread once the last one was confirmed, so jupyter_rfb's
    pull (`get_frame`, called on whatever thread a message arrived on) is never used to render."""

    def __init__(self, view: "View", **kwargs: Any):
        self._view = view
        super().__init__(**kwargs)

    def get_frame(self) -> Any:
        return None

    def handle_event(self, event: dict[str, Any]) -> None:
        self._view._post(self._view._event, event)


# ------------------------------------------------------------------ the view


def _duration(lab: Lab) -> float:
    scene = lab.scene
    end = max(10.0, scene.frames / scene.fps, lab.start + 1.0)
    if scene.camera is not None and scene.camera.keyframes:
        end = max(end, scene.camera.keyframes[-1].time)
    return float(math.ceil(end))


class View(widgets.VBox):
    """A live view of a lab in a notebook; `shaderlab.notebook.view()` and `Lab.view()` make one."""

    poll_interval = 0.25  # seconds between hot-reload checks of the lab's files

    def __init__(
        self,
        lab: Lab,
        *,
        owns_lab: bool = False,
        playing: bool = True,
        scale: int | None = None,
        quality: int = 80,
    ):
        self.lab = lab
        self._owns_lab = owns_lab
        self.timer = ClockTimer(step=1.0 / lab.fps)
        self.timer.time = lab.time if lab.frame else lab.start
        self.timer.paused = not playing
        self.pointer = Pointer()
        self.keys_down: set[int] = set()  # JavaScript key codes held while the picture has the focus
        self.frame = 0  # iFrame of the next frame
        self.rendered = 0  # frames rendered by this view
        self.render_ms = 0.0  # the last frame's render and read-back time
        self.image: np.ndarray | None = None  # the last frame, (h, w, 3) uint8
        self.messages: list[str] = []  # what the lab logged (reload results, missing files)
        self.chooser = FormatChooser(quality)
        self._dirty = True  # something changed since the last frame: draw even while paused
        self._want = True  # a frame should be sent when the browser is ready for one
        self._pump_scheduled = False
        self.sent = 0  # frames sent to the browser
        self._thread = threading.get_ident()  # the GL thread: where the view (and the lab's context) lives
        try:
            self._loop: asyncio.AbstractEventLoop | None = asyncio.get_running_loop()
        except RuntimeError:  # not in a kernel (a script, a test): everything runs where it is called
            self._loop = None
        self._ahead: np.ndarray | None = None  # the next frame, rendered while the last one travels
        self._closed = False
        self._poll_handle: Any = None
        self._syncing = False
        self._last_sync = 0.0
        self._synced_time = -1.0  # the time the view last put on the time slider
        lab.log = self.messages.append
        w, h = lab.size
        self.scale = scale if scale is not None else max(1, min(480 // max(w, 1), 360 // max(h, 1)))
        self._css = (float(w * self.scale), float(h * self.scale))
        self.canvas = ViewCanvas(
            self,
            css_width=f"{self._css[0]:g}px",
            css_height=f"{self._css[1]:g}px",
            resizable=False,
            max_buffered_frames=1,  # jupyter_rfb's own pull would obey it too; the view never calls it
            quality=quality,
            cursor="crosshair",
        )
        self.canvas.add_class("shaderlab-view-canvas")
        self.canvas.observe(lambda _c: self._post(self._pump), names=["_frame_feedback", "_has_visible_views"])
        self._build_toolbar()
        self.error = widgets.HTML(value="")
        self.error.add_class("shaderlab-view-error")
        self.preset = widgets.Dropdown(description="preset", style={"description_width": "9em"})
        self.preset.add_class("shaderlab-view-preset")
        self.preset.observe(lambda c: self._post(self._on_preset, c), names="value")
        self.controls: dict[str, Control] = {}
        self.params_box = widgets.VBox([])
        self.params_box.add_class("shaderlab-view-params")
        self._signature: Any = None
        self._build_params()
        self._show_errors()
        super().__init__([self.toolbar, self.canvas, self.error, self.preset, self.params_box])
        self.add_class("shaderlab-view")
        self._start_polling()
        self._request()

    # ------------------------------------------------------------- widgets

    def _build_toolbar(self) -> None:
        button = dict(layout=widgets.Layout(width="3.2em"))
        self.play_button = widgets.ToggleButton(
            value=not self.timer.paused,
            icon="pause" if not self.timer.paused else "play",
            tooltip="play / pause",
            **button,
        )
        self.play_button.add_class("shaderlab-view-play")
        self.play_button.observe(lambda c: self._post(self._on_play, c), names="value")
        self.back_button = widgets.Button(icon="step-backward", tooltip="one frame back (pauses)", **button)
        self.next_button = widgets.Button(icon="step-forward", tooltip="one frame on (pauses)", **button)
        self.reset_button = widgets.Button(icon="undo", tooltip="time and frame to 0", **button)
        self.back_button.on_click(lambda _b: self._post(self.step, -1))
        self.next_button.on_click(lambda _b: self._post(self.step, 1))
        self.reset_button.on_click(lambda _b: self._post(self.reset))
        self.time_slider = widgets.FloatSlider(
            value=self.timer.time,
            min=0.0,
            max=_duration(self.lab),
            step=0.01,
            description="time",
            readout_format=".2f",
            continuous_update=True,
            style={"description_width": "3em"},
            layout=widgets.Layout(flex="1 1 auto"),
        )
        self.time_slider.add_class("shaderlab-view-time")
        self.time_slider.observe(lambda c: self._post(self._on_time, c), names="value")
        self.status = widgets.HTML(value="")
        self.status.add_class("shaderlab-view-status")
        self.toolbar = widgets.HBox(
            [self.play_button, self.back_button, self.next_button, self.reset_button, self.time_slider, self.status]
        )

    def _build_params(self) -> None:
        """Controls for the scene's parameters and presets (again when a reload changes what is declared)."""
        scene = self.lab.scene
        signature = (
            tuple((n, p.type, p.range, p.doc) for n, p in scene.params.items()),
            tuple(scene.presets),
        )
        if signature == self._signature:
            return
        self._signature = signature
        self.controls = {}
        for name, param in scene.params.items():
            control = build_control(param, self.lab.params.get(name, param.default))
            control.on_change(functools.partial(self._post, self._on_param, name))
            self.controls[name] = control
        self.params_box.children = [c.widget for c in self.controls.values()]
        self._syncing = True
        try:
            self.preset.options = [("(defaults)", None)] + [(name, name) for name in scene.presets]
            self.preset.value = self.lab._preset if self.lab._preset in scene.presets else None
        finally:
            self._syncing = False
        self.preset.layout.display = None if scene.presets else "none"

    def _show_values(self) -> None:
        for name, control in self.controls.items():
            if name in self.lab.params:
                control.show(self.lab.params[name])

    def _show_errors(self) -> None:
        errors = self.lab.errors
        if errors:
            text = html.escape(errors[-1])
            self.error.value = (
                f'<pre class="shaderlab-error" style="color:#b00020;white-space:pre-wrap;margin:2px 0">{text}</pre>'
            )
        else:
            self.error.value = ""

    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        """The widget, plus a PNG of the picture for pages that cannot run widgets (a notebook
        read on a code host, nbconvert): they show the frame instead of the widget's text."""
        data = super()._repr_mimebundle_(**kwargs)
        if isinstance(data, dict) and not self._closed:
            import io

            from PIL import Image

            image = self.image if self.image is not None else self.lab.read("screen", "uint8")[..., :3]
            buffer = io.BytesIO()
            Image.fromarray(np.ascontiguousarray(image)).save(buffer, format="PNG")
            data["image/png"] = buffer.getvalue()
        return data

    # ------------------------------------------------------------- user actions

    def _on_param(self, name: str, value: Any) -> None:
        param = self.lab.scene.params.get(name)
        if param is None:
            return
        self.lab.set(**{name: control_value(param, value)})
        self._changed()

    def _on_preset(self, change: Any) -> None:
        if self._syncing:
            return
        self.lab.apply_preset(change["new"])
        self._show_values()
        self._changed()

    def _on_play(self, change: Any) -> None:
        self.timer.paused = not change["new"]
        self.play_button.icon = "pause" if change["new"] else "play"
        self._changed()

    def _on_time(self, change: Any) -> None:
        # Not the view's own update, nor the browser's slider sending it back snapped to its step
        # (which would rewind the clock and drop the frame rendered ahead).
        if self._syncing or abs(float(change["new"]) - self._synced_time) <= self.time_slider.step / 2 + 1e-9:
            return
        self.timer.time = max(0.0, float(change["new"]))
        self._changed()

    def _changed(self) -> None:
        self._dirty = True
        self._ahead = None  # a frame rendered ahead shows the old state: render anew
        self._request()

    def set(self, **values: Any) -> "View":
        """Set parameters (checked like `Lab.set`); the controls follow."""
        self.lab.set(**values)
        self._show_values()
        self._changed()
        return self

    def apply_preset(self, name: str | None) -> "View":
        self.preset.value = name  # the drop-down's observer applies it
        return self

    def play(self) -> "View":
        self.play_button.value = True
        return self

    def pause(self) -> "View":
        self.play_button.value = False
        return self

    def step(self, n: int = 1) -> "View":
        """Pause and move `n` frames (negative: back in time)."""
        self.pause()
        self.timer.step_frames(n)
        self._changed()
        return self

    def reset(self) -> "View":
        self.timer.reset()
        self.frame = 0
        self._changed()
        return self

    # ------------------------------------------------------------- pointer

    def _pixel(self, event: dict[str, Any]) -> tuple[float, float]:
        """Browser pixels (y down, the picture's CSS size) to render pixels (y up), as the live window does."""
        rw, rh = self.lab.size
        cw, ch = self._css
        return float(event["x"]) * rw / max(cw, 1.0), (ch - float(event["y"])) * rh / max(ch, 1.0)

    def _event(self, event: dict[str, Any]) -> None:
        kind = event.get("type") or event.get("event_type")
        if kind == "resize":
            self._css = (float(event["width"]), float(event["height"]))
        elif kind == "pointer_down" and event.get("button") == 1:
            self.pointer.press(*self._pixel(event))
            self._changed()
        elif kind == "pointer_move" and self.pointer.pressed:
            self.pointer.move(*self._pixel(event))
            self._changed()
        elif kind == "pointer_up" and event.get("button") == 1:
            # The browser throttles moves: the last one may come after the release, so the release
            # carries the final position (where the live window's cursor is when the button goes up).
            if self.pointer.pressed and "x" in event:
                self.pointer.move(*self._pixel(event))
            self.pointer.release()
            self._changed()
        elif kind in ("key_down", "key_up"):
            from ..scene.keyboard import browser_to_js

            code = browser_to_js(str(event.get("key", "")))
            if code is not None:  # Shadertoy's keyboard texture, as the live window fills it
                (self.keys_down.add if kind == "key_down" else self.keys_down.discard)(code)
                self._changed()
        elif kind == "wheel":
            self.pointer.wheel(-float(event.get("dy", 0.0)) / 100.0)  # browsers: 100 px a notch, down positive
            self._changed()

    # ------------------------------------------------------------- frames

    def _post(self, fn: Callable[..., Any], *args: Any) -> None:
        """Run fn(*args) on the view's thread: now when called there, else on its event loop."""
        if self._loop is None or threading.get_ident() == self._thread:
            fn(*args)
        elif not self._loop.is_closed():
            self._loop.call_soon_threadsafe(fn, *args)

    def _request(self) -> None:
        """A frame is wanted; send it as soon as the browser has confirmed the last one."""
        self._want = True
        if self._loop is None:
            self._pump()
        elif not self._pump_scheduled:
            self._pump_scheduled = True
            self._loop.call_soon(self._pump)

    def in_flight(self) -> int:
        """Frames sent and not yet confirmed by the browser (0 or 1)."""
        unconfirmed: int = self.canvas._rfb_frame_index - int(self.canvas._frame_feedback.get("index", 0))
        return unconfirmed

    def _pump(self) -> None:
        """Send a frame if one is wanted, the browser shows the view and no frame is in flight.

        While playing, the frame after this one is rendered as soon as this one is sent, while the
        browser decodes and confirms it (one frame ahead, never more; a change of parameters, time or
        pointer drops it), so a frame period is about max(render, round trip), not their sum.
        """
        self._pump_scheduled = False
        if self._closed or not self._want or not self.canvas._has_visible_views or self.in_flight() > 0:
            return
        image: np.ndarray | None
        if self._ahead is not None and not self.timer.paused:
            image, self._ahead = self._ahead, None
        else:
            self._ahead = None
            image = self._draw()
        self._want = not self.timer.paused
        if image is None:
            return
        self.canvas.quality = self.chooser.widget_quality(image)
        self.canvas.send_frame(image)
        self.sent += 1
        if not self.timer.paused and self._loop is not None:
            self._loop.call_soon(self._render_ahead)

    def _render_ahead(self) -> None:
        if not self._closed and not self.timer.paused and self._ahead is None:
            self._ahead = self._draw()

    def _draw(self) -> np.ndarray | None:
        """Render one frame with the clock, the pointer and the current parameters; read it back."""
        t, dt = self.timer.next_frame()
        moving = not self.timer.paused or dt > 0.0 or self.frame == 0
        if not moving and not self._dirty and self.image is not None:
            return None
        self._dirty = False
        frame = self.frame if moving else max(self.frame - 1, 0)
        start = time.perf_counter()
        today = datetime.datetime.now()
        secs = today.hour * 3600 + today.minute * 60 + today.second + today.microsecond / 1e6
        self.lab.draw(
            FrameInputs(
                time=t,
                time_delta=dt if dt > 0 else 1.0 / self.lab.fps,
                frame=frame,
                mouse=self.pointer.frame_mouse(),
                date=(today.year, today.month - 1, today.day, secs),
                camera=self.pointer.camera(self.lab.scene.camera, t),
                keys=tuple(sorted(self.keys_down)),
            )
        )
        if moving:
            self.frame = frame + 1
        image = np.ascontiguousarray(self.lab.read("screen", "uint8")[..., :3])
        self.render_ms = (time.perf_counter() - start) * 1000.0
        self.rendered += 1
        self.image = image
        self._sync_time(t)
        return image

    def _sync_time(self, t: float, force: bool = False) -> None:
        """Move the time slider to the clock, at most 5 times a second while playing."""
        now = time.perf_counter()
        if not force and not self.timer.paused and now - self._last_sync < 0.2:
            return
        self._last_sync = now
        self._syncing = True
        try:
            if t > self.time_slider.max:
                self.time_slider.max = float(math.ceil(t / 10.0) * 10.0)
            self._synced_time = round(t, 2)  # on the slider's step: the browser has nothing to snap
            self.time_slider.value = self._synced_time
            fps = 1000.0 / self.render_ms if self.render_ms > 0 else 0.0
            self.status.value = f"<code>frame {self.frame} &middot; {self.render_ms:.1f} ms ({fps:.0f} fps)</code>"
        finally:
            self._syncing = False

    # ------------------------------------------------------------- hot reload

    def _start_polling(self) -> None:
        """Poll on the view's loop (without one, in a script or a test, call poll() yourself)."""
        if self._loop is not None and not self._closed:
            self._poll_handle = self._loop.call_later(self.poll_interval, self._tick)

    def _tick(self) -> None:
        if self._closed:
            return
        try:
            self.poll()
        finally:
            self._start_polling()

    def poll(self) -> bool:
        """Reload when a file of the scene changed (`Lab.poll`); True when one did. The view calls
        this every `poll_interval` seconds on the kernel's event loop."""
        changed = bool(self.lab.poll())
        if changed:
            self._build_params()
            self._show_values()
            self._show_errors()
            self._changed()
        return changed

    # ------------------------------------------------------------- lifetime

    def close(self) -> None:
        """Stop rendering and polling, close the widgets; a lab the view opened is closed too."""
        if self._closed:
            return
        self._closed = True
        if self._poll_handle is not None:
            self._poll_handle.cancel()
        self.canvas.close()
        super().close()
        if self._owns_lab:
            self.lab.close()
