"""The examples run as documented."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_random_agent_example_runs():
    out = subprocess.run(
        [sys.executable, "examples/random_agent.py", "--episodes", "1", "--scenes", "bathroom_21"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    ).stdout
    assert out.startswith("episode 0: bathroom_21")
