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


def test_the_ceilings_group_by_the_true_instance_and_take_its_box():
    """Two touching instances labelled as one category: ``instance*`` keeps the labelled pixels
    of the one with most of them (its extent), ``instance-box*`` the whole instance's box, also
    where the label map misses part of it."""
    from agents.crest.tools.detector_boxes import ceiling_rows

    s, cat = 12, 5
    logits = torch.zeros(1, 23, s, s)
    logits[0, 22] = 5.0
    instance = np.full((1, s, s), -1, np.int16)
    instance[0, 2:6, 1:7] = 3  # 24 pixels, of which the map labels columns 2-6 (20)
    instance[0, 3:5, 7:9] = 8  # 4 pixels touching it
    logits[0, cat, 2:6, 2:7] = 10.0
    logits[0, cat, 3:5, 7:9] = 10.0
    merged = rows(logits, "largest")[0, cat]
    np.testing.assert_allclose(merged[1:5], [2 / s, 2 / s, 9 / s, 6 / s])
    seg = np.where(instance >= 0, cat, -1).astype(np.int16)
    grouped = ceiling_rows(logits, instance, seg, true_box=False)[0, cat]
    np.testing.assert_allclose(grouped[1:], [2 / s, 2 / s, 7 / s, 6 / s, 20 / s**2], rtol=1e-6)
    boxed = ceiling_rows(logits, instance, seg, true_box=True)[0, cat]
    np.testing.assert_allclose(boxed[1:5], [1 / s, 2 / s, 7 / s, 6 / s])
    assert boxed[0] > 0.99 and grouped[5] == boxed[5]  # the area: labelled pixels either way

    # The big instance is another category's: the row keeps the small one of its own.
    other = seg.copy()
    other[0][instance[0] == 3] = cat + 1
    own = ceiling_rows(logits, instance, other, true_box=True)[0, cat]
    np.testing.assert_allclose(own[1:], [7 / s, 3 / s, 9 / s, 5 / s, 4 / s**2], rtol=1e-6)
    # No instance of its own at all: every labelled pixel, as the shipped rows take them.
    none = ceiling_rows(logits, instance, np.full_like(seg, -1), true_box=True)[0, cat]
    np.testing.assert_allclose(none[1:5], merged[1:5])
