"""examples/sb3_ppo.py: an agent from a library nobody here wrote (Stable-Baselines3's PPO),
scored by ``mjnav eval`` and recorded by ``mjnav record`` through ``--agent PKG.MODULE:NAME``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import gymnasium as gym
import pytest

pytest.importorskip("stable_baselines3", reason="needs the sb3 extra")

import mjnav
from mjnav.cli import main

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "models" / "sb3" / "ppo_mjnav.zip"
SPEC = "examples.sb3_ppo:load"


@pytest.fixture()
def in_repo(monkeypatch):
    """Run from the checkout's root, as the README's commands do (``examples`` is importable)."""
    monkeypatch.chdir(ROOT)
    monkeypatch.syspath_prepend(str(ROOT))
    yield
    for name in [m for m in sys.modules if m == "examples" or m.startswith("examples.")]:
        sys.modules.pop(name)


def test_the_shipped_sb3_agent_is_scored_and_recorded(in_repo, tmp_path, capsys):
    assert SHIPPED.is_file(), "train it: python examples/sb3_ppo.py --minutes 5"
    row = tmp_path / "sb3.json"
    argv = ["eval", "--agent", SPEC, "--size", "64", "--split", "val", "--episodes", "4"]
    assert main([*argv, "--max-steps", "20", "--quiet", "--json", str(row)]) == 0
    assert SPEC in capsys.readouterr().out
    doc = json.loads(row.read_text())
    assert doc["episodes"] == 4 and all(r["episode_length"] <= 20 for r in doc["records"])
    rrd = tmp_path / "sb3.rrd"
    rec = ["record", "--agent", SPEC, "--size", "64", "--scenes", "val", "--episodes", "1"]
    assert main([*rec, "--max-steps", "10", "--out", str(rrd), "--quiet"]) == 0
    assert rrd.stat().st_size > 0


def test_it_acts_at_any_render_size_and_refuses_what_it_cannot_read(in_repo, capsys):
    argv = ["eval", "--agent", SPEC, "--size", "32", "--episodes", "1", "--max-steps", "3"]
    assert main([*argv, "--quiet"]) == 0  # 32 px images are resized to its 64
    assert main([*argv, "--observations", "target", "--quiet"]) == 2
    assert "reads observations ['rgb', 'target']" in capsys.readouterr().err
    path = ["--agent-kwargs", "path=/no/such/model.zip"]
    assert main(["eval", "--agent", SPEC, "--size", "64", "--episodes", "1", *path]) == 2
    assert "no SB3 model" in capsys.readouterr().err


def test_a_few_seconds_of_training_write_a_loadable_model(in_repo, tmp_path):
    from examples import sb3_ppo

    out = sb3_ppo.train(tmp_path / "tiny.zip", minutes=0.05)
    env = sb3_ppo.make_env()
    try:
        agent = sb3_ppo.load(env, out)
        obs, info = env.reset(seed=0)
        assert agent.act(obs, info) in range(len(mjnav.Action))
    finally:
        env.close()
    assert isinstance(env.observation_space, gym.spaces.Dict)
