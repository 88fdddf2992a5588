"""Memory an output will hold, checked before the first frame renders.

An output held in memory (an array the API returns, a .npy or EXR file, the frames of an animation)
at a size that cannot fit would otherwise render for minutes and end in numpy's MemoryError; the
estimate is compared with the memory available now and the render refused with both figures.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import RenderError

__all__ = ["available_memory", "require_memory", "out_of_memory", "format_bytes"]

MEMINFO = Path("/proc/meminfo")


def available_memory() -> int | None:
    """Bytes the system can give without swapping (Linux MemAvailable), else the free physical
    pages; None when neither is known."""
    try:
        for line in MEMINFO.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def format_bytes(n: float) -> str:
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{int(n)} bytes"


UNCHECKED_BYTES = 64 * 2**20
"""Below this an output is not checked (reading /proc/meminfo for every small frame would be waste)."""


def require_memory(nbytes: int, what: str) -> None:
    """A RenderError naming `what` and both figures when `nbytes` is more than the available memory."""
    if nbytes < UNCHECKED_BYTES:
        return
    available = available_memory()
    if available is not None and nbytes > available:
        raise RenderError(
            f"{what} needs about {format_bytes(nbytes)} of memory, and {format_bytes(available)} is available; "
            "render it smaller, or as a PNG (a tiled poster streams to disk band by band)"
        )


def out_of_memory(what: str) -> RenderError:
    """The one-line error for a MemoryError met while rendering `what`."""
    available = available_memory()
    have = f" ({format_bytes(available)} available)" if available is not None else ""
    return RenderError(f"{what}: out of memory{have}; render it smaller, or as a PNG, which streams to disk")
