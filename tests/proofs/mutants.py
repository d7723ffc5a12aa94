"""Mutants of the env's rules: each must make its rule's tests fail (issue 30).

For every rule, a copy of the repository gets one edit (a constant or an expression changed),
and the rule's home test file runs against the copy; a mutant that passes means the rule is not
guarded. Not collected by pytest (no ``test_`` prefix): it takes minutes.

    MUJOCO_GL=egl python tests/proofs/mutants.py            # all mutants
    MUJOCO_GL=egl python tests/proofs/mutants.py --only fov # one
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: name: (file, text, replacement, the home test file of the rule).
MUTANTS: dict[str, tuple[str, str, str, str]] = {
    "step": ("mjnav/rules.py", "STEP = 0.25", "STEP = 0.3", "tests/mjnav/test_motion.py"),
    "yaw": ("mjnav/rules.py", "YAW_STEP = 45", "YAW_STEP = 30", "tests/mjnav/test_motion.py"),
    "pitch": (
        "mjnav/rules.py",
        "PITCH_MIN, PITCH_MAX = -30, 60",
        "PITCH_MIN, PITCH_MAX = -30, 30",
        "tests/mjnav/test_motion.py",
    ),
    "radius": (
        "mjnav/rules.py",
        "AGENT_RADIUS = 0.2",
        "AGENT_RADIUS = 0.15",
        "tests/mjnav/test_motion.py",
    ),
    "eye": ("mjnav/rules.py", "EYE_HEIGHT = 1.5", "EYE_HEIGHT = 1.4", "tests/mjnav/test_motion.py"),
    "fov": ("mjnav/rules.py", "FOV_Y_DEG = 90", "FOV_Y_DEG = 80", "tests/mjnav/test_motion.py"),
    "visibility": (
        "mjnav/rules.py",
        "VISIBILITY_DISTANCE = 1.5",
        "VISIBILITY_DISTANCE = 2.0",
        "tests/mjnav/test_visibility.py",
    ),
    "step_limit": (
        "mjnav/rules.py",
        '"living_room": 200,',
        '"living_room": 150,',
        "tests/mjnav/test_episode_end.py",
    ),
    "success_reward": (
        "mjnav/config.py",
        "success_reward: float = 5.0",
        "success_reward: float = 4.0",
        "tests/mjnav/test_episode_end.py",
    ),
    "step_penalty": (
        "mjnav/config.py",
        "step_penalty: float = -0.001",
        "step_penalty: float = -0.002",
        "tests/mjnav/test_episode_end.py",
    ),
    "done_rule": (
        "mjnav/env.py",
        "self._success = world.nav.visible(lp, self._target)",
        "self._success = True",
        "tests/mjnav/test_episode_end.py",
    ),
    "spl": (
        "mjnav/metrics.py",
        "lo / max(p, lo)",
        "lo / p",
        "tests/mjnav/test_metrics.py",
    ),
    "blocked_move": (
        "mjnav/env.py",
        "ok = world.nav.can_move(lp) if a == Action.MOVE_AHEAD else nxt != lp",
        "ok = True if a == Action.MOVE_AHEAD else nxt != lp",
        "tests/mjnav/test_motion.py",
    ),
}


def run(name: str, timeout: float) -> tuple[bool, float, str]:
    """Apply mutant ``name`` to a copy and run its test file; True if the tests failed."""
    path, text, new, test = MUTANTS[name]
    with tempfile.TemporaryDirectory(prefix=f"mutant-{name}-") as tmp:
        copy = Path(tmp)
        for part in ("mjnav", "agents", "viz", "tests", "models", "pyproject.toml"):
            src = ROOT / part
            if src.is_dir():
                shutil.copytree(src, copy / part, ignore=shutil.ignore_patterns("__pycache__"))
            else:
                shutil.copy2(src, copy / part)
        target = copy / path
        source = target.read_text()
        if source.count(text) != 1:
            raise SystemExit(f"mutant {name}: {text!r} is not once in {path}")
        target.write_text(source.replace(text, new))
        env = {**os.environ, "PYTHONPATH": str(copy), "MUJOCO_GL": "egl"}
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test]
        proc = subprocess.run(
            cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=timeout, check=False
        )
        tail = (proc.stdout.strip().splitlines() or [""])[-1]
        return proc.returncode != 0, time.perf_counter() - t0, tail


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", nargs="*", default=list(MUTANTS), choices=list(MUTANTS))
    p.add_argument("--timeout", type=float, default=900.0)
    args = p.parse_args(argv)
    survivors = []
    for name in args.only:
        killed, seconds, tail = run(name, args.timeout)
        verdict = "killed" if killed else "SURVIVED"
        print(f"{name:<15} {verdict} ({seconds:.0f} s): {tail}", flush=True)
        if not killed:
            survivors.append(name)
    print("every mutant killed" if not survivors else f"survivors: {survivors}")
    return 1 if survivors else 0


if __name__ == "__main__":
    raise SystemExit(main())
