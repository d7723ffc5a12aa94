"""A clean exit: scripts that leave envs, vector envs or recorders open print nothing at
interpreter exit (no ``Exception ignored in ... __del__``, no EGL traceback), a recorder left
open still leaves a valid file, and ``close()`` may be called twice."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import pytest

import mjnav

ROOT = Path(__file__).resolve().parents[1]


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def test_the_readmes_first_example_exits_with_empty_stderr(tmp_path):
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Using the environment\s+```python\n(.*?)```", readme, re.S)
    assert block, "the README's first example is where this test expects it"
    code = block.group(1)
    assert "env.step" in code and "close()" not in code  # the example as users copy it
    # A few more resets compile more scenes (each left for the exit to clean up).
    code += "\nfor s in range(3):\n    env.reset(seed=s)\nprint('ran')\n"
    done = _run(code, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ran"
    assert done.stderr == ""


def test_vector_envs_and_recorders_left_open_exit_cleanly(tmp_path):
    pytest.importorskip("rerun", reason="needs the viz extra")
    code = textwrap.dedent(
        """
        import gymnasium as gym
        import mjnav
        from viz.wrapper import RerunRecorder

        if __name__ == "__main__":
            envs = gym.make_vec("mjnav/ObjectNav-v0", num_envs=2,
                                vectorization_mode="async", scenes="val", render_size=32)
            envs.reset(seed=0)
            envs.step([0, 1])
            env = gym.make("mjnav/ObjectNav-v0", scenes="kitchen_01", render_size=32,
                           render_mode="rgb_array")
            rec = RerunRecorder(env, "left_open.rrd")
            rec.reset(seed=0)
            rec.step(mjnav.Action.DONE)  # one whole episode, committed
            rec.reset(seed=1)
            rec.step(0)  # an unfinished one, dropped
            print("ran")
        """
    )
    (tmp_path / "left_open.py").write_text(code)
    done = subprocess.run(
        [sys.executable, "left_open.py"],
        cwd=tmp_path,
        env={**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    from rrd_helpers import read_rrd, verify

    path = tmp_path / "left_open.rrd"
    assert not (tmp_path / "left_open.rrd.partial").exists()
    verify(path)  # a complete file (footer written), which rerun reads
    entities = read_rrd(path)
    assert "/episodes/success" in entities  # the committed episode's summary is there


def test_close_is_idempotent():
    env = gym.make(mjnav.ENV_ID, scenes="kitchen_01", render_size=32)
    env.reset(seed=0)
    env.close()
    env.close()
