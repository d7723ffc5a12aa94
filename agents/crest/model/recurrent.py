"""The recurrent policy interface every variant offers to RL code, and its state (docs/spec.md §7).

The interface (``RecurrentPolicy``) works on batches, or on sequences [T, B] for recurrent PPO:
the visual encoder runs once over all T*B frames; the LSTM steps through T, resetting the state
of every env whose ``episode_start`` is set before that step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch
from torch import Tensor, nn
from torch.distributions import Categorical

from agents.crest.model.config import CrestConfig

#: Key of a frozen backbone's map standing in for ``rgb`` in precomputed observations.
RGB_FEATURES = "rgb_features"


class RecurrentState(NamedTuple):
    """What the policy carries between steps, for a batch of B envs.

    Attributes:
        h: LSTM hidden state [num_layers, B, hidden].
        c: LSTM cell state [num_layers, B, hidden].
        prev_action_probs: Softmax of the previous step's logits [B, A] (zeros at an episode
            start); what VTNet's action embedding reads.
    """

    h: Tensor
    c: Tensor
    prev_action_probs: Tensor

    @property
    def batch_size(self) -> int:
        """Number of envs B."""
        return self.prev_action_probs.shape[0]

    def select(self, idx: Tensor | slice | Sequence[int]) -> RecurrentState:
        """The states of the envs ``idx`` (indexing the batch axis of every tensor)."""
        return RecurrentState(self.h[:, idx], self.c[:, idx], self.prev_action_probs[idx])

    def reset_where(self, episode_start: Tensor) -> RecurrentState:
        """Zero the state of the envs where ``episode_start`` [B] (bool or 0/1) is set."""
        keep = (~episode_start.to(device=self.h.device, dtype=torch.bool)).to(self.h.dtype)
        return RecurrentState(
            self.h * keep[None, :, None],
            self.c * keep[None, :, None],
            self.prev_action_probs * keep[:, None],
        )

    @staticmethod
    def cat(states: Sequence[RecurrentState]) -> RecurrentState:
        """Concatenate states along the batch axis."""
        return RecurrentState(
            torch.cat([s.h for s in states], dim=1),
            torch.cat([s.c for s in states], dim=1),
            torch.cat([s.prev_action_probs for s in states], dim=0),
        )


class ActResult(NamedTuple):
    """What ``RecurrentPolicy.act`` returns for a batch of B envs.

    Attributes:
        action: [B] int64 actions.
        log_prob: [B] log-probabilities of ``action``.
        value: [B] critic values.
        state: The recurrent state after this step.
    """

    action: Tensor
    log_prob: Tensor
    value: Tensor
    state: RecurrentState


class RecurrentPolicy(nn.Module):
    """The interface every variant offers to RL code.

    Observations are dicts of batched tensors (or numpy arrays) keyed as the env's
    ``observation_space``: ``rgb`` uint8 [B, H, W, 3], ``target`` int [B], ``detections``
    float [B, 22, 6]; for sequences every entry has a leading [T, B]. Extra keys are ignored.
    """

    variant: str
    config: CrestConfig
    num_actions: int
    obs_keys: tuple[str, ...]

    # -- to implement -------------------------------------------------------------------------
    def initial_state(self, batch_size: int) -> RecurrentState:
        """The state at the start of an episode for ``batch_size`` envs."""
        raise NotImplementedError

    def forward_sequence(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """Evaluate T steps of B envs (recurrent PPO's sequence evaluation).

        Args:
            obs: Observations with leading dims [T, B].
            state: State before step 0 (as stored at the start of the sequence).
            episode_start: [T, B] bool: obs[t] is the first of an episode; the state of that
                env is reset to ``initial_state`` before step t. ``None``: no resets.
            prev_action: [T, B] the action taken just before obs[t]; used only with
                ``prev_action_input="onehot"``.

        Returns:
            logits [T, B, A], values [T, B], and the state after step T-1.
        """
        raise NotImplementedError

    # -- optional -----------------------------------------------------------------------------
    def precompute(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        """Observations with the per-frame work that training never changes done once.

        A policy whose CNN is frozen returns ``rgb`` replaced by the CNN map (``RGB_FEATURES``),
        which every method accepts in its place: a rollout stores the map, and the PPO epochs
        skip the CNN (identical numbers, see tests). The default changes nothing.
        """
        return dict(obs)

    def precomputed_shapes(
        self, shapes: Mapping[str, tuple[tuple[int, ...], torch.dtype]]
    ) -> dict[str, tuple[tuple[int, ...], torch.dtype]]:
        """The (shape, dtype) per key of ``precompute``'s output, given the env's."""
        return dict(shapes)

    # -- shared -------------------------------------------------------------------------------
    @property
    def device(self) -> torch.device:
        """Device of the policy's tensors."""
        return next(self.buffers(), next(self.parameters(), torch.empty(0))).device

    def obs_to_tensors(self, obs: Mapping[str, Any]) -> dict[str, Tensor]:
        """The used entries of ``obs`` as tensors on the policy's device.

        ``rgb`` keeps its dtype (uint8 is converted to float inside), ``target`` becomes int64,
        everything else float32. Numpy arrays (a vector env's batch) are accepted.
        """
        out: dict[str, Tensor] = {}
        for key in self.obs_keys:
            if key == "rgb" and key not in obs and RGB_FEATURES in obs:
                key = RGB_FEATURES  # precomputed (frozen CNN)
            if key not in obs:
                raise KeyError(f"observation is missing {key!r}; this policy uses {self.obs_keys}")
            v = torch.as_tensor(obs[key], device=self.device)
            if key == "target":
                v = v.long()
            elif key != "rgb":
                v = v.float()
            out[key] = v
        return out

    def _episode_start(self, episode_start: Any, shape: tuple[int, ...]) -> Tensor:
        if episode_start is None:
            return torch.zeros(shape, dtype=torch.bool, device=self.device)
        es = torch.as_tensor(episode_start, device=self.device).bool()
        if tuple(es.shape) != shape:
            raise ValueError(f"episode_start must have shape {shape}, got {tuple(es.shape)}")
        return es

    def forward(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """Evaluate one step of B envs.

        Args:
            obs: Observations with leading dim [B].
            state: State from the previous step (or ``initial_state(B)``).
            episode_start: [B] bool: obs is the first of an episode (state reset first).
            prev_action: [B] the previous action (``prev_action_input="onehot"`` only).

        Returns:
            logits [B, A], value [B], new state.
        """
        keys = (*self.obs_keys, RGB_FEATURES)
        seq = {k: torch.as_tensor(v).unsqueeze(0) for k, v in obs.items() if k in keys}
        es = None if episode_start is None else torch.as_tensor(episode_start).unsqueeze(0)
        pa = None if prev_action is None else torch.as_tensor(prev_action).unsqueeze(0)
        logits, values, new_state = self.forward_sequence(seq, state, es, pa)
        return logits[0], values[0], new_state

    def act(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        deterministic: bool = False,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> ActResult:
        """Choose actions for one step without building a graph (rollouts, evaluation).

        Args:
            obs: Observations with leading dim [B].
            state: State from the previous step.
            episode_start: [B] bool, as in ``forward``.
            deterministic: Greedy (argmax) actions, as VTNet evaluates; else sample.
            prev_action: As in ``forward``.

        Returns:
            ``ActResult(action, log_prob, value, state)``.
        """
        # no_grad, so callers may mix the results with autograd; the trainer's rollout wraps
        # this in torch.inference_mode (no autograd bookkeeping at all).
        with torch.no_grad():
            logits, value, new_state = self(obs, state, episode_start, prev_action)
            log_probs = torch.log_softmax(logits, dim=-1)
            if deterministic:
                action = logits.argmax(-1)
            else:  # Categorical(logits).sample() without its validation overhead
                action = torch.multinomial(log_probs.exp(), 1, True).squeeze(-1)
            log_prob = log_probs.gather(-1, action.unsqueeze(-1)).squeeze(-1)
            return ActResult(action, log_prob, value, new_state)

    def evaluate_actions(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None,
        actions: Tensor,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, Tensor]:
        """Log-probabilities, entropies and values of taken actions over a sequence (PPO loss).

        Args:
            obs: Observations [T, B, ...].
            state: State before step 0.
            episode_start: [T, B] bool.
            actions: [T, B] actions taken.
            prev_action: As in ``forward_sequence``.

        Returns:
            log_prob [T, B], entropy [T, B], value [T, B].
        """
        logits, values, _ = self.forward_sequence(obs, state, episode_start, prev_action)
        dist = Categorical(logits=logits)
        actions = torch.as_tensor(actions, device=logits.device).long()
        return dist.log_prob(actions), dist.entropy(), values
