"""The env fuzzed against its own invariants (Hypothesis): random scenes, seeds, reset options and
action sequences, and action values of every type a caller might pass.

Invariants, checked after every step: the pose stays on the 45/30-degree grid and on a free
spot (the disc fits, by the simulator's geometry); a move that succeeds crosses nothing that a
ray cast against the compiled MuJoCo model finds in its path (an independent check: exact
shapes, not the simulator's boxes); a move or turn that fails leaves the pose unchanged; the
reward is -0.001 or +5, +5 only on a successful DONE; ``terminated`` exactly on DONE; ``info``
holds its documented keys and types; the same seed and actions give the same episode. Invalid
actions and reset options raise ``ValueError`` naming what is allowed, and the env still works.

Profiles: ``default`` (a few dozen examples, part of ``make test``) and ``long``
(``HYPOTHESIS_PROFILE=long``, ``make fuzz``: thousands, for hours).
"""

from __future__ import annotations

import math
import os

import gymnasium as gym
import mujoco
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis", reason="needs the dev extra")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import mjnav  # noqa: E402
from mjnav.catalog import CATEGORIES, scene_names  # noqa: E402
from mjnav.rules import AGENT_HEIGHT, AGENT_RADIUS, STEP, Action  # noqa: E402

settings.register_profile(
    "default",
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "long",
    max_examples=20_000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: Scenes the short profile draws from (one per kind and split: 12 compile once per session);
#: the long profile draws from all 120.
SHORT_SCENES = ["kitchen_01", "kitchen_21", "kitchen_26", "living_room_02", "living_room_22"]
SHORT_SCENES += ["living_room_27", "bedroom_03", "bedroom_23", "bedroom_28", "bathroom_04"]
SHORT_SCENES += ["bathroom_24", "bathroom_29"]
ALL_SCENES = [name for split in ("train", "val", "test") for name in scene_names(split)]
LONG = os.environ.get("HYPOTHESIS_PROFILE") == "long"
SCENES = ALL_SCENES if LONG else SHORT_SCENES
#: Examples of the async vector env test: each costs up to ~1 s of pipes and worker steps.
VECTOR_EXAMPLES = 2_000 if LONG else 6
#: How far inside the disc the side rays start (m): tangent contact is not a collision.
TANGENT = 1e-6
#: Heights (m) of the rays that check a move against the compiled model.
RAY_HEIGHTS = (0.05, 0.3, 0.6, 0.9, 1.2, 1.5, AGENT_HEIGHT - 0.05)
INFO_TYPES = {
    "scene": str,
    "target_name": str,
    "pose": tuple,
    "last_action_success": bool,
    "success": bool,
    "episode_length": int,
    "optimal_length": int,
    "distance_to_success": float,
}


@pytest.fixture(scope="module")
def env():
    e = gym.make(
        mjnav.ENV_ID,
        scenes=SCENES,
        observations=("target",),
        render_size=16,
        scene_cache_size=len(SCENES) if len(SCENES) <= 12 else 8,
        compute_optimal_length=False,
    )
    yield e
    e.close()


def _blocked_by_model(base, x: float, y: float, yaw_deg: float) -> bool:
    """Whether a ray from the disc's centre or its two sides, along the heading, hits a blocking
    geom of the compiled model within the move's reach (the swept disc's rectangle and cap).

    The side rays start a micrometre inside the disc: a disc tangent to a box is free
    (docs/spec.md §3), and a ray along the tangent would graze the box's face. The long profile
    found that case (bedroom_09, a move along the bed at exactly 0.2 m, distance 0.2 + 2e-16).
    """
    sim = base.world.sim
    fwd = np.array([math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg)), 0.0])
    side = np.array([-fwd[1], fwd[0], 0.0])
    geomid = np.zeros(1, np.int32)
    for z in RAY_HEIGHTS:
        for offset, reach in (
            (0.0, STEP + AGENT_RADIUS),
            (AGENT_RADIUS - TANGENT, STEP),
            (-AGENT_RADIUS + TANGENT, STEP),
        ):
            start = np.array([x, y, z]) + offset * side
            d = mujoco.mj_ray(sim.model, sim.data, start, fwd, sim._ray_groups, 1, -1, geomid)
            if 0 <= d < reach - 1e-6:
                return True
    return False


def _check_step(base, before, action, reward, terminated, truncated, info) -> None:
    for key, typ in INFO_TYPES.items():
        assert isinstance(info[key], typ), (key, type(info[key]))
    x, y, yaw, pitch = info["pose"]
    assert yaw % 45 == 0 and pitch in (-30.0, 0.0, 30.0, 60.0)
    assert base.world.sim.is_free(x, y), f"pose {info['pose']} overlaps something"
    assert terminated == (action == Action.DONE)
    assert reward in (base.config.step_penalty, base.config.success_reward)
    assert (reward == base.config.success_reward) == (info["success"] and terminated)
    if not info["last_action_success"]:
        assert info["pose"] == before
    elif action == Action.MOVE_AHEAD:
        bx, by, byaw, _ = before
        assert math.isclose(math.hypot(x - bx, y - by), STEP, abs_tol=1e-9)
        assert not _blocked_by_model(base, bx, by, byaw), f"moved through a geom from {before}"


def _episode(env, seed, options, actions):
    obs, info = env.reset(seed=seed, options=options)
    trace = [(int(obs["target"]), info["pose"], info["scene"], info["target_name"])]
    base = env.unwrapped
    for action in actions:
        before = info["pose"]
        obs, reward, terminated, truncated, info = env.step(action)
        _check_step(base, before, Action(action), reward, terminated, truncated, info)
        trace.append((reward, terminated, truncated, info["pose"], info["success"]))
        if terminated or truncated:
            break
    return trace


#: Action sequences: moves, turns and looks, with a DONE now and then (an episode ends there).
actions_st = st.lists(st.sampled_from([0, 0, 0, 1, 2, 3, 4, 0, 1, 2, 5]), min_size=1, max_size=40)


def plan_targets(scene: str) -> list[str]:
    from mjnav.layout import plan, targets_present

    return list(targets_present(plan(scene)))


@example(seed=23051, scene="bedroom_09", target=0, actions=[0])  # tangent to the bed: free
@given(
    seed=st.integers(0, 2**31 - 1),
    scene=st.sampled_from(SCENES),
    target=st.none() | st.integers(0, len(CATEGORIES) - 1),
    actions=actions_st,
)
def test_every_step_keeps_the_invariants_and_is_deterministic(env, seed, scene, target, actions):
    options = {"scene": scene}
    if target is not None:
        name = CATEGORIES[target]
        if name not in plan_targets(scene):  # not in this room: refused, naming the present ones
            with pytest.raises(ValueError, match="categories present"):
                env.reset(seed=seed, options={"scene": scene, "target": name})
            return
        options["target"] = name
    first = _episode(env, seed, options, actions)
    again = _episode(env, seed, options, actions)
    assert first == again


#: Action values a caller might pass, and whether each is a valid action.
ODD_ACTIONS = [
    (np.int64(2), True),
    (np.int8(0), True),
    (np.array(3), True),
    (int(Action.LOOK_DOWN), True),
    (Action.ROTATE_LEFT, True),
    (2.0, False),
    (np.float32(1), False),
    (-1, False),
    (6, False),
    (None, False),
    ("1", False),
    (np.array([1]), False),
    (np.array(1.5), False),
    (True, False),
    (np.bool_(False), False),
]


@pytest.mark.parametrize(("value", "valid"), ODD_ACTIONS, ids=[repr(v) for v, _ in ODD_ACTIONS])
def test_action_values_of_every_type(env, value, valid):
    env.reset(seed=3, options={"scene": SCENES[0]})
    if valid:
        _, reward, *_ = env.step(value)
        assert reward in (-0.001, 5.0)
    else:
        with pytest.raises(ValueError, match="valid actions: 0=MOVE_AHEAD"):
            env.step(value)
        # Nothing was corrupted: the episode goes on, and a new one starts.
        _, _, _, _, info = env.step(Action.ROTATE_LEFT)
        assert info["episode_length"] == 1
        env.reset(seed=4)


@given(
    options=st.fixed_dictionaries(
        {},
        optional={
            "scene": st.sampled_from([*SCENES[:3], "kitchen_99", "", "Kitchen_01", 3]),
            "target": st.sampled_from(["Fridge", "Toaster", "Sofa", "", None, 7]),
            "start_pose": st.sampled_from(
                [(0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 45.0, 30.0), (1.0, 1.0, 10.0, 0.0), (1, 2), "x"]
            ),
            "bogus": st.just(1),
        },
    ),
    seed=st.integers(0, 1000),
)
def test_reset_options_valid_or_refused_clearly(env, options, seed):
    try:
        obs, info = env.reset(seed=seed, options=options)
    except ValueError as err:
        assert str(err), "an empty error message"
    else:
        assert env.observation_space.contains(obs)
        assert all(isinstance(info[k], t) for k, t in INFO_TYPES.items())
    # Whatever happened, the env still works.
    env.reset(seed=seed, options={"scene": SCENES[0]})
    env.step(Action.ROTATE_RIGHT)


@pytest.fixture(scope="module")
def vec_env():
    envs = gym.make_vec(
        mjnav.ENV_ID,
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},  # this process has rendered: no fork
        scenes=SCENES[:2],
        observations=("target",),
        render_size=16,
    )
    yield envs
    envs.close()


@settings(max_examples=VECTOR_EXAMPLES)
@given(seed=st.integers(0, 2**20), actions=actions_st)
def test_the_async_vector_env_keeps_them_too(vec_env, seed, actions):
    obs, _ = vec_env.reset(seed=seed)
    for a in actions:
        obs, reward, *_ = vec_env.step(np.array([a, (a + 1) % 5]))
        # 0 is the reward of the step that autoresets an ended episode (Gymnasium's next-step
        # autoreset).
        assert set(np.round(reward, 6).tolist()) <= {-0.001, 5.0, 0.0}
        assert all(
            vec_env.single_observation_space["target"].contains(int(t)) for t in obs["target"]
        )


def test_the_async_vector_env_refuses_a_bad_action_clearly():
    envs = gym.make_vec(
        mjnav.ENV_ID,
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},
        scenes=SCENES[:1],
        observations=("target",),
        render_size=16,
    )
    try:
        envs.reset(seed=0)
        with pytest.raises(ValueError, match="valid actions"):
            envs.step(np.array([0, 9]))
    finally:
        envs.close()


def test_the_long_profile_draws_from_every_catalogue_scene():
    """``make fuzz`` (the long profile) reads ALL_SCENES at import: it once named a split that
    does not exist and failed at collection, unseen because the default run never built it."""
    assert len(ALL_SCENES) == 120 and len(set(ALL_SCENES)) == 120
    assert set(SHORT_SCENES) <= set(ALL_SCENES)
