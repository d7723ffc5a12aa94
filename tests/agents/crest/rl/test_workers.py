"""Issue 12: the training vector env's worker processes (several envs each), what a run does
when one dies: it is replaced (``--worker-restarts``), and one death too many saves ``last.pt``
and exits with a message naming the worker and the resume command; ``--resume`` continues; and
``--profile``'s JSON."""

from __future__ import annotations

import dataclasses
import json
import os
import signal

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from crest_helpers import TINY_TRAIN_ARGV  # noqa: E402

from agents.crest import train  # noqa: E402
from agents.crest.rl import checkpoint as ckpt  # noqa: E402
from agents.crest.rl import envs as rl_envs  # noqa: E402
from agents.crest.rl import profiler, trainer  # noqa: E402

#: Two envs in one worker process (not in-process as in the other tiny runs).
ASYNC = [*TINY_TRAIN_ARGV, "--vectorization", "async", "--envs-per-worker", "2"]


def test_killed_worker_is_replaced_then_the_run_saves_and_resumes(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    step = rl_envs.WorkerVecEnv.step
    calls = {"n": 0}

    def step_and_kill(self, actions):
        calls["n"] += 1
        if calls["n"] in (13, 30):  # mid-rollout (8-step rollouts) of updates 2 and 4
            os.kill(self.worker_pids()[0], signal.SIGKILL)
        return step(self, actions)

    monkeypatch.setattr(rl_envs.WorkerVecEnv, "step", step_and_kill)
    argv = [*ASYNC, "--out", str(out), "--total-steps", "96", "--worker-restarts", "1"]
    with pytest.warns(RuntimeWarning, match=r"env worker 0 \(envs 0-1\) died .*SIGKILL"):
        status = train.main(argv)
    err = capsys.readouterr().err
    # First death: replaced, the run goes on; second: last.pt and a clear message.
    assert status == trainer.WORKER_DIED_STATUS
    assert "env worker 0 (envs 0-1) died: killed by signal SIGKILL" in err
    assert "--resume" in err and str(out) in err
    saved = ckpt.load(out / "last.pt")["step"]
    assert saved == 48  # three full updates of 16 steps; the fourth was cut
    monkeypatch.setattr(rl_envs.WorkerVecEnv, "step", step)
    assert train.main([*ASYNC, "--out", str(out), "--resume", "--total-steps", "80"]) == 0
    doc = ckpt.load(out / "last.pt")
    assert doc["step"] == 80 and doc["update"] == 5
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows if "policy_loss" in r] == [16, 32, 48, 64, 80]


def test_worker_processes_step_several_envs_like_in_process_envs():
    cfg = train.presets.resolve(
        "quick",
        {
            "render_size": 32,
            "num_envs": 3,
            "envs_per_worker": 2,
            "max_episode_steps": 5,
            "minibatches": 1,
        },
    )
    scenes = ("bathroom_07",)
    actions = np.random.default_rng(0).integers(0, 6, (12, 3))
    runs = []
    for vec in ("async", "sync"):
        envs = rl_envs.make_vec_env(dataclasses.replace(cfg, vectorization=vec), scenes)
        try:
            assert len(envs.workers) == (2 if vec == "async" else 0)
            obs, _ = envs.reset(seed=[1, 2, 3])
            frames = [{k: v.copy() for k, v in obs.items()}]
            for a in actions:
                obs, r, te, tr, _ = envs.step(a)
                frames.append({k: v.copy() for k, v in obs.items()} | {"r": r, "d": te | tr})
        finally:
            envs.close()
        runs.append(frames)
    for fa, fs in zip(*runs, strict=True):
        for k in fa:
            np.testing.assert_array_equal(fa[k], fs[k])
    assert any(f["d"].any() for f in runs[0][1:])  # the 5-step limit autoreset happened


def test_profile_writes_the_per_part_seconds_and_the_env_alone_rate(tmp_path, capsys):
    out = tmp_path / "prof"
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "32", "--profile"]
    assert train.main(argv) == 0
    prof = json.loads((out / "profile.json").read_text())
    for key in ("train_sps", "env_sps", "update_ms_per_sample", "act_ms_per_sample"):
        assert isinstance(prof[key], float) and prof[key] > 0, key
    assert set(prof["seconds"]) == {*profiler.PROFILE_PARTS, "other"}
    assert prof["steps"] == 32 and 0 < prof["train_over_env"] < 10
    assert "env alone" in capsys.readouterr().err
    # The running totals also reach metrics.jsonl, one row per update.
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert all("prof_update_backward_s" in r for r in rows if "policy_loss" in r)


def test_pinned_scenes_give_each_env_its_own_share_kept_compiled():
    scenes = ("bathroom_07", "bathroom_13", "bedroom_20", "kitchen_01", "kitchen_02")
    cfg = train.presets.resolve(
        "quick",
        {"render_size": 32, "num_envs": 2, "minibatches": 1, "vectorization": "sync"},
    )
    for pin, want in ((True, [scenes[0::2], scenes[1::2]]), (False, [scenes, scenes])):
        envs = rl_envs.make_vec_env(dataclasses.replace(cfg, pin_scenes=pin), scenes)
        try:
            for env, names in zip(envs._group.envs, want, strict=True):
                config = env.unwrapped.config
                assert config.scene_names == names
                assert config.scene_cache_size == len(names)  # few scenes: all kept anyway
        finally:
            envs.close()
    with pytest.raises(ValueError, match="pin_scenes must be True or False"):
        dataclasses.replace(cfg, pin_scenes="yes")
