"""agents.crest.tools.curves: the Markdown table and the PNG of a run's learning curves."""

from __future__ import annotations

import csv

import pytest

pytest.importorskip("matplotlib")

from agents.crest.tools import curves

FIELDS = ["step", "update", "success", "reward", "policy_loss", "val_success"]


def _log(path, rows):
    path.mkdir()
    with open(path / "log.csv", "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        w.writerows(rows)


def test_table_and_png_of_two_runs(tmp_path, capsys):
    for name, scale in (("a", 1.0), ("b", 0.5)):
        _log(
            tmp_path / name,
            [
                {
                    "step": s,
                    "update": s // 10,
                    "success": scale * s / 40,
                    "reward": s / 10,
                    "policy_loss": 0.1,
                    "val_success": "" if s % 20 else scale * s / 50,
                }
                for s in range(10, 41, 10)
            ],
        )
    png = tmp_path / "img" / "curves.png"
    runs = [str(tmp_path / "a"), str(tmp_path / "b")]
    assert curves.main([*runs, "--every", "20", "--png", str(png), "--labels", "A,B"]) == 0
    table = capsys.readouterr().out
    assert "| 20 | 0.50 / 2.00 / 0.40 | 0.25 / 2.00 / 0.20 |" in table
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    with pytest.raises(SystemExit):
        curves.main([*runs, "--png", str(png), "--labels", "only-one"])


def test_max_step_cuts_every_run_at_the_shared_budget(tmp_path, capsys):
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        rows = ["step,update,success,reward,policy_loss,val_success"]
        rows += [f"{s},{s // 10},{s / 40},{s / 10},0.1,{s / 50}" for s in range(10, 81, 10)]
        (tmp_path / name / "log.csv").write_text("\n".join(rows) + "\n")
    runs = [str(tmp_path / "a"), str(tmp_path / "b")]
    assert curves.main([*runs, "--every", "20", "--max-step", "40"]) == 0
    table = capsys.readouterr().out
    assert "| 40 | 1.00 / 4.00 / 0.80 | 1.00 / 4.00 / 0.80 |" in table
    assert "| 60 |" not in table and "| 80 |" not in table
    with pytest.raises(SystemExit):
        curves.main([*runs, "--max-step", "0"])
