"""agents.crest.tools.table: eval result files as the Markdown Table 1 of docs/results.md."""

from __future__ import annotations

import json

import pytest

from agents.crest.tools import table
from mjnav.metrics import summarize_by_kind


def _result(path, split="val", max_steps=None, succeed_in="bathroom"):
    """A result as `mjnav eval --json` writes it, from real metrics over 4 episode records."""
    records = [
        {
            "episode_id": f"{split}/{kind}_01/0",
            "scene": f"{kind}_01",
            "target": "Book" if kind == "bedroom" else "Sink",
            "success": kind == succeed_in,
            "episode_length": 8,
            "optimal_length": 4 if kind == "kitchen" else 6,
            "distance_to_success": 0.0 if kind == succeed_in else 1.5,
        }
        for kind in ("kitchen", "living_room", "bedroom", "bathroom")
    ]
    result = summarize_by_kind(records) | {
        "split": split,
        "max_steps": max_steps,
        "name": "crest",
        "records": records,
    }
    path.write_text(json.dumps(result))
    return path


def test_rows_per_method_and_kind_with_the_real_metrics(tmp_path, capsys):
    a = _result(tmp_path / "a.json")
    b = _result(tmp_path / "b.json", succeed_in="kitchen")
    assert table.main([f"shipped={a}", str(b), "--bold", "shipped"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| val list, 4 episodes, env step limits")
    assert len(lines) == 2 + 2 * 5  # header, rule, 2 methods x (overall + 4 kinds)
    assert lines[2] == "| **shipped** | 0.250 | 0.188 | 0.333 | 0.250 | 1.12 | 4 |"
    assert lines[6] == "| &nbsp;&nbsp;bathroom | 1.000 | 0.750 | 1.000 | 0.750 | 0.00 | 1 |"
    # the bare path is named by the file's own name field; kitchen (L=4) is not in L>=5
    assert lines[7] == "| crest | 0.250 | 0.125 | 0.000 | 0.000 | 1.12 | 4 |"
    assert lines[8] == "| &nbsp;&nbsp;kitchen | 1.000 | 0.500 | - | - | 0.00 | 1 |"


def test_overall_only_or_kinds_under_named_rows(tmp_path, capsys):
    a = _result(tmp_path / "a.json", max_steps=50)
    assert table.main([f"x={a}", "--overall"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "50-step limit" in out[0] and len(out) == 3
    assert table.main([f"x={a}", f"y={a}", "--kinds", "y"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(" | ")[0] for line in out[2:4]] == ["| x", "| y"] and len(out) == 8
    assert table.main([f"x={a}", "--kinds", "z"]) == 2
    assert "--kinds names no row: ['z']" in capsys.readouterr().err
    assert table.main([f"x={a}", "--bold", "z"]) == 2
    assert "--bold names no row: 'z'; the rows are ['x']" in capsys.readouterr().err


@pytest.mark.parametrize("other", [{"split": "test"}, {"max_steps": 50}], ids=["split", "limit"])
def test_refuses_rows_from_different_lists(tmp_path, capsys, other):
    a = _result(tmp_path / "a.json")
    b = _result(tmp_path / "b.json", **other)
    assert table.main([f"a={a}", f"b={b}"]) == 2
    assert "different episode lists or limits" in capsys.readouterr().err


def test_bad_files_are_named(tmp_path, capsys):
    assert table.main([f"a={tmp_path / 'missing.json'}"]) == 2
    assert "no such result file" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("{")
    assert table.main([str(tmp_path / "bad.json")]) == 2
    assert "not JSON" in capsys.readouterr().err
    (tmp_path / "other.json").write_text(json.dumps({"success": 1.0}))
    assert table.main([str(tmp_path / "other.json")]) == 2
    assert "not an eval result (missing spl" in capsys.readouterr().err


def test_targets_gives_each_rows_sr_per_target_category(tmp_path, capsys):
    a = _result(tmp_path / "a.json")  # succeeds in the bathroom only: 1 of the 3 Sink episodes
    b = _result(tmp_path / "b.json", succeed_in="bedroom")
    assert table.main([f"a={a}", f"b={b}", "--targets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert (
        lines[0]
        == "| target (val list, 4 episodes, env step limits (100; 200 in living rooms)) | a | b |"
    )
    assert lines[2:] == ["| Book | 0.00 (0/1) | 1.00 (1/1) |", "| Sink | 0.33 (1/3) | 0.00 (0/3) |"]
    bare = json.loads(a.read_text()) | {"records": []}
    (tmp_path / "bare.json").write_text(json.dumps(bare))
    assert table.main([f"bare={tmp_path / 'bare.json'}", "--targets"]) == 2
    assert "no episode records" in capsys.readouterr().err


def test_paired_gives_the_difference_its_standard_error_and_the_episodes_gained_and_lost(
    tmp_path, capsys
):
    a = _result(tmp_path / "a.json")  # succeeds in the bathroom only
    b = _result(tmp_path / "b.json", succeed_in="bedroom")  # in the bedroom only
    c = _result(tmp_path / "c.json")  # the same episodes as a
    assert table.main([f"a={a}", f"b={b}", f"c={c}", "--paired", "a"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| against a (val list, 4 episodes")
    # b - a per episode: 0, 0, +1, -1: mean 0, sd sqrt(2/3), se sqrt(2/3)/2 = 0.408
    assert lines[2] == "| b | 0.250 | +0.000 | 0.408 | 1 | 1 |"
    assert lines[3] == "| c | 0.250 | +0.000 | 0.000 | 0 | 0 |"
    assert table.main([f"a={a}", f"b={b}", "--paired", "z"]) == 2
    assert "--paired names no row: 'z'" in capsys.readouterr().err
    other = json.loads(b.read_text())
    other["records"][0]["episode_id"] = "val/elsewhere/0"
    (tmp_path / "o.json").write_text(json.dumps(other))
    assert table.main([f"a={a}", f"o={tmp_path / 'o.json'}", "--paired", "a"]) == 2
    assert "ran different episodes" in capsys.readouterr().err
    assert table.main([f"a={a}", f"b={b}", "--paired", "a", "--targets"]) == 2
    assert "give one" in capsys.readouterr().err
