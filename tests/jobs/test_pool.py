"""The process-pool runner of offline renders and sweeps, with plain-Python tasks (no GL): results
in order, the bound on work in flight, errors as RenderError, interrupts left to the caller."""

from __future__ import annotations

import os
import signal

import pytest

from shaderlab.base.errors import RenderError, SceneError
from shaderlab.jobs.pool import run_in_processes

_offset: list[int] = []


def _remember(offset: int) -> None:
    _offset[:] = [offset]


def _refuse(name: str) -> None:
    raise SceneError(f"{name}: cannot start")


def _affine(item: int) -> tuple[int, int]:
    return item, 3 * item + _offset[0]


def _fail_on_five(item: int) -> int:
    if item == 5:
        raise SceneError(f"item {item}: bad input")
    return item


def _die(item: int) -> int:
    os._exit(3)


def _handlers(item: int) -> tuple[bool, bool]:
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN, signal.getsignal(signal.SIGTERM) == signal.SIG_IGN


def test_results_come_in_order_with_at_most_twice_jobs_in_flight():
    jobs, pulled, seen = 2, [], []

    def items():
        for i in range(20):
            pulled.append(i)
            yield i

    for result in run_in_processes(_remember, (7,), _affine, items(), jobs):
        seen.append(result)
        assert len(pulled) - len(seen) < 2 * jobs  # submitted, not yet handed back
    assert seen == [(i, 3 * i + 7) for i in range(20)]


def test_an_error_in_a_task_is_a_render_error_with_its_message():
    got = []
    with pytest.raises(RenderError, match=r"^item 5: bad input$"):
        for result in run_in_processes(_remember, (0,), _fail_on_five, range(10), 2):
            got.append(result)
    assert got == [0, 1, 2, 3, 4]


def test_an_initializer_error_is_a_render_error_with_its_message():
    with pytest.raises(RenderError, match=r"^scene.toml: cannot start$"):
        list(run_in_processes(_refuse, ("scene.toml",), _affine, range(3), 1))


def test_a_worker_that_dies_is_a_render_error():
    with pytest.raises(RenderError, match="a worker process died"):
        list(run_in_processes(_remember, (0,), _die, range(3), 1))


def test_workers_leave_sigint_and_sigterm_to_the_caller():
    assert list(run_in_processes(_remember, (0,), _handlers, range(2), 2)) == [(True, True)] * 2
