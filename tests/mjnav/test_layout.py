"""Layouts (pure numpy, no MuJoCo)."""

from __future__ import annotations

import pytest

from mjnav.catalog import MIN_TARGETS, TARGETS_BY_KIND, parse_name, scene_names
from mjnav.layout import ROOM_SIZES, plan, targets_present, unfindable


@pytest.mark.parametrize("name", scene_names())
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
    sizes = {plan(n).size for n in scene_names(kind="kitchen")}
    assert len(sizes) > 20
    styles = {plan(n).style.wall_rgb for n in scene_names()}
    assert len(styles) >= 4
    assert any(plan(n).cut is not None for n in scene_names())  # some L-shaped rooms


@pytest.mark.parametrize("name", scene_names()[::11])
def test_chosen_layouts_pass_the_planning_check(name):
    assert unfindable(plan(name)) == []


def test_floor_furniture_does_not_overlap():
    for name in scene_names()[::7]:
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
