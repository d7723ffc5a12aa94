"""docs/spec.md §3 episode rules: step penalty on every kind of step, step limits by scene kind
(200 in living rooms, 100 elsewhere) with truncation exactly at the limit, the ``step_limit``
override, and an unsuccessful DONE terminating with the step penalty."""

from __future__ import annotations

import gymnasium
import pytest

import mjnav
from mjnav import Action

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
