"""A closed lab: every public member raises one UsageError saying it is closed."""

from __future__ import annotations

import pytest
from lab_scenes import gradient_scene

import shaderlab


def test_every_public_member_of_a_closed_lab_says_it_is_closed(ctx):
    lab = shaderlab.open(gradient_scene(), size=(4, 4), ctx=ctx)
    lab.step()
    public = sorted(name for name in dir(lab) if not name.startswith("_") and name != "close")
    assert {"step", "read", "time", "seek", "reset", "set", "scene", "params", "fps", "frame"} <= set(public)
    lab.close()
    answered = []
    for name in public:
        try:
            getattr(lab, name)
        except shaderlab.UsageError as err:
            if "the lab of scene 'gradient' is closed" in str(err):
                continue
        answered.append(name)
    assert answered == []


def test_step_after_close_is_a_usage_error_and_closing_again_is_harmless(ctx):
    with shaderlab.open(gradient_scene(), size=(4, 4), ctx=ctx) as lab:
        lab.step()
    lab.close()
    with pytest.raises(shaderlab.UsageError, match="closed"):
        lab.step()
    assert "closed" in repr(lab)
