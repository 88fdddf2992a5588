"""Keyframed values: a parameter or a camera path as keys at times. Pure data, no GL.

A curve is a tuple of `Key(time, value, interpolation)` with strictly increasing times; `value` is a
tuple of components (one for a float, three for a vec3 or a colour) and is interpolated component
by component. A key's `interpolation` says how the curve goes from that key to the next one:

- `linear`: straight line, `a + (b - a) u` with `u = (t - t0) / (t1 - t0)`;
- `smooth`: ease in and out, `a + (b - a) (3u^2 - 2u^3)` (smoothstep: flat at both keys);
- `step`: hold `a` until the next key's time;
- `catmull-rom`: the uniform Catmull-Rom spline through the neighbouring keys (what camera paths
  use by default: smooth through every key).

Before the first key the curve holds the first value, after the last key the last value. The same
curves drive scene parameters (`[params.NAME] keys`, `--key NAME=T:V,...`) and camera keyframes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

from ..base.errors import SceneError, UsageError

__all__ = ["Key", "INTERPOLATIONS", "evaluate", "parse_keys_text", "keys_from_toml", "format_keys", "sparkline"]

INTERPOLATIONS = ("linear", "smooth", "step", "catmull-rom")


@dataclass(frozen=True)
class Key:
    time: float
    value: tuple[float, ...]
    interpolation: str = "linear"  # from this key to the next


def evaluate(keys: Sequence[Key], time: float) -> tuple[float, ...]:
    """The curve's value at `time` (each component interpolated on its own)."""
    if len(keys) == 1 or time <= keys[0].time:
        return keys[0].value
    if time >= keys[-1].time:
        return keys[-1].value
    i = max(j for j in range(len(keys) - 1) if keys[j].time <= time)
    a, b = keys[i], keys[i + 1]
    u = (time - a.time) / (b.time - a.time)
    mode = a.interpolation
    if mode == "step":
        return a.value
    if mode == "catmull-rom":
        p0 = keys[max(i - 1, 0)].value
        p3 = keys[min(i + 2, len(keys) - 1)].value
        u2, u3 = u * u, u * u * u
        return tuple(
            0.5 * ((2 * v1) + (-v0 + v2) * u + (2 * v0 - 5 * v1 + 4 * v2 - v3) * u2 + (-v0 + 3 * v1 - 3 * v2 + v3) * u3)
            for v0, v1, v2, v3 in zip(p0, a.value, b.value, p3, strict=True)
        )
    w = u * u * (3.0 - 2.0 * u) if mode == "smooth" else u
    return tuple(va + (vb - va) * w for va, vb in zip(a.value, b.value, strict=True))


def _check_times(keys: list[Key], where: str, error: type[Exception]) -> tuple[Key, ...]:
    if not keys:
        raise error(f"{where}: expected at least one key")
    times = [k.time for k in keys]
    if any(not math.isfinite(t) for t in times):
        raise error(f"{where}: key times must be finite, found {times}")
    if any(t1 <= t0 for t0, t1 in zip(times, times[1:], strict=False)):
        raise error(f"{where}: key times must be strictly increasing, found {times}")
    return tuple(keys)


def _mode(text: Any, where: str, error: type[Exception]) -> str:
    if text not in INTERPOLATIONS:
        from ..base.errors import closest

        raise error(
            f"{where}: unknown interpolation {text!r}{closest(str(text), INTERPOLATIONS)}; "
            f"expected one of: {', '.join(INTERPOLATIONS)}"
        )
    return str(text)


def keys_from_toml(entries: Any, default_mode: str, coerce: Any, where: str, components: int) -> tuple[Key, ...]:
    """Keys of a scene file: `[[t, v], ...]`, `[[t, v, "smooth"], ...]` or tables `{time, value, interpolation}`.

    `coerce(value, where)` checks one value against the parameter and returns it normalised.
    """
    if not isinstance(entries, list):
        raise SceneError(f"{where}: key 'keys' expected a list of [time, value] pairs, found {entries!r}")
    keys = []
    for i, entry in enumerate(entries):
        at = f"{where} keys #{i + 1}"
        if isinstance(entry, dict):
            unknown = set(entry) - {"time", "value", "interpolation"}
            if unknown or "time" not in entry or "value" not in entry:
                raise SceneError(f"{at}: expected a table with 'time', 'value' and optionally 'interpolation'")
            time, value, mode = entry["time"], entry["value"], entry.get("interpolation", default_mode)
        elif isinstance(entry, list) and len(entry) in (2, 3):
            time, value = entry[0], entry[1]
            mode = entry[2] if len(entry) == 3 else default_mode
        else:
            raise SceneError(f"{at}: expected [time, value], [time, value, interpolation] or a table, found {entry!r}")
        if isinstance(time, bool) or not isinstance(time, (int, float)):
            raise SceneError(f"{at}: time expected a number of seconds, found {time!r}")
        keys.append(Key(float(time), _components(coerce(value, at), components), _mode(mode, at, SceneError)))
    return _check_times(keys, where, SceneError)


def _components(value: Any, components: int) -> tuple[float, ...]:
    if isinstance(value, bool):
        return (1.0 if value else 0.0,)
    if isinstance(value, (tuple, list)):
        return tuple(float(v) for v in value)
    return (float(value),)


def parse_keys_text(
    text: str, parse: Any, components: int, where: str, default_mode: str = "linear"
) -> tuple[Key, ...]:
    """The command-line form `T:V,T:V` (vectors: `T:X,Y,Z;T:X,Y,Z`), each key optionally `T:V:MODE`.

    `parse(text, where)` reads one value the way `--set` does.
    """
    items = [s for s in text.split(";" if components > 1 or ";" in text else ",") if s.strip()]
    if not items:
        raise UsageError(f"{where}: expected TIME:VALUE keys, for example 0:0.3,4:0.8")
    keys = []
    for item in items:
        parts = item.strip().split(":")
        if len(parts) not in (2, 3):
            raise UsageError(f"{where}: '{item}' is not TIME:VALUE or TIME:VALUE:INTERPOLATION")
        try:
            time = float(parts[0])
        except ValueError:
            raise UsageError(f"{where}: time '{parts[0]}' is not a number of seconds") from None
        mode = _mode(parts[2].strip(), where, UsageError) if len(parts) == 3 else default_mode
        keys.append(Key(time, _components(parse(parts[1], where), components), mode))
    return _check_times(keys, where, UsageError)


def keys_from_python(value: Iterable[Any], coerce: Any, components: int, where: str) -> tuple[Key, ...]:
    """Keys given in Python: `[(t, v), (t, v, "smooth"), ...]` or `Key` objects."""
    keys = []
    for item in value:
        if isinstance(item, Key):
            keys.append(
                Key(
                    item.time,
                    _components(coerce(list(item.value) if components > 1 else item.value[0], where), components),
                    _mode(item.interpolation, where, SceneError),
                )
            )
            continue
        if not isinstance(item, (tuple, list)) or len(item) not in (2, 3):
            raise SceneError(f"{where}: expected (time, value) or (time, value, interpolation), found {item!r}")
        mode = _mode(item[2], where, SceneError) if len(item) == 3 else "linear"
        keys.append(Key(float(item[0]), _components(coerce(item[1], where), components), mode))
    return _check_times(keys, where, SceneError)


def format_keys(keys: Sequence[Key], fmt: Any = None) -> str:
    """`0:0.3 -> 4:0.8 (linear)`; modes shown when they differ from key to key."""
    modes = {k.interpolation for k in keys[:-1]} or {keys[0].interpolation}

    def value(k: Key) -> str:
        return ",".join(f"{v:g}" for v in k.value)

    if len(modes) == 1:
        return " -> ".join(f"{k.time:g}:{value(k)}" for k in keys) + f" ({modes.pop()})"
    return " -> ".join(f"{k.time:g}:{value(k)}" + (f" [{k.interpolation}]" if k is not keys[-1] else "") for k in keys)


def sparkline(keys: Sequence[Key], width: int = 32) -> str:
    """The curve's first component from the first to the last key, as a row of block characters."""
    if len(keys) < 2:
        return ""
    t0, t1 = keys[0].time, keys[-1].time
    values = [evaluate(keys, t0 + (t1 - t0) * i / (width - 1))[0] for i in range(width)]
    lo, hi = min(values), max(values)
    blocks = "▁▂▃▄▅▆▇█"
    if hi - lo < 1e-12:
        return blocks[3] * width
    return "".join(blocks[min(7, int((v - lo) / (hi - lo) * 8))] for v in values)
