"""The detector network: the agent's light CNN as backbone, a small FPN decoder, dense heads.

Why this design: the env's ground-truth detector reports per category the largest instance in
the frame (score, box, area fraction). A dense per-pixel category head gives exactly that after
a connected-component pass (``agents.crest.perception.detector``), needs no anchors or box
matching, and trains on the free per-pixel labels of mjnav's renders. The backbone is
``LightCNN`` with the agent's widths and input normalisation, so its weights load into the
agent's global-feature encoder (``CrestConfig.backbone_weights``) unchanged.

Shapes at 64 px: backbone stages at strides 2, 4, 8, 16 (32, 64, 128, 256 channels); the decoder
merges strides 16 -> 8 -> 4 -> 2; category logits and appearance features at stride 2.

The optional box head (``DetectorConfig.box_head``) predicts at every stride-2 cell the
distances to the four edges of the box of the instance under it (FCOS's parametrisation). A
category map alone cannot tell two touching instances apart (four stove burners, books on a
shelf) nor join the parts of one that an occluder or its own shape splits (a lamp's pole and
shade), where the ground truth's box is always one instance's: the box head lets the
post-processing find that instance (``agents.crest.perception.detector.rows_from_logits``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from agents.crest.model.backbones import EfficientNetLite0, LightCNN, make_norm

#: The backbone's stage widths: the agent's ``LightCNN`` defaults (weights load into it).
BACKBONE_WIDTHS: tuple[int, ...] = (32, 64, 128, 256)
#: The detector's backbones (``DetectorConfig.backbone``).
BACKBONES = ("light", "efficientnet_lite0")
#: EfficientNet-Lite0's trunk: the MBConv block after which each stride ends (2, 4, 8, 16) and
#: the widths there.
_LITE0_TAPS, _LITE0_WIDTHS = (0, 2, 4, 10), (16, 24, 40, 112)


@dataclass(frozen=True)
class DetectorConfig:
    """The detector's architecture and input size (saved with its weights)."""

    num_categories: int = 22
    """Detection rows (mjnav's target categories)."""

    image_size: int = 64
    """Side of the input image; other sizes are resized to it (area interpolation)."""

    decoder: int = 64
    """Channels of the decoder at strides 8 and 4."""

    fine: int = 32
    """Channels of the stride-2 level (small objects: the median one covers ~8 pixels at 64)."""

    appearance_dim: int = 64
    """Width of the appearance vector per category (the stand-in for DETR's 256-d feature)."""

    backbone: str = "light"
    """``"light"`` (the agent's ``LightCNN``, from scratch) or ``"efficientnet_lite0"`` (its
    ImageNet-pretrained trunk, ``BACKBONES``); files without the key are ``light``."""

    box_head: bool = False
    """A per-pixel box head: at every stride-2 cell, the distances to the edges of its
    instance's box, so that a row's box is one instance's (the ground truth's is its largest
    instance's) and not the category's largest connected region's; files without the key have
    none."""

    def __post_init__(self) -> None:
        """Validate sizes, the backbone's name and the box head's flag."""
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "box_head":
                if not isinstance(v, bool):
                    raise ValueError(f"DetectorConfig.box_head must be a bool, got {v!r}")
                continue
            if f.name == "backbone":
                if v not in BACKBONES:
                    raise ValueError(
                        f"DetectorConfig.backbone must be one of {BACKBONES}, got {v!r}"
                    )
                continue
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"DetectorConfig.{f.name} must be a positive int, got {v!r}")
        if self.image_size % 16:
            raise ValueError(f"image_size must be a multiple of 16, got {self.image_size}")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for ``torch.save`` (loads with ``weights_only=True``)."""
        return asdict(self)


class DetectorOutput(NamedTuple):
    """What ``DetectorNet`` computes from a batch of images."""

    logits: Tensor
    """Category logits [N, C + 1, S/2, S/2] (background last)."""
    appearance: Tensor
    """Appearance map [N, A, S/2, S/2]."""
    grid: Tensor
    """The backbone's stride-16 map [N, 256 (112 for efficientnet_lite0), S/16, S/16]."""
    boxes: Tensor | None
    """Raw box-head outputs [N, 4, S/2, S/2] (``box_edges`` turns them into boxes), or None
    without a box head."""


def box_edges(raw: Tensor) -> Tensor:
    """Boxes (x1, y1, x2, y2), normalised to the image side, from the box head's raw outputs.

    The head predicts, per pixel, the distances from the pixel's centre to the left, top, right
    and bottom edges of its instance's box, as a fraction of the image side through a softplus
    (positive, and smooth near zero where a one-pixel object's edges lie).

    Args:
        raw: [N, 4, H, W] at the resolution where the boxes are wanted (the image's).

    Returns:
        [N, 4, H, W] boxes in normalised image coordinates.
    """
    h, w = raw.shape[-2:]
    d = F.softplus(raw)
    xs = (torch.arange(w, dtype=raw.dtype, device=raw.device) + 0.5) / w
    ys = (torch.arange(h, dtype=raw.dtype, device=raw.device) + 0.5) / h
    cx, cy = xs.view(1, 1, w), ys.view(1, h, 1)
    return torch.stack([cx - d[:, 0], cy - d[:, 1], cx + d[:, 2], cy + d[:, 3]], 1)


def _conv(in_ch: int, out_ch: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(in_ch, out_ch, 3, 1, 1, bias=False), make_norm("group", out_ch), nn.ReLU()
    )


class DetectorNet(nn.Module):
    """Normalised images [N, 3, S, S] -> category logits, appearance map and the backbone grid."""

    def __init__(self, config: DetectorConfig) -> None:
        """Build the network.

        Args:
            config: Sizes.
        """
        super().__init__()
        self.config = config
        d, fine = config.decoder, config.fine
        if config.backbone == "light":
            self.backbone: nn.Module = LightCNN("group", BACKBONE_WIDTHS)
            widths = BACKBONE_WIDTHS
        else:  # ImageNet-pretrained, its batch norms trained on with the rest
            self.backbone = EfficientNetLite0(pretrained=True)
            widths = _LITE0_WIDTHS
        w2, w4, w8, w16 = widths
        self.lateral16 = nn.Conv2d(w16, d, 1)
        self.lateral8 = nn.Conv2d(w8, d, 1)
        self.lateral4 = nn.Conv2d(w4, d, 1)
        self.lateral2 = nn.Conv2d(w2, fine, 1)
        self.smooth8 = _conv(d, d)
        self.smooth4 = _conv(d, d)
        self.reduce2 = nn.Conv2d(d, fine, 1)
        self.smooth2 = _conv(fine, fine)
        self.logits = nn.Conv2d(fine, config.num_categories + 1, 1)  # last channel: background
        self.appearance = nn.Conv2d(fine, config.appearance_dim, 1)
        if config.box_head:  # a tower of its own: instance extent is not a category's evidence
            self.box_tower = _conv(fine, fine)
            self.boxes = nn.Conv2d(fine, 4, 1)
            # softplus(-3) = 0.049: a box about a tenth of the image wide, a typical target's.
            nn.init.constant_(self.boxes.bias, -3.0)

    def stages(self, x: Tensor) -> list[Tensor]:
        """The backbone's four stage outputs (strides 2, 4, 8, 16)."""
        out = []
        if self.config.backbone == "efficientnet_lite0":
            x = self.backbone.stem(x)
            for i, block in enumerate(self.backbone.blocks):
                x = block(x)
                if i in _LITE0_TAPS:
                    out.append(x)
            return out
        for i, layer in enumerate(self.backbone.features):
            x = layer(x)
            if i % 3 == 2:  # after each conv, norm, ReLU triple
                out.append(x)
        return out

    def forward(self, x: Tensor) -> DetectorOutput:
        """Run the network.

        Args:
            x: ImageNet-normalised images [N, 3, S, S] (``rgb_to_input``).

        Returns:
            ``DetectorOutput``: logits [N, 23, S/2, S/2] (22 categories, then background),
            appearance map [N, A, S/2, S/2], the backbone's stride-16 grid, and the box head's
            raw outputs [N, 4, S/2, S/2] (None without one).
        """
        c2, c4, c8, c16 = self.stages(x)
        up = lambda t: F.interpolate(t, scale_factor=2.0, mode="nearest")  # noqa: E731
        p = self.lateral16(c16)
        p = self.smooth8(self.lateral8(c8) + up(p))
        p = self.smooth4(self.lateral4(c4) + up(p))
        p = self.smooth2(self.lateral2(c2) + up(self.reduce2(p)))
        boxes = self.boxes(self.box_tower(p)) if self.config.box_head else None
        return DetectorOutput(self.logits(p), self.appearance(p), c16, boxes)
