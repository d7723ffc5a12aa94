"""Local Feature (paper Sec. 3.2, VTNet): one d-wide token per category from its top detection."""

from __future__ import annotations

import torch
from torch import Tensor, nn


class LocalFeatureEmbedding(nn.Module):
    """Embed per-category detection rows and the target indicator into tokens.

    Token i (category i) is ``Linear([appearance_i, row_i, indicator_i]) + label_embedding[i]``,
    where ``row_i`` is the detector's row (mjnav: score, x1, y1, x2, y2, area fraction),
    ``indicator_i`` is 1 for the target category and 0 elsewhere (the only way the target
    reaches VTNet and CResT), and ``appearance_i`` is a learned detector's feature vector
    (VTNet: DETR's 256-d query feature). The ground-truth detector has no appearance, so
    ``appearance_dim=0``; a learned detector plugs in by giving ``appearance_dim`` and passing
    ``appearance`` (observation key ``config.appearance_key``).

    VTNet concatenates the label as a raw scalar; a learned per-category embedding carries the
    same identity without imposing an order on the categories.
    """

    def __init__(
        self,
        num_categories: int,
        row_dim: int,
        d_model: int = 256,
        appearance_dim: int = 0,
        feature_mask: nn.Module | None = None,
    ) -> None:
        """Build the embedding.

        Args:
            num_categories: Number of categories (rows), 22 in mjnav.
            row_dim: Width of a detection row, 6 in mjnav.
            d_model: Token width d.
            appearance_dim: Width of appearance features, 0 for none.
            feature_mask: Module applied to the raw input vectors (Random Mask for
                ``mask_stage="features"``), or ``None``.
        """
        super().__init__()
        self.num_categories = num_categories
        self.appearance_dim = appearance_dim
        self.in_dim = appearance_dim + row_dim + 1
        self.proj = nn.Linear(self.in_dim, d_model)
        self.label = nn.Embedding(num_categories, d_model)
        nn.init.normal_(self.label.weight, std=0.02)
        self.feature_mask = feature_mask if feature_mask is not None else nn.Identity()

    def indicator(self, target: Tensor) -> Tensor:
        """One-hot target indicator [B, num_categories, 1] from target indices [B]."""
        onehot = torch.nn.functional.one_hot(target.long(), self.num_categories)
        return onehot.unsqueeze(-1).float()

    def forward(
        self, detections: Tensor, target: Tensor, appearance: Tensor | None = None
    ) -> Tensor:
        """Embed one frame's detections.

        Args:
            detections: [B, num_categories, row_dim] float rows.
            target: [B] target category indices.
            appearance: [B, num_categories, appearance_dim] or ``None`` (required iff
                ``appearance_dim > 0``).

        Returns:
            Local tokens [B, num_categories, d].
        """
        parts = [detections.float(), self.indicator(target).to(detections.device)]
        if self.appearance_dim:
            if appearance is None:
                raise ValueError(
                    f"this local embedding expects appearance features of width "
                    f"{self.appearance_dim}, got none"
                )
            parts.insert(0, appearance.float())
        x = self.feature_mask(torch.cat(parts, dim=-1))
        return self.proj(x) + self.label.weight.unsqueeze(0)
