"""The policy interface: shapes, recurrent resets, sequence evaluation, every variant."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from crest_helpers import action_space, cut_state_embedding, observation_space, random_obs

from agents.crest import VARIANTS, RecurrentState, make_policy

LIGHT = {"backbone": "light"}


def _light(variant: str, size: int = 64, **kw):
    torch.manual_seed(0)
    return make_policy(variant, observation_space(size), action_space(), **{**LIGHT, **kw})


def _fwd_bwd(policy, size: int, batch: int = 2):
    obs = random_obs(observation_space(size), (batch,))
    logits, value, state = policy(obs, policy.initial_state(batch))
    assert logits.shape == (batch, 6) and value.shape == (batch,)
    assert torch.isfinite(logits).all() and torch.isfinite(value).all()
    (logits.logsumexp(-1).sum() + value.sum()).backward()
    grads = [p.grad for p in policy.encoder.parameters() if p.requires_grad]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert any(g.abs().sum() > 0 for g in grads)
    return state


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_builds_runs_and_backpropagates(variant):
    policy = _light(variant, num_layers=1) if variant != "crest-8layer" else _light(variant)
    policy.train()
    state = _fwd_bwd(policy, 64, batch=3)
    assert state.batch_size == 3
    res = policy.act(random_obs(observation_space(64), (3,)), state)
    assert res.action.shape == (3,) and res.action.dtype == torch.int64
    assert ((res.action >= 0) & (res.action < 6)).all()
    # The inputs reach the actions: another target changes every variant's logits; other
    # detections change all but SAVN's, which reads the image and the target only.
    policy.eval()
    obs = random_obs(observation_space(64), (3,))
    st = policy.initial_state(3)
    with torch.no_grad():
        logits = policy(obs, st)[0]
        other_target = policy({**obs, "target": (obs["target"] + 1) % 22}, st)[0]
        no_detections = policy({**obs, "detections": obs["detections"] * 0}, st)[0]
    assert not torch.equal(logits, other_target)
    assert torch.equal(logits, no_detections) == (variant == "savn")


def test_crest_resnet18_at_224_has_vtnet_shapes():
    torch.manual_seed(0)
    policy = make_policy("crest", observation_space(224), action_space())
    assert policy.encoder.global_feature.grid == (7, 7)
    assert policy.encoder.num_tokens == 49
    assert policy.head.lstm.input_size == 49 * 64 + 64  # VTNet's 3200
    assert policy.head.lstm.hidden_size == 512
    policy.train()
    _fwd_bwd(policy, 224, batch=2)


@pytest.mark.parametrize(("backbone", "tokens"), [("resnet18", 16), ("light", 64)])
def test_crest_at_128(backbone, tokens):
    torch.manual_seed(0)
    policy = make_policy(
        "crest", observation_space(128), action_space(), backbone=backbone, num_layers=2
    )
    assert policy.encoder.num_tokens == tokens
    policy.train()
    _fwd_bwd(policy, 128, batch=2)


def test_state_resets_where_episode_starts():
    policy = _light("crest", num_layers=1).eval()
    space = observation_space(64)
    obs1, obs2 = random_obs(space, (2,), seed=1), random_obs(space, (2,), seed=2)
    _, _, s1 = policy(obs1, policy.initial_state(2))
    assert s1.h.abs().sum() > 0 and s1.prev_action_probs.sum() > 0
    logits, value, s2 = policy(obs2, s1, episode_start=np.array([True, False]))
    fresh_logits, fresh_value, fresh_state = policy(obs2, policy.initial_state(2))
    torch.testing.assert_close(logits[0], fresh_logits[0])
    torch.testing.assert_close(value[0], fresh_value[0])
    torch.testing.assert_close(s2.h[:, 0], fresh_state.h[:, 0])
    assert not torch.allclose(logits[1], fresh_logits[1])
    # Without a reset the second env keeps its memory: same as continuing from s1.
    cont_logits, _, _ = policy(obs2, s1)
    torch.testing.assert_close(logits[1], cont_logits[1])


def test_reset_where_zeroes_only_flagged_envs():
    state = RecurrentState(torch.ones(2, 3, 4), torch.ones(2, 3, 4), torch.ones(3, 6))
    out = state.reset_where(torch.tensor([False, True, False]))
    assert out.h[:, 1].abs().sum() == 0 and out.prev_action_probs[1].sum() == 0
    assert out.h[:, 0].min() == 1 and out.c[:, 2].min() == 1
    both = RecurrentState.cat([state.select([0]), out.select(slice(1, 3))])
    assert both.batch_size == 3
    torch.testing.assert_close(both.h, out.h)


@pytest.mark.parametrize("variant", ["crest", "savn"])
def test_sequence_evaluation_equals_stepping(variant):
    policy = _light(variant, num_layers=1).eval()
    T, B = 5, 2
    obs = random_obs(observation_space(64), (T, B), seed=3)
    starts = np.zeros((T, B), bool)
    starts[0] = True
    starts[3, 1] = True  # env 1 begins a new episode at t=3
    state0 = policy.initial_state(B)
    logits, values, last = policy.forward_sequence(obs, state0, starts)
    assert logits.shape == (T, B, 6) and values.shape == (T, B)
    state = state0
    for t in range(T):
        step = {k: v[t] for k, v in obs.items()}
        lt, vt, state = policy(step, state, starts[t])
        torch.testing.assert_close(logits[t], lt, rtol=1e-4, atol=1e-5)
        torch.testing.assert_close(values[t], vt, rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(last.h, state.h, rtol=1e-4, atol=1e-5)
    # evaluate_actions agrees with the sequence's logits (the PPO ratio's denominator).
    actions = torch.randint(0, 6, (T, B))
    logp, ent, val = policy.evaluate_actions(obs, state0, starts, actions)
    expected = torch.log_softmax(logits, -1).gather(-1, actions[..., None])[..., 0]
    torch.testing.assert_close(logp, expected)
    assert ent.shape == (T, B) and (ent > 0).all()
    torch.testing.assert_close(val, values)


def test_sequence_backward_reaches_the_first_step():
    policy = _light("crest", num_layers=1).train()
    obs = random_obs(observation_space(64), (3, 2))
    obs["rgb"] = torch.as_tensor(obs["rgb"])
    state0 = policy.initial_state(2)
    h0 = state0.h.clone().requires_grad_()
    _, values, _ = policy.forward_sequence(obs, state0._replace(h=h0), None)
    values[-1].sum().backward()
    assert h0.grad is not None and h0.grad.abs().sum() > 0


def test_act_deterministic_is_argmax_and_log_prob_matches():
    policy = _light("crest", num_layers=1).eval()
    obs = random_obs(observation_space(64), (4,))
    state = policy.initial_state(4)
    logits, value, _ = policy(obs, state)
    res = policy.act(obs, state, deterministic=True)
    assert torch.equal(res.action, logits.argmax(-1))
    torch.testing.assert_close(
        res.log_prob, torch.log_softmax(logits, -1)[torch.arange(4), res.action]
    )
    torch.testing.assert_close(res.value, value)
    assert not res.log_prob.requires_grad


def test_onehot_previous_action_needs_and_uses_prev_action():
    policy = _light("crest", num_layers=1, prev_action_input="onehot").eval()
    obs = random_obs(observation_space(64), (2,))
    state = policy.initial_state(2)
    with pytest.raises(ValueError, match="prev_action"):
        policy(obs, state)
    a, _, _ = policy(obs, state, prev_action=np.array([0, 0]))
    b, _, _ = policy(obs, state, prev_action=np.array([3, 3]))
    assert not torch.allclose(a, b)
    # At an episode start the previous action is ignored.
    c, _, _ = policy(obs, state, episode_start=np.array([True, True]), prev_action=np.array([3, 3]))
    d, _, _ = policy(obs, state, episode_start=np.array([True, True]), prev_action=np.array([0, 0]))
    torch.testing.assert_close(c, d)


def test_bad_inputs_raise_clear_errors():
    policy = _light("crest", num_layers=1).eval()
    obs = random_obs(observation_space(64), (2,))
    with pytest.raises(ValueError, match="episode_start must have shape"):
        policy(obs, policy.initial_state(2), episode_start=np.array([True, False, True]))
    del obs["detections"]
    with pytest.raises(KeyError, match="detections"):
        policy(obs, policy.initial_state(2))


def test_appearance_features_plug_into_the_local_embedding():
    torch.manual_seed(0)
    space = observation_space(64, appearance_dim=8)
    policy = make_policy("crest", space, action_space(), backbone="light", num_layers=1)
    assert policy.encoder.local_feature.appearance_dim == 8
    assert "detection_features" in policy.obs_keys
    obs = random_obs(space, (2,))
    a, _, _ = policy.eval()(obs, policy.initial_state(2))
    obs["detection_features"] = obs["detection_features"] + 1.0
    b, _, _ = policy(obs, policy.initial_state(2))
    assert not torch.allclose(a, b)


def test_frozen_backbone_gets_no_gradient_and_stays_in_eval():
    policy = _light("crest", num_layers=1, freeze_backbone=True, cnn_norm="batch").train()
    backbone = policy.encoder.global_feature.backbone
    assert not backbone.training
    obs = random_obs(observation_space(64), (2,))
    _, value, _ = policy(obs, policy.initial_state(2))
    value.sum().backward()
    assert all(p.grad is None for p in backbone.parameters())
    assert policy.encoder.global_feature.conv.weight.grad is not None


@pytest.mark.parametrize("variant", ["crest", "vtnet"])
def test_target_shortcut_feeds_the_target_row_to_the_lstm(variant):
    policy = _light(variant, num_layers=1, target_shortcut=16)
    plain = _light(variant, num_layers=1)
    assert policy.head.lstm.input_size == plain.head.lstm.input_size + 16
    policy.eval()
    obs = random_obs(observation_space(64), (2,))
    obs["target"] = np.array([3, 7])
    det = np.random.default_rng(0).random((2, 22, 6)).astype(np.float32)
    obs["detections"] = det
    feats = policy.encode(obs)
    # The extra columns are the shortcut of exactly the target's row, detections[b, target[b]].
    expected = policy.target_shortcut(torch.as_tensor(det[[0, 1], [3, 7]]))
    torch.testing.assert_close(feats[:, -16:], expected)
    logits, _, _ = policy(obs, policy.initial_state(2))
    logits.logsumexp(-1).sum().backward()
    grad = policy.target_shortcut[0].weight.grad
    assert grad is not None and grad.abs().sum() > 0


def test_target_shortcut_on_savn_reads_the_detections():
    policy = _light("savn", target_shortcut=8)
    assert "detections" in policy.obs_keys
    assert "detections" not in _light("savn").obs_keys
    policy.train()
    _fwd_bwd(policy, 64)
    with pytest.raises(ValueError, match="target_shortcut must be an int >= 0"):
        _light("crest", target_shortcut=-1)


@pytest.mark.parametrize("variant", VARIANTS)
def test_visual_pathway_is_what_feeds_the_lstm_and_its_stats_see_a_dead_one(variant):
    """``visual_pathway`` of [T, B] observations equals the state part of ``encode`` of the
    flattened batch; with the embedding's last layer cut, ``pathway_stats`` reports 0 live."""
    from agents.crest.model.policy import pathway_stats

    policy = _light(variant, num_layers=1).eval()
    obs = random_obs(observation_space(64), (3, 2), seed=4)
    with torch.no_grad():
        tokens, emb = policy.visual_pathway(obs)
        flat = {k: v.reshape(6, *v.shape[2:]) for k, v in obs.items()}
        state = policy.encode(flat)[:, : emb.shape[1]]
        assert tokens.shape[0] == emb.shape[0] == 6
        assert torch.allclose(emb, state, atol=1e-6)
        live = pathway_stats(tokens, emb)
        assert 0.0 < live["live_units"] <= 1.0 and live["token_spread"] > 0.0
        if not cut_state_embedding(policy):  # savn: no state MLP, tokens go to the LSTM as is
            assert torch.equal(emb, tokens.flatten(1))
            return
        dead = pathway_stats(*policy.visual_pathway(obs))
    assert dead["live_units"] == 0.0 and dead["embedding_mean"] == 0.0
    assert dead["token_spread"] == pytest.approx(live["token_spread"])  # the encoder is intact
