"""GAE and the clipped PPO loss of agents.crest.rl.ppo against values computed by hand.

The expectations are literal numbers worked out on paper (the comments show the arithmetic), not
the module's own formulas run a second time.
"""

from __future__ import annotations

import math

import pytest
import torch
from torch import nn

from agents.crest.model.recurrent import RecurrentState
from agents.crest.rl.ppo import PPOSettings, RolloutStorage, update


def test_gae_matches_hand_computed_advantages_and_returns():
    # T = 4 steps, B = 3 envs, gamma = lambda = 0.5 (so gamma * lambda = 0.25).
    st = RolloutStorage({}, T=4, B=3)
    st.rewards = torch.tensor([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    st.values = torch.tensor([[0.5, 1.0, 0.0]] * 4)
    st.dones = torch.zeros(4, 3, dtype=torch.bool)
    st.dones[1, 1] = True  # env 1: its episode ends at step 1
    st.dones[3, 2] = True  # env 2: at the last step (the bootstrap value must be cut)
    st.compute_gae(torch.tensor([2.0, 4.0, 100.0]), gamma=0.5, lam=0.5)
    # env 0, no episode end, bootstrap 2:
    #   t3: delta = 1 + .5*2 - .5 = 1.5                 A = 1.5
    #   t2: delta = 0 + .5*.5 - .5 = -.25               A = -.25 + .25*1.5 = .125
    #   t1: delta = -.25                                A = -.25 + .25*.125 = -.21875
    #   t0: delta = -.25                                A = -.25 + .25*(-.21875) = -.3046875
    # env 1, done at t1, bootstrap 4:
    #   t3: delta = 0 + .5*4 - 1 = 1                    A = 1
    #   t2: delta = 0 + .5*1 - 1 = -.5                  A = -.5 + .25*1 = -.25
    #   t1: done: delta = 1 - 1 = 0                     A = 0 (the trace is cut)
    #   t0: delta = 0 + .5*1 - 1 = -.5                  A = -.5 + .25*0 = -.5
    # env 2, done at t3, bootstrap 100 ignored, values 0:
    #   t3: A = 1; t2: A = .25; t1: A = .0625; t0: A = .015625
    expected = torch.tensor(
        [
            [-0.3046875, -0.5, 0.015625],
            [-0.21875, 0.0, 0.0625],
            [0.125, -0.25, 0.25],
            [1.5, 1.0, 1.0],
        ]
    )
    torch.testing.assert_close(st.advantages, expected, rtol=0, atol=1e-7)
    torch.testing.assert_close(st.returns, expected + st.values, rtol=0, atol=1e-7)


class _FixedPolicy(nn.Module):
    """A 'policy' whose log-probs and values are given tensors plus a parameter each (0 at
    first), so the PPO loss and its gradient can be worked out by hand.

    The observation ``col`` carries each env's column, so a minibatch permutation is harmless.
    """

    def __init__(self, log_prob: torch.Tensor, value: torch.Tensor, entropy: torch.Tensor):
        super().__init__()
        self.base_lp, self.base_v, self.ent = log_prob, value, entropy
        self.theta = nn.Parameter(torch.zeros_like(log_prob))
        self.phi = nn.Parameter(torch.zeros_like(value))

    def evaluate_actions(self, obs, state, starts, actions, prev_action=None):
        idx = obs["col"][0].long()
        lp = self.base_lp[:, idx] + self.theta[:, idx]
        v = self.base_v[:, idx] + self.phi[:, idx]
        return lp, self.ent[:, idx], v


def test_ppo_clip_loss_stats_and_gradient_match_hand_computed_values():
    T, B = 3, 2
    # Ratios r = exp(log_prob - old): e^.5 (above 1 + clip), e^-.5 (below 1 - clip), e^.1 (inside).
    log_ratio = torch.tensor([[0.5, 0.5], [-0.5, -0.5], [0.1, 0.1]])
    old = torch.tensor([[-1.0, -2.0], [-0.3, -1.2], [-0.7, -0.4]])
    raw_adv = torch.tensor([[1.0, -1.0], [1.0, -1.0], [2.0, -2.0]])
    values = torch.tensor([[0.0, 1.0], [2.0, 0.5], [1.0, -1.0]])
    returns = torch.tensor([[1.0, 1.0], [0.0, 0.5], [2.0, 1.0]])
    entropy = torch.tensor([[1.0, 0.5], [0.25, 1.25], [1.0, 2.0]])

    st = RolloutStorage({"col": ((), torch.int64)}, T=T, B=B)
    st.obs["col"][:] = torch.arange(B)
    st.log_probs, st.advantages, st.returns = old, raw_adv, returns
    st.state0 = RecurrentState(torch.zeros(1, B, 1), torch.zeros(1, B, 1), torch.zeros(B, 6))
    policy = _FixedPolicy(old + log_ratio, values, entropy)
    opt = torch.optim.SGD(policy.parameters(), lr=1.0)  # new param = -gradient
    settings = PPOSettings(
        clip=0.2, epochs=1, minibatches=1, value_coef=0.5, entropy_coef=0.01, max_grad_norm=1e9
    )
    stats = update(policy, opt, st, settings, generator=torch.Generator().manual_seed(0))

    # Advantages are normalised: mean 0, unbiased std sqrt((4 * 1 + 2 * 4) / 5) = sqrt(2.4).
    s = math.sqrt(2.4)
    a1, a2 = 1 / s, 2 / s
    e5, em5, e1 = math.exp(0.5), math.exp(-0.5), math.exp(0.1)
    # min(r * a, clip(r) * a) per element:
    #   r = e^.5, a > 0: clipped 1.2 a         r = e^.5, a < 0: unclipped e^.5 a
    #   r = e^-.5, a > 0: unclipped e^-.5 a    r = e^-.5, a < 0: clipped 0.8 a
    #   r = e^.1: unclipped r a (both signs)
    surrogate = [1.2 * a1, -e5 * a1, em5 * a1, -0.8 * a1, e1 * a2, -e1 * a2]
    assert stats["policy_loss"] == pytest.approx(-sum(surrogate) / 6, rel=1e-5)
    # 0.5 * mean((R - V)^2): errors 1, 0, -2, 0, 1, 2.
    assert stats["value_loss"] == pytest.approx(0.5 * (1 + 0 + 4 + 0 + 1 + 4) / 6, rel=1e-6)
    assert stats["entropy"] == pytest.approx(6.0 / 6, rel=1e-6)
    assert stats["clip_frac"] == pytest.approx(4 / 6)
    kl = [(e5 - 1) - 0.5] * 2 + [(em5 - 1) + 0.5] * 2 + [(e1 - 1) - 0.1] * 2
    assert stats["approx_kl"] == pytest.approx(sum(kl) / 6, rel=1e-5)

    # The gradient of the policy loss flows only through the unclipped terms:
    # d(-mean(r a)) / d log_prob = -r a / 6 there, 0 where the clipped term is the minimum.
    g_theta = torch.tensor(
        [[0.0, e5 * a1 / 6], [-em5 * a1 / 6, 0.0], [-e1 * a2 / 6, e1 * a2 / 6]],
        dtype=torch.float32,
    )
    # value_coef * d(0.5 * mean((R - V)^2)) / dV = -0.5 * (R - V) / 6.
    g_phi = -0.5 * (returns - values) / 6
    torch.testing.assert_close(policy.theta.detach(), -g_theta, rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(policy.phi.detach(), -g_phi, rtol=1e-5, atol=1e-7)
    norm = math.sqrt(float((g_theta**2).sum() + (g_phi**2).sum()))
    assert stats["grad_norm"] == pytest.approx(norm, rel=1e-5)


def test_ppo_gradient_is_clipped_to_max_grad_norm():
    st = RolloutStorage({"col": ((), torch.int64)}, T=1, B=2)
    st.obs["col"][:] = torch.arange(2)
    st.log_probs = torch.zeros(1, 2)
    st.advantages = torch.tensor([[1.0, -1.0]])
    st.returns = torch.tensor([[30.0, -40.0]])
    st.state0 = RecurrentState(torch.zeros(1, 2, 1), torch.zeros(1, 2, 1), torch.zeros(2, 6))
    policy = _FixedPolicy(torch.zeros(1, 2), torch.zeros(1, 2), torch.zeros(1, 2))
    opt = torch.optim.SGD(policy.parameters(), lr=1.0)
    settings = PPOSettings(
        clip=0.2, epochs=1, minibatches=1, value_coef=1.0, entropy_coef=0.0, max_grad_norm=0.5
    )
    stats = update(policy, opt, st, settings)
    # Normalised advantages +-1/sqrt(2); ratio 1: d(-mean(r a))/dtheta = -a / 2 = -+0.3536.
    # Value: d(0.5 * mean((R - V)^2))/dV = -(R - V) / 2 = (-15, 20); total norm sqrt(625.25).
    g = torch.tensor([-0.5 / math.sqrt(2), 0.5 / math.sqrt(2), -15.0, 20.0])
    assert stats["grad_norm"] == pytest.approx(float(g.norm()), rel=1e-5)
    step = torch.cat([policy.theta.detach().reshape(-1), policy.phi.detach().reshape(-1)])
    torch.testing.assert_close(step, -g * 0.5 / g.norm(), rtol=1e-4, atol=1e-6)
