"""Files: atomic writes (readers see the old file or the new one, never a half-written one), and
reads that name the file and the problem when its contents are bad (``BadFileError``)."""

from __future__ import annotations

import contextlib
import glob
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


def _umask() -> int:
    mask = os.umask(0)  # the only portable read of the umask is to set it and put it back
    os.umask(mask)
    return mask


#: The process's umask, read once at import (``atomic_write`` gives files the mode it implies).
_UMASK = _umask()


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str], mode: str = "w", *, fsync: bool = False
) -> Iterator[IO[Any]]:
    """Open a temp file next to `path` for writing and move it onto `path` when the block ends.

    A block that raises leaves `path` as it was and removes the temp file. Parent folders are
    created.

    Args:
        path: The file to (re)write.
        mode: ``"w"`` for text, ``"wb"`` for bytes.
        fsync: Flush the data to disk before the rename (for checkpoints that must survive a crash
            of the machine, not only of the process).

    Example:
        ``with atomic_write(p) as f: json.dump(doc, f)``
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as f:
            yield f
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        # mkstemp makes the file 0600; give it the mode a plain open() would (0666 less the
        # umask), so a list, result or checkpoint is as readable as any other file of the user.
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def remove_stale_temporaries(path: str | os.PathLike[str]) -> int:
    """Remove the temporaries that ``atomic_write(path)`` calls killed mid-write left next to
    `path` (``<name>.<random>.tmp``); returns how many. Call it before writing `path` again, in
    a program that is the file's only writer."""
    path = Path(path)
    stale = list(path.parent.glob(f"{glob.escape(path.name)}.*.tmp"))
    for p in stale:
        p.unlink(missing_ok=True)
    return len(stale)


class BadFileError(ValueError):
    """A file whose contents cannot be used: the message names the file, what is wrong with it,
    and what was expected (a ValueError, so callers that catch those report it unchanged)."""

    def __init__(self, path: str | os.PathLike[str], problem: str, expected: str = "") -> None:
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path}: {problem}" + (f" (expected {expected})" if expected else ""))


def read_json(path: str | os.PathLike[str], expected: str) -> Any:
    """The JSON document in ``path``.

    Args:
        path: The file.
        expected: What the file should be, for the error (e.g. "an episode list").

    Raises:
        FileNotFoundError: no such file.
        BadFileError: empty, not UTF-8 text, or not JSON (with the line and column).
    """
    path = Path(path)
    data = path.read_bytes()
    if not data.strip():
        raise BadFileError(path, "the file is empty", expected)
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise BadFileError(path, f"not UTF-8 text (byte {err.start})", expected) from None
    except json.JSONDecodeError as err:
        raise BadFileError(
            path, f"not JSON (line {err.lineno}, column {err.colno}: {err.msg})", expected
        ) from None
