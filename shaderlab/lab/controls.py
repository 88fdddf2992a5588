"""How a parameter is shown as a control (slider, checkbox, colour, vector) and how a control's value
becomes the parameter's: one answer for the live panel, the notebook view and a web page."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..base.errors import SceneError, UsageError

if TYPE_CHECKING:
    from ..scene.model import Param

__all__ = ["control_kind", "control_value"]


def control_kind(param: Param) -> str:
    """The control a parameter gets from its type and range, in the live panel and the notebook view alike.

    checkbox (bool), color (a colour picker), int_slider / int_field (int with / without a range),
    slider / field (float), vector_slider / vector_field (vec2-4, one control per component).
    """
    ranged = param.range is not None
    if param.type == "bool":
        return "checkbox"
    if param.type in ("color", "color4"):  # a vec3 or vec4 colour (// @color on either)
        return "color"
    if param.type == "int":
        return "int_slider" if ranged else "int_field"
    if param.components == 1:
        return "slider" if ranged else "field"
    return "vector_slider" if ranged else "vector_field"


def control_value(param: Param, value: Any) -> Any:
    """A value from a control, as the parameter takes it: clamped to the range, ints rounded, checked.

    Raises UsageError (naming the parameter) for a value of the wrong kind.
    """
    if param.range is not None and param.type not in ("bool",):
        lo, hi = param.range
        value = (
            [min(max(float(v), lo), hi) for v in value] if isinstance(value, (list, tuple)) else min(max(value, lo), hi)
        )
    if param.type == "int":
        value = int(round(value))
    try:
        return param.coerce(value, "panel")
    except SceneError as err:
        raise UsageError(str(err)) from None
