"""The source checkout the agent runs from: files shipped under ``models/`` and the commit."""

from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path
from typing import Any

#: The repository root (``models/`` lives here in a source checkout).
ROOT = Path(__file__).resolve().parents[2]


def repo_path(path: str | Path) -> Path:
    """``path`` as given, or relative to the repository when it is relative and absent from the
    working directory (so ``models/...`` in a config works from any directory)."""
    p = Path(path)
    if not p.is_absolute() and not p.exists() and (ROOT / p).exists():
        return ROOT / p
    return p


def source_commit() -> str:
    """Short hash of the working directory's git HEAD, or ``"unknown"`` (recorded in the meta
    of shipped files)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file: the identity of a detector a checkpoint was trained with, and of
    the checkpoint an eval result was scored with."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def load_torch_file(path: str | os.PathLike[str], expected: str) -> Any:
    """``torch.load(path, weights_only=True)`` on CPU, with a clear error for a bad file.

    Args:
        path: The file.
        expected: What it should be, for the error (e.g. "a detector file").

    Raises:
        FileNotFoundError: no such file.
        BadFileError: empty, truncated, not a torch file, or one that needs unpickling of
            arbitrary objects (refused: ``weights_only``).
    """
    import torch

    from mjnav.fileio import BadFileError

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {path} (expected {expected})")
    if path.stat().st_size == 0:
        raise BadFileError(path, "the file is empty", expected)
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many kinds for a damaged or foreign file
        first = str(err).splitlines()[0] if str(err) else ""
        raise BadFileError(
            path,
            f"not a readable torch file: corrupt, truncated or foreign ({type(err).__name__}: "
            f"{first[:200]})",
            expected,
        ) from err
