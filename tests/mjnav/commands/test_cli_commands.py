"""``mjnav record``, ``eval``, ``train``, ``demo`` and ``scenes check`` run through
``mjnav.cli.main`` (the hand-off, its argv and its exit status), in tiny configurations."""

from __future__ import annotations

import json

import pytest
from crest_helpers import TINY_TRAIN_ARGV
from rrd_helpers import read_rrd

from mjnav import cli
from mjnav.cli import main


def test_record_through_the_cli_writes_the_oracles_successful_episodes(tmp_path, capsys):
    out = tmp_path / "rec.rrd"
    argv = ["record", "--scenes", "kitchen_01", "--episodes", "2", "--out", str(out)]
    argv += ["--size", "32", "--map-size", "64", "--quiet"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "wrote 2 episode(s)" in captured.out + captured.err
    data = read_rrd(out)
    assert [s[0] for s in data["/episodes/success"]["Scalars:scalars"]] == [1.0, 1.0]
    assert [s[0] for s in data["/episodes/spl"]["Scalars:scalars"]] == [1.0, 1.0]
    assert set(data["/world/agent/camera/rgb"]["episode"]) == {0, 1}
    # A bad agent spec is a usage error (status 2), not a traceback.
    assert main(["record", "--agent", "nope", "--out", str(tmp_path / "x.rrd"), "--quiet"]) == 2


def test_eval_through_the_cli_writes_the_json(tmp_path):
    out = tmp_path / "oracle.json"
    argv = ["eval", "--agent", "oracle", "--split", "val", "--episodes", "2"]
    assert main([*argv, "--json", str(out), "--quiet"]) == 0
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 2 and doc["success"] == 1.0 and doc["spl"] == pytest.approx(1.0)
    assert [r["success"] for r in doc["records"]] == [True, True]


def test_train_then_eval_the_checkpoint_through_the_cli(tmp_path, capsys):
    run = tmp_path / "run"
    argv = ["train", *TINY_TRAIN_ARGV, "--variant", "savn", "--out", str(run)]
    assert main([*argv, "--total-steps", "16"]) == 0
    from agents.crest.rl import checkpoint as ckpt

    assert ckpt.load(run / "last.pt")["step"] == 16
    capsys.readouterr()
    res = tmp_path / "ckpt.json"
    ev = ["eval", "--checkpoint", str(run / "last.pt"), "--episodes", "1", "--max-steps", "3"]
    assert main([*ev, "--json", str(res), "--quiet"]) == 0
    doc = json.loads(res.read_text())
    assert doc["episodes"] == 1 and doc["records"][0]["episode_length"] <= 3
    # Errors of the handed-off command come back as its exit status.
    assert main(["train", *TINY_TRAIN_ARGV, "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "not found" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["train"])
def test_a_missing_agent_extra_is_named(capsys, monkeypatch, command):
    monkeypatch.setitem(cli._EXTRAS, "agent", ("no_such_torch_for_mjnav",))
    assert main([command, "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert f"mjnav {command} needs the 'agent' extra" in err
    assert "no_such_torch_for_mjnav" in err and "pip install 'mjnav[agent]'" in err


def test_scenes_check_fails_and_names_an_unfindable_target(capsys, monkeypatch):
    from mjnav.navigation import NavMesh

    real = NavMesh.view_spot

    def view_spot(self, index):  # the first instance of every scene has no view spot
        return None if index == 0 else real(self, index)

    monkeypatch.setattr(NavMesh, "view_spot", view_spot)
    status = main(["scenes", "check", "--split", "test", "--kind", "bathroom", "--size", "32"])
    out = capsys.readouterr().out
    assert status == 1
    assert "NOT FINDABLE (5):" in out and "every target instance is visible" not in out


def test_demo_in_a_tiny_configuration(tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--episodes", "1", "--train-minutes", "0"]) == 0
    rows = json.loads((out / "reference.json").read_text())
    assert rows["Oracle (shortest path)"]["success"] == 1.0
    assert rows["Oracle (shortest path)"]["spl"] == pytest.approx(1.0)
    assert rows["Random"]["episodes"] == 1
    assert len(list((out / "scenes").glob("*.png"))) == 4
    summary = (out / "summary.md").read_text()
    assert "Oracle (shortest path)" in summary and "episodes.rrd" in summary
    for name in ("episodes.rrd", "random.rrd"):
        data = read_rrd(out / name)
        assert len(data["/episodes/success"]["step"]) == 2  # two episodes each
    oracle = read_rrd(out / "episodes.rrd")
    assert [s[0] for s in oracle["/episodes/success"]["Scalars:scalars"]] == [1.0, 1.0]
    # The shipped agent: its stored test row in the summary, two recorded episodes.
    assert "Shipped agent" in summary and "split test, 1000 episodes" in summary
    assert len(read_rrd(out / "crest_shipped.rrd")["/episodes/success"]["step"]) == 2
