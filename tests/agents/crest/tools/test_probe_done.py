"""The supervised DONE probe's ROC AUC against a brute-force pair count."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from agents.crest.tools.probe_done import roc_auc


def _brute_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    pos, neg = scores[labels], scores[~labels]
    wins = sum(1.0 if p > n else 0.5 if p == n else 0.0 for p, n in itertools.product(pos, neg))
    return wins / (len(pos) * len(neg))


def test_roc_auc_matches_pair_counting_with_ties():
    rng = np.random.default_rng(0)
    scores = rng.integers(0, 5, size=60).astype(float)  # many ties
    labels = rng.random(60) < 0.3
    assert roc_auc(scores, labels) == pytest.approx(_brute_auc(scores, labels))
    assert roc_auc(np.arange(4.0), np.array([0, 0, 1, 1], bool)) == 1.0
    assert roc_auc(-np.arange(4.0), np.array([0, 0, 1, 1], bool)) == 0.0


def test_roc_auc_needs_both_classes():
    with pytest.raises(ValueError, match="both positive and negative"):
        roc_auc(np.ones(3), np.ones(3, bool))


def test_collected_labels_are_what_done_would_give(monkeypatch):
    """Each state's label is the outcome of DONE at that state: replayed in a second env from
    the recorded scene, target and pose, DONE succeeds exactly on the positive labels."""
    import gymnasium as gym

    from agents.crest.rl import envs
    from agents.crest.tools import probe_done
    from mjnav import ENV_ID, Action

    states: list[tuple] = []  # (scene, target, pose) of every state collect() could label

    class Recorder(gym.Wrapper):
        def reset(self, **kw):
            out = self.env.reset(**kw)
            states.append((out[1]["scene"], out[1]["target_name"], out[1]["pose"]))
            return out

        def step(self, action):
            out = self.env.step(action)
            if not (out[2] or out[3]):  # a terminal state is reset at once, never labelled
                states.append((out[4]["scene"], out[4]["target_name"], out[4]["pose"]))
            return out

    real = envs.make_eval_env
    monkeypatch.setattr(probe_done, "make_eval_env", lambda *a, **k: Recorder(real(*a, **k)))
    data = probe_done.collect(120, seed=4, render_size=16, scenes="bathroom_07")
    replay = gym.make(ENV_ID, scenes="bathroom_07", render_size=16, observations=("target",),
                      compute_optimal_length=False)  # fmt: skip
    outcomes = []
    for scene, target, pose in states[: len(data["label"])]:
        replay.reset(options={"scene": scene, "target": target, "start_pose": pose})
        outcomes.append(bool(replay.step(Action.DONE)[-1]["success"]))
    assert data["label"].any() and not data["label"].all(), "need both classes to mean anything"
    np.testing.assert_array_equal(data["label"], np.array(outcomes))
