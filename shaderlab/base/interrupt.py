"""SIGTERM handled as Ctrl-C: `timeout`, CI runners and systemd stop a command with SIGTERM, and its
`finally` blocks (the removal of an atomic write's temporary file among them) must run then too.

Worker processes (a process pool's) leave both signals to the process that started them: that one
writes the files, stops the pool and reports; a worker interrupted on its own would print a
traceback from inside concurrent.futures and break the pool.
"""

from __future__ import annotations

import signal
from typing import Any

__all__ = ["sigterm_as_interrupt", "raise_interrupt", "leave_interrupts_to_parent"]


def raise_interrupt(signum: int, frame: Any) -> None:
    """The SIGTERM handler: the same KeyboardInterrupt a SIGINT raises."""
    raise KeyboardInterrupt


def sigterm_as_interrupt() -> Any:
    """Make SIGTERM raise KeyboardInterrupt in this process; return the handler it replaced (None
    where handlers cannot be set: outside the main thread)."""
    try:
        return signal.signal(signal.SIGTERM, raise_interrupt)
    except ValueError:  # "signal only works in main thread of the main interpreter"
        return None


def leave_interrupts_to_parent() -> None:
    """In a pool worker: ignore SIGINT and SIGTERM (Ctrl-C and a CI runner signal the whole process
    group); the parent, interrupted by the same signal, shuts the pool down."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
