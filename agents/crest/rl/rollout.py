"""Collecting one rollout: the policy acts in the vector env for ``rollout_steps`` and every step
goes into the rollout storage, which then holds its returns (GAE) for the PPO update."""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor

from agents.crest.model.recurrent import RecurrentState
from agents.crest.rl.monitors import Finished
from agents.crest.rl.ppo import RolloutStorage


class Carry(NamedTuple):
    """What one rollout hands the next, per env.

    Attributes:
        obs: The current observations (a vector env's batch).
        state: The policy's recurrent state before ``obs``.
        starts: [B] bool, ``obs`` is the first of an episode.
        prev_action: [B] the action taken before ``obs`` (ignored where ``starts``).
    """

    obs: dict[str, np.ndarray]
    state: RecurrentState
    starts: Tensor
    prev_action: Tensor


def first_carry(envs: Any, policy: Any, seeds: list[int], device: torch.device) -> Carry:
    """Reset every env with its seed and start the recurrent state: the first rollout's carry."""
    obs, _ = envs.reset(seed=seeds)
    n = len(seeds)
    return Carry(
        obs,
        policy.initial_state(n),
        torch.ones(n, dtype=torch.bool, device=device),
        torch.zeros(n, dtype=torch.long, device=device),
    )


class Rollouts:
    """The policy, its vector env and the storage a rollout fills; ``episode`` holds the return
    and length of each env's episode so far (they span rollouts).

    Args:
        timer: seconds per part (``agents.crest.rl.profiler.PROFILE_PARTS``), added to.
        threads: torch threads while acting (0: unchanged).
    """

    def __init__(
        self,
        policy: Any,
        envs: Any,
        storage: RolloutStorage,
        *,
        gamma: float,
        gae_lambda: float,
        timer: dict[str, float],
        threads: int = 0,
    ) -> None:
        self.policy, self.envs, self.storage, self.timer = policy, envs, storage, timer
        self.gamma, self.gae_lambda, self.threads = gamma, gae_lambda, threads
        n = storage.B
        self.episode = {"ret": np.zeros(n), "len": np.zeros(n, dtype=np.int64)}

    def collect(self, carry: Carry) -> tuple[Carry, list[Finished]]:
        """One rollout (policy in eval mode: no mask, no dropout), then its GAE.

        Each step's observations are copied once into the storage and the policy acts on
        those views; ``act`` runs under ``torch.inference_mode``.

        Returns:
            The carry for the next rollout and each episode that ended in it (episodes cut by
            a replaced worker are left out).
        """
        self.policy.eval()
        threads = torch.get_num_threads()
        if self.threads:
            torch.set_num_threads(self.threads)
        # A normal (not inference-mode) copy of the state: the update backpropagates from it.
        self.storage.state0 = RecurrentState(*(x.clone() for x in carry.state))
        try:
            with torch.inference_mode():
                carry, finished, last_value = self._steps(carry)
        finally:
            torch.set_num_threads(threads)
        t0 = time.perf_counter()
        self.storage.compute_gae(last_value.clone(), self.gamma, self.gae_lambda)
        self.timer["storage"] += time.perf_counter() - t0
        return carry, finished

    def _steps(self, carry: Carry) -> tuple[Carry, list[Finished], Tensor]:
        policy, st, tm, clock, ep = (
            self.policy,
            self.storage,
            self.timer,
            time.perf_counter,
            self.episode,
        )
        device = carry.starts.device
        obs, state, starts, prev_action = carry
        finished: list[Finished] = []
        for t in range(st.T):
            t0 = clock()
            pre = policy.precompute(obs)  # a frozen CNN's map (act time), else obs itself
            tp = clock()
            stored = st.put_obs(t, pre)
            t1 = clock()
            res = policy.act(stored, state, starts, prev_action=prev_action)
            actions = res.action.numpy() if device.type == "cpu" else res.action.cpu().numpy()
            t2 = clock()
            # A copy: step() writes the next observations into the same (shared) buffers.
            targets = np.array(obs["target"]).reshape(len(actions), -1)[:, 0]
            next_obs, reward, term, trunc, infos = self.envs.step(actions)
            t3 = clock()
            done = np.logical_or(term, trunc)
            st.insert(t, starts, res.action, res.log_prob, res.value, reward, done, prev_action)
            ep["ret"] += reward
            ep["len"] += 1
            for i in np.flatnonzero(done):
                if not infos["restarted"][i]:
                    finished.append(
                        Finished(
                            float(infos["success"][i]),
                            float(ep["ret"][i]),
                            float(ep["len"][i]),
                            int(targets[i]),
                        )
                    )
                ep["ret"][i] = 0.0
                ep["len"][i] = 0
            obs, state, prev_action = next_obs, res.state, res.action
            starts = torch.from_numpy(done).to(device)
            t4 = clock()
            tm["storage"] += (t1 - tp) + (t4 - t3)
            tm["act"] += (t2 - t1) + (tp - t0)
            tm["env"] += t3 - t2
        t0 = clock()
        last_value = policy.act(obs, state, starts, prev_action=prev_action).value
        tm["act"] += clock() - t0
        return Carry(obs, state, starts, prev_action), finished, last_value
