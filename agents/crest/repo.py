"""The source checkout the agent runs from: files shipped under ``models/`` and the commit."""

from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path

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
