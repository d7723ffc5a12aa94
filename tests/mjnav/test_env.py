"""The Gymnasium env: the rules of docs/spec.md §3-§5 and Gymnasium's contract."""

from __future__ import annotations

import itertools
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjnav
from mjnav import Action
from mjnav.catalog import CATEGORIES

SCENE = "living_room_03"


def make(**kw) -> gym.Env:
    kw.setdefault("scenes", SCENE)
    kw.setdefault("render_size", 64)
    return gym.make(mjnav.ENV_ID, **kw)


def test_registration_and_spaces():
    env = make(observations=("rgb", "target", "depth", "segmentation", "detections"))
    space = env.observation_space
    assert space["rgb"].shape == (64, 64, 3) and space["rgb"].dtype == np.uint8
    assert space["target"].n == 22
    assert space["depth"].dtype == np.float32 and space["segmentation"].dtype == np.int16
    assert space["detections"].shape == (22, 6)
    assert env.action_space.n == 6
    assert list(Action) == [0, 1, 2, 3, 4, 5]
    assert mjnav.CATEGORIES[0] == "AlarmClock" and len(CATEGORIES) == 22
    obs, info = env.reset(seed=0)
    assert space.contains(obs)
    # Every documented key, holding the episode's state (docs/spec.md §5).
    assert set(info) == {
        "scene", "target_name", "pose", "last_action_success", "success", "episode_length",
        "optimal_length", "distance_to_success",
    }  # fmt: skip
    world, lp = env.unwrapped.world, env.unwrapped.lattice_pose
    assert info["scene"] == SCENE and info["target_name"] == CATEGORIES[obs["target"]]
    assert info["pose"] == (lp.x, lp.y, lp.yaw * 45.0, lp.pitch * 30.0)
    assert (info["episode_length"], info["success"], info["last_action_success"]) == (
        0,
        False,
        True,
    )
    path = world.nav.shortest_path(lp, obs["target"])
    assert info["optimal_length"] == len(path) + 1  # the actions to a success state, plus DONE
    dts = world.nav.distance_to_success(lp, obs["target"])
    assert info["distance_to_success"] == dts
    env.close()


def test_check_env_passes():
    env = make(observations=("rgb", "target", "detections"), render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_config_validation_errors():
    with pytest.raises(ValueError, match="valid keys"):
        make(observations=("rgb", "lidar"))
    with pytest.raises(ValueError, match="unknown scenes"):
        make(scenes="garage_01")
    with pytest.raises(ValueError, match="render_size"):
        make(render_size=3)
    with pytest.raises(ValueError, match="step_limit"):
        make(step_limit=0)


def test_reset_option_errors():
    env = make(observations=("target",))
    with pytest.raises(ValueError, match="valid"):
        env.reset(options={"scene": "kitchen_99"})
    with pytest.raises(ValueError, match="categories present"):
        env.reset(options={"target": "Toaster"})
    with pytest.raises(ValueError, match="blocked or outside"):
        env.reset(options={"start_pose": (-5.0, -5.0, 0, 0)})
    with pytest.raises(ValueError, match="multiple of 45"):
        env.reset(options={"start_pose": (1.0, 1.0, 30, 0)})
    with pytest.raises(ValueError, match="pitch"):
        env.reset(options={"start_pose": (1.0, 1.0, 0, 90)})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"goal": "Fridge"})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="0=MOVE_AHEAD"):
        env.step(7)
    with pytest.raises(ValueError, match="valid actions"):
        env.step("left")
    env.close()


def test_start_states_vary_with_seed_and_are_not_success():
    env = make(scenes="val", observations=("target",), compute_optimal_length=False)
    starts = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        starts.add((info["scene"], info["target_name"], info["pose"]))
        assert info["distance_to_success"] > 0.0 or not env.unwrapped.navmesh.visible(
            env.unwrapped.lattice_pose, env.unwrapped.target_index
        )
        assert not env.unwrapped.navmesh.visible(
            env.unwrapped.lattice_pose, env.unwrapped.target_index
        )
        assert info["pose"][3] == 0 and info["pose"][2] % 45 == 0
    assert len(starts) == 12
    env.close()


def run_actions(env, seed, actions):
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        trace.append((obs, info, r))
        if term or trunc:
            break
    return trace


def test_seeded_determinism_and_fresh_arrays():
    actions = np.random.default_rng(0).integers(0, 5, size=25)
    kw = {"observations": ("rgb", "target", "detections", "depth")}
    a = run_actions(make(**kw), 7, actions)
    b = run_actions(make(**kw), 7, actions)
    assert len(a) == len(b)
    for sa, sb in zip(a, b, strict=True):
        for key in sa[0]:
            np.testing.assert_array_equal(sa[0][key], sb[0][key])
        assert sa[1] == sb[1]
    for prev, nxt in itertools.pairwise(a):
        for key in ("rgb", "detections", "depth"):
            assert not np.shares_memory(prev[0][key], nxt[0][key])


def test_pickle_round_trip_continues_the_episode():
    env = make(observations=("rgb", "target")).unwrapped
    env.reset(seed=5)
    env.step(Action.ROTATE_LEFT)
    clone = pickle.loads(pickle.dumps(env))
    o1, *_, i1 = env.step(Action.MOVE_AHEAD)
    o2, *_, i2 = clone.step(Action.MOVE_AHEAD)
    np.testing.assert_array_equal(o1["rgb"], o2["rgb"])
    assert i1 == i2
    env.close()
    clone.close()


def test_render_rgb_array_shows_the_room():
    env = make(observations=("target",), render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 10
    env.close()


def test_async_vector_env():
    # forkserver: this test process has rendered already, and EGL contexts do not survive fork().
    envs = gym.make_vec(
        mjnav.ENV_ID,
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "forkserver"},
        scenes="bathroom_01",
        render_size=32,
        compute_optimal_length=False,
    )
    obs, _ = envs.reset(seed=0)
    assert obs["rgb"].shape == (2, 32, 32, 3)
    for _ in range(3):
        obs, rewards, _terms, _truncs, _infos = envs.step(np.array([1, 2]))
    assert rewards.shape == (2,)
    assert not np.array_equal(obs["rgb"][0], obs["rgb"][1])  # the two envs face different ways
    envs.close()


# The worker's error is also reported by gymnasium as UserWarnings; it is the expected outcome.
@pytest.mark.filterwarnings("ignore:.*Worker-0|.*Traceback|.*Raising the last exception")
def test_fork_after_rendering_fails_clearly():
    env = make(observations=("rgb", "target"))
    env.reset(seed=0)  # this process now holds a GL context
    envs = gym.make_vec(
        mjnav.ENV_ID,
        num_envs=1,
        vectorization_mode="async",
        vector_kwargs={"context": "fork"},
        scenes="bathroom_01",
        render_size=32,
        compute_optimal_length=False,
    )
    with pytest.raises(Exception, match="forkserver"):
        envs.reset(seed=0)
    envs.close(terminate=True)
    env.close()


def test_observation_cache_gives_identical_outputs(monkeypatch):
    actions = [int(a) for a in np.random.default_rng(2).integers(0, 5, size=40)]
    kw = {"observations": ("rgb", "target", "depth", "segmentation", "detections")}
    plain = run_actions(make(**kw), 11, actions * 2)
    cached_env = make(**kw, obs_cache_size=64)
    renders: list[tuple] = []
    base = cached_env.unwrapped
    real = base._render_obs
    monkeypatch.setattr(base, "_render_obs", lambda w, lp: renders.append(lp.key()) or real(w, lp))
    cached = run_actions(cached_env, 11, actions * 2)
    # It hits: each distinct pose is rendered once, however often the walk comes back to it.
    poses = [tuple(t[1]["pose"]) for t in cached]
    assert len(renders) == len(set(renders)) == len(set(poses)) < len(poses)
    for a, b in zip(plain, cached, strict=True):
        for key in a[0]:
            np.testing.assert_array_equal(a[0][key], b[0][key])
        assert a[1] == b[1]
    # Hits return fresh arrays too.
    for prev, nxt in itertools.pairwise(cached):
        assert not np.shares_memory(prev[0]["rgb"], nxt[0]["rgb"])
    with pytest.raises(ValueError, match="obs_cache_size"):
        make(obs_cache_size=-1)


def test_scene_cache_evicts_and_rebuilds():
    env = make(scenes=["bathroom_01", "bathroom_02", "bathroom_03"], scene_cache_size=1,
               compute_optimal_length=False)  # fmt: skip
    seen = set()
    for seed in range(6):
        _, info = env.reset(seed=seed)
        obs, *_ = env.step(Action.ROTATE_LEFT)
        seen.add(info["scene"])
        assert obs["rgb"].std() > 5
        assert len(env.unwrapped._worlds) == 1
    assert len(seen) >= 2
    env.close()


def test_the_default_scene_cache_is_sized_by_memory(monkeypatch):
    """With ``scene_cache_size=None`` (the default) an env keeps as many compiled scenes as
    ``scene_cache_mb`` holds, every catalogue room at 224 px; a kept scene is never built again."""
    from mjnav import env as env_module
    from mjnav.config import ObjectNavConfig, scene_memory_mb

    cfg = ObjectNavConfig(render_size=224)
    assert cfg.scene_cache_size is None and cfg.scenes_kept == int(1024 // scene_memory_mb(224))
    assert cfg.scenes_kept >= 120
    assert ObjectNavConfig(scene_cache_mb=60).scenes_kept == int(60 // scene_memory_mb(224))
    assert ObjectNavConfig(scene_cache_size=3).scenes_kept == 3
    for bad in ({"scene_cache_mb": 0}, {"scene_cache_mb": "1G"}, {"scene_cache_size": 0}):
        with pytest.raises(ValueError, match="scene_cache"):
            ObjectNavConfig(**bad)
    built = []
    real = env_module.World
    monkeypatch.setattr(env_module, "World", lambda n, s: built.append(n) or real(n, s))
    names = ["bathroom_01", "bathroom_02", "bathroom_03", "bathroom_04", "bathroom_05"]
    env = make(scenes=names, observations=("target",), compute_optimal_length=False)
    for name in names * 2:
        env.reset(seed=0, options={"scene": name})
    assert built == names  # the second round found all five kept
    env.close()
