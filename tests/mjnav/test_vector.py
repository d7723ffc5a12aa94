"""mjnav's own vector env (``mjnav.vector.ObjectNavVectorEnv``, the env's ``vector_entry_point``):
the same observations, rewards, flags and infos as Gymnasium's ``SyncVectorEnv`` in each autoreset
mode, several envs per worker, ``render``/``call``/``get_attr``/``set_attr``, clear errors for bad
settings, and a dead worker named or replaced (issue 33)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import mjnav
from mjnav.vector import ObjectNavVectorEnv, WorkerDiedError

#: Two small rooms and a 6-step limit: episodes end (and autoreset) within the tests' walks.
KW = {"scenes": ["bathroom_07", "kitchen_01"], "render_size": 32, "step_limit": 6}


def assert_same(a, b, where="") -> None:
    """Equal nested infos/observations: same keys, equal arrays (object arrays element-wise)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), (where, sorted(a), sorted(b))
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and a.shape == b.shape, where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, (where, a.dtype, b.dtype)
        np.testing.assert_array_equal(a, b, err_msg=where)
    else:
        assert a == b, (where, a, b)


def walk(envs, actions, seed=5):
    out = [envs.reset(seed=seed)]
    out += [envs.step(a) for a in actions]
    return out


@pytest.mark.parametrize("share_main", [True, False])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_matches_sync_vector_env_in_every_step(mode, share_main):
    actions = np.random.default_rng(0).integers(0, 6, (16, 3))
    sync = gym.make_vec(mjnav.ENV_ID, 3, "sync", vector_kwargs={"autoreset_mode": mode}, **KW)
    ours = gym.make_vec(
        mjnav.ENV_ID, 3, num_workers=2, share_main=share_main, autoreset_mode=mode.value, **KW
    )
    try:
        assert isinstance(ours, ObjectNavVectorEnv) and ours.num_workers == 2
        assert ours.metadata["autoreset_mode"] == mode
        assert ours.observation_space == sync.observation_space
        assert ours.action_space == sync.action_space
        a, b = walk(sync, actions), walk(ours, actions)
    finally:
        sync.close()
        ours.close()
    for t, (x, y) in enumerate(zip(a, b, strict=True)):
        assert_same(x, y, f"step {t}")
    ended = sum(int((x[2] | x[3]).sum()) for x in a[1:])
    assert ended >= 3  # the comparison covered autoresets
    if mode == AutoresetMode.SAME_STEP:
        assert any("final_obs" in x[4] for x in a[1:])


def test_make_vec_picks_it_by_default_and_gymnasiums_on_request():
    ours = gym.make_vec(mjnav.ENV_ID, 2, num_workers=0, **KW)
    sync = gym.make_vec(mjnav.ENV_ID, 2, vectorization_mode="sync", **KW)
    try:
        assert isinstance(ours, ObjectNavVectorEnv) and ours.num_workers == 0
        assert isinstance(sync, gym.vector.SyncVectorEnv)
        assert ours.spec.id == mjnav.ENV_ID and ours.spec.kwargs["num_envs"] == 2
    finally:
        ours.close()
        sync.close()


def test_disabled_autoreset_resets_by_mask_and_refuses_a_step_after_the_end():
    envs = ObjectNavVectorEnv(2, num_workers=2, autoreset_mode="Disabled", **KW)
    try:
        envs.reset(seed=0)
        for _ in range(6):  # the step limit ends both episodes
            _, _, term, trunc, _ = envs.step(np.array([1, 1]))
        assert (term | trunc).all()
        with pytest.raises(RuntimeError, match="reset_mask"):
            envs.step(np.array([1, 1]))
        _, infos = envs.reset(options={"reset_mask": np.array([True, False])})
        assert infos["_scene"].tolist() == [True, False]
        with pytest.raises(RuntimeError, match=r"envs \[1\]"):
            envs.step(np.array([1, 1]))
        envs.reset(options={"reset_mask": np.array([False, True])})
        envs.step(np.array([0, 0]))
    finally:
        envs.close()


def test_render_call_get_attr_and_set_attr_reach_every_env():
    envs = ObjectNavVectorEnv(3, num_workers=2, render_mode="rgb_array", **KW)
    try:
        envs.reset(seed=1)
        frames = envs.render()
        assert len(frames) == 3 and all(f.ndim == 3 and f.std() > 5 for f in frames)
        assert envs.get_attr("render_mode") == ("rgb_array",) * 3
        sizes = envs.call("get_wrapper_attr", "config")
        assert [c.render_size for c in sizes] == [32, 32, 32]
        envs.set_attr("probe", [1, 2, 3])
        assert envs.get_attr("probe") == (1, 2, 3)
        envs.set_attr("probe", 7)
        assert envs.get_attr("probe") == (7, 7, 7)
        with pytest.raises(ValueError, match="num_envs=3"):
            envs.set_attr("probe", [1, 2])
    finally:
        envs.close()


def test_copy_false_returns_views_that_the_next_step_overwrites():
    envs = ObjectNavVectorEnv(2, num_workers=1, copy=False, info_keys=("success",), **KW)
    try:
        obs, infos = envs.reset(seed=3)
        assert set(infos) == {"success", "_success"}
        first = obs["rgb"].copy()
        obs2, *_ = envs.step(np.array([1, 1]))
        assert obs2["rgb"] is obs["rgb"] and not np.array_equal(first, obs["rgb"])
    finally:
        envs.close()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"num_envs": 0}, ValueError, "num_envs must be a positive int"),
        ({"num_workers": -1}, ValueError, "num_workers must be an int >= 0"),
        ({"share_main": "yes"}, TypeError, "share_main must be True or False"),
        ({"autoreset_mode": "sometimes"}, ValueError, "autoreset_mode must be one of"),
        ({"render_size": 0}, ValueError, "render_size"),
        ({"scenes": "nowhere"}, ValueError, "nowhere"),
        ({"env_fn": mjnav.vector.make_objectnav}, TypeError, "observation_space"),
        ({"timeout_s": 0}, ValueError, "timeout_s must be a number of seconds > 0"),
        ({"max_restarts": -1}, ValueError, "max_restarts must be an int >= 0"),
    ],
)
def test_bad_settings_fail_in_this_process_with_what_is_allowed(kwargs, error, match):
    settings = {"num_envs": 2, "num_workers": 2, **KW, **kwargs}
    with pytest.raises(error, match=match):
        ObjectNavVectorEnv(**settings)


def test_bad_reset_and_step_arguments_name_what_is_allowed():
    envs = ObjectNavVectorEnv(2, num_workers=0, **KW)
    try:
        with pytest.raises(ValueError, match="num_envs=2 seeds"):
            envs.reset(seed=[1, 2, 3])
        with pytest.raises(TypeError, match="bool numpy array"):
            envs.reset(options={"reset_mask": [True, False]})
        envs.reset(seed=0)
        with pytest.raises(ValueError, match="one entry per env"):
            envs.step(np.array([1, 1, 1]))
        envs.step(np.array([1, 1]))  # still usable
    finally:
        envs.close()


def test_a_killed_worker_is_named_or_replaced():
    envs = ObjectNavVectorEnv(3, num_workers=2, **KW)
    try:
        envs.reset(seed=0)
        os.kill(envs.worker_pids()[1], signal.SIGKILL)
        with pytest.raises(WorkerDiedError, match=r"env worker 1 \(envs 2-2\) died: killed by"):
            envs.step(np.array([1, 1, 1]))
    finally:
        envs.close()
    envs = ObjectNavVectorEnv(3, num_workers=2, share_main=False, max_restarts=1, **KW)
    try:
        envs.reset(seed=40)
        os.kill(envs.worker_pids()[0], signal.SIGKILL)
        with pytest.warns(RuntimeWarning, match=r"env worker 0 \(envs 0-1\) died .*SIGKILL"):
            obs, _, term, trunc, infos = envs.step(np.array([1, 1, 1]))
        assert infos["restarted"].tolist() == [True, True, False]
        assert trunc.tolist() == [True, True, False] and not term.any()
        # The fresh episodes' first frames: seeded from each env's own reset seed (40, 41) and
        # the restart count, so a run's seed still decides them.
        single = gym.make(mjnav.ENV_ID, **KW)
        try:
            for i in (0, 1):
                want, _ = single.reset(seed=40 + i + 1_000_003)
                np.testing.assert_array_equal(obs["rgb"][i], want["rgb"])
        finally:
            single.close()
        envs.step(np.array([1, 1, 1]))  # the replaced worker steps on
    finally:
        envs.close()


def test_a_stopped_worker_is_taken_as_hung_and_replaced():
    envs = ObjectNavVectorEnv(2, num_workers=1, share_main=False, max_restarts=1, timeout_s=2, **KW)
    try:
        envs.reset(seed=3)
        os.kill(envs.worker_pids()[0], signal.SIGSTOP)
        hung = r"env worker 0 \(envs 0-1\) died \(no reply \(hung\)\)"
        with pytest.warns(RuntimeWarning, match=hung):
            _, _, _, trunc, infos = envs.step(np.array([1, 1]))
        assert infos["restarted"].tolist() == [True, True] and trunc.all()
        assert envs.restarts == 1
    finally:
        envs.close()


#: A child that steps a one-worker vector env (2 s hang timeout) for 8 s, then prints its restarts.
_STEPPER = f"""
import time, numpy as np
from mjnav.vector import ObjectNavVectorEnv
envs = ObjectNavVectorEnv(2, num_workers=1, share_main=False, timeout_s=2, max_restarts=3, **{KW!r})
envs.reset(seed=0)
print("ready", flush=True)
start, steps = time.monotonic(), 0
while time.monotonic() - start < 8:
    envs.step(np.array([1, 1]))
    steps += 1
print(envs.restarts, steps, flush=True)
envs.close()
"""


def test_a_job_stopped_longer_than_the_timeout_resumes_with_its_workers():
    # Ctrl-Z then fg, or `kill -STOP` of the process group: the parent and its worker stop
    # together, and the 5 s pause (longer than the 2 s timeout) is not the worker's silence.
    child = subprocess.Popen(
        [sys.executable, "-c", _STEPPER],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        time.sleep(1.0)  # the parent is waiting on its worker nearly all the time
        os.killpg(child.pid, signal.SIGSTOP)
        time.sleep(5.0)
        os.killpg(child.pid, signal.SIGCONT)
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    assert child.returncode == 0, err
    restarts, steps = map(int, out.split())
    assert restarts == 0 and "died" not in err, err
    assert steps > 0
