"""Rendering a scene's checks in a process of its own, killed when it runs past a timeout.

A shader that loops forever blocks inside the driver, holding the process's only GL thread, so
nothing inside that process can stop it: the grader waits on a spawned process and kills it.
The process renders each check (its size, time, frames and parameters) to FOLDER/CHECK.png and
keeps what it prints in FOLDER/render.log.
"""

from __future__ import annotations

import multiprocessing
import sys
from pathlib import Path
from typing import Any

from ..base.errors import CompileError, ShaderlabError

__all__ = ["render_isolated", "STARTUP_GUARD_S"]

STARTUP_GUARD_S = 120.0  # a render process that has not made its context by then is stuck, not slow


def _render_checks(source: str, checks: list[Any], folder: str, result: Any) -> None:
    """In a spawned process: render each check of `source` to FOLDER/CHECK.png; send (status, error).
    What the scene and the driver print goes to FOLDER/render.log, not among the grader's lines."""
    import os

    log = os.open(Path(folder) / "render.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
        os.dup2(log, stream.fileno())
    try:
        from ..lab.lab import Lab, headless
        from ..outputs.files import write_png
        from ..scene.loaders import load_scene

        context = headless()
        result.send(("started", ""))  # the timeout counts from here: the render, not the start
        scene = load_scene(source)
        for check in checks:
            own = {k: v for k, v in check.params.items() if k in scene.params}  # a knob it lacks: left out
            with Lab(scene, size=check.size, time=check.time, params=own, ctx=context) as lab:
                lab.step(check.frames if check.frames is not None else lab.scene.frames)
                write_png(Path(folder) / f"{check.name}.png", lab.read("screen"))
        result.send(("ok", ""))
    except CompileError as err:
        result.send(("compile_error", str(err)))
    except ShaderlabError as err:
        result.send(("failed", str(err)))
    except Exception as err:  # a submission must never end the grading: any failure is its row
        result.send(("failed", f"{type(err).__name__}: {err}"))


def _receive(pipe: Any, timeout: float) -> tuple[str | None, str]:
    """The next (status, error) from a worker; (None, "") when none came in `timeout` seconds, ("", "")
    when the worker ended without one."""
    if not pipe.poll(timeout):
        return None, ""
    try:
        status, error = pipe.recv()
        return status, error
    except EOFError:
        return "", ""


def render_isolated(source: str, checks: list[Any], folder: Path, timeout: float) -> tuple[str, str]:
    """(status, error) of rendering `checks` of `source` into `folder` in a process of its own,
    killed after `timeout` seconds (a shader that loops forever holds the driver, not Python)."""
    spawn = multiprocessing.get_context("spawn")  # an EGL context does not survive fork
    folder.mkdir(parents=True, exist_ok=True)
    for check in checks:  # an earlier run's images would stand in for renders that fail now
        for stale in (folder / f"{check.name}.png", folder / f"{check.name}-diff.png"):
            stale.unlink(missing_ok=True)
    receive, send = spawn.Pipe(duplex=False)
    worker = spawn.Process(target=_render_checks, args=(source, checks, str(folder), send), daemon=True)
    worker.start()
    send.close()
    try:
        status, error = _receive(receive, STARTUP_GUARD_S)
        if status == "started":
            status, error = _receive(receive, timeout)
            if status is None and worker.is_alive():
                return "timeout", f"still running after {timeout:g} s (--timeout); killed (a loop that never ends?)"
        elif status is None and worker.is_alive():
            return "failed", f"the renderer did not start in {STARTUP_GUARD_S:g} s"
        if status:
            worker.join(timeout)
            return status, error
        worker.join(1.0)
        return "failed", f"the renderer ended without a result (exit code {worker.exitcode})"
    finally:
        if worker.is_alive():
            worker.kill()
        worker.join()
        receive.close()
