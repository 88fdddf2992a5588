"""A polling file watcher that compares content, not only mtime.

It only reports paths; the caller does all GL work on its own thread. A file
that cannot be read (an editor mid-save, a rename in progress, a deletion) is
reported neither as changed nor as gone until it is readable again, so the
last good state stays in use; so is an empty file, which is almost always an
editor between truncating and writing. Two saves in one second are both seen because
the content hash is compared whenever the stat signature moves.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

try:  # hashlib's own blake2b; importing hashlib itself would load OpenSSL, which no digest here needs
    from _blake2 import blake2b
except ImportError:  # a Python built without its bundled hashes
    from hashlib import blake2b

__all__ = ["Watcher", "content_digest"]


def content_digest(path: Path) -> str | None:
    """A 128-bit BLAKE2b digest of the file's bytes (hex), or None when it cannot be read."""
    try:
        return blake2b(path.read_bytes(), digest_size=16).hexdigest()
    except OSError:
        return None


class Watcher:
    def __init__(self, paths: Iterable[Path] = ()):
        self._state: dict[Path, tuple[tuple[int, int, int, int] | None, str | None]] = {}
        self.missing: set[Path] = set()
        self.watch(paths)

    @staticmethod
    def _stat(path: Path) -> tuple[int, int, int, int] | None:
        try:
            st = os.stat(path)
        except OSError:
            return None
        return (st.st_mtime_ns, st.st_size, st.st_ino, st.st_ctime_ns)

    def watch(self, paths: Iterable[Path]) -> None:
        """Set the watched files (new ones are hashed now; dropped ones forgotten)."""
        wanted = {Path(p).resolve() for p in paths}
        for p in list(self._state):
            if p not in wanted:
                del self._state[p]
        for p in wanted:
            if p not in self._state:
                self._state[p] = (self._stat(p), content_digest(p))

    @property
    def paths(self) -> set[Path]:
        return set(self._state)

    def poll(self) -> set[Path]:
        """Paths whose content changed since the last poll (unreadable files are skipped)."""
        changed: set[Path] = set()
        self.missing = set()
        for path, (sig, digest) in list(self._state.items()):
            new_sig = self._stat(path)
            if new_sig is None:
                self.missing.add(path)
                continue
            if new_sig == sig:
                continue
            if new_sig[1] == 0:
                continue  # an editor that truncates then writes: wait for the content
            new_digest = content_digest(path)
            if new_digest is None:
                self.missing.add(path)
                continue
            self._state[path] = (new_sig, new_digest)
            if new_digest != digest:
                changed.add(path)
        return changed
