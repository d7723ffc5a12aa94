"""Atomic writes: all or nothing."""

from __future__ import annotations

import pytest

from mjnav.fileio import atomic_write


def test_atomic_write_replaces_and_cleans_up(tmp_path):
    path = tmp_path / "sub" / "a.txt"
    with atomic_write(path) as f:
        f.write("one")
    assert path.read_text() == "one"
    with pytest.raises(RuntimeError), atomic_write(path) as f:
        f.write("two")
        raise RuntimeError("crash mid-write")
    assert path.read_text() == "one"  # the old file survives
    with atomic_write(path, "wb", fsync=True) as f:
        f.write(b"three")
    assert path.read_bytes() == b"three"
    assert [p.name for p in path.parent.iterdir()] == ["a.txt"]  # no temp files left
    with pytest.raises(ValueError, match="mode"):
        atomic_write(path, "a").__enter__()
