"""The navigation head: VTNet's A3C-LSTM actor-critic on the visual tokens (SPEC §7).

tokens [B, n, d] -> per-token MLP d-128-64 (ReLU) -> flatten   (the state representation)
prev action (probs of the last step, or one-hot) -> ReLU(Linear(A -> 64))
cat -> LSTM(512, 2 layers) -> actor Linear(512 -> A) | critic Linear(512 -> 64 -> 1)
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from agents.crest.model.recurrent import RecurrentState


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
