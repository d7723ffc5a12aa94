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


def test_its_vec_env_is_mjnavs_and_steps_like_sb3s_own(in_repo):
    import numpy as np
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.monitor import Monitor

    from examples import sb3_ppo

    kwargs = {"max_steps": 3, "size": 32}
    ours = sb3_ppo.make_sb3_vec_env(2, seed=4, **kwargs)
    theirs = make_vec_env(sb3_ppo.make_env, n_envs=2, seed=4, env_kwargs=kwargs)
    try:
        assert ours.env_is_wrapped(Monitor) == [
            True,
            True,
        ]
        a, b = ours.reset(), theirs.reset()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
        for t in range(4):
            actions = np.array([1, 2])
            ours.step_async(actions)
            theirs.step_async(actions)
            (oa, ra, da, ia), (ob, rb, db, ib) = ours.step_wait(), theirs.step_wait()
            for k in oa:
                np.testing.assert_array_equal(oa[k], ob[k])
            np.testing.assert_array_equal(ra, rb)
            np.testing.assert_array_equal(da, db)
            assert da.all() == (t == 2)  # the 3-step limit
            for x, y in zip(ia, ib, strict=True):
                assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
                if "terminal_observation" in y:
                    np.testing.assert_array_equal(
                        x["terminal_observation"]["rgb"], y["terminal_observation"]["rgb"]
                    )
                    assert x["episode"]["l"] == y["episode"]["l"] == 3
    finally:
        ours.close()
        theirs.close()
