"""Procedural rooms (``kitchen_p42``) and the stream of them (``scenes="procedural"``): names,
the catalogue's checks, determinism, and what the env does with a room the checks refuse."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import mjnav
from mjnav import catalog
from mjnav import env as env_mod
from mjnav.catalog import (
    MIN_TARGETS,
    PROCEDURAL_SEEDS,
    is_procedural,
    kind_of,
    parse_procedural,
    procedural_name,
    scene_names,
    stream_kinds,
)
from mjnav.layout import plan, problems, targets_present


def test_names_and_streams():
    assert procedural_name("living_room", 42) == "living_room_p42"
    assert kind_of("living_room_p42") == "living_room" and kind_of("bedroom_07") == "bedroom"
    assert parse_procedural("living_room_p42") == ("living_room", 42)
    assert parse_procedural(f"house_p{PROCEDURAL_SEEDS - 1}") == ("house", PROCEDURAL_SEEDS - 1)
    for name in ("kitchen_p01", "kitchen_07", "attic_p3"):
        with pytest.raises(ValueError, match="not a procedural room"):
            parse_procedural(name)
    assert is_procedural("kitchen_p0") and is_procedural(f"kitchen_p{PROCEDURAL_SEEDS - 1}")
    for name in ("kitchen_p01", f"kitchen_p{PROCEDURAL_SEEDS}", "kitchen_p", "attic_p3", "p3"):
        assert not is_procedural(name)
    assert stream_kinds("procedural") == catalog.KINDS
    assert stream_kinds("procedural:bathroom") == ("bathroom",)
    assert stream_kinds("train") is None and stream_kinds(("kitchen_01",)) is None
    with pytest.raises(ValueError, match="'procedural:KIND' with KIND in"):
        stream_kinds("procedural:attic")
    with pytest.raises(ValueError, match="seed is an int in"):
        procedural_name("kitchen", -1)
    with pytest.raises(ValueError, match="valid kinds"):
        procedural_name("attic", 1)
    with pytest.raises(ValueError, match="'kitchen_p42'"):
        kind_of("kitchen_p01")
    assert catalog.resolve_scenes(["kitchen_p3", "bathroom_02"]) == ("kitchen_p3", "bathroom_02")
    with pytest.raises(ValueError, match="is a stream of procedural rooms or houses"):
        catalog.resolve_scenes("procedural")


@pytest.mark.parametrize("seed", range(8))
def test_procedural_rooms_pass_the_catalogue_checks(seed):
    name = procedural_name(catalog.KINDS[seed % 4], seed)
    layout = plan(name)
    assert problems(layout) == []
    assert len(targets_present(layout)) >= MIN_TARGETS[layout.kind]
    world = env_mod.World(name, 32)
    try:
        assert world.problems() == []  # 20 reachable points, every instance visible from one
    finally:
        world.close()


def test_a_procedural_room_is_none_of_the_catalogue_rooms_and_the_same_in_any_process():
    catalogue = {plan(n) for n in scene_names()}
    rooms = [plan(procedural_name(k, s)) for k in catalog.KINDS for s in range(5)]
    assert not catalogue & set(rooms)
    assert len(set(rooms)) == len(rooms)
    code = (
        "import hashlib; from mjnav.scenes import build; "
        "print(hashlib.sha256(build('bedroom_p77').to_xml().encode()).hexdigest())"
    )
    digests = {
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        ).stdout
        for _ in range(2)
    }
    assert len(digests) == 1


def _stream(**kw) -> gym.Env:
    return gym.make(mjnav.ENV_ID, scenes="procedural", render_size=32, **kw)


def test_the_stream_draws_a_room_per_seed_deterministically():
    env = _stream()
    try:
        obs, info = env.reset(seed=5)
        again, info2 = env.reset(seed=5)
        assert is_procedural(info["scene"]) and info["scene"] == info2["scene"]
        np.testing.assert_array_equal(obs["rgb"], again["rgb"])
        assert info["pose"] == info2["pose"] and info["target_name"] == info2["target_name"]
        assert info["optimal_length"] >= 1  # exact SPL holds in a procedural room
        rooms = {env.reset(seed=s)[1]["scene"] for s in range(6)}
        assert len(rooms) == 6
        assert len({kind_of(r) for r in rooms}) >= 2
    finally:
        env.close()


def test_rooms_are_reused_for_procedural_episodes_and_a_seed_draws_a_new_one():
    env = gym.make(
        mjnav.ENV_ID, scenes="procedural:bathroom", render_size=32, procedural_episodes=3
    )
    try:
        rooms = [env.reset(seed=0)[1]["scene"]] + [env.reset()[1]["scene"] for _ in range(5)]
        assert rooms[0] == rooms[1] == rooms[2] != rooms[3] == rooms[4] == rooms[5]
        assert all(kind_of(r) == "bathroom" for r in rooms)
        assert env.reset(seed=0)[1]["scene"] == rooms[0]
        assert env.reset(seed=1)[1]["scene"] != rooms[0]  # a seed always draws
    finally:
        env.close()
    with pytest.raises(ValueError, match="procedural_episodes must be a positive int"):
        gym.make(mjnav.ENV_ID, scenes="procedural", procedural_episodes=0)


def test_a_room_the_checks_refuse_is_replaced_in_a_stream_and_named_when_asked_for(monkeypatch):
    refused = []
    real = env_mod.World.problems

    def problems_(self):
        if len(refused) < 2:  # the first two rooms built fail
            refused.append(self.scene.name)
            return ["Sink_0 is visible from no reachable pose"]
        return real(self)

    monkeypatch.setattr(env_mod.World, "problems", problems_)
    env = _stream()
    try:
        _, info = env.reset(seed=3)
        assert len(refused) == 2 and info["scene"] not in refused
        with pytest.raises(env_mod.InvalidRoomError, match="fails the catalogue's checks"):
            monkeypatch.setattr(env_mod.World, "problems", lambda self: ["Sink_0 is visible"])
            env.reset(options={"scene": "kitchen_p12"})
        monkeypatch.setattr(env_mod.World, "problems", real)
        assert env.reset(options={"scene": "kitchen_p12"})[1]["scene"] == "kitchen_p12"
    finally:
        env.close()


def test_procedural_rooms_stay_out_of_the_disk_and_scene_caches(tmp_path, monkeypatch):
    from mjnav import _model_cache, scenes

    monkeypatch.setenv("MJNAV_CACHE_DIR", str(tmp_path))
    world = env_mod.World("kitchen_p9", 32)
    world.close()
    assert not list(tmp_path.rglob("*.mjb"))
    assert ("kitchen_p9", None) not in scenes._SCENES._items
    assert _model_cache.load(("kitchen_p9", None)) is None


def test_the_cli_exports_shows_and_surveys_procedural_rooms(tmp_path, capsys):
    from mjnav.cli import main

    assert main(["scenes", "export", "kitchen_p3", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "kitchen_p3.xml").read_text().startswith("<mujoco")
    out = tmp_path / "survey.json"
    args = ["scenes", "procedural", "--seeds", "8", "--worlds", "2", "--json", str(out)]
    assert main(args) == 0
    assert "8 procedural rooms" in capsys.readouterr().out
    import json

    doc = json.loads(out.read_text())
    assert doc["seeds"] == 8 and doc["invalid_worlds"] == [] and doc["new_room"]["median_ms"] > 0


def test_a_seeded_reset_restarts_the_stream_whatever_came_before():
    def after(history) -> str:
        env = gym.make(
            mjnav.ENV_ID, scenes="procedural:bathroom", render_size=32, procedural_episodes=3
        )
        try:
            for seed in history:
                env.reset(seed=seed)
            env.reset(seed=7, options={"scene": "kitchen_p5"})
            return env.reset()[1]["scene"]
        finally:
            env.close()

    assert after([]) == after([1]) == after([1, None])


def test_a_pickled_stream_env_goes_on_in_the_same_room():
    import pickle

    env = gym.make(
        mjnav.ENV_ID, scenes="procedural:bedroom", render_size=32, procedural_episodes=2
    ).unwrapped
    try:
        room = env.reset(seed=4)[1]["scene"]
        env.step(1)
        copy = pickle.loads(pickle.dumps(env))
        try:
            assert copy.reset()[1]["scene"] == env.reset()[1]["scene"] == room
            assert copy.reset()[1]["scene"] == env.reset()[1]["scene"] != room
        finally:
            copy.close()
    finally:
        env.close()


def test_the_trainer_takes_a_stream_unpinned_and_procedural_names():
    """(Training on the stream: tests/agents/crest/rl/test_train.py.)"""
    pytest.importorskip("torch")
    from agents.crest.rl.presets import TrainConfig

    assert TrainConfig(scenes="procedural").is_stream
    with pytest.raises(ValueError, match="add --pin-scenes false"):
        TrainConfig(scenes="procedural:kitchen", pin_scenes=True)
    named = TrainConfig(scenes="kitchen_p1,bedroom_p2")
    assert named.scenes == ("kitchen_p1", "bedroom_p2") and not named.is_stream


def test_a_stream_gives_no_train_list_and_says_so():
    """A checkpoint trained on a stream records its name as its scenes; ``--split train`` then
    says why there is no list instead of calling the stream an unknown scene."""
    from mjnav.episodes.scoring import episode_list

    for scenes in (["procedural:bathroom"], "procedural", ["houses"]):
        with pytest.raises(ValueError, match=r"stream of new rooms .* score on val or test"):
            episode_list("train", 8, train_scenes=scenes)
    assert len(episode_list("train", 4, train_scenes=["kitchen_01"])) == 4
