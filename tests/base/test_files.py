"""Temporary and atomic files without tempfile: each new file is private, unused before and never
replaces one that exists; an atomic write leaves the usual permissions. Expected modes come from
the process's umask, read here with os.umask."""

from __future__ import annotations

import os
import stat

from shaderlab.base.files import atomic_write, new_private_file


def test_new_private_files_are_new_private_and_absolute(tmp_path):
    made = []
    for _ in range(20):
        fd, path = new_private_file(tmp_path, ".out.png.", ".tmp")
        os.close(fd)
        made.append(path)
    assert len(set(made)) == 20
    for path in made:
        name = os.path.basename(path)
        assert os.path.isabs(path) and os.path.dirname(path) == str(tmp_path)
        assert name.startswith(".out.png.") and name.endswith(".tmp")
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o600


def test_a_new_private_file_never_takes_a_name_that_exists(tmp_path, monkeypatch):
    # the first random name drawn is taken already: that file is left alone and another name used
    draws = iter([b"\x00" * 6, b"\x00" * 6, b"\x01" * 6])
    monkeypatch.setattr(os, "urandom", lambda n: next(draws))
    fd, first = new_private_file(tmp_path, "p.")
    os.write(fd, b"first")
    os.close(fd)
    fd, second = new_private_file(tmp_path, "p.")
    os.close(fd)
    assert first != second and os.path.basename(second) == "p." + "01" * 6
    with open(first, "rb") as f:
        assert f.read() == b"first"


def test_atomic_write_gives_the_file_the_umask_permissions(tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    target = tmp_path / "out.txt"
    atomic_write(target, lambda tmp: tmp.write_text("done"))
    assert target.read_text() == "done"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
