"""The navigation head: VTNet's A3C-LSTM actor-critic on the visual tokens (docs/spec.md §7).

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
    """State representation -> LSTM -> actor and critic (VTNet's ``a3clstm``, docs/spec.md §7)."""

    def __init__(
        self,
        num_tokens: int,
        token_dim: int,
        num_actions: int,
        *,
        state_mlp: tuple[int, ...] = (128, 64),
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
        """Run the LSTM through a sequence.

        ``"probs"`` (VTNet) feeds each step the softmax of the previous step's logits, so the
        LSTM is stepped in Python, but cheaply: the input projection of ``feats`` (all but the
        64 action columns) is one matmul over all T x B, each step is one ``addmm`` for the
        gates of each layer plus the cell's pointwise ops, and the critic runs once after the
        loop. ``"onehot"`` knows every input in advance: ``nn.LSTM`` runs once over the
        sequence, split into episode segments at the episode starts (a packed sequence, as
        habitat-lab's DD-PPO), so the resets stay exact.

        Args:
            feats: State representations [T, B, state_dim + extra_dim].
            state: State before step 0.
            episode_start: [T, B] bool; where set, the state is zeroed before that step.
            prev_action: [T, B] actions taken just before each step (``"onehot"`` only).

        Returns:
            logits [T, B, A], values [T, B], state after step T-1.
        """
        if self.prev_action_input == "onehot":
            if prev_action is None:
                raise ValueError("prev_action_input='onehot' needs prev_action")
            return self._unroll_onehot(feats, state, episode_start.bool(), prev_action)
        return self._unroll_probs(feats, state, episode_start.bool())

    def _unroll_probs(
        self, feats: Tensor, state: RecurrentState, episode_start: Tensor
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        lstm, T = self.lstm, feats.shape[0]
        n_feat = feats.shape[-1]
        w_ih0 = lstm.weight_ih_l0
        # Gates of layer 0 from the visual features, for all steps at once (biases folded in).
        pre = torch.addmm(
            lstm.bias_ih_l0 + lstm.bias_hh_l0,
            feats.reshape(-1, n_feat),
            w_ih0[:, :n_feat].t(),
        ).view(T, feats.shape[1], -1)
        # Per step, layer 0's gates are one addmm over [action embedding, h]; layer l > 0 over
        # [h_{l-1}, h_l].
        w_step = [torch.cat((w_ih0[:, n_feat:], lstm.weight_hh_l0), dim=1).t()]
        b_step: list[Tensor | None] = [None]
        for layer in range(1, lstm.num_layers):
            w_ih, w_hh = getattr(lstm, f"weight_ih_l{layer}"), getattr(lstm, f"weight_hh_l{layer}")
            w_step.append(torch.cat((w_ih, w_hh), dim=1).t())
            b_step.append(getattr(lstm, f"bias_ih_l{layer}") + getattr(lstm, f"bias_hh_l{layer}"))
        w_a, b_a = self.embed_action.weight.t(), self.embed_action.bias
        w_pi, b_pi = self.actor.weight.t(), self.actor.bias
        hs, cs, probs = list(state.h.unbind(0)), list(state.c.unbind(0)), state.prev_action_probs
        keep_all = (~episode_start).to(feats.dtype).unsqueeze(-1)  # [T, B, 1]
        resets = episode_start.any(dim=1).tolist()
        outs, logits_t = [], []
        for t in range(T):
            if resets[t]:
                keep = keep_all[t]
                hs = [h * keep for h in hs]
                cs = [c * keep for c in cs]
                probs = probs * keep
            x = torch.relu(torch.addmm(b_a, probs, w_a))
            for layer in range(lstm.num_layers):
                xh = torch.cat((x, hs[layer]), dim=1)
                if layer == 0:
                    gates = torch.addmm(pre[t], xh, w_step[0])
                else:
                    gates = torch.addmm(b_step[layer], xh, w_step[layer])
                i, f, g, o = gates.chunk(4, dim=1)
                c = torch.sigmoid(f) * cs[layer] + torch.sigmoid(i) * torch.tanh(g)
                x = torch.sigmoid(o) * torch.tanh(c)
                hs[layer], cs[layer] = x, c
            logits = torch.addmm(b_pi, x, w_pi)
            probs = torch.softmax(logits, dim=-1)
            outs.append(x)
            logits_t.append(logits)
        values = self.critic(torch.stack(outs)).squeeze(-1)
        new_state = RecurrentState(torch.stack(hs), torch.stack(cs), probs)
        return torch.stack(logits_t), values, new_state

    def _unroll_onehot(
        self, feats: Tensor, state: RecurrentState, episode_start: Tensor, prev_action: Tensor
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        keep = (~episode_start).to(feats.dtype).unsqueeze(-1)
        a_in = F.one_hot(prev_action.long(), self.num_actions).to(feats.dtype) * keep
        x = torch.cat((feats, F.relu(self.embed_action(a_in))), dim=-1)
        h0, c0 = state.h, state.c
        if not bool(episode_start[1:].any()):  # no reset after step 0: one nn.LSTM call
            k0 = keep[0].unsqueeze(0)
            out, (h, c) = self.lstm(x, (h0 * k0, c0 * k0))
        else:
            out, (h, c) = self._lstm_segments(x, h0, c0, episode_start)
        logits = self.actor(out)
        values = self.critic(out).squeeze(-1)
        return logits, values, RecurrentState(h, c, F.softmax(logits[-1], dim=-1))

    def _lstm_segments(
        self, x: Tensor, h0: Tensor, c0: Tensor, episode_start: Tensor
    ) -> tuple[Tensor, tuple[Tensor, Tensor]]:
        """``nn.LSTM`` over [T, B] inputs whose state is zeroed at ``episode_start``: every
        env's sequence is cut into episode segments, run as one packed batch."""
        T, B, D = x.shape
        cut = episode_start.t().clone()  # [B, T], env-major
        cut[:, 0] = True
        flat_cut = cut.reshape(-1)
        seg = torch.cumsum(flat_cut.long(), 0) - 1  # segment id of every (b, t)
        first = torch.nonzero(flat_cut).squeeze(1)  # flat index where each segment starts
        pos = torch.arange(B * T, device=x.device) - first[seg]
        lengths = torch.bincount(seg)
        S = lengths.shape[0]
        padded = x.new_zeros(int(lengths.max()), S, D)
        padded[pos, seg] = x.transpose(0, 1).reshape(B * T, D)
        env_first_seg = seg[torch.arange(B, device=x.device) * T]  # [B]
        keep0 = (~episode_start[0]).to(x.dtype)[None, :, None]
        shape = (h0.shape[0], S, h0.shape[2])
        hs = h0.new_zeros(shape).index_copy(1, env_first_seg, h0 * keep0)
        cs = c0.new_zeros(shape).index_copy(1, env_first_seg, c0 * keep0)
        packed = nn.utils.rnn.pack_padded_sequence(padded, lengths.cpu(), enforce_sorted=False)
        out_p, (h_n, c_n) = self.lstm(packed, (hs, cs))
        out_pad, _ = nn.utils.rnn.pad_packed_sequence(out_p)
        out = out_pad[pos, seg].view(B, T, -1).transpose(0, 1)
        env_last_seg = seg[torch.arange(B, device=x.device) * T + T - 1]
        return out, (h_n[:, env_last_seg], c_n[:, env_last_seg])
