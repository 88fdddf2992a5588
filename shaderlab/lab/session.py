"""Recorded live sessions: what the user did in `shaderlab live --record`, replayed offline.

`Recorder` is fed each frame the live window draws (its clock, scene time and inputs) and keeps
the clock and time of every frame plus an event wherever an input changed: mouse, keys, camera
orbit, parameter values, a preset, a reset. `Session` reads the file back and `replay_frames`
turns it into the frames of an offline render at any size and frame rate: output frame k shows
the session at clock k / fps, with the scene time interpolated between the two recorded frames
around it (a pause stays still, a speed change or a scrub is followed) and every input as it was
then. Mouse positions are stored as fractions of the render size, so another size replays the same
gestures. The files on disk are read as they are when replaying (edits made during the session are
not recorded).
"""

from __future__ import annotations

import bisect
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator

from ..base.errors import SceneError
from ..base.tomlwrite import toml_value
from ..planning.camera import CameraState, camera_at, orbit

if TYPE_CHECKING:
    from ..scene.model import Camera
    from .lab import Lab

__all__ = ["Recorder", "Session", "load_session", "live_camera", "replay_frames"]

_FORMAT = 1


def live_camera(camera: Camera | None, time: float, offset: tuple[float, float, float]) -> CameraState | None:
    """The camera of the live window: the scene's camera at `time`, orbited by the user's drag and wheel."""
    if camera is None:
        return None
    state = camera_at(camera, time)
    yaw, pitch, zoom = offset
    if (yaw, pitch, zoom) != (0.0, 0.0, 1.0):
        state = orbit(state, yaw, pitch, zoom)
    return state


@dataclass
class Recorder:
    """Collects a live session; `save(path)` writes it as TOML."""

    scene: str
    size: tuple[int, int]
    fps: float
    date: tuple[float, float, float, float]
    clock: list[float] = field(default_factory=list)
    time: list[float] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    _last: dict[str, Any] = field(default_factory=dict)

    def frame(
        self,
        clock: float,
        time: float,
        *,
        mouse: tuple[float, float, float, float],
        keys: tuple[int, ...],
        camera: tuple[float, float, float],
        params: dict[str, Any],
        preset: str | None = None,
        reset: bool = False,
    ) -> None:
        """One drawn frame. `mouse` in pixels of the render size `self.size` (it is stored as fractions)."""
        w, h = self.size
        state = {
            "mouse": [mouse[0] / w, mouse[1] / h, mouse[2] / w, mouse[3] / h],
            "keys": list(keys),
            "camera": list(camera),
            "preset": preset or "",  # "": the defaults
        }
        event: dict[str, Any] = {k: v for k, v in state.items() if self._last.get(k) != v}
        if event.get("preset") == "" and "preset" not in self._last:
            del event["preset"]
        changed = {k: _plain(v) for k, v in params.items() if self._last.get("params", {}).get(k) != _plain(v)}
        if changed:
            event["params"] = changed
        if reset:
            event["reset"] = True
        self._last.update(state)
        self._last["params"] = {k: _plain(v) for k, v in params.items()}
        if event:
            self.events.append({"frame": len(self.clock), **event})
        self.clock.append(float(clock))
        self.time.append(float(time))

    def set_size(self, size: tuple[int, int]) -> None:
        """The render size changed (a resized window): later mouse positions are fractions of this one."""
        self.size = (int(size[0]), int(size[1]))

    def text(self) -> str:
        lines = [
            "# A shaderlab live session: replay it with",
            f"#   shaderlab render {self.scene} --replay THIS_FILE -o clip.mp4 --size 1920x1080",
            f"format = {_FORMAT}",
            f"scene = {toml_value(self.scene)}",
            f"size = {toml_value(list(self.size))}",
            f"fps = {toml_value(float(self.fps))}",
            f"date = {toml_value([float(v) for v in self.date])}",
            f"frames = {len(self.clock)}",
            "# per drawn frame: seconds since the recording began, and the scene time it showed",
            f"clock = {toml_value([round(c, 9) for c in self.clock])}",
            f"time = {toml_value([round(t, 9) for t in self.time])}",
        ]
        for event in self.events:
            lines += ["", "[[events]]"]
            lines += [f"{key} = {toml_value(value)}" for key, value in event.items() if value is not None]
        return "\n".join(lines) + "\n"

    def save(self, path: Path) -> None:
        from ..base.files import atomic_write

        text = self.text()
        atomic_write(Path(path), lambda tmp: tmp.write_text(text))


def _plain(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [float(v) for v in value]
    if hasattr(value, "item"):
        return value.item()
    return value


@dataclass(frozen=True)
class Session:
    path: Path
    scene: str
    size: tuple[int, int]
    fps: float
    date: tuple[float, float, float, float]
    clock: tuple[float, ...]
    time: tuple[float, ...]
    events: tuple[dict[str, Any], ...]

    @property
    def duration(self) -> float:
        return self.clock[-1] if self.clock else 0.0

    def frame_count(self, fps: float) -> int:
        """Output frames at `fps` that cover the session: clock 0, 1/fps, ... up to its last frame."""
        return int(self.duration * fps + 1e-4) + 1

    def time_at(self, clock: float) -> float:
        """The scene time at `clock`: linear between the recorded frames around it (forward only)."""
        i = bisect.bisect_right(self.clock, clock)
        if i == 0:
            return self.time[0]
        if i >= len(self.clock):
            return self.time[-1]
        c0, c1, t0, t1 = self.clock[i - 1], self.clock[i], self.time[i - 1], self.time[i]
        if c1 <= c0 or t1 < t0:  # time went back (a rewind, a scrub): hold, then jump, as the window did
            return t0
        return t0 + (t1 - t0) * (clock - c0) / (c1 - c0)

    def frame_at(self, clock: float) -> int:
        """The index of the last recorded frame drawn at or before `clock` (a tiny tolerance for rounding)."""
        return max(0, bisect.bisect_right(self.clock, clock + 1e-6) - 1)


def load_session(path: str | Path) -> Session:
    """Read a session file written by `shaderlab live --record`; SceneError names what is wrong."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as err:
        raise SceneError(f"{path}: cannot read session file: {err.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise SceneError(f"{path}: not a session file: {err}") from None
    try:
        clock = tuple(float(c) for c in doc["clock"])
        times = tuple(float(t) for t in doc["time"])
        size = tuple(int(v) for v in doc["size"])
        session = Session(
            path=path,
            scene=str(doc.get("scene", "")),
            size=(size[0], size[1]),
            fps=float(doc.get("fps", 60.0)),
            date=tuple(float(v) for v in doc.get("date", (2026.0, 0.0, 1.0, 0.0)))[:4],  # type: ignore[arg-type]
            clock=clock,
            time=times,
            events=tuple(dict(e) for e in doc.get("events", [])),
        )
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise SceneError(f"{path}: not a session file (missing or bad key: {err})") from None
    if not clock or len(clock) != len(times) or any(b < a for a, b in zip(clock, clock[1:], strict=False)):
        raise SceneError(f"{path}: 'clock' and 'time' must be lists of the same length with a rising clock")
    return session


def replay_frames(
    session: Session, lab: Lab, fps: float, *, on_params: Callable[[dict[str, Any]], None] | None = None
) -> Iterator[int]:
    """Drive `lab` through the session at `fps`: each iteration renders output frame k and yields k.

    The mouse is scaled to the lab's size; parameters, presets, resets, keys and the camera orbit
    take effect from the recorded frame on which they happened.
    """
    from ..base.uniforms import FrameInputs

    w, h = lab.size
    mouse = (0.0, 0.0, 0.0, 0.0)
    keys: tuple[int, ...] = ()
    offset = (0.0, 0.0, 1.0)
    events = sorted(session.events, key=lambda e: int(e.get("frame", 0)))
    applied = 0
    iframe = 0
    previous_time: float | None = None
    for k in range(session.frame_count(fps)):
        clock = k / fps
        recorded = session.frame_at(clock)
        reset = False
        while applied < len(events) and int(events[applied].get("frame", 0)) <= recorded:
            event = events[applied]
            applied += 1
            if "preset" in event:
                lab.apply_preset(event["preset"] or None)
            if "params" in event:
                known = {n: v for n, v in event["params"].items() if n in lab.scene.params}
                lab.set(**known)
                if on_params is not None:
                    on_params(known)
            if "mouse" in event:
                mx, my, cx, cy = (float(v) for v in event["mouse"])
                mouse = (mx * w, my * h, cx * w, cy * h)
            if "keys" in event:
                keys = tuple(int(c) for c in event["keys"])
            if "camera" in event:
                yaw, pitch, zoom = (float(v) for v in event["camera"])
                offset = (yaw, pitch, zoom)
            if event.get("reset"):
                reset = True
        if reset:
            lab.reset()
            iframe = 0
            previous_time = None
        t = session.time_at(clock)
        dt = t - previous_time if previous_time is not None and t > previous_time else 1.0 / fps
        previous_time = t
        # iMouse.w > 0 only on the first output frame at or after a click (while the button is down)
        click = _click_frame(events, recorded, session.frame_at((k - 1) / fps) if k else -1)
        cw = mouse[3]
        shown = (mouse[0], mouse[1], mouse[2], (abs(cw) if click and mouse[2] > 0 else -abs(cw)) if cw else cw)
        y, m, d, secs = session.date
        lab.draw(
            FrameInputs(
                time=t,
                time_delta=dt,
                frame=iframe,
                mouse=shown,
                date=(y, m, d, (secs + clock) % 86400.0),
                camera=live_camera(lab.scene.camera, t, offset),
                keys=keys,
            )
        )
        iframe += 1
        yield k


def _click_frame(events: list[dict[str, Any]], recorded: int, previous: int) -> bool:
    """A click (iMouse.w > 0) was recorded on a frame in (previous, recorded]."""
    for e in events:
        f = int(e.get("frame", 0))
        if previous < f <= recorded and "mouse" in e and float(e["mouse"][3]) > 0:
            return True
    return False
