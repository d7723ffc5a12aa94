"""CrestConfig validation, the variant table and make_policy's errors."""

from __future__ import annotations

import dataclasses

import pytest
import torch
from crest_helpers import action_space, observation_space
from gymnasium import spaces

from agents.crest import VARIANT_FIELDS, VARIANTS, CrestConfig, config_dict, make_policy
from agents.crest.model.backbones import LightCNN
from agents.crest.model.factory import variant_config


def test_variants_are_the_documented_names():
    assert VARIANTS == (
        "crest",
        "crest-1layer",
        "crest-8layer",
        "no-connection",
        "no-mask",
        "vtnet",
        "savn",
    )


def test_crest_defaults_are_the_paper_settings():
    c = CrestConfig()
    assert c.architecture == "crest" and c.connections == ("C1", "C2", "C3")
    assert c.mask_threshold == 0.1 and c.num_layers == 6
    assert (c.d_model, c.nhead, c.dim_feedforward, c.dropout) == (256, 8, 512, 0.1)
    assert c.lstm_hidden == 512 and c.action_embed_dim == 64 and c.state_mlp == (128, 64)


@pytest.mark.parametrize("variant", ["crest-1layer", "crest-8layer", "no-connection", "no-mask"])
def test_ablations_differ_from_crest_in_one_field(variant):
    base, cfg = dataclasses.asdict(CrestConfig()), dataclasses.asdict(variant_config(variant))
    assert len([k for k in base if base[k] != cfg[k]]) == 1


def test_vtnet_is_one_standard_transformer_without_mask():
    c = variant_config("vtnet")
    assert c.architecture == "vtnet" and c.connections == () and c.mask_threshold == 0.0
    assert c.decoder_query == "pos"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mask_threshold": 1.0}, "mask_threshold"),
        ({"mask_threshold": -0.1}, "mask_threshold"),
        ({"d_model": 250}, "divisible by nhead"),
        ({"num_layers": 0}, "num_layers"),
        ({"connections": ("C4",)}, "connections"),
        ({"connections": ("C1", "C1")}, "connections"),
        ({"connections": "C1"}, "string"),
        (
            {"backbone": "vgg"},
            r"backbone must be one of \['resnet18', 'light', 'efficientnet_lite0'\]",
        ),
        ({"architecture": "ppo"}, "architecture"),
        ({"state_mlp": (128, 0)}, "state_mlp"),
        ({"critic_hidden": 0}, "critic_hidden"),
        ({"dropout": 1.5}, "dropout"),
    ],
)
def test_invalid_values_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CrestConfig(**kwargs)


def test_connections_are_normalised():
    assert CrestConfig(connections=["C3", "C1"]).connections == ("C1", "C3")


def test_unknown_variant_names_the_valid_ones():
    with pytest.raises(ValueError, match="valid variants") as err:
        make_policy("cres", observation_space(), action_space())
    for name in VARIANTS:
        assert name in str(err.value)


def test_unknown_override_names_the_valid_fields():
    with pytest.raises(ValueError, match="unknown override") as err:
        make_policy("crest", observation_space(), action_space(), layers=3)
    assert "num_layers" in str(err.value)


def test_bad_override_value_raises():
    with pytest.raises(ValueError, match="mask_threshold"):
        make_policy("crest", observation_space(), action_space(), mask_threshold=2)


def test_spaces_are_checked():
    no_det = observation_space(64, detections=False)
    with pytest.raises(ValueError, match="detections"):
        make_policy("crest", no_det, action_space(), backbone="light")
    make_policy("savn", no_det, action_space(), backbone="light")  # SAVN needs no detections
    with pytest.raises(ValueError, match="Discrete"):
        make_policy("crest", observation_space(), spaces.Box(0, 1, (6,)))
    with pytest.raises(ValueError, match="Dict"):
        make_policy("crest", observation_space()["rgb"], action_space())
    bad = spaces.Dict({**observation_space().spaces, "detections": spaces.Box(0, 1, (20, 6))})
    with pytest.raises(ValueError, match="one row per target"):
        make_policy("crest", bad, action_space(), backbone="light")


def test_config_round_trips_through_a_dict():
    policy = make_policy(
        "no-mask", observation_space(64), action_space(), backbone="light", num_layers=1
    )
    assert policy.variant == "no-mask"
    assert CrestConfig(**config_dict(policy.config)) == policy.config
    assert VARIANT_FIELDS["no-mask"] == {"mask_threshold": 0.0}


def test_backbone_weights_load_from_a_local_file(tmp_path):
    torch.manual_seed(1)
    source = LightCNN("group")
    path = tmp_path / "light.pt"
    torch.save(source.state_dict(), path)
    policy = make_policy(
        "crest",
        observation_space(64),
        action_space(),
        backbone="light",
        num_layers=1,
        backbone_weights=str(path),
    )
    loaded = policy.encoder.global_feature.backbone.state_dict()
    for k, v in source.state_dict().items():
        torch.testing.assert_close(loaded[k], v)
    with pytest.raises(ValueError, match="do not fit"):
        make_policy(
            "crest", observation_space(64), action_space(), num_layers=1, backbone_weights=str(path)
        )
