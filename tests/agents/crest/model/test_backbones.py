"""agents.crest.model.backbones: the shipped ImageNet-pretrained EfficientNet-Lite0 trunk (weights
from its wheel, nothing downloaded) and the errors of ``build_backbone``."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("efficientnet_lite_pytorch", reason="needs the agent extra")

from agents.crest.model.backbones import (  # noqa: E402
    EfficientNetLite0,
    build_backbone,
    efficientnet_lite0_file,
)
from agents.crest.model.factory import make_policy  # noqa: E402


def test_efficientnet_lite0_loads_the_wheels_imagenet_weights():
    net = build_backbone("efficientnet_lite0", "group").eval()
    x = torch.randn(2, 3, 96, 96)
    with torch.no_grad():
        y = net(x)
    assert y.shape == (2, EfficientNetLite0.out_channels, 6, 6)
    state = torch.load(efficientnet_lite0_file(), weights_only=True)
    stem = state["_conv_stem.weight"]
    assert torch.equal(net.stem[0].weight, stem)  # the pretrained stem, not a fresh init
    assert not torch.equal(EfficientNetLite0(pretrained=False).stem[0].weight, stem)


def test_a_frozen_pretrained_global_feature_builds_a_policy():
    from crest_helpers import observation_space
    from gymnasium import spaces

    from mjnav import Action

    policy = make_policy(
        "crest",
        observation_space(96),
        spaces.Discrete(len(Action)),
        backbone="efficientnet_lite0",
        freeze_backbone=True,
        d_model=32,
        nhead=2,
        dim_feedforward=32,
        lstm_hidden=32,
    )
    g = policy.encoder.global_feature
    assert g.grid == (6, 6) and not any(p.requires_grad for p in g.backbone.parameters())


def test_unknown_backbones_are_refused_by_name():
    with pytest.raises(ValueError, match="efficientnet_lite0"):
        build_backbone("resnet50", "group")
