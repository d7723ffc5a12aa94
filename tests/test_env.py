"""The Gymnasium env: the rules of docs/spec.md §3-§5 and Gymnasium's contract."""

from __future__ import annotations

import itertools
import math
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


def open_spot(env, clearance: float = 0.8):
    """A reachable lattice point with room to move `clearance` m in every direction."""
    world = env.unwrapped.world
    for x, y in world.nav.reachable_points():
        ok = all(
            world.sim.path_free(x, y, x + clearance * math.cos(a), y + clearance * math.sin(a))
            for a in np.arange(8) * math.pi / 4
        )
        if ok:
            return float(x), float(y)
    raise AssertionError("no open spot")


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
    for key in (
        "scene",
        "target_name",
        "pose",
        "last_action_success",
        "success",
        "episode_length",
        "optimal_length",
        "distance_to_success",
    ):
        assert key in info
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


def test_move_ahead_is_exact_at_every_heading():
    env = make(observations=("target",))
    env.reset(seed=0)
    x, y = open_spot(env)
    for k in range(8):
        _, info = env.reset(options={"start_pose": (x, y, 45 * k, 0)})
        _, _, _, _, info = env.step(Action.MOVE_AHEAD)
        assert info["last_action_success"]
        nx, ny, yaw, pitch = info["pose"]
        assert math.hypot(nx - x, ny - y) == pytest.approx(0.25, abs=1e-12)
        assert math.atan2(ny - y, nx - x) == pytest.approx(
            math.atan2(math.sin(math.radians(45 * k)), math.cos(math.radians(45 * k))), abs=1e-9
        )
        assert (yaw, pitch) == (45 * k, 0)
    # Eight diagonal moves then eight back return exactly to the start (no drift, no snapping).
    env.reset(options={"start_pose": (x, y, 45, 0)})
    for a in [Action.MOVE_AHEAD] * 2 + [Action.ROTATE_LEFT] * 4 + [Action.MOVE_AHEAD] * 2:
        _, _, _, _, info = env.step(a)
    assert info["pose"][:2] == (x, y)
    env.close()


def test_blocked_move_leaves_pose_unchanged():
    env = make(observations=("target",))
    env.reset(seed=0)
    world = env.unwrapped.world
    # Walk towards a wall until blocked: the last move must fail and leave the pose as it was.
    x, y = open_spot(env)
    env.reset(options={"start_pose": (x, y, 0, 0)})
    before = None
    for _ in range(60):
        _, _, _, _, info = env.step(Action.MOVE_AHEAD)
        if not info["last_action_success"]:
            break
        before = info["pose"]
    assert not info["last_action_success"]
    assert info["pose"] == before
    px, py = info["pose"][:2]
    assert world.sim.is_free(px, py)
    assert not world.sim.path_free(px, py, px + 0.25, py)
    env.close()


def test_rotation_and_pitch_limits():
    env = make(observations=("target",))
    _, info = env.reset(seed=1)
    x, y, yaw0, _ = info["pose"]
    _, _, _, _, info = env.step(Action.ROTATE_LEFT)
    assert info["pose"][2] == (yaw0 + 45) % 360
    _, _, _, _, info = env.step(Action.ROTATE_RIGHT)
    _, _, _, _, info = env.step(Action.ROTATE_RIGHT)
    assert info["pose"][2] == (yaw0 - 45) % 360
    assert info["pose"][:2] == (x, y)
    _, _, _, _, info = env.step(Action.LOOK_UP)
    assert info["pose"][3] == -30 and info["last_action_success"]
    _, _, _, _, info = env.step(Action.LOOK_UP)
    assert info["pose"][3] == -30 and not info["last_action_success"]
    for expect in (0, 30, 60):
        _, _, _, _, info = env.step(Action.LOOK_DOWN)
        assert info["pose"][3] == expect and info["last_action_success"]
    _, _, _, _, info = env.step(Action.LOOK_DOWN)
    assert info["pose"][3] == 60 and not info["last_action_success"]
    env.close()


def test_done_success_reward_and_termination():
    env = make(observations=("target",))
    env.reset(seed=0)
    nav, sim = env.unwrapped.world.nav, env.unwrapped.world.sim
    inst = 0
    spot = nav.view_spot(inst)
    target = CATEGORIES[sim.instance_category[inst]]
    p = spot.pose()
    _, info = env.reset(
        options={"target": target, "start_pose": (p.x, p.y, p.yaw_deg, p.pitch_deg)}
    )
    assert info["distance_to_success"] == 0.0
    _, reward, terminated, truncated, info = env.step(Action.DONE)
    assert terminated and not truncated and info["success"] and reward == 5.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(Action.MOVE_AHEAD)
    # DONE away from any target: terminates, fails, step penalty.
    _, info = env.reset(seed=3)
    _, reward, terminated, _, info = env.step(Action.DONE)
    assert terminated and not info["success"] and reward == pytest.approx(-0.001)
    env.close()


@pytest.mark.parametrize(("scene", "limit"), [("living_room_02", 200), ("bedroom_02", 100)])
def test_step_limits(scene, limit):
    env = make(scenes=scene, observations=("target",), compute_optimal_length=False)
    env.reset(seed=0)
    for t in range(1, limit + 1):
        _, reward, terminated, truncated, info = env.step(Action.ROTATE_LEFT)
        assert reward == pytest.approx(-0.001) and not terminated
        assert truncated == (t == limit)
    assert info["episode_length"] == limit
    env.close()
    env = make(scenes=scene, observations=("target",), step_limit=3, compute_optimal_length=False)
    env.reset(seed=0)
    assert [env.step(Action.ROTATE_LEFT)[3] for _ in range(3)] == [False, False, True]
    env.close()
    # A limit above the kind's default really is longer (step_limit is the env's own setting).
    longer = limit + 20
    env = make(
        scenes=scene,
        observations=("target",),
        compute_optimal_length=False,
        step_limit=longer,
    )
    env.reset(seed=0)
    flags = [env.step(Action.ROTATE_LEFT)[3] for _ in range(longer)]
    assert flags.index(True) == longer - 1
    env.close()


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


def test_segmentation_and_detections_agree(world_cache):
    env = make(observations=("rgb", "target", "segmentation", "detections"))
    env.reset(seed=0)
    nav, sim = env.unwrapped.world.nav, env.unwrapped.world.sim
    spot = nav.view_spot(0)
    p = spot.pose()
    target = CATEGORIES[sim.instance_category[0]]
    obs, _ = env.reset(options={"target": target, "start_pose": (p.x, p.y, p.yaw_deg, p.pitch_deg)})
    seg, det = obs["segmentation"], obs["detections"]
    cat = sim.instance_category[0]
    assert (seg == cat).any()
    assert det[cat, 0] == 1.0
    x1, y1, x2, y2, area = det[cat, 1:]
    assert 0 <= x1 < x2 <= 1 and 0 <= y1 < y2 <= 1 and 0 < area <= (x2 - x1) * (y2 - y1) + 1e-6
    # Every category in the segmentation has a detection and vice versa.
    assert set(np.unique(seg[seg >= 0]).tolist()) == set(np.flatnonzero(det[:, 0]).tolist())
    env.close()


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


def test_observation_cache_gives_identical_outputs():
    actions = [int(a) for a in np.random.default_rng(2).integers(0, 5, size=40)]
    kw = {"observations": ("rgb", "target", "depth", "segmentation", "detections")}
    plain = run_actions(make(**kw), 11, actions * 2)
    cached_env = make(**kw, obs_cache_size=64)
    cached = run_actions(cached_env, 11, actions * 2)
    assert len(cached_env.unwrapped._obs_cache) > 0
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
