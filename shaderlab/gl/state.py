"""An executor's state between frames as plain data: every target's texels and the `once` bakes' runs.

`read_state` gives, for each target, its textures as raw texels in the order (front, back) (one
texture unless ping-pong; a cube target's six faces one after the other), and for each `once` pass
whether it ran, when and where the camera was; `write_state` puts such a state into an executor
whose plan has the same targets, so the next frame goes on from it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .bakes import OnceBakes

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["read_state", "write_state", "target_layout"]


def target_layout(executor: Any) -> dict[str, dict[str, Any]]:
    """What a state must match, per target: kind, format, size, ping-pong."""
    return {
        name: dict(kind=t.target.kind, format=t.target.format, size=list(t.size), ping_pong=bool(t.target.ping_pong))
        for name, t in executor._targets.items()
        if t.target.kind != "keyboard"
    }


def _texels(texture: Any, kind: str) -> bytes:
    if kind == "cube":
        return b"".join(texture.read(face) for face in range(6))
    texels: bytes = texture.read()
    return texels


def read_state(executor: Any) -> dict[str, Any]:
    executor.ctx.finish()
    textures = {}
    for name, t in executor._targets.items():
        if t.target.kind == "keyboard":
            continue
        order = [t.front_index] + ([1 - t.front_index] if t.target.ping_pong else [])
        textures[name] = [np.frombuffer(_texels(t.textures[i], t.target.kind), np.uint8).copy() for i in order]
    once = {}
    for p in executor.plan.passes:
        if p.once:
            key = OnceBakes.key(p, executor._programs.get(p.index), executor._targets)
            camera = executor._bakes.camera.get(key)
            once[str(p.index)] = dict(
                done=key in executor._bakes.done,
                time=executor._bakes.time.get(key),
                camera=None if camera is None else list(camera),
            )
    return dict(textures=textures, once=once, frame_count=executor.frame_count)


def write_state(executor: Any, state: dict[str, Any]) -> None:
    for name, halves in state["textures"].items():
        t = executor._targets[name]
        order = [t.front_index] + ([1 - t.front_index] if t.target.ping_pong else [])
        for index, data in zip(order, halves, strict=True):
            texture = t.textures[index]
            raw = np.ascontiguousarray(data, np.uint8).tobytes()
            if t.target.kind == "cube":
                face = len(raw) // 6
                for k in range(6):
                    texture.write(k, raw[k * face : (k + 1) * face])
            else:
                texture.write(raw)
            if t.mipmaps:
                texture.build_mipmaps()
    for p in executor.plan.passes:
        entry = state["once"].get(str(p.index))
        if not p.once or entry is None:
            continue
        key = OnceBakes.key(p, executor._programs.get(p.index), executor._targets)
        if entry["done"]:
            executor._bakes.done.add(key)
        else:
            executor._bakes.done.discard(key)
        if entry["time"] is not None:
            executor._bakes.time[key] = float(entry["time"])
        if entry["camera"] is not None:
            executor._bakes.camera[key] = tuple(entry["camera"])
    executor.frame_count = int(state["frame_count"])
