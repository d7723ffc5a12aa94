"""Houses: planned from their names like rooms, joined by doorways, playable end to end."""

from __future__ import annotations

import gymnasium as gym
import pytest

from mjnav import ENV_ID
from mjnav.catalog import (
    HOUSE,
    HOUSE_STREAM_SEEDS,
    MIN_TARGETS,
    kind_of,
    procedural_name,
    resolve_scenes,
    stream_kinds,
)
from mjnav.episodes.oracle import ShortestPathAgent
from mjnav.layout import plan, problems, targets_present
from mjnav.layout.houses import DOORWAY_WIDTH, HOUSE_ROOMS, house_problems
from mjnav.layout.types import grow, overlap
from mjnav.rules import DEFAULT_MAX_STEPS, Action

SEEDS = range(12)


def test_house_names_and_stream():
    assert procedural_name(HOUSE, 42) == "house_p42"
    assert kind_of("house_p42") == HOUSE
    assert resolve_scenes("house_p42") == ("house_p42",)
    assert stream_kinds("houses") == (HOUSE,)
    with pytest.raises(ValueError, match="house_p"):
        kind_of("house_42")
    assert DEFAULT_MAX_STEPS[HOUSE] == 500
    val, test = resolve_scenes("houses:val"), resolve_scenes("houses:test")
    assert len(val) == len(test) == 200 and not set(val) & set(test)
    assert val[0] == "house_p0" and test[0] == "house_p200"
    with pytest.raises(ValueError, match="valid"):
        resolve_scenes("houses:train")


def test_the_stream_never_draws_a_fixed_house():
    """The stream's seeds start above the fixed sets' (as the room stream's names never meet
    the catalogue's)."""
    env = gym.make(ENV_ID, scenes="houses", render_size=16, observations=("target",))
    try:
        fixed = set(resolve_scenes("houses:val")) | set(resolve_scenes("houses:test"))
        for seed in range(3):
            _, info = env.reset(seed=seed)
            assert info["scene"] not in fixed
            assert int(info["scene"].rpartition("_p")[2]) >= HOUSE_STREAM_SEEDS.start
    finally:
        env.close()


@pytest.mark.parametrize("seed", SEEDS)
def test_house_layout_passes_the_checks_and_joins_its_rooms(seed):
    layout = plan(procedural_name(HOUSE, seed))
    assert layout.kind == HOUSE and problems(layout) == []
    assert HOUSE_ROOMS[0] <= len(layout.rooms) <= HOUSE_ROOMS[1]
    assert {"kitchen", "living_room"} <= {r.kind for r in layout.rooms}
    assert len(targets_present(layout)) >= MIN_TARGETS[HOUSE]
    names = [p.name for p in layout.placements]
    assert len(names) == len(set(names)), "instance names must be unique in a house"
    w, d = layout.size
    for p in layout.placements:
        x0, y0, x1, y1 = p.footprint()
        assert x0 >= -1e-6 and x1 <= w + 1e-6 and y0 >= -1e-6 and y1 <= d + 1e-6, p.name
        # Nothing stands in a doorway (small objects on surfaces stand on what is placed).
        if p.pos[2] == 0.0:
            for door in layout.doorways:
                assert not overlap(grow(p.footprint(), -0.005), door), (p.name, door)
    for x0, y0, x1, y1 in layout.doorways:
        assert max(x1 - x0, y1 - y0) == pytest.approx(DOORWAY_WIDTH)


def test_a_house_without_its_doorways_is_refused():
    layout = plan(procedural_name(HOUSE, 2))
    assert len(layout.rooms) > 2
    cut = type(layout)(**{**layout.__dict__, "doorways": layout.doorways[:1]})
    assert house_problems(cut) and "parts" in house_problems(cut)[0]


def test_the_same_name_gives_the_same_house():
    a, b = plan("house_p7"), plan("house_p7")
    assert a == b
    assert plan("house_p8") != a


def test_houses_stream_plays_end_to_end_with_the_oracle():
    """A stream house resets, keeps the 500-step limit, and the oracle's path is the optimal
    length it reports, ending in success."""
    env = gym.make(ENV_ID, scenes="houses", render_size=16, observations=("rgb", "target"))
    try:
        agent = ShortestPathAgent(env)
        obs, info = env.reset(seed=3)
        assert kind_of(info["scene"]) == HOUSE
        agent.reset()
        steps, done = 0, False
        while not done:
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            steps += 1
            done = term or trunc
        assert info["success"] and steps == info["optimal_length"]
        # The step limit: 500 actions that never end an episode, then truncation.
        env.reset(seed=4)
        for k in range(1, 501):
            _, _, term, trunc, _ = env.step(int(Action.ROTATE_LEFT))
            assert not term and trunc == (k == 500), k
    finally:
        env.close()


def test_the_oracle_scores_one_on_the_house_test_list():
    """``mjnav eval --split houses:test``: the first episodes of the shipped list, replayed at
    the houses' own step limit; the oracle's paths have the list's optimal lengths (SPL 1)."""
    from mjnav.episodes.scoring import evaluate_reference

    row = evaluate_reference("oracle", split="houses:test", episodes=2)
    assert row["episodes"] == 2 and row["success"] == 1.0 and row["spl"] == 1.0
    assert {r["scene"] for r in row["records"]} == {"house_p200", "house_p201"}
