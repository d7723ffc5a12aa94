"""Random Mask (paper Sec. 3.4, eq. 1): zero each element where U < threshold, in training only."""

from __future__ import annotations

import torch
from torch import Tensor, nn


class RandomMask(nn.Module):
    """Elementwise data augmentation of a feature map: ``x * 1[U >= threshold]``, U ~ U[0, 1).

    A fresh U of the input's shape is drawn at every call in training mode, so about
    ``threshold`` of the elements become 0 and the rest pass unchanged (eq. 1 has no rescaling,
    unlike inverted dropout). In eval mode, or with ``threshold == 0``, it is the identity.
    """

    def __init__(self, threshold: float = 0.1) -> None:
        """Build the mask.

        Args:
            threshold: Probability of masking an element, in [0, 1).
        """
        super().__init__()
        if not 0.0 <= threshold < 1.0:
            raise ValueError(f"threshold must be in [0, 1), got {threshold}")
        self.threshold = float(threshold)

    def forward(self, x: Tensor) -> Tensor:
        """Mask ``x`` (any shape) in training mode; return it unchanged otherwise."""
        if not self.training or self.threshold == 0.0:
            return x
        keep = torch.rand_like(x, dtype=torch.float32) >= self.threshold  # eq. 1: b = 1[m >= t]
        return x * keep.to(x.dtype)

    def extra_repr(self) -> str:
        """Show the threshold in ``print(model)``."""
        return f"threshold={self.threshold}"
