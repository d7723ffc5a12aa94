"""Global Feature (paper Sec. 3.2): CNN map -> 1x1 conv to d, ReLU, + 2D sine position -> tokens."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from agents.crest.model.backbones import build_backbone

#: ImageNet statistics: the standard input normalisation of ResNet18 (and so of VTNet's features).
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def sine_position_embedding(
    height: int, width: int, dim: int, temperature: float = 10000.0
) -> Tensor:
    """VTNet's 2D sine positional embedding, for any grid.

    Half of the channels encode the row (1..height), half the column (1..width), each as
    interleaved sin/cos of ``pos / temperature ** (2 * (i // 2) / (dim / 2))``; positions are
    not normalised (VTNet ``get_gloabal_pos_embedding``).

    Args:
        height: Grid rows.
        width: Grid columns.
        dim: Channels, a multiple of 4.
        temperature: Frequency base.

    Returns:
        Tensor [1, dim, height, width]: rows first, then columns along the channel axis.
    """
    if dim % 4:
        raise ValueError(f"dim must be a multiple of 4, got {dim}")
    half = dim // 2
    y = torch.arange(1, height + 1, dtype=torch.float32)[:, None].expand(height, width)
    x = torch.arange(1, width + 1, dtype=torch.float32)[None, :].expand(height, width)
    i = torch.arange(half, dtype=torch.float32)
    freq = temperature ** (2 * torch.div(i, 2, rounding_mode="floor") / half)
    pos_y = y[..., None] / freq
    pos_x = x[..., None] / freq
    pos_y = torch.stack((pos_y[..., 0::2].sin(), pos_y[..., 1::2].cos()), dim=-1).flatten(-2)
    pos_x = torch.stack((pos_x[..., 0::2].sin(), pos_x[..., 1::2].cos()), dim=-1).flatten(-2)
    return torch.cat((pos_y, pos_x), dim=-1).permute(2, 0, 1).unsqueeze(0).contiguous()


def rgb_to_input(rgb: Tensor) -> Tensor:
    """Turn uint8 images [B, H, W, 3] into ImageNet-normalised float [B, 3, H, W].

    Args:
        rgb: Images, uint8 in 0..255 (or float already in 0..255).

    Returns:
        Float tensor, channels first.
    """
    x = rgb.permute(0, 3, 1, 2).float().div(255.0)
    mean = torch.tensor(IMAGENET_MEAN, device=x.device).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD, device=x.device).view(1, 3, 1, 1)
    return (x - mean) / std


def resize_rgb(rgb: Tensor, size: tuple[int, int]) -> Tensor:
    """Resize uint8 images [B, H, W, 3] to ``size`` (area interpolation, rounded to uint8).

    The one resize between a rendered frame and a policy of another size: the agent's
    (``CrestAgent``) and the training envs' (``LearnedDetections(policy_size=...)``), so that a
    policy trained on resized frames is scored on the very same pixels.
    """
    if tuple(rgb.shape[1:3]) == tuple(size):
        return rgb
    x = F.interpolate(rgb.permute(0, 3, 1, 2).float(), size=size, mode="area")
    return x.round().clamp(0, 255).to(torch.uint8).permute(0, 2, 3, 1).contiguous()


def feature_grid(backbone: nn.Module, height: int, width: int) -> tuple[int, int]:
    """The (h, w) of the map ``backbone`` gives for an image of ``height x width``.

    Computed by a dry run, so it is exact for every padding and stride.
    """
    was_training = backbone.training
    backbone.eval()
    with torch.no_grad():
        out = backbone(torch.zeros(1, 3, height, width))
    backbone.train(was_training)
    return int(out.shape[-2]), int(out.shape[-1])


class GlobalFeatureEncoder(nn.Module):
    """The Global Feature: one d-wide token per cell of the CNN map (VTNet: 49 tokens at 224).

    ``forward`` takes the raw uint8 images; the optional ``feature_mask`` (a Random Mask for
    ``mask_stage="features"``) acts on the CNN map before the 1x1 conv.
    """

    def __init__(
        self,
        image_size: tuple[int, int],
        *,
        backbone: str = "resnet18",
        norm: str = "group",
        d_model: int = 256,
        grid: int | None = None,
        weights: str | None = None,
        freeze: bool = False,
        feature_mask: nn.Module | None = None,
    ) -> None:
        """Build the encoder.

        Args:
            image_size: (H, W) of the observations.
            backbone: ``"resnet18"`` or ``"light"``.
            norm: CNN normalisation, ``"batch"`` or ``"group"``.
            d_model: Token width d.
            grid: Pool the map to ``grid x grid`` if set.
            weights: Local backbone ``state_dict`` path, or ``None``.
            freeze: Keep the backbone fixed and in eval mode.
            feature_mask: Module applied to the CNN map (Random Mask), or ``None``.
        """
        super().__init__()
        self.backbone = build_backbone(backbone, norm, weights)
        self.freeze = freeze
        if freeze:
            self.backbone.requires_grad_(False)
        self.pool = nn.AdaptiveAvgPool2d(grid) if grid is not None else nn.Identity()
        h, w = (grid, grid) if grid is not None else feature_grid(self.backbone, *image_size)
        self.grid = (h, w)
        self.num_tokens = h * w
        self.feature_mask = feature_mask if feature_mask is not None else nn.Identity()
        self.conv = nn.Conv2d(self.backbone.out_channels, d_model, 1)
        # VTNet scales this conv's initial weights by the ReLU gain.
        self.conv.weight.data.mul_(nn.init.calculate_gain("relu"))
        self.register_buffer("pos", sine_position_embedding(h, w, d_model), persistent=False)

    def train(self, mode: bool = True) -> GlobalFeatureEncoder:
        """Set train/eval mode; a frozen backbone always stays in eval mode."""
        super().train(mode)
        if self.freeze:
            self.backbone.eval()
        return self

    def backbone_map(self, rgb: Tensor) -> Tensor:
        """The (pooled) CNN map [B, C, h, w] of uint8 images [B, H, W, 3], before any mask.

        With a frozen backbone this is a fixed function of the image, so RL code may compute
        it once per frame (``RecurrentPolicy.precompute``) instead of once per PPO epoch.
        """
        return self.pool(self.backbone(rgb_to_input(rgb)))

    def forward(self, rgb: Tensor | None = None, *, fmap: Tensor | None = None) -> Tensor:
        """Encode images, or their precomputed ``backbone_map``.

        Args:
            rgb: uint8 images [B, H, W, 3].
            fmap: ``backbone_map(rgb)`` computed earlier (a frozen backbone only), instead.

        Returns:
            Global tokens [B, h*w, d].
        """
        if fmap is None:
            if rgb is None:
                raise ValueError("GlobalFeatureEncoder needs rgb or fmap")
            fmap = self.backbone_map(rgb)
        elif not self.freeze:
            raise ValueError("a precomputed fmap is only valid for a frozen backbone")
        fmap = self.feature_mask(fmap)
        emb = torch.relu(self.conv(fmap))
        pos = self.pos
        if pos.shape[-2:] != emb.shape[-2:]:
            pos = sine_position_embedding(emb.shape[-2], emb.shape[-1], emb.shape[1]).to(emb)
        return (emb + pos).flatten(2).transpose(1, 2)
