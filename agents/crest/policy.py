"""Navigation policy (VTNet's A3C-LSTM head, SPEC §7) and the recurrent policy interface for RL.

Every variant is ``visual encoder -> NavigationHead``:

    tokens [B, n, d] -> per-token MLP d-128-64 (ReLU) -> flatten   (the state representation)
    prev action (probs of the last step, or one-hot) -> ReLU(Linear(A -> 64))
    cat -> LSTM(512, 2 layers) -> actor Linear(512 -> A) | critic Linear(512 -> 64 -> 1)

The interface (``RecurrentPolicy``) works on batches, or on sequences [T, B] for recurrent PPO:
the visual encoder runs once over all T*B frames; the LSTM steps through T, resetting the state
of every env whose ``episode_start`` is set before that step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.distributions import Categorical

from agents.crest.config import CrestConfig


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

    def detach(self) -> RecurrentState:
        """The same state cut from the autograd graph (truncated BPTT, rollout storage)."""
        return RecurrentState(self.h.detach(), self.c.detach(), self.prev_action_probs.detach())

    def to(self, device: torch.device | str) -> RecurrentState:
        """The state on ``device``."""
        return RecurrentState(
            self.h.to(device), self.c.to(device), self.prev_action_probs.to(device)
        )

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


def norm_col_init(weight: Tensor, std: float = 1.0) -> Tensor:
    """VTNet/A3C init: Gaussian rows rescaled to norm ``std``."""
    x = torch.randn_like(weight)
    return x * (std / x.pow(2).sum(1, keepdim=True).sqrt())


class NavigationHead(nn.Module):
    """State representation -> LSTM -> actor and critic (VTNet's ``a3clstm``, SPEC §7)."""

    def __init__(
        self,
        num_tokens: int,
        token_dim: int,
        num_actions: int,
        *,
        state_mlp: tuple[int, ...] = (128, 64),
        state_dropout: float = 0.0,
        action_embed_dim: int = 64,
        lstm_hidden: int = 512,
        lstm_layers: int = 2,
        critic_hidden: int | None = 64,
        prev_action_input: str = "probs",
        extra_dim: int = 0,
    ) -> None:
        """Build the head.

        Args:
            num_tokens: Tokens of the visual encoder's output.
            token_dim: Their width.
            num_actions: Size of the discrete action space.
            state_mlp: Widths of the per-token MLP (ReLU after each).
            state_dropout: Dropout after the MLP.
            action_embed_dim: Width of the previous-action embedding.
            lstm_hidden: LSTM hidden size.
            lstm_layers: LSTM layers.
            critic_hidden: Hidden width of the critic, or ``None`` for a single Linear.
            prev_action_input: ``"probs"`` or ``"onehot"``.
            extra_dim: Width of features concatenated to the state representation before the
                LSTM (the target shortcut); ``unroll`` takes ``feats`` of width
                ``state_dim + extra_dim``.
        """
        super().__init__()
        layers: list[nn.Module] = []
        width = token_dim
        for w in state_mlp:
            layers += [nn.Linear(width, w), nn.ReLU()]
            width = w
        if state_dropout > 0.0:
            layers.append(nn.Dropout(state_dropout))
        self.state_embedding = nn.Sequential(*layers)
        self.state_dim = num_tokens * width
        self.num_actions = num_actions
        self.prev_action_input = prev_action_input
        self.embed_action = nn.Linear(num_actions, action_embed_dim)
        self.lstm = nn.LSTM(self.state_dim + extra_dim + action_embed_dim, lstm_hidden, lstm_layers)
        self.actor = nn.Linear(lstm_hidden, num_actions)
        # VTNet's critic: two Linears with no nonlinearity between them.
        if critic_hidden is None:
            self.critic: nn.Module = nn.Linear(lstm_hidden, 1)
        else:
            self.critic = nn.Sequential(
                nn.Linear(lstm_hidden, critic_hidden), nn.Linear(critic_hidden, 1)
            )
        with torch.no_grad():
            self.actor.weight.copy_(norm_col_init(self.actor.weight, 0.01))
            self.actor.bias.zero_()
            for m in self.critic.modules():
                if isinstance(m, nn.Linear):
                    m.weight.copy_(norm_col_init(m.weight, 1.0))
                    m.bias.zero_()
            for name, p in self.lstm.named_parameters():
                if name.startswith("bias"):
                    p.zero_()

    def initial_state(self, batch_size: int, device: torch.device | None = None) -> RecurrentState:
        """Zero LSTM state and zero previous-action probabilities."""
        shape = (self.lstm.num_layers, batch_size, self.lstm.hidden_size)
        return RecurrentState(
            torch.zeros(shape, device=device),
            torch.zeros(shape, device=device),
            torch.zeros(batch_size, self.num_actions, device=device),
        )

    def embed_state(self, tokens: Tensor) -> Tensor:
        """State representation [N, state_dim] from tokens [N, n, d]."""
        return self.state_embedding(tokens).flatten(1)

    def unroll(
        self,
        feats: Tensor,
        state: RecurrentState,
        episode_start: Tensor,
        prev_action: Tensor | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """Step the LSTM through a sequence.

        Args:
            feats: State representations [T, B, state_dim + extra_dim].
            state: State before step 0.
            episode_start: [T, B] bool; where set, the state is zeroed before that step.
            prev_action: [T, B] actions taken just before each step (``"onehot"`` only).

        Returns:
            logits [T, B, A], values [T, B], state after step T-1.
        """
        if self.prev_action_input == "onehot" and prev_action is None:
            raise ValueError("prev_action_input='onehot' needs prev_action")
        h, c, probs = state
        logits_t, values_t = [], []
        for t in range(feats.shape[0]):
            h, c, probs = RecurrentState(h, c, probs).reset_where(episode_start[t])
            if self.prev_action_input == "onehot":
                assert prev_action is not None
                keep = (~episode_start[t].bool()).to(feats.dtype)[:, None]
                a_in = F.one_hot(prev_action[t].long(), self.num_actions).to(feats.dtype) * keep
            else:
                a_in = probs
            x = torch.cat((feats[t], F.relu(self.embed_action(a_in))), dim=-1)
            out, (h, c) = self.lstm(x.unsqueeze(0), (h, c))
            logits = self.actor(out[0])
            logits_t.append(logits)
            values_t.append(self.critic(out[0]).squeeze(-1))
            probs = F.softmax(logits, dim=-1)
        return torch.stack(logits_t), torch.stack(values_t), RecurrentState(h, c, probs)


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
        seq = {k: torch.as_tensor(v).unsqueeze(0) for k, v in obs.items() if k in self.obs_keys}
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
        with torch.no_grad():
            logits, value, new_state = self(obs, state, episode_start, prev_action)
            dist = Categorical(logits=logits)
            action = logits.argmax(-1) if deterministic else dist.sample()
            return ActResult(action, dist.log_prob(action), value, new_state)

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


class CrestPolicy(RecurrentPolicy):
    """A visual encoder (CResT, VTNet or SAVN) followed by the navigation head."""

    def __init__(
        self,
        config: CrestConfig,
        encoder: nn.Module,
        num_actions: int,
        obs_keys: tuple[str, ...],
        variant: str = "custom",
        row_dim: int = 6,
    ) -> None:
        """Assemble the policy (use ``agents.crest.make_policy`` rather than this).

        Args:
            config: The configuration it was built from.
            encoder: Module mapping an observation dict [N, ...] to tokens [N, n, d], with
                ``num_tokens`` and ``token_dim`` attributes.
            num_actions: Size of the action space.
            obs_keys: Observation keys the encoder reads.
            variant: Name of the variant (for logs and checkpoints).
            row_dim: Width of a detection row (read by ``config.target_shortcut``).
        """
        super().__init__()
        self.config = config
        self.variant = variant
        self.num_actions = num_actions
        self.obs_keys = obs_keys
        self.encoder = encoder
        self.head = NavigationHead(
            encoder.num_tokens,
            encoder.token_dim,
            num_actions,
            state_mlp=config.state_mlp,
            state_dropout=config.state_dropout,
            action_embed_dim=config.action_embed_dim,
            lstm_hidden=config.lstm_hidden,
            lstm_layers=config.lstm_layers,
            critic_hidden=config.critic_hidden,
            prev_action_input=config.prev_action_input,
            extra_dim=config.target_shortcut,
        )
        self.target_shortcut: nn.Module | None = None
        if config.target_shortcut:
            if "detections" not in obs_keys:
                raise ValueError("target_shortcut needs the 'detections' observation")
            self.target_shortcut = nn.Sequential(
                nn.Linear(row_dim, config.target_shortcut), nn.ReLU()
            )

    def initial_state(self, batch_size: int) -> RecurrentState:
        """Zero LSTM state and previous-action probabilities for ``batch_size`` envs."""
        return self.head.initial_state(batch_size, self.device)

    def encode(self, obs: Mapping[str, Any]) -> Tensor:
        """LSTM inputs but the action, [N, state_dim + extra_dim], of observations [N, ...]."""
        return self._features(self.obs_to_tensors(obs))

    def _features(self, flat: Mapping[str, Tensor]) -> Tensor:
        feats = self.head.embed_state(self.encoder(flat))
        if self.target_shortcut is None:
            return feats
        det, target = flat["detections"], flat["target"].long()
        row = det[torch.arange(det.shape[0], device=det.device), target]
        return torch.cat((feats, self.target_shortcut(row)), dim=-1)

    def forward_sequence(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """See ``RecurrentPolicy.forward_sequence``."""
        tensors = self.obs_to_tensors(obs)
        T, B = tensors["rgb"].shape[:2]
        flat = {k: v.reshape(T * B, *v.shape[2:]) for k, v in tensors.items()}
        feats = self._features(flat).reshape(T, B, -1)
        es = self._episode_start(episode_start, (T, B))
        pa = None if prev_action is None else torch.as_tensor(prev_action, device=self.device)
        return self.head.unroll(feats, state, es, pa)


class RandomPolicy(RecurrentPolicy):
    """Uniform random actions over all of A (DONE included), the paper's Random baseline.

    Logits and values are zeros; ``act`` samples even when ``deterministic`` (a greedy random
    agent would always MOVE_AHEAD). Its state has the usual shape with a width-1 LSTM.
    """

    def __init__(self, config: CrestConfig, num_actions: int, variant: str = "random") -> None:
        """Build the policy.

        Args:
            config: The configuration (only ``architecture="random"`` matters).
            num_actions: Size of the action space.
            variant: Name of the variant.
        """
        super().__init__()
        self.config = config
        self.variant = variant
        self.num_actions = num_actions
        self.obs_keys = ()
        self.register_buffer("_anchor", torch.zeros(0), persistent=False)

    def initial_state(self, batch_size: int) -> RecurrentState:
        """A placeholder state (width-1 'LSTM', zero probabilities)."""
        z = torch.zeros(1, batch_size, 1, device=self.device)
        return RecurrentState(
            z, z.clone(), torch.zeros(batch_size, self.num_actions, device=self.device)
        )

    def forward(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """Zero logits [B, A] and values [B]; the state passes through."""
        B = state.batch_size
        return (
            torch.zeros(B, self.num_actions, device=self.device),
            torch.zeros(B, device=self.device),
            state,
        )

    def forward_sequence(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """Zero logits [T, B, A] and values [T, B]; T from ``episode_start`` or any obs entry."""
        ref = episode_start if episode_start is not None else next(iter(obs.values()))
        T = int(np.shape(ref)[0])
        B = state.batch_size
        dev = self.device
        return torch.zeros(T, B, self.num_actions, device=dev), torch.zeros(T, B, device=dev), state

    def act(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        deterministic: bool = False,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> ActResult:
        """Uniform samples, whatever ``deterministic`` says."""
        logits, value, _ = self(obs, state)
        dist = Categorical(logits=logits)
        action = dist.sample()
        return ActResult(action, dist.log_prob(action), value, state)
