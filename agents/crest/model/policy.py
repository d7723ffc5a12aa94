"""``CrestPolicy``: a visual encoder (CResT, VTNet or SAVN) followed by the navigation head."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from agents.crest.model.config import CrestConfig
from agents.crest.model.global_feature import GlobalFeatureEncoder
from agents.crest.model.head import NavigationHead
from agents.crest.model.recurrent import RGB_FEATURES, RecurrentPolicy, RecurrentState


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

    def _frozen_global(self) -> GlobalFeatureEncoder | None:
        g = getattr(self.encoder, "global_feature", None)
        return g if isinstance(g, GlobalFeatureEncoder) and g.freeze else None

    def precompute(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        """See ``RecurrentPolicy.precompute``: with ``freeze_backbone`` the CNN map replaces rgb."""
        g = self._frozen_global()
        if g is None or "rgb" not in obs:
            return dict(obs)
        out = {k: v for k, v in obs.items() if k != "rgb"}
        if RGB_FEATURES in obs:  # the env's detector already ran this CNN (shares_backbone_map)
            fmap = torch.as_tensor(obs[RGB_FEATURES], device=self.device)
            if tuple(fmap.shape[-3:]) != (g.backbone.out_channels, *g.grid):
                raise ValueError(
                    f"{RGB_FEATURES} of shape {tuple(fmap.shape[-3:])} do not fit the global "
                    f"feature's CNN map {(g.backbone.out_channels, *g.grid)}"
                )
            out[RGB_FEATURES] = fmap
            return out
        rgb = torch.as_tensor(obs["rgb"], device=self.device)
        lead = rgb.shape[:-3]
        with torch.no_grad():
            fmap = g.backbone_map(rgb.reshape(-1, *rgb.shape[-3:]))
        out[RGB_FEATURES] = fmap.reshape(*lead, *fmap.shape[1:])
        return out

    def precomputed_shapes(
        self, shapes: Mapping[str, tuple[tuple[int, ...], torch.dtype]]
    ) -> dict[str, tuple[tuple[int, ...], torch.dtype]]:
        """See ``RecurrentPolicy.precomputed_shapes``."""
        g = self._frozen_global()
        out = dict(shapes)
        if g is None or "rgb" not in out:
            return out
        out.pop("rgb")
        if RGB_FEATURES in out:  # given by the env (shares_backbone_map)
            return out
        out[RGB_FEATURES] = ((g.backbone.out_channels, *g.grid), torch.float32)
        return out

    def initial_state(self, batch_size: int) -> RecurrentState:
        """Zero LSTM state and previous-action probabilities for ``batch_size`` envs."""
        return self.head.initial_state(batch_size, self.device)

    def encode(self, obs: Mapping[str, Any]) -> Tensor:
        """LSTM inputs but the action, [N, state_dim + extra_dim], of observations [N, ...]."""
        return self._features(self.obs_to_tensors(obs))

    def _pathway(self, flat: Mapping[str, Tensor]) -> tuple[Tensor, Tensor]:
        tokens = self.encoder(flat)
        return tokens, self.head.embed_state(tokens)

    def _features(self, flat: Mapping[str, Tensor]) -> Tensor:
        feats = self._pathway(flat)[1]
        if self.target_shortcut is None:
            return feats
        det, target = flat["detections"], flat["target"].long()
        row = det[torch.arange(det.shape[0], device=det.device), target]
        return torch.cat((feats, self.target_shortcut(row)), dim=-1)

    def visual_pathway(self, obs: Mapping[str, Any]) -> tuple[Tensor, Tensor]:
        """The encoder's tokens [N, n, d] and their state embedding [N, state_dim] for
        observations [N, ...] or [T, B, ...] (flattened to N), in the current mode.

        The state embedding is the only way what the agent sees reaches the LSTM (the target
        shortcut and the previous action aside); ``pathway_stats`` says whether it still does.
        """
        tensors = self.obs_to_tensors(obs)
        lead = tensors["target"].dim()  # 1 for [N], 2 for [T, B]
        return self._pathway({k: v.flatten(0, lead - 1) for k, v in tensors.items()})

    def forward_sequence(
        self,
        obs: Mapping[str, Any],
        state: RecurrentState,
        episode_start: Tensor | np.ndarray | None = None,
        prev_action: Tensor | np.ndarray | None = None,
    ) -> tuple[Tensor, Tensor, RecurrentState]:
        """See ``RecurrentPolicy.forward_sequence``."""
        tensors = self.obs_to_tensors(obs)
        T, B = tensors["target"].shape[:2]
        flat = {k: v.reshape(T * B, *v.shape[2:]) for k, v in tensors.items()}
        feats = self._features(flat).reshape(T, B, -1)
        es = self._episode_start(episode_start, (T, B))
        pa = None if prev_action is None else torch.as_tensor(prev_action, device=self.device)
        return self.head.unroll(feats, state, es, pa)


def pathway_stats(tokens: Tensor, embedding: Tensor) -> dict[str, float]:
    """The visual pathway's health over N observations (``CrestPolicy.visual_pathway``).

    A policy whose pathway has died still acts, on the target shortcut and its memory, so a
    dead pathway shows in no loss; these numbers show it.

    Args:
        tokens: The encoder's output [N, n, d].
        embedding: The state embedding of those tokens [N, ...] (ReLU outputs).

    Returns:
        ``live_units`` (share of embedding outputs > 0 on at least one observation; 0: the
        agent is blind, and no gradient reaches the encoder through the embedding),
        ``token_spread`` (mean std of the tokens across observations over their mean |value|;
        near 0: the tokens no longer depend on the input) and ``embedding_mean`` (mean
        |embedding|).

    Raises:
        ValueError: fewer than 2 observations.
    """
    if tokens.shape[0] < 2:
        raise ValueError(f"need at least 2 observations, got {tokens.shape[0]}")
    flat_tok, flat_emb = tokens.detach().flatten(1), embedding.detach().flatten(1)
    return {
        "live_units": float((flat_emb > 0).any(0).float().mean()),
        "token_spread": float(flat_tok.std(0).mean() / (flat_tok.abs().mean() + 1e-12)),
        "embedding_mean": float(flat_emb.abs().mean()),
    }
