"""The shipped val and test episode lists."""

from __future__ import annotations

import collections
import json

import pytest

from mjnav import episodes
from mjnav.catalog import KINDS, parse_name, scene_names
from mjnav.layout import plan, targets_present


@pytest.mark.parametrize("split", ["val", "test"])
def test_lists_have_250_episodes_per_kind_over_the_splits_scenes(split):
    eps = episodes.load(split)
    assert len(eps) == 1000
    per_kind = collections.Counter(parse_name(e.scene)[0] for e in eps)
    assert per_kind == dict.fromkeys(KINDS, 250)
    assert {e.scene for e in eps} == set(scene_names(split))
    assert len({e.episode_id for e in eps}) == 1000
    present = {name: targets_present(plan(name)) for name in scene_names(split)}
    for e in eps:
        assert e.target in present[e.scene]
        assert e.optimal_length >= 2  # at least one action and DONE: starts never see the target
        assert e.start_pose[2] % 45 == 0 and e.start_pose[3] == 0


def test_lists_are_regenerated_exactly_from_the_seed():
    shipped = [e for e in episodes.load("test") if e.scene == "bedroom_28"][:3]
    again = episodes.generate("test", scenes=["bedroom_28"], indices=range(3))
    assert again == shipped


def _recomputed_lengths(eps):
    """Each episode's optimal length from the current A* (actions to success plus DONE)."""
    from mjnav.catalog import CATEGORY_INDEX
    from mjnav.env import ObjectNavEnv
    from mjnav.rules import LatticePose

    scenes = sorted({e.scene for e in eps})
    env = ObjectNavEnv(scenes=scenes, observations=("target",), compute_optimal_length=False)
    try:
        out = {}
        for e in sorted(eps, key=lambda e: e.scene):
            env.reset(options=e.reset_options())
            path = env.unwrapped._world.nav.shortest_path(
                LatticePose.at(*e.start_pose), CATEGORY_INDEX[e.target]
            )
            out[e.episode_id] = -1 if path is None else len(path) + 1
        return out
    finally:
        env.close()


@pytest.mark.parametrize("split", ["val", "test"])
def test_shipped_optimal_lengths_are_todays_for_a_sample(split):
    """Every 25th episode (and the four test episodes whose lengths were stale until 2026-12-22:
    the list dated from before later scene fixes) has the optimal length that A* finds today.
    ``-m slow`` checks all 2 000."""
    eps = episodes.load(split)
    stale = {"test/bathroom_28/10", "test/bathroom_29/13", "test/bathroom_29/30"}
    sample = [e for i, e in enumerate(eps) if i % 25 == 0 or e.episode_id in stale]
    got = _recomputed_lengths(sample)
    assert {e.episode_id: e.optimal_length for e in sample} == got


@pytest.mark.slow
@pytest.mark.parametrize("split", ["val", "test"])
def test_shipped_optimal_lengths_are_todays(split):
    eps = episodes.load(split)
    assert {e.episode_id: e.optimal_length for e in eps} == _recomputed_lengths(eps)


def test_train_has_no_fixed_list():
    with pytest.raises(ValueError, match="sampled"):
        episodes.load("train")


def test_save_is_atomic_and_round_trips(tmp_path, monkeypatch):
    from mjnav.episodes import lists

    eps = episodes.load("val")[:5]
    path = episodes.save("val", eps, tmp_path / "x.json")
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]  # no temp file left behind
    assert len(json.loads(path.read_text())["episodes"]) == 5
    # Read back through load(): the same episodes, field for field (tuples restored).
    monkeypatch.setattr(lists, "path_for", lambda split: path)
    back = episodes.load("val")
    assert back == eps
    assert all(isinstance(e.start_pose, tuple) for e in back)


def test_run_episode_reports_info_success_and_calls_back():
    import gymnasium as gym

    import mjnav

    ep = episodes.load("val")[0]
    env = gym.make(mjnav.ENV_ID, scenes=ep.scene, observations=("target",), render_size=32)
    agent = episodes.ShortestPathAgent(env)
    seen: list[tuple] = []
    rec = episodes.run_episode(
        env,
        agent,
        options=ep.reset_options(),
        on_reset=lambda obs, info: seen.append(("reset", info["episode_length"])),
        on_step=lambda obs, a, r, term, trunc, info: seen.append((int(a), r, term)),
    )
    assert rec["success"] and rec["optimal_length"] == ep.optimal_length
    assert rec["episode_length"] == ep.optimal_length == len(seen) - 1
    assert seen[0] == ("reset", 0) and seen[-1] == (int(mjnav.Action.DONE), 5.0, True)
    assert rec["return"] == pytest.approx(5.0 - 0.001 * (len(seen) - 2))
    # max_steps stops early; run_episodes keeps the list's order, ids and optimal lengths.
    short = episodes.run_episode(env, agent, options=ep.reset_options(), max_steps=1)
    assert short["episode_length"] == 1
    eps = [ep, episodes.load("val")[1]]
    recs = episodes.run_episodes(env, episodes.RandomAgent(seed=0), eps)
    assert [r["episode_id"] for r in recs] == [e.episode_id for e in eps]
    assert list(recs[0]) == [
        "episode_id",
        "scene",
        "target",
        "success",
        "episode_length",
        "optimal_length",
        "distance_to_success",
        "return",
    ]
    env.close()


@pytest.mark.parametrize("house_set", ["houses:val", "houses:test"])
def test_house_lists_hold_5_episodes_a_house_index_major(house_set):
    """1000 episodes over the set's 200 houses, every house's episode 0 first, then 1, ...: the
    first N of the list (``mjnav eval --episodes N``) visit N different houses."""
    from mjnav.catalog import house_names

    eps = episodes.load(house_set)
    names = house_names(house_set.partition(":")[2])
    assert len(eps) == 1000 and len({e.episode_id for e in eps}) == 1000
    for k, e in enumerate(eps):
        assert e.scene == names[k % 200] and e.episode_id == f"{house_set}/{e.scene}/{k // 200}"
        assert e.optimal_length >= 2 and e.start_pose[2] % 45 == 0 and e.start_pose[3] == 0
    from mjnav.episodes.scoring import episode_list

    assert len({e.scene for e in episode_list(house_set, 40)}) == 40


def test_house_lists_are_regenerated_exactly_from_the_seed():
    shipped = [e for e in episodes.load("houses:val") if e.scene in ("house_p0", "house_p1")]
    again = episodes.generate_houses("houses:val", houses=["house_p0", "house_p1"])
    assert again == shipped


def test_a_list_naming_a_house_outside_the_fixed_sets_is_refused(tmp_path):
    from mjnav.fileio import BadFileError

    eps = episodes.load("houses:test")[:2]
    bad = [eps[0], episodes.Episode(**{**eps[1].__dict__, "scene": "house_p5000"})]
    path = episodes.save("houses:test", bad, tmp_path / "list.json")
    from mjnav.episodes.lists import read

    with pytest.raises(BadFileError, match="house_p5000"):
        read(path)


def test_scene_shares_split_a_list_by_whole_scenes_and_evenly():
    from mjnav.catalog import kind_of
    from mjnav.episodes.runner import scene_shares
    from mjnav.rules import DEFAULT_MAX_STEPS

    eps = episodes.load("val")
    for workers in (1, 2, 3, 7, 40):
        shares = scene_shares(eps, workers)
        assert sorted(i for s in shares for i in s) == list(range(len(eps)))  # each once
        assert len(shares) == min(workers, 20)  # 20 val scenes: no empty share
        scenes = [{eps[i].scene for i in s} for s in shares]
        assert all(not (a & b) for k, a in enumerate(scenes) for b in scenes[k + 1 :])
        # balanced by step limits: within one scene's weight (50 living-room episodes of 200)
        loads = [sum(DEFAULT_MAX_STEPS[kind_of(eps[i].scene)] for i in s) for s in shares]
        assert max(loads) - min(loads) <= 50 * 200
        assert scene_shares(eps, workers) == shares  # the list and the count decide
