"""agents.crest.evaluate and agents.crest.agent (episode lists, JSON report, load_agent) and the
DONE probe's env parts (agents.crest.tools.probe_done)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")

from crest_helpers import TINY_TRAIN_ARGV

from agents.crest import evaluate, train
from agents.crest.agent import load_agent
from agents.crest.rl import checkpoint as ckpt
from mjnav import ENV_ID
from mjnav.episodes import spread

KEYS = {"success", "spl", "success_l5", "spl_l5", "dts", "episodes", "per_kind"}


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    """A 2-update CResT run at 32 px on two scenes (in-process envs)."""
    out = tmp_path_factory.mktemp("ckpt") / "run"
    argv = [
        *TINY_TRAIN_ARGV,
        "--out",
        str(out),
        "--num-envs",
        "1",
        "--total-steps",
        "16",
        "--scenes",
        "bathroom_07,bedroom_20",
        "--max-episode-steps",
        "10",
    ]
    assert train.main(argv) == 0
    return out / "last.pt"


@dataclass
class _Ep:
    scene: str
    i: int


def test_spread_interleaves_kinds_in_list_order():
    eps = [_Ep("kitchen_21", i) for i in range(5)] + [_Ep("bathroom_21", i) for i in range(2)]
    eps += [_Ep("bedroom_22", i) for i in range(3)]
    got = [(e.scene.split("_")[0], e.i) for e in spread(eps, 7)]
    assert got == [
        ("kitchen", 0),
        ("bathroom", 0),
        ("bedroom", 0),
        ("kitchen", 1),
        ("bathroom", 1),
        ("bedroom", 1),
        ("kitchen", 2),
    ]
    assert spread(eps, None) == eps and spread(eps, 100) == eps


def test_train_split_sample_is_fixed_and_uses_the_training_scenes():
    a = evaluate.episode_list("train", 4, train_scenes=["bathroom_07", "bedroom_20"])
    b = evaluate.episode_list("train", 4, train_scenes=["bathroom_07", "bedroom_20"])
    assert [e.episode_id for e in a] == [e.episode_id for e in b]
    assert [e.start_pose for e in a] == [e.start_pose for e in b]
    assert {e.scene for e in a} == {"bathroom_07", "bedroom_20"} and len(a) == 4
    with pytest.raises(ValueError, match="training scenes"):
        evaluate.episode_list("train", 4)


def _reference_eval(agent: str, out, *extra: str) -> dict:
    """`mjnav eval --agent AGENT` on 4 val episodes; returns the JSON it wrote."""
    argv = ["--agent", agent, "--split", "val", "--episodes", "4", "--json", str(out), "--quiet"]
    assert evaluate.main([*argv, *extra]) == 0
    return json.loads(out.read_text())


def test_oracle_eval_succeeds_everywhere_and_writes_the_json(tmp_path, capsys):
    doc = _reference_eval("oracle", tmp_path / "oracle.json")
    table = capsys.readouterr().out
    assert "Success(L>=5)" in table and "oracle" in table
    assert set(doc) >= KEYS and doc["episodes"] == 4
    assert doc["success"] == 1.0 and doc["spl"] == pytest.approx(1.0)
    assert len(doc["per_kind"]) == 4 and len(doc["records"]) == 4


def test_compact_json_is_one_line_with_the_same_document(tmp_path):
    doc = _reference_eval("oracle", tmp_path / "a.json")
    compact = tmp_path / "b.json"
    assert _reference_eval("oracle", compact, "--compact") == doc
    text = compact.read_text()
    assert text.count("\n") == 1 and text.endswith("}\n") and ", " not in text


def test_random_eval_json_keys(tmp_path):
    doc = _reference_eval("random", tmp_path / "random.json")
    assert set(doc) >= KEYS and doc["episodes"] == 4
    recs = doc["records"]
    assert len(recs) == 4
    # The summary is the records' SR and SPL (S * l / max(p, l), averaged), worked out here.
    hits = [bool(r["success"]) for r in recs]
    assert doc["success"] == pytest.approx(sum(hits) / 4)
    spl = sum(
        h * r["optimal_length"] / max(r["episode_length"], r["optimal_length"])
        for h, r in zip(hits, recs, strict=True)
    )
    assert doc["spl"] == pytest.approx(spl / 4)
    for r in recs:
        assert r["episode_length"] >= 1 and r["optimal_length"] >= 1
        assert not r["success"] or r["distance_to_success"] == 0.0  # a success is at a target


def test_checkpoint_eval_on_train_and_val(tiny_checkpoint, tmp_path):
    for split in ("train", "val"):
        out = tmp_path / f"{split}.json"
        argv = [
            "--checkpoint",
            str(tiny_checkpoint),
            "--split",
            split,
            "--episodes",
            "3",
            "--max-steps",
            "8",
            "--json",
            str(out),
            "--quiet",
        ]
        assert evaluate.main(argv) == 0
        doc = json.loads(out.read_text())
        assert set(doc) >= KEYS and doc["episodes"] == 3
        assert all(r["episode_length"] <= 8 for r in doc["records"])
        # the result names the exact weights and their step count
        assert doc["checkpoint_sha256"] == hashlib.sha256(tiny_checkpoint.read_bytes()).hexdigest()
        assert doc["step"] == ckpt.load(tiny_checkpoint)["step"] > 0
    train_scenes = {
        r["scene"] for r in json.loads((tmp_path / "train.json").read_text())["records"]
    }
    assert train_scenes <= {"bathroom_07", "bedroom_20"}


def test_a_checkpoint_scores_the_same_in_two_worker_processes(tiny_checkpoint):
    # A greedy checkpoint's actions depend on its episode alone: the list split by scene over
    # two processes gives the records of one, in the list's order.
    kw = {"split": "val", "episodes": 4, "max_steps": 6}
    one = evaluate.evaluate("checkpoint", checkpoint=str(tiny_checkpoint), **kw)
    two = evaluate.evaluate("checkpoint", checkpoint=str(tiny_checkpoint), workers=2, **kw)
    assert len({r["scene"] for r in one["records"]}) == 4  # so both processes play
    assert two["records"] == one["records"]
    assert two["checkpoint_sha256"] == one["checkpoint_sha256"]


def test_eval_errors_are_clear(tmp_path, capsys):
    assert evaluate.main(["--split", "val"]) == 2
    assert "--checkpoint" in capsys.readouterr().err
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00garbage")
    assert evaluate.main(["--checkpoint", str(bad)]) == 2
    assert "corrupt" in capsys.readouterr().err


def test_load_agent_acts_greedily_and_resizes_images(tiny_checkpoint):
    env = gym.make(
        ENV_ID,
        scenes="bathroom_07",
        render_size=48,
        observations=("rgb", "target", "detections", "depth"),
        max_episode_steps=6,
    )
    try:
        agent = load_agent(tiny_checkpoint, env)
        runs = []
        for _ in range(2):
            obs, info = env.reset(seed=3)
            agent.reset()
            actions = []
            for _ in range(6):
                a = agent.act(obs, info)
                assert env.action_space.contains(a)
                actions.append(a)
                obs, _, term, trunc, info = env.step(a)
                if term or trunc:
                    break
            runs.append(actions)
        assert runs[0] == runs[1]  # greedy and reset: the same episode twice
    finally:
        env.close()
    small = gym.make(ENV_ID, scenes="bathroom_07", render_size=32, observations=("rgb", "target"))
    try:
        with pytest.raises(ValueError, match="detections"):
            load_agent(tiny_checkpoint, small)
    finally:
        small.close()


def test_greedy_profile_splits_the_policy_by_success_states(tiny_checkpoint):
    from agents.crest.tools.probe_done import greedy_profile

    prof = greedy_profile(str(tiny_checkpoint), episodes=2, max_steps=10)
    n = prof["success_states"] + prof["other_states"]
    assert 2 <= n <= 20 and int(prof["action_counts"].sum()) == n
    for key, count in (("success_probs", "success_states"), ("other_probs", "other_states")):
        probs = prof[key]
        assert probs.shape == (6,)
        if prof[count] == 0:  # no state of that kind: no mean to take
            assert np.isnan(probs).all(), key
        else:
            assert not np.isnan(probs).any() and (probs >= 0).all(), key
            assert probs.sum() == pytest.approx(1.0, abs=1e-5), key
    assert prof["other_states"] > 0  # 2 episodes of up to 10 steps are not all at a target


def test_probe_collects_labelled_random_walk_states():
    from agents.crest.tools.probe_done import collect

    data = collect(30, seed=0, render_size=32, scenes=["bathroom_07"])
    assert data["rgb"].shape == (30, 32, 32, 3) and data["detections"].shape == (30, 22, 6)
    assert data["label"].dtype == bool and data["target"].shape == (30,)


def test_evaluate_agent_scores_a_checkpoint_in_its_own_env(tiny_checkpoint):
    """``mjnav.evaluate_agent("checkpoint:PATH")`` gives ``mjnav eval --checkpoint``'s row: the
    checkpoint's render size and inputs, not the API's defaults."""
    import mjnav

    kw = {"split": "val", "episodes": 2, "max_steps": 3}
    by_api = mjnav.evaluate_agent(f"checkpoint:{tiny_checkpoint}", **kw)
    direct = evaluate.evaluate("checkpoint", checkpoint=str(tiny_checkpoint), **kw)
    assert by_api["checkpoint_sha256"] == direct["checkpoint_sha256"]
    assert by_api["records"] == direct["records"]
