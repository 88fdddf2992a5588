"""Atomic file writes: a temporary name in the destination folder, moved into place.

An interrupted write never leaves a partial file and never destroys an existing good one.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path
from typing import Callable

__all__ = ["atomic_write", "new_private_file", "UMASK"]

UMASK = os.umask(0o022)
os.umask(UMASK)

_NEW_FILE_FLAGS = os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0)


def new_private_file(folder: str | os.PathLike[str], prefix: str, suffix: str = "") -> tuple[int, str]:
    """(open descriptor, absolute path) of a new file of mode 0600 under an unused random name in
    `folder`, as tempfile.mkstemp makes one: made here because importing tempfile (and with it
    shutil, random, bz2 and lzma) would be a good part of a one-image render's start-up."""
    for _ in range(100):
        path = os.path.abspath(os.path.join(folder, f"{prefix}{os.urandom(6).hex()}{suffix}"))
        try:
            return os.open(path, _NEW_FILE_FLAGS, 0o600), path
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no unused temporary file name", str(folder))


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """Call write(tmp_path) then move tmp_path onto path; remove the temporary on any failure."""
    path = Path(path)
    fd, tmp = new_private_file(path.parent or ".", f".{path.name}.", ".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~UMASK)  # the new file is private (0600); outputs get the usual permissions
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
