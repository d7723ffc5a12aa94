"""Scene names, splits and layouts (pure numpy, no MuJoCo)."""

from __future__ import annotations

import pytest

from mjnav import scenes
from mjnav.catalog import KINDS, MIN_TARGETS, TARGETS_BY_KIND
from mjnav.layout import ROOM_SIZES, parse_name, plan, targets_present, unfindable


def test_split_sizes_and_names():
    assert len(scenes.names()) == 120
    sizes = {s: len(scenes.names(s)) for s in ("train", "val", "test")}
    assert sizes == {"train": 80, "val": 20, "test": 20}
    assert set(scenes.names("train")) | set(scenes.names("val")) | set(scenes.names("test")) == set(
        scenes.names()
    )
    assert scenes.names("val", "kitchen") == [f"kitchen_{i}" for i in range(21, 26)]
    assert scenes.split_of("bathroom_26") == "test"
    for kind in KINDS:
        assert len(scenes.names(kind=kind)) == 30


@pytest.mark.parametrize(
    "bad", ["kitchen_1", "kitchen_31", "garage_01", "kitchen_00", "", "kitchen"]
)
def test_bad_names_raise(bad):
    with pytest.raises(ValueError, match="scene"):
        parse_name(bad)


def test_bad_split_and_kind_raise():
    with pytest.raises(ValueError, match="valid splits"):
        scenes.names("training")
    with pytest.raises(ValueError, match="valid kinds"):
        scenes.names(kind="garage")


@pytest.mark.parametrize("name", scenes.names())
def test_layout_targets_and_size(name):
    layout = plan(name)
    kind, _ = parse_name(name)
    present = targets_present(layout)
    assert set(present) <= set(TARGETS_BY_KIND[kind])
    assert len(present) >= MIN_TARGETS[kind]
    if kind == "bathroom":
        assert set(present) == set(TARGETS_BY_KIND["bathroom"])
    lo, hi = ROOM_SIZES[kind]
    assert all(lo - 1e-9 <= s <= hi + 1e-9 for s in layout.size)
    # Instances are named {Category}_{n}, numbered from 0 without gaps.
    for cat in present:
        insts = sorted(p.name for p in layout.placements if p.category == cat)
        assert insts == sorted(f"{cat}_{i}" for i in range(len(insts)))


def test_layout_is_deterministic_and_varied():
    assert plan("kitchen_05") == plan("kitchen_05")
    assert plan("kitchen_05") != plan("kitchen_05", attempt=7)
    sizes = {plan(n).size for n in scenes.names(kind="kitchen")}
    assert len(sizes) > 20
    styles = {plan(n).style.wall_rgb for n in scenes.names()}
    assert len(styles) >= 4
    assert any(plan(n).cut is not None for n in scenes.names())  # some L-shaped rooms


@pytest.mark.parametrize("name", scenes.names()[::11])
def test_chosen_layouts_pass_the_planning_check(name):
    assert unfindable(plan(name)) == []


def test_floor_furniture_does_not_overlap():
    for name in scenes.names()[::7]:
        layout = plan(name)
        # Chairs are tucked under their desk or table on purpose; everything else stands apart.
        floor = [
            p for p in layout.placements if p.pos[2] == 0.0 and p.prefab not in ("door", "Chair")
        ]
        for i, a in enumerate(floor):
            fa = a.footprint()
            assert layout.inside(*a.pos[:2]), (name, a.name)
            for b in floor[i + 1 :]:
                fb = b.footprint()
                overlap_x = min(fa[2], fb[2]) - max(fa[0], fb[0])
                overlap_y = min(fa[3], fb[3]) - max(fa[1], fb[1])
                assert min(overlap_x, overlap_y) < 0.02, (name, a.name, b.name)
