"""Reference agents: the oracle (a shortest path on the env's exact action graph, then DONE) and
the uniformly random agent (the paper's Random row)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from mjnav.rules import Action


class ShortestPathAgent:
    """Follows an optimal plan from the env's current state and calls DONE at its end.

    It replans whenever the pose differs from the plan's expectation, so it also works when started
    mid-episode. It reads the env's exact pose through ``env.unwrapped``, the one privilege an
    oracle needs.

    Args:
        env: An ``mjnav.ENV_ID`` env (wrappers are fine).
    """

    def __init__(self, env: gym.Env):
        self.env = env
        self._plan: list[int] = []
        self._expect = None

    def reset(self) -> None:
        """Forget the current plan (call after ``env.reset``)."""
        self._plan = []
        self._expect = None

    def act(self, obs: Any = None, info: dict[str, Any] | None = None) -> Action:
        """The next action of an optimal path to success."""
        base = self.env.unwrapped
        lp = base.lattice_pose
        if self._expect != lp or not self._plan:
            path = base.navmesh.shortest_path(lp, base.target_index)
            if path is None:
                raise RuntimeError(f"no path to a {base.target_index} target from {lp}")
            self._plan = [*path, Action.DONE]
        action = Action(self._plan.pop(0))
        self._expect = lp.after(action)
        return action


class RandomAgent:
    """Uniformly random actions over all of them, DONE included, from a seeded generator.

    Args:
        n_actions: Size of the action space.
        seed: Seed of the generator (None: fresh entropy).
    """

    def __init__(self, n_actions: int = len(Action), *, seed: int | None = None):
        self.n = n_actions
        self.rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """Nothing to forget between episodes."""

    def act(self, obs: Any = None, info: Any = None) -> int:
        """A uniformly random action."""
        return int(self.rng.integers(self.n))
