"""Visual encoding networks (paper Sec. 3.1): observations -> state tokens, per architecture."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from agents.crest.model.backbones import build_backbone
from agents.crest.model.config import CrestConfig
from agents.crest.model.cross_query import CrossQueryNetwork
from agents.crest.model.global_feature import GlobalFeatureEncoder, feature_grid, rgb_to_input
from agents.crest.model.local_feature import LocalFeatureEmbedding
from agents.crest.model.random_mask import RandomMask
from agents.crest.model.recurrent import RGB_FEATURES
from agents.crest.model.residual_transformer import ResidualTransformer


def _mask(config: CrestConfig, stage: str) -> nn.Module:
    if config.mask_threshold > 0.0 and config.mask_stage == stage:
        return RandomMask(config.mask_threshold)
    return nn.Identity()


class TransformerVisualEncoder(nn.Module):
    """Global Feature + Local Feature + Random Masks + transformer: CResT or VTNet.

    ``crest``: the cross-query network of Sec. 3.2 (three Residual Transformers).
    ``vtnet``: VTNet's single visual transformer: the encoder over the local tokens, the decoder
    queried by the global tokens (VTNet ``visual_transformer(src=local, query_embed=global)``),
    which is ``ResidualTransformer(local, global)`` with the configured connections (none for
    the ``vtnet`` variant).
    """

    def __init__(
        self,
        config: CrestConfig,
        image_size: tuple[int, int],
        num_categories: int,
        row_dim: int,
        appearance_dim: int = 0,
    ) -> None:
        """Build the encoder.

        Args:
            config: Architecture ``crest`` or ``vtnet``.
            image_size: (H, W) of the rgb observation.
            num_categories: Rows of the detections (= target categories).
            row_dim: Width of a detection row.
            appearance_dim: Width of appearance features (0: none).
        """
        super().__init__()
        if config.architecture not in ("crest", "vtnet"):
            raise ValueError(f"not a transformer architecture: {config.architecture!r}")
        self.architecture = config.architecture
        self.appearance_key = config.appearance_key
        self.global_feature = GlobalFeatureEncoder(
            image_size,
            backbone=config.backbone,
            norm=config.cnn_norm,
            d_model=config.d_model,
            grid=config.global_grid,
            weights=config.backbone_weights,
            freeze=config.freeze_backbone,
            feature_mask=_mask(config, "features"),
        )
        self.local_feature = LocalFeatureEmbedding(
            num_categories,
            row_dim,
            config.d_model,
            appearance_dim,
            feature_mask=_mask(config, "features"),
        )
        # Two independent masks, one per feature (Fig. 1).
        self.mask_global = _mask(config, "tokens")
        self.mask_local = _mask(config, "tokens")
        n_global, n_local = self.global_feature.num_tokens, num_categories
        if config.architecture == "crest":
            self.transformer: nn.Module = CrossQueryNetwork(
                n_global, n_local, config.transformer, fusion_query=config.fusion_query
            )
            self.num_tokens = self.transformer.num_tokens
        else:
            self.transformer = ResidualTransformer(n_local, n_global, config.transformer)
            self.num_tokens = n_global
        self.token_dim = config.d_model

    def features(self, obs: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """The (masked in training) global [B, n_global, d] and local [B, n_local, d] tokens."""
        g = self.mask_global(self.global_feature(obs.get("rgb"), fmap=obs.get(RGB_FEATURES)))
        appearance = obs.get(self.appearance_key) if self.local_feature.appearance_dim else None
        loc = self.local_feature(obs["detections"], obs["target"], appearance)
        return g, self.mask_local(loc)

    def forward(self, obs: dict[str, Tensor]) -> Tensor:
        """Encode a batch of observations into state tokens [B, num_tokens, d]."""
        g, loc = self.features(obs)
        if self.architecture == "crest":
            return self.transformer(g, loc)
        return self.transformer(loc, g)


class SAVNVisualEncoder(nn.Module):
    """SAVN-like baseline (Wortsman et al. 2019): CNN map + target embedding, no transformer.

    SAVN: ReLU(1x1 conv 512 -> 64) of the ResNet18 map, ReLU(Linear(GloVe -> 64)) of the target
    broadcast over the map, a 1x1 "pointwise" conv of both to 64, flattened into an LSTM. mjnav
    gives a category index, so a learned ``Embedding(22, 64)`` replaces GloVe; the previous-action
    embedding joins in the policy head (after the map is flattened) instead of as map channels.
    """

    def __init__(
        self, config: CrestConfig, image_size: tuple[int, int], num_categories: int
    ) -> None:
        """Build the encoder.

        Args:
            config: Architecture ``savn``.
            image_size: (H, W) of the rgb observation.
            num_categories: Number of target categories.
        """
        super().__init__()
        c = config.savn_channels
        self.backbone = build_backbone(config.backbone, config.cnn_norm, config.backbone_weights)
        self.freeze = config.freeze_backbone
        if self.freeze:
            self.backbone.requires_grad_(False)
        self.pool = (
            nn.AdaptiveAvgPool2d(config.global_grid) if config.global_grid else nn.Identity()
        )
        h, w = (
            (config.global_grid, config.global_grid)
            if config.global_grid
            else feature_grid(self.backbone, *image_size)
        )
        self.image_embed = nn.Conv2d(self.backbone.out_channels, c, 1)
        self.target_embed = nn.Embedding(num_categories, c)
        self.pointwise = nn.Conv2d(2 * c, c, 1)
        self.num_tokens = h * w
        self.token_dim = c

    def train(self, mode: bool = True) -> SAVNVisualEncoder:
        """Set train/eval mode; a frozen backbone always stays in eval mode."""
        super().train(mode)
        if self.freeze:
            self.backbone.eval()
        return self

    def forward(self, obs: dict[str, Tensor]) -> Tensor:
        """Encode a batch of observations into tokens [B, h*w, savn_channels]."""
        fmap = self.image_embed(self.pool(self.backbone(rgb_to_input(obs["rgb"])))).relu()
        tgt = self.target_embed(obs["target"].long()).relu()[:, :, None, None]
        fused = self.pointwise(torch.cat((fmap, tgt.expand_as(fmap)), dim=1)).relu()
        return fused.flatten(2).transpose(1, 2)
