"""Unit tier (no GL): session files and their clock, the frame limiter, GIF delays, saved presets and
"copy as --set". Every expected number is worked out by hand from the definitions in the docstrings."""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent.parent


def test_session_round_trip_and_time_between_frames(tmp_path):
    from shaderlab.lab.session import Recorder, load_session

    rec = Recorder(scene="feedback", size=(40, 20), fps=60.0, date=(2026.0, 0.0, 1.0, 10.0))
    state = dict(keys=(), camera=(0.0, 0.0, 1.0), params={"increment": 0.125})
    rec.frame(0.0, 0.0, mouse=(0.0, 0.0, 0.0, 0.0), **state)
    rec.frame(0.5, 1.0, mouse=(10.0, 5.0, 10.0, 5.0), **state)  # a click at (10, 5) pixels: 1/4, 1/4
    rec.frame(1.5, 1.0, mouse=(20.0, 5.0, 10.0, -5.0), **state)  # paused for a second, mouse dragged
    rec.frame(2.0, 3.0, mouse=(20.0, 5.0, 10.0, -5.0), **{**state, "params": {"increment": 0.5}})
    rec.save(tmp_path / "s.toml")
    session = load_session(tmp_path / "s.toml")
    assert session.size == (40, 20) and session.clock == (0.0, 0.5, 1.5, 2.0)
    assert [e["frame"] for e in session.events] == [0, 1, 2, 3]
    assert session.events[1]["mouse"] == [0.25, 0.25, 0.25, 0.25]  # fractions of the render size
    assert session.events[3] == {"frame": 3, "params": {"increment": 0.5}}  # only what changed
    # linear between recorded frames: still while paused, the jump of frame 3 spread over its half second
    assert session.time_at(0.25) == pytest.approx(0.5)
    assert session.time_at(1.0) == pytest.approx(1.0)
    assert session.time_at(1.75) == pytest.approx(2.0)
    assert session.time_at(5.0) == pytest.approx(3.0)
    assert session.frame_count(60.0) == 121  # clock 0 .. 2 s at 60 fps, both ends
    assert session.frame_at(1.49) == 1 and session.frame_at(1.5) == 2


def test_a_bad_session_file_is_a_scene_error(tmp_path):
    from shaderlab import SceneError
    from shaderlab.lab.session import load_session

    (tmp_path / "a.toml").write_text("clock = [0.0, 1.0]\ntime = [0.0]\nsize = [4, 4]\n")
    with pytest.raises(SceneError, match="same length"):
        load_session(tmp_path / "a.toml")
    (tmp_path / "b.toml").write_text("not toml at all [")
    with pytest.raises(SceneError, match="not a session file"):
        load_session(tmp_path / "b.toml")


def test_frame_limiter_spaces_frames_by_one_period():
    from shaderlab.live.window import FrameLimiter

    now = [0.0]
    sleeps = []

    def sleep(seconds):
        sleeps.append(seconds)
        now[0] += seconds

    limiter = FrameLimiter(10.0, clock=lambda: now[0], sleep=sleep)
    limiter.wait()  # the first frame starts at once
    now[0] += 0.03  # a frame that took 30 ms
    limiter.wait()
    assert sleeps == [pytest.approx(0.07)]  # 100 ms between frame starts at 10 fps
    now[0] += 0.5  # a frame far too slow: no sleep, and no rush to catch up afterwards
    assert limiter.wait() == 0.0
    now[0] += 0.01
    assert limiter.wait() == pytest.approx(0.09)
    assert FrameLimiter(None, clock=lambda: now[0], sleep=sleep).wait() == 0.0


def test_gif_delays_follow_the_clip_clock_in_centiseconds():
    from shaderlab.outputs.files import gif_delays, gif_note

    assert gif_delays(3, 25.0) == [40, 40, 40]
    assert gif_delays(6, 30.0) == [30, 40, 30, 30, 40, 30]  # ends at 33.3, 66.7, 100, ... ms rounded to 10
    assert gif_delays(4, 60.0) == [20, 20, 20, 20]  # capped: browsers play < 20 ms as 100 ms
    assert gif_note(50.0) is None and "50 fps" in (gif_note(60.0) or "")


def test_saved_presets_live_beside_the_scene(tmp_path):
    import shaderlab
    from shaderlab.scene.presets import save_preset

    for name in ("uniforms.toml", "uniforms.frag.glsl"):
        (tmp_path / name).write_text((HERE / "scenes" / "teaching" / name).read_text())
    scene = shaderlab.load_scene(tmp_path / "uniforms.toml")
    path = save_preset(scene, "warm", {**scene.param_values(), "level": 0.5, "count": 2})
    assert path == tmp_path / "uniforms.presets.toml"
    again = shaderlab.load_scene(tmp_path / "uniforms.toml")
    assert again.presets["warm"] == {"level": 0.5}  # count 2 is the default: not saved
    assert path in again.files  # watched like the scene file
    save_preset(again, "cold", {**again.param_values(), "lit": False})
    assert set(shaderlab.load_scene(tmp_path / "uniforms.toml").presets) == {"bright", "warm", "cold"}
    path.write_text("[presets.bad]\nno_such = 1\n")
    with pytest.raises(shaderlab.SceneError, match=r"uniforms\.presets\.toml \[presets\.bad\].*no_such"):
        shaderlab.load_scene(tmp_path / "uniforms.toml")
    with pytest.raises(shaderlab.SceneError, match="preset name"):
        save_preset(again, "has space", {})


def test_copy_as_set_names_only_the_changes():
    import shaderlab
    from shaderlab.live.panel import set_args

    scene = shaderlab.load_scene(HERE / "scenes" / "teaching" / "uniforms.toml")
    values = scene.param_values()
    assert set_args(scene, values) == ""
    assert set_args(scene, {**values, "tint": (0.0, 0.25, 0.0)}) == "--set tint=0,0.25,0"
    bright = scene.param_values("bright")
    assert set_args(scene, bright, "bright") == "--preset bright"
    assert set_args(scene, {**bright, "level": 0.25}, "bright") == "--preset bright --set level=0.25"


class _FakeLab:
    """What replay_frames needs of a Lab, recording each call (no GL)."""

    def __init__(self, size):
        from types import SimpleNamespace

        self.size = size
        self.scene = SimpleNamespace(params={"gain": None}, camera=None)
        self.calls: list = []

    def apply_preset(self, name):
        self.calls.append(("preset", name))

    def set(self, **values):
        self.calls.append(("set", values))

    def reset(self):
        self.calls.append(("reset",))

    def draw(self, inputs):
        self.calls.append(("draw", inputs))


def test_replay_scales_the_mouse_keeps_the_click_frame_and_resets(tmp_path):
    from shaderlab.lab.session import Recorder, load_session, replay_frames

    rec = Recorder(scene="s", size=(40, 20), fps=10.0, date=(2026.0, 0.0, 1.0, 0.0))
    base = dict(keys=(), camera=(0.0, 0.0, 1.0))
    rec.frame(0.0, 0.0, mouse=(0.0, 0.0, 0.0, 0.0), params={"gain": 0.25}, **base)
    rec.frame(0.1, 0.1, mouse=(10.0, 5.0, 10.0, 5.0), params={"gain": 0.25}, **base)  # the click
    rec.frame(0.2, 0.2, mouse=(20.0, 5.0, 10.0, -5.0), params={"gain": 0.5}, preset="dim", **base)
    rec.frame(
        0.3,
        0.0,
        mouse=(20.0, 5.0, 10.0, -5.0),
        params={"gain": 0.5},
        preset="dim",
        reset=True,
        **{**base, "keys": (65,)},
    )
    rec.frame(0.4, 0.1, mouse=(20.0, 5.0, -10.0, -5.0), params={"gain": 0.25}, preset=None, **base)
    rec.save(tmp_path / "s.toml")
    session = load_session(tmp_path / "s.toml")
    assert session.events[-1]["preset"] == ""  # back to the defaults is recorded, not dropped
    lab = _FakeLab((80, 40))  # twice the recorded size
    assert list(replay_frames(session, lab, 20.0)) == list(range(9))  # clock 0 .. 0.4 s at 20 fps
    draws = [c[1] for c in lab.calls if c[0] == "draw"]
    # the mouse in fractions of 40x20, scaled to 80x40; iMouse.w > 0 only on the first frame after the click
    assert draws[2].mouse == (20.0, 10.0, 20.0, 10.0) and draws[3].mouse == (20.0, 10.0, 20.0, -10.0)
    assert [d.time for d in draws] == pytest.approx([0.0, 0.05, 0.1, 0.15, 0.2, 0.2, 0.0, 0.05, 0.1])
    assert [d.frame for d in draws] == [0, 1, 2, 3, 4, 5, 0, 1, 2]  # the reset starts iFrame again
    assert draws[6].keys == (65,) and draws[8].keys == ()
    assert ("preset", "dim") in lab.calls and ("preset", None) in lab.calls and ("reset",) in lab.calls
    assert draws[1].time_delta == pytest.approx(0.05) and draws[6].time_delta == pytest.approx(0.05)
