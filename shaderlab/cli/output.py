"""The one check of an output path, made by every command that writes before it renders or writes anything.

A path that cannot be written (a read-only folder, a path under a file, a folder where a
file is wanted) is refused with one message naming the flag and the path, so a command
never fails halfway through and never leaves a partial output or loses an old one.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from ..base.errors import UsageError
from ..base.files import UMASK, new_private_file

__all__ = ["check_output", "check_new_folder", "staged_folder"]


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe(folder: Path, flag: str, text: str) -> None:
    """Create and remove a file in `folder`: os.access says yes to root even on a read-only mount."""
    try:
        fd, probe = new_private_file(folder, ".shaderlab-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise UsageError(f"{flag} {text}: folder '{folder}' is not writable ({err.strerror})") from None


def _folder_above(path: Path) -> Path:
    return path.parent if str(path.parent) else Path(".")


def check_output(text: str, flag: str = "-o", *, folder: bool = False, example: str = "out.png") -> Path:
    """Refuse an output path that cannot be written; return it as a Path.

    A file output (`folder` False) needs its folder to exist, except for a %d frame
    sequence, whose folder is made; a folder output may be new, under a folder that exists.
    `example` is the file name suggested when a folder is given where a file is wanted.
    """
    path = Path(text)
    if text == "-":  # standard output
        return path
    if not folder and path.is_dir():
        raise UsageError(
            f"{flag} {text}: is a folder; give a file in it such as {path / example}"
            + (f" or a frame sequence {path / '%04d.png'}" if example.endswith(".png") else "")
        )
    if folder and path.exists() and not path.is_dir():
        raise UsageError(f"{flag} {text}: exists and is not a folder; give a folder to write the files into")
    start = path if folder else _folder_above(path)
    existing = _nearest_existing(start)
    if not existing.is_dir():
        raise UsageError(f"{flag} {text}: '{existing}' is a file, not a folder")
    if not folder and existing != start and "%" not in path.name:
        raise UsageError(f"{flag} {text}: folder '{start}' does not exist")
    _probe(existing, flag, text)
    return path


def check_new_folder(text: str, flag: str, *, force: bool = False) -> Path:
    """A folder a command fills with files: refused when it already holds files, unless `force`."""
    path = check_output(text, flag, folder=True)
    if path.is_dir() and any(path.iterdir()) and not force:
        raise UsageError(
            f"{flag} {text}: folder '{text}' already exists and holds files; give --force to overwrite them "
            "or another folder"
        )
    return path


@contextmanager
def staged_folder(out: Path) -> Iterator[Path]:
    """A hidden folder beside `out` to write into; its files move into `out` only when the block ends
    without an error, so a failed or interrupted command leaves `out` (and the folders above it) as they were."""
    import shutil
    import tempfile

    out = Path(out)
    parent = _folder_above(out)
    made = [p for p in (parent, *parent.parents) if not p.exists()]
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=parent))
    done = False
    try:
        yield staging
        staging.chmod(0o777 & ~UMASK)  # mkdtemp makes a private folder; the result gets the usual mode
        if not out.exists():
            os.replace(staging, out)
        else:
            for file in sorted(p for p in staging.rglob("*") if p.is_file()):
                target = out / file.relative_to(staging)
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(file, target)
        done = True
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if not done:
            for folder in made:  # innermost first
                try:
                    folder.rmdir()
                except OSError:
                    break
