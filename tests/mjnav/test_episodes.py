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
