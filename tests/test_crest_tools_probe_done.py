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
