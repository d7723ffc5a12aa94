"""Random Mask (paper eq. 1): about ``threshold`` of the elements zeroed in training only."""

from __future__ import annotations

import pytest
import torch
from crest_helpers import action_space, observation_space, random_obs

from agents.crest import make_policy
from agents.crest.model.random_mask import RandomMask


@pytest.mark.parametrize("threshold", [0.1, 0.3])
def test_training_masks_about_threshold_and_keeps_the_rest(threshold):
    torch.manual_seed(0)
    mask = RandomMask(threshold).train()
    x = torch.rand(400, 500) + 1.0  # no zeros of its own
    y = mask(x)
    zero = y == 0
    assert abs(zero.float().mean().item() - threshold) < 0.005
    torch.testing.assert_close(y[~zero], x[~zero])  # eq. 1: no rescaling
    assert not torch.equal(mask(x) == 0, zero)  # a fresh mask every call


def test_eval_and_zero_threshold_are_identity():
    x = torch.randn(64, 64)
    assert torch.equal(RandomMask(0.1).eval()(x), x)
    assert torch.equal(RandomMask(0.0).train()(x), x)


def test_kept_elements_pass_unscaled_as_in_eq_1():
    torch.manual_seed(0)
    x = torch.ones(1000, 100)
    y = RandomMask(0.2).train()(x)
    assert set(torch.unique(y).tolist()) == {0.0, 1.0}


def test_gradient_flows_only_through_kept_elements():
    torch.manual_seed(0)
    x = (torch.rand(50, 50) + 1.0).requires_grad_()
    y = RandomMask(0.1).train()(x)
    y.sum().backward()
    torch.testing.assert_close(x.grad, (y != 0).float())


def test_invalid_threshold_raises():
    with pytest.raises(ValueError, match="threshold"):
        RandomMask(1.0)


def _zero_fraction(policy, obs) -> tuple[float, float]:
    g, loc = policy.encoder.features(policy.obs_to_tensors(obs))
    return (g == 0).float().mean().item(), (loc == 0).float().mean().item()


def test_crest_masks_global_and_local_tokens_in_training_only():
    torch.manual_seed(0)
    space = observation_space(64)
    policy = make_policy("crest", space, action_space(), backbone="light", num_layers=1)
    obs = random_obs(space, (8,))
    policy.eval()
    g_eval, l_eval = _zero_fraction(policy, obs)
    assert g_eval < 0.01 and l_eval < 0.01
    policy.train()
    g_train, l_train = _zero_fraction(policy, obs)
    assert abs(g_train - g_eval - 0.1) < 0.02
    assert abs(l_train - l_eval - 0.1) < 0.02
    no_mask = make_policy("no-mask", space, action_space(), backbone="light", num_layers=1).train()
    assert _zero_fraction(no_mask, obs)[1] < 0.01


def test_feature_stage_masks_the_cnn_map():
    space = observation_space(64)
    policy = make_policy(
        "crest", space, action_space(), backbone="light", num_layers=1, mask_stage="features"
    )
    assert isinstance(policy.encoder.global_feature.feature_mask, RandomMask)
    assert isinstance(policy.encoder.local_feature.feature_mask, RandomMask)
    assert not isinstance(policy.encoder.mask_global, RandomMask)
