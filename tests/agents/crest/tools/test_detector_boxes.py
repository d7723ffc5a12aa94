"""The box variants of ``agents.crest.tools.detector_boxes``."""

import numpy as np
import pytest
import torch

from agents.crest.perception.detector import rows_from_logits
from agents.crest.tools.detector_boxes import region, rows


def test_largest_is_the_detectors_own_rows():
    logits = torch.randn(3, 23, 16, 16) * 3
    logits[:, -1] += 2.0  # mostly background, as in real frames
    mine = rows(logits, "largest")
    theirs, _ = rows_from_logits(logits)
    np.testing.assert_allclose(mine, theirs, atol=1e-5)


def test_gaps_merge_a_split_instance_and_union_takes_every_pixel():
    mask = np.zeros((12, 12), bool)
    mask[1:4, 2:6] = True  # a lamp's shade, 12 pixels
    mask[5:11, 3] = True  # its pole, one pixel apart: 6 pixels
    mask[10, 10] = True  # something far away
    assert region(mask, "largest").sum() == 12
    assert region(mask, "gap1").sum() == 18  # shade and pole, not the far pixel
    assert region(mask, "gap1")[10, 10] == np.False_
    assert region(mask, "union").sum() == 19
    wide = np.zeros((5, 12), bool)
    wide[2, 0:3] = wide[2, 6:9] = True  # two pieces 3 pixels apart
    assert region(wide, "gap1").sum() == 3  # dilated by 1: merges gaps of up to 2 pixels
    assert region(wide, "gap2").sum() == 6  # dilated by 2: up to 4
    with pytest.raises(ValueError, match="mode must be one of"):
        region(mask, "gap")
