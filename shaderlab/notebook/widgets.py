"""The notebook view's parts that are not the view: how a frame is encoded for the browser (JPEG or
PNG, whichever is smaller) and one ipywidgets control per parameter, from the shared control kinds."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Callable

import ipywidgets as widgets

from ..lab.controls import control_kind

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["FormatChooser", "Control", "build_control", "hex_color", "color_from_hex"]


# ------------------------------------------------------------------ frame encoding


def _encoded_sizes(image: np.ndarray, quality: int) -> tuple[int, int]:
    """(PNG bytes, JPEG bytes) of the frame, encoded as jupyter_rfb sends it."""
    from jupyter_rfb._utils import array2compressed  # the encoder the widget itself uses

    png = array2compressed(image, 100)[1]
    mimetype, jpeg = array2compressed(image, quality)
    return len(png), (len(jpeg) if "jpeg" in mimetype else len(png) + 1)


class FormatChooser:
    """PNG or JPEG for a view's frames, whichever is smaller; measured on the first frame, on a size
    change and every `every` frames after that (two encodings, once in a while)."""

    every = 60

    def __init__(self, quality: int = 80, measure: Callable[[np.ndarray, int], tuple[int, int]] = _encoded_sizes):
        self.quality = quality
        self.measure = measure
        self.format = "png"
        self.sizes: tuple[int, int] | None = None  # (png, jpeg) bytes at the last measurement
        self._shape: tuple[int, ...] | None = None
        self._count = 0

    def choose(self, image: np.ndarray) -> str:
        """'png' or 'jpeg' for this frame."""
        if image.shape != self._shape or self._count % self.every == 0:
            self.sizes = self.measure(image, self.quality)
            self.format = "png" if self.sizes[0] <= self.sizes[1] else "jpeg"
            self._shape = image.shape
            self._count = 0
        self._count += 1
        return self.format

    def widget_quality(self, image: np.ndarray) -> int:
        """The `quality` the widget encodes this frame with (100 means PNG to jupyter_rfb)."""
        return 100 if self.choose(image) == "png" else self.quality


# ------------------------------------------------------------------ controls from parameter metadata


def hex_color(value: Any) -> str:
    """'#rrggbb' of an (r, g, b[, a]) colour in [0, 1]."""
    return "#" + "".join(f"{min(max(round(float(v) * 255), 0), 255):02x}" for v in list(value)[:3])


def color_from_hex(text: str) -> tuple[float, float, float]:
    text = text.lstrip("#")
    if len(text) == 3:
        text = "".join(c * 2 for c in text)
    return (int(text[0:2], 16) / 255.0, int(text[2:4], 16) / 255.0, int(text[4:6], 16) / 255.0)


def _step(lo: float, hi: float) -> float:
    """A slider step of about a thousandth of the range, rounded to 1, 2 or 5 times a power of ten."""
    span = (hi - lo) / 1000.0
    if span <= 0:
        return 0.001
    power = 10.0 ** math.floor(math.log10(span))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= span)


class Control:
    """The widget of one parameter; `get()` reads it as the parameter's value, `show(value)` sets it
    without reporting a change, `on_change(fn)` calls fn(value) when the user changes it."""

    def __init__(self, param: Any, kind: str, widget: Any, parts: list[Any]):
        self.param, self.kind, self.widget, self.parts = param, kind, widget, parts
        self._quiet = False
        self._callbacks: list[Callable[[Any], None]] = []
        self._shown = self.get()
        for part in parts:
            part.observe(self._changed, names="value")

    def get(self) -> Any:
        if self.kind == "color":
            rgb = color_from_hex(self.parts[0].value)
            return rgb + tuple(self.param.default[3:]) if self.param.components == 4 else rgb
        if self.kind.startswith("vector"):
            return tuple(float(p.value) for p in self.parts)
        return self.parts[0].value

    def show(self, value: Any) -> None:
        self._quiet = True
        try:
            if self.kind == "color":
                self.parts[0].value = hex_color(value)
            elif self.kind.startswith("vector"):
                for part, v in zip(self.parts, value, strict=False):
                    part.value = float(v)
            elif self.kind == "checkbox":
                self.parts[0].value = bool(value)
            elif self.kind.startswith("int"):
                self.parts[0].value = int(value)
            else:
                self.parts[0].value = float(value)
        finally:
            self._quiet = False
            self._shown = self.get()

    def on_change(self, callback: Callable[[Any], None]) -> None:
        self._callbacks.append(callback)

    def _is_echo(self, value: Any) -> bool:
        """A slider sends back a value it was given snapped to its step: not a change by the user."""
        if self.kind not in ("slider", "vector_slider"):
            return False
        half = self.parts[0].step / 2.0 + 1e-12
        new = value if isinstance(value, tuple) else (value,)
        old = self._shown if isinstance(self._shown, tuple) else (self._shown,)
        return all(abs(float(a) - float(b)) <= half for a, b in zip(new, old, strict=False))

    def _changed(self, change: Any) -> None:
        if self._quiet:
            return
        value = self.get()
        if self._is_echo(value):
            return
        self._shown = value
        for callback in self._callbacks:
            callback(value)


def build_control(param: Any, value: Any) -> Control:
    """The widget for a parameter from its type, range and doc: the live panel's `control_kind`.

    checkbox: Checkbox; color: ColorPicker; int_slider / slider: IntSlider / FloatSlider over the
    range; int_field / field: IntText / FloatText; vector_*: one slider or field per component.
    The doc is the tooltip.
    """
    kind = control_kind(param)
    style = {"description_width": "9em"}
    common = dict(description=param.name, tooltip=param.doc or None, style=style, continuous_update=True)
    # numbers wherever a slider uses them: control_kind picks a slider only for a parameter with a range
    lo: Any
    hi: Any
    lo, hi = param.range if param.range is not None else (None, None)
    parts: list[Any]
    if kind == "checkbox":
        parts = [widgets.Checkbox(value=bool(value), description=param.name, tooltip=param.doc or None, indent=True)]
        box = parts[0]
    elif kind == "color":
        parts = [
            widgets.ColorPicker(value=hex_color(value), description=param.name, tooltip=param.doc or None, style=style)
        ]
        box = parts[0]
    elif kind == "int_slider":
        parts = [widgets.IntSlider(value=int(value), min=int(lo), max=int(hi), **common)]
        box = parts[0]
    elif kind == "int_field":
        parts = [widgets.IntText(value=int(value), **common)]
        box = parts[0]
    elif kind == "slider":
        parts = [
            widgets.FloatSlider(value=float(value), min=lo, max=hi, step=_step(lo, hi), readout_format=".4g", **common)
        ]
        box = parts[0]
    elif kind == "field":
        parts = [widgets.FloatText(value=float(value), step=0.01, **common)]
        box = parts[0]
    else:
        names = "xyzw"
        layout = widgets.Layout(width="auto", flex="1 1 0")
        narrow = {"description_width": "1.2em"}
        parts = []
        for i, v in enumerate(value):
            if kind == "vector_slider":
                part = widgets.FloatSlider(
                    value=float(v),
                    min=lo,
                    max=hi,
                    step=_step(lo, hi),
                    readout_format=".3g",
                    description=names[i],
                    style=narrow,
                    layout=layout,
                    continuous_update=True,
                )
            else:
                part = widgets.FloatText(value=float(v), step=0.01, description=names[i], style=narrow, layout=layout)
            parts.append(part)
        label = widgets.Label(param.name, tooltip=param.doc or None, layout=widgets.Layout(width="9em"))
        box = widgets.HBox([label, *parts])
    return Control(param, kind, box, parts)


# ------------------------------------------------------------------ the picture
