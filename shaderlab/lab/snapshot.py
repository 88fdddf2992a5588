"""State snapshots of a Lab: everything a next frame depends on, to save and to go on from.

A snapshot is a dict of plain values and numpy arrays: the scene's name, the size, each target's
kind, format and size with its texels (both halves of a ping-pong target, `once` bakes too), the
clock (start, fps), the frame counter, and when each `once` bake last ran. `Lab.restore()` refuses a
snapshot of another scene, size or set of targets, naming what differs. `save()` and `load()` keep
one in an .npz file (written atomically); frames rendered after a restore are bit for bit the frames
the snapshotted lab would have rendered next.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..base.errors import SceneError, UsageError
from ..base.files import atomic_write
from ..base.paths import display_path
from ..gl.state import read_state, target_layout, write_state

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Snapshots", "save_snapshot", "load_snapshot", "SNAPSHOT_VERSION"]

SNAPSHOT_VERSION = 1


class Snapshots:
    """`snapshot()` and `restore()` of a Lab (see the module's docstring)."""

    executor: Any
    scene: Any
    frame: int
    start: float
    fps: float

    @property
    def size(self) -> tuple[int, int]:  # the Lab's picture size (`Lab.size`)
        raise NotImplementedError

    def snapshot(self) -> dict[str, Any]:
        """The lab's state after the last frame rendered (see the module's docstring)."""
        state = read_state(self.executor)
        return dict(
            version=SNAPSHOT_VERSION,
            scene=self.scene.name,
            size=list(self.size),
            frame=int(self.frame),
            start=float(self.start),
            fps=float(self.fps),
            layout=target_layout(self.executor),
            **state,
        )

    def restore(self, snapshot: dict[str, Any], source: str = "snapshot") -> Any:
        """Go on from `snapshot` (from `snapshot()` or `load_snapshot()`): the next frame rendered is the
        one after the snapshotted lab's last. `source` names it in errors (a file)."""
        problem = _mismatch(self, snapshot)
        if problem:
            raise SceneError(f"{source}: {problem}")
        write_state(self.executor, snapshot)
        self.frame = int(snapshot["frame"])
        self.start = float(snapshot["start"])
        self.fps = float(snapshot["fps"])
        return self


def _mismatch(lab: Any, snapshot: dict[str, Any]) -> str | None:
    if snapshot.get("version") != SNAPSHOT_VERSION:
        return f"not a shaderlab snapshot of version {SNAPSHOT_VERSION} (found {snapshot.get('version')!r})"
    if snapshot["scene"] != lab.scene.name:
        return f"a snapshot of scene '{snapshot['scene']}'; this is scene '{lab.scene.name}'"
    if tuple(snapshot["size"]) != tuple(lab.size):
        w, h = snapshot["size"]
        return f"a snapshot at {w}x{h}; this render is {lab.size[0]}x{lab.size[1]} (give --size {w}x{h})"
    layout = target_layout(lab.executor)
    theirs = snapshot["layout"]
    if set(theirs) != set(layout):
        missing = sorted(set(layout) - set(theirs))
        extra = sorted(set(theirs) - set(layout))
        return f"the targets differ: missing from the snapshot {missing or 'none'}, not in this scene {extra or 'none'}"
    for name, mine in layout.items():
        for key in ("kind", "format", "size", "ping_pong"):
            if theirs[name][key] != mine[key]:
                return f"target '{name}': {key} {theirs[name][key]!r} in the snapshot, {mine[key]!r} in this scene"
    return None


def save_snapshot(snapshot: dict[str, Any], path: str | Path) -> None:
    """Write `snapshot` to an .npz file: the texels as arrays, everything else as one JSON entry."""
    import json

    arrays: dict[str, np.ndarray] = {}
    for halves in snapshot["textures"].values():
        for data in halves:
            arrays[f"target{len(arrays)}"] = data
    meta = {k: v for k, v in snapshot.items() if k != "textures"}
    meta["texture_names"] = [[name, len(halves)] for name, halves in snapshot["textures"].items()]
    buffer = io.BytesIO()
    # numpy's stub lets **arrays reach allow_pickle (a bool); the keys here are only meta and targetN
    np.savez_compressed(buffer, meta=np.array(json.dumps(meta)), **arrays)  # type: ignore[arg-type]
    atomic_write(Path(path), lambda tmp: tmp.write_bytes(buffer.getvalue()))


def load_snapshot(path: str | Path) -> dict[str, Any]:
    """A snapshot from `save_snapshot`'s file; a file that is not one is a UsageError naming it."""
    import json

    shown = display_path(Path(path))
    try:
        with np.load(path, allow_pickle=False) as data:
            meta: dict[str, Any] = json.loads(str(data["meta"]))
            textures: dict[str, list[np.ndarray]] = {}
            index = 0
            for name, count in meta.pop("texture_names"):
                textures[name] = [data[f"target{index + k}"] for k in range(count)]
                index += count
    except FileNotFoundError:
        raise UsageError(f"{shown}: no such snapshot file") from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise UsageError(f"{shown}: not a shaderlab snapshot (.npz from --save-state): {err}") from None
    meta["textures"] = textures
    return meta
