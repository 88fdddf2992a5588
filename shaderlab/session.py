"""Recorded live sessions (`shaderlab live --record`), for scripts and tools.

`Recorder(scene, size, fps, date)` collects frames and changes (`frame(...)`, `save(path)`);
`load_session(path)` reads a session file (a `SceneError` names what is wrong); `replay_frames(session,
lab, fps)` drives a `Lab` through it, yielding each output frame's index, as `render --replay` does.
"""

from .lab.session import Recorder, Session, load_session, replay_frames

__all__ = ["Recorder", "Session", "load_session", "replay_frames"]
