"""The fast sequence evaluation (issue 12) is exact: the same log-probs, values and entropies as
stepping the policy one observation at a time and as the reference ``nn.LSTM`` step loop, with
episode starts inside the minibatch, for both previous-action inputs."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from crest_helpers import action_space, observation_space, random_obs

from agents.crest import RecurrentState, make_policy

TOL = {"rtol": 0.0, "atol": 1e-5}


def _policy(mode: str, lstm_layers: int, **extra):
    torch.manual_seed(0)
    return make_policy(
        "crest",
        observation_space(32),
        action_space(),
        backbone="light",
        num_layers=1,
        d_model=32,
        nhead=2,
        dim_feedforward=32,
        lstm_hidden=48,
        lstm_layers=lstm_layers,
        target_shortcut=16,
        prev_action_input=mode,
        **extra,
    )


def _reference_unroll(head, feats, state, starts, prev_action):
    """The pre-issue-12 loop: ``nn.LSTM`` called once per step, resets via ``reset_where``."""
    h, c, probs = state
    logits_t, values_t = [], []
    for t in range(feats.shape[0]):
        h, c, probs = RecurrentState(h, c, probs).reset_where(starts[t])
        if head.prev_action_input == "onehot":
            keep = (~starts[t]).to(feats.dtype)[:, None]
            a_in = F.one_hot(prev_action[t], head.num_actions).to(feats.dtype) * keep
        else:
            a_in = probs
        x = torch.cat((feats[t], F.relu(head.embed_action(a_in))), dim=-1)
        out, (h, c) = head.lstm(x.unsqueeze(0), (h, c))
        logits = head.actor(out[0])
        logits_t.append(logits)
        values_t.append(head.critic(out[0]).squeeze(-1))
        probs = F.softmax(logits, dim=-1)
    return torch.stack(logits_t), torch.stack(values_t), RecurrentState(h, c, probs)


def _case(T: int = 9, B: int = 4):
    obs = random_obs(observation_space(32), (T, B), seed=5)
    starts = np.zeros((T, B), bool)
    starts[0, 0] = True  # env 0 starts at t=0, the others continue their stored state
    starts[3, 1] = starts[6, 1] = True  # two starts inside env 1's sequence
    starts[5, 2] = True
    starts[T - 1, 3] = True  # a start at the very last step
    g = torch.Generator().manual_seed(1)
    actions = torch.randint(0, 6, (T, B), generator=g)
    prev = torch.cat((torch.randint(0, 6, (1, B), generator=g), actions[:-1]))
    return obs, torch.as_tensor(starts), actions, prev


@pytest.mark.parametrize("mode", ["probs", "onehot"])
@pytest.mark.parametrize("lstm_layers", [1, 2])
def test_fast_sequence_evaluation_equals_stepping_and_the_reference_loop(mode, lstm_layers):
    policy = _policy(mode, lstm_layers).eval()
    obs, starts, actions, prev = _case()
    T, B = actions.shape
    g = torch.Generator().manual_seed(2)
    state0 = policy.initial_state(B)
    state0 = RecurrentState(
        torch.randn(state0.h.shape, generator=g),
        torch.randn(state0.c.shape, generator=g),
        torch.softmax(torch.randn(state0.prev_action_probs.shape, generator=g), -1),
    )
    with torch.no_grad():
        logp, ent, val = policy.evaluate_actions(obs, state0, starts, actions, prev)
        logits, values, last = policy.forward_sequence(obs, state0, starts, prev)
        # One step at a time through the public forward (as rollouts act).
        state, step_logits, step_values = state0, [], []
        for t in range(T):
            lt, vt, state = policy({k: v[t] for k, v in obs.items()}, state, starts[t], prev[t])
            step_logits.append(lt)
            step_values.append(vt)
        step_logits, step_values = torch.stack(step_logits), torch.stack(step_values)
        # The reference loop on the same LSTM inputs.
        feats = policy.encode({k: v.reshape(T * B, *v.shape[2:]) for k, v in obs.items()})
        ref_logits, ref_values, ref_last = _reference_unroll(
            policy.head, feats.view(T, B, -1), state0, starts, prev
        )
    dist = torch.distributions.Categorical(logits=step_logits)
    for expected_logits, expected_values in ((step_logits, step_values), (ref_logits, ref_values)):
        d = torch.distributions.Categorical(logits=expected_logits)
        torch.testing.assert_close(logp, d.log_prob(actions), **TOL)
        torch.testing.assert_close(ent, d.entropy(), **TOL)
        torch.testing.assert_close(val, expected_values, **TOL)
    torch.testing.assert_close(logits, step_logits, **TOL)
    torch.testing.assert_close(values, step_values, **TOL)
    for a, b, c in zip(last, state, ref_last, strict=True):
        torch.testing.assert_close(a, b, **TOL)
        torch.testing.assert_close(a, c, **TOL)
    assert torch.isfinite(dist.entropy()).all()


@pytest.mark.parametrize("mode", ["probs", "onehot"])
def test_fast_sequence_gradients_equal_the_reference_loop(mode):
    policy = _policy(mode, 2).train()
    for m in policy.modules():  # no dropout or mask: both passes must see the same network
        if hasattr(m, "p"):
            m.p = 0.0
    obs, starts, actions, prev = _case(T=7, B=4)
    T, B = actions.shape
    feats = policy.encode({k: v.reshape(T * B, *v.shape[2:]) for k, v in obs.items()}).detach()
    feats = feats.view(T, B, -1)
    state0 = policy.initial_state(B)
    grads = []
    for unroll in (policy.head.unroll, lambda *a: _reference_unroll(policy.head, *a)):
        policy.zero_grad()
        logits, values, _ = unroll(feats, state0, starts, prev)
        (torch.log_softmax(logits, -1)[..., 0].sum() + values.pow(2).sum()).backward()
        grads.append([p.grad.clone() for p in policy.head.parameters() if p.grad is not None])
    for a, b in zip(*grads, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("mask_stage", ["tokens", "features"])
def test_precomputed_frozen_cnn_maps_give_the_same_numbers(mask_stage):
    """A frozen CNN's map stored by the rollout (``precompute``) instead of rgb: the PPO
    sequence evaluation is unchanged, Random Mask included (same torch seed)."""
    space = observation_space(32)
    policy = _policy("probs", 1, freeze_backbone=True, mask_stage=mask_stage)
    policy.train()
    T, B = 6, 3
    obs = random_obs(space, (T, B), seed=4)
    starts = np.zeros((T, B), bool)
    starts[0] = starts[3, 1] = True
    actions = torch.randint(0, 6, (T, B))
    pre = policy.precompute(obs)
    shapes = policy.precomputed_shapes(
        {k: (tuple(s.shape), torch.float32) for k, s in space.spaces.items()}
    )
    assert "rgb" not in pre and "rgb" not in shapes
    assert tuple(pre["rgb_features"].shape[2:]) == shapes["rgb_features"][0]
    state = policy.initial_state(B)
    torch.manual_seed(1)
    ref = policy.evaluate_actions(obs, state, starts, actions)
    torch.manual_seed(1)
    got = policy.evaluate_actions(pre, state, starts, actions)
    for a, b in zip(ref, got, strict=True):
        assert torch.equal(a, b)  # the same operations on the same numbers
    # One step (act) on a precomputed batch matches too; a trainable CNN precomputes nothing.
    policy.eval()
    one = {k: v[0] for k, v in obs.items()}
    r1 = policy.act(one, state, starts[0], deterministic=True)
    r2 = policy.act(policy.precompute(one), state, starts[0], deterministic=True)
    assert torch.equal(r1.value, r2.value) and torch.equal(r1.action, r2.action)
    trainable = _policy("probs", 1)
    assert set(trainable.precompute(obs)) == set(obs)
