"""Helpers of the recording tests: envs with every observation, and .rrd files read back."""

from __future__ import annotations

import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from rerun.chunk import RrdReader

import mjnav

REPO = Path(__file__).resolve().parents[2]
RERUN_CLI = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
INDEXES = ("episode", "step", "train_step")
ALL_OBS = ("rgb", "target", "depth", "segmentation", "detections")


def make_env(**kw) -> gym.Env:
    kw.setdefault("scenes", "kitchen_01")
    return gym.make(mjnav.ENV_ID, observations=ALL_OBS, render_size=64, **kw)


def read_rrd(path: Path) -> dict[str, dict[str, list]]:
    """Per entity path: every column (index and data) over all its chunks, rows sorted by step."""
    out: dict[str, dict[str, list]] = {}
    rows: dict[str, int] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        cols = out.setdefault(chunk.entity_path, {})
        before, n = rows.get(chunk.entity_path, 0), chunk.num_rows
        # Index columns (timelines) and component columns ("Archetype:field"), not row ids.
        names = [f.name for f in batch.schema if f.name in INDEXES or ":" in f.name]
        for name in names:
            cols.setdefault(name, [None] * before).extend(batch.column(name).to_pylist())
        for name in set(cols) - set(names):
            cols[name].extend([None] * n)
        rows[chunk.entity_path] = before + n
    for cols in out.values():
        if "step" in cols and all(s is not None for s in cols["step"]):
            order = np.argsort(cols["step"], kind="stable")
            for name in cols:
                cols[name] = [cols[name][i] for i in order]
    return out


def rerun_cli_missing() -> bool:
    """True (with a warning) when the ``rerun`` CLI is not installed; under CI that fails.

    A test whose other assertions already ran should stay passed, not turn into a skip; CI
    installs rerun-sdk (which ships the CLI), so there a missing CLI is a broken install.
    """
    if RERUN_CLI is not None:
        return False
    from ci import in_ci

    if in_ci():
        pytest.fail("CI: the rerun CLI (part of rerun-sdk) is not installed", pytrace=False)
    warnings.warn("rerun CLI not found: the .rrd file was not verified", stacklevel=3)
    return True


def verify(path: Path) -> None:
    """``rerun rrd verify`` the file (a warning, not a skip, where the CLI is missing)."""
    if rerun_cli_missing():
        return
    res = subprocess.run(
        [RERUN_CLI, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stdout + res.stderr


def run_episode(env, agent, seed=None):
    obs, info = env.reset(seed=seed)
    agent.reset()
    infos = [info]
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        infos.append(info)
        if terminated or truncated:
            return infos
