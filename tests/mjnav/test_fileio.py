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


def test_atomic_write_gives_the_mode_a_plain_open_gives(tmp_path):
    """Not mkstemp's 0600: 0666 less the umask, as ``open(path, "w")`` would."""
    import os
    import stat

    from mjnav.fileio import atomic_write

    with atomic_write(tmp_path / "a.json") as f:
        f.write("{}")
    with open(tmp_path / "b.json", "w") as f:
        f.write("{}")
    mode = lambda p: stat.S_IMODE(os.stat(p).st_mode)  # noqa: E731
    assert mode(tmp_path / "a.json") == mode(tmp_path / "b.json")
