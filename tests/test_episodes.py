"""The shipped val and test episode lists."""

from __future__ import annotations

import collections
import json

import pytest

from mjnav import episodes, scenes
from mjnav.catalog import KINDS
from mjnav.layout import parse_name, plan, targets_present


@pytest.mark.parametrize("split", ["val", "test"])
def test_lists_have_250_episodes_per_kind_over_the_splits_scenes(split):
    eps = episodes.load(split)
    assert len(eps) == 1000
    per_kind = collections.Counter(parse_name(e.scene)[0] for e in eps)
    assert per_kind == dict.fromkeys(KINDS, 250)
    assert {e.scene for e in eps} == set(scenes.names(split))
    assert len({e.episode_id for e in eps}) == 1000
    present = {name: targets_present(plan(name)) for name in scenes.names(split)}
    for e in eps:
        assert e.target in present[e.scene]
        assert e.optimal_length >= 2  # at least one action and DONE: starts never see the target
        assert e.start_pose[2] % 45 == 0 and e.start_pose[3] == 0


def test_lists_are_regenerated_exactly_from_the_seed():
    shipped = [e for e in episodes.load("test") if e.scene == "bedroom_28"][:3]
    again = episodes.generate("test", scenes=["bedroom_28"], indices=range(3))
    assert again == shipped


def test_train_has_no_fixed_list():
    with pytest.raises(ValueError, match="sampled"):
        episodes.load("train")


def test_save_is_atomic_and_round_trips(tmp_path):
    eps = episodes.load("val")[:5]
    path = episodes.save("val", eps, tmp_path / "x.json")
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]  # no temp file left behind
    assert len(json.loads(path.read_text())["episodes"]) == 5
