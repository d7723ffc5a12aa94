"""How an episode ends (docs/spec.md §3, §5): a successful DONE (+5), step penalty on every
other step, step limits by scene kind step penalty on every kind of step, step limits by scene kind
(200 in living rooms, 100 elsewhere) with truncation exactly at the limit, the ``step_limit``
override, and an unsuccessful DONE terminating with the step penalty."""

from __future__ import annotations

import gymnasium
import pytest

import mjnav
from mjnav import Action
from mjnav.catalog import CATEGORIES


def make_env(**kw):
    return gymnasium.make(mjnav.ENV_ID, scenes="living_room_03", observations=("target",),
                          render_size=32, **kw)  # fmt: skip


LIMITS = {"living_room_01": 200, "kitchen_01": 100, "bedroom_01": 100, "bathroom_01": 100}


@pytest.fixture(scope="module")
def env():
    e = gymnasium.make(
        mjnav.ENV_ID,
        scenes=list(LIMITS),
        observations=("target",),
        render_size=32,
        compute_optimal_length=False,
    )
    yield e
    e.close()


@pytest.mark.parametrize("scene", list(LIMITS))
def test_truncated_exactly_at_the_kind_step_limit(env, scene):
    _, info = env.reset(seed=3, options={"scene": scene})
    assert info["episode_length"] == 0
    limit = LIMITS[scene]
    total = 0.0
    cycle = [
        Action.ROTATE_LEFT, Action.LOOK_UP, Action.LOOK_UP, Action.LOOK_DOWN,
        Action.ROTATE_RIGHT, Action.MOVE_AHEAD, Action.LOOK_DOWN, Action.ROTATE_LEFT,
    ]  # fmt: skip
    for t in range(1, limit + 1):
        _, r, term, trunc, info = env.step(cycle[t % len(cycle)])
        total += r
        # Every step that is not a successful DONE costs -0.001, failed actions included.
        assert r == pytest.approx(-0.001, abs=1e-12)
        assert info["episode_length"] == t
        assert not term
        assert trunc == (t == limit), t
        assert not info["success"]
    assert total == pytest.approx(-0.001 * limit)
    with pytest.raises(RuntimeError):
        env.step(Action.ROTATE_LEFT)


def test_step_limit_override_and_failed_done():
    e = gymnasium.make(
        mjnav.ENV_ID, scenes=["bathroom_01"], observations=("target",), render_size=32,
        compute_optimal_length=False, step_limit=7,
    )  # fmt: skip
    try:
        e.reset(seed=1)
        for t in range(1, 8):
            _, _, term, trunc, _ = e.step(Action.ROTATE_RIGHT)
            assert not term and trunc == (t == 7)
        _, info = e.reset(seed=1)
        # The start is never a success state (docs/spec.md §3), so an immediate DONE fails.
        _, r, term, trunc, info = e.step(Action.DONE)
        assert term and not trunc and not info["success"]
        assert r == pytest.approx(-0.001, abs=1e-12)
        assert info["episode_length"] == 1
    finally:
        e.close()


def test_done_success_reward_and_termination():
    env = make_env()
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


def test_a_step_limit_above_the_kinds_default_lengthens_episodes():
    """``step_limit`` is the env's own setting, not a TimeLimit on top: it can lengthen."""
    e = gymnasium.make(
        mjnav.ENV_ID, scenes=["bedroom_02"], observations=("target",), render_size=32,
        compute_optimal_length=False, step_limit=120,
    )  # fmt: skip
    e.reset(seed=0)
    flags = [e.step(Action.ROTATE_LEFT)[3] for _ in range(120)]
    assert flags.index(True) == 119
    e.close()


def test_distance_in_the_final_info_only_holds_the_same_value():
    """``distance_every_step=False`` (the trainer's env) leaves ``distance_to_success`` out of
    every info but the one that ends the episode, where it equals the default env's value."""
    kw = {"scenes": ["bedroom_02"], "observations": ("target",), "render_size": 32}
    full = gymnasium.make(mjnav.ENV_ID, **kw)
    lean = gymnasium.make(mjnav.ENV_ID, **kw, distance_every_step=False)
    for seed in range(4):
        _, a = full.reset(seed=seed)
        _, b = lean.reset(seed=seed)
        assert "distance_to_success" in a and "distance_to_success" not in b
        actions = [Action.MOVE_AHEAD, Action.ROTATE_LEFT] * 3 + [Action.DONE]
        for act in actions:
            a = full.step(act)[4]
            b = lean.step(act)[4]
            if act != Action.DONE:
                assert "distance_to_success" not in b
        assert b["distance_to_success"] == a["distance_to_success"]
        assert {k: v for k, v in a.items() if k != "distance_to_success"} == {
            k: v for k, v in b.items() if k != "distance_to_success"
        }
    with pytest.raises(ValueError, match="distance_every_step"):
        gymnasium.make(mjnav.ENV_ID, **kw, distance_every_step="no")
    full.close()
    lean.close()
