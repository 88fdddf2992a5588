"""Work in spawned worker processes: the frames of a clip, the cells of a sweep.

Each worker runs `initializer(*initargs)` once (where it opens its headless context: 'spawn', since
an EGL context does not survive fork) and then `task(item)` for the items it is given. The caller
gets the results in the items' order; at most 2 * jobs items are submitted and not yet handed
back, so a long clip holds a few frames in memory, not the clip. Workers leave SIGINT and SIGTERM
to the caller, which stops the pool and reports (see base/interrupt.py).
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, TypeVar

from ..base.errors import RenderError, ShaderlabError
from ..base.interrupt import leave_interrupts_to_parent

if TYPE_CHECKING:
    from concurrent.futures import Future

__all__ = ["run_in_processes"]

Item = TypeVar("Item")
Result = TypeVar("Result")

_failed_start: list[str] = []  # in a worker: why its initializer failed, reported by every task it is given


def _start_worker(initializer: Callable[..., None], initargs: tuple[Any, ...]) -> None:
    leave_interrupts_to_parent()
    try:
        initializer(*initargs)
    except ShaderlabError as err:
        _failed_start.append(str(err))


def _run_task(task: Callable[[Any], Any], item: Any) -> tuple[Any, str | None]:
    """(result, None), or (None, the error) for a ShaderlabError: an error's text crosses back to
    the caller whatever its class takes to rebuild it."""
    if _failed_start:
        return None, _failed_start[0]
    try:
        return task(item), None
    except ShaderlabError as err:
        return None, str(err)


def run_in_processes(
    initializer: Callable[..., None],
    initargs: tuple[Any, ...],
    task: Callable[[Item], Result],
    items: Iterable[Item],
    jobs: int,
) -> Iterator[Result]:
    """`task(item)` for every item, in order, from `jobs` spawned processes.

    `initializer` and `task` are module-level functions (a spawned worker imports them). A
    ShaderlabError in either, or a worker that dies, is a RenderError here; stopping early (an
    error, Ctrl-C, the caller closing the generator) cancels what was not started yet.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=jobs, mp_context=spawn, initializer=_start_worker, initargs=(initializer, tuple(initargs))
    ) as pool:
        pending: deque[Future[tuple[Any, str | None]]] = deque()
        todo = iter(items)
        try:
            while True:
                for item in todo:
                    pending.append(pool.submit(_run_task, task, item))
                    if len(pending) >= 2 * jobs:
                        break
                if not pending:
                    return
                try:
                    result, error = pending.popleft().result()
                except BrokenProcessPool:
                    raise RenderError(
                        f"a worker process died ({jobs} worker(s)); the render stopped (out of memory? try fewer --jobs)"
                    ) from None
                if error is not None:
                    raise RenderError(error)
                yield result
        finally:
            for future in pending:
                future.cancel()
