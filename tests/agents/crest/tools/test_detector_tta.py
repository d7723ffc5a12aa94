"""The inference-time variants of ``agents.crest.tools.detector_tta``."""

import numpy as np
import torch
from crest_helpers import random_detector as _detector

from agents.crest.perception.detector import rows_from_logits
from agents.crest.tools.detector_tta import logits, pick


def _frames(n: int = 3) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 256, (n, 32, 32, 3), dtype=np.uint8)


def test_no_flip_no_bias_is_the_detector_itself():
    det, rgb = _detector(), _frames()
    mine = logits(det, rgb, flip=False, bias=0.0)
    np.testing.assert_array_equal(mine.numpy(), det._forward(rgb)[0].numpy())
    np.testing.assert_array_equal(rows_from_logits(mine)[0], det(rgb))


def test_flip_is_mirror_symmetric_and_differs_from_one_pass():
    det, rgb = _detector(), _frames()
    both = logits(det, rgb, flip=True, bias=0.0)
    mirrored = logits(det, rgb[:, :, ::-1].copy(), flip=True, bias=0.0)
    np.testing.assert_allclose(mirrored.flip(-1).numpy(), both.numpy(), atol=1e-5)
    assert not torch.allclose(both, logits(det, rgb, flip=False, bias=0.0), atol=1e-4)


def test_the_bias_lowers_only_the_background():
    det, rgb = _detector(), _frames()
    plain = logits(det, rgb, flip=False, bias=0.0)
    biased = logits(det, rgb, flip=False, bias=1.5)
    np.testing.assert_allclose((plain - biased)[:, -1].numpy(), 1.5, rtol=1e-6)
    np.testing.assert_array_equal(plain[:, :-1].numpy(), biased[:, :-1].numpy())
    huge = logits(det, rgb, flip=False, bias=1e4)
    assert (huge.argmax(1) != huge.shape[1] - 1).all()  # no pixel stays background


def test_pick_takes_the_best_recall_within_the_false_detection_budget():
    row = lambda m, r, f: {"map50": m, "recall_at_success": r, "false_detection_rate": f}  # noqa: E731
    scores = {
        (False, 0.0): row(0.39, 0.939, 0.018),
        (False, 1.0): row(0.40, 0.951, 0.029),  # best recall, over the budget
        (True, 0.5): row(0.40, 0.943, 0.016),
        (True, 1.0): row(0.41, 0.943, 0.0195),  # same recall, higher mAP
    }
    assert pick(scores) == (True, 1.0)
    assert pick({(True, 1.0): row(0.5, 0.99, 0.05)}) == (False, 0.0)
