"""Where the repository is, for tests at any depth under tests/ (``from testpaths import REPO``)."""

from pathlib import Path

#: The repository root.
REPO = Path(__file__).resolve().parents[2]
