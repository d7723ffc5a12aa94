"""``mjnav bench`` in a tiny configuration, so the benchmark cannot rot."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mjnav.commands import bench

KEYS = (
    "raw_fps",
    "raw_seg_fps",
    "env_rgb_sps",
    "env_detections_sps",
    "cached_sps",
    "vec2_sps",
    "vec1_sps",
    "rss_mb",
    "reset_ms",
    "reset_optimal_ms",
    "first_reset_ms",
    "env_over_raw",
    "vec2_over_env",
)


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    argv = ["--size", "32", "--steps", "12", "--repeats", "1", "--no-miniworld", "--json"]
    assert bench.main([*argv, str(out)]) == 0
    return json.loads(out.read_text())


def test_report_has_every_figure_and_they_are_positive(report: dict) -> None:
    for key in KEYS:
        assert isinstance(report[key], float) and report[key] > 0, key
    assert report["size"] == 32
    assert report["steps"] == 12
    assert report["miniworld_oneroom_sps"] is None
    assert report["miniworld_maze_sps"] is None
    assert report["cpu_count"] >= 1
    assert len(report["load_avg_start"]) == 3


def test_raw_renderer_draws_what_the_env_draws(report: dict) -> None:
    assert report["raw_matches_env"] is True


def test_cache_pattern_and_targets(report: dict) -> None:
    cache = report["cache"]
    assert cache is not None  # the env has obs_cache_size
    (first,) = cache["passes"]
    assert first["first_pass_hits"] + first["first_pass_misses"] == 12
    assert first["warm_pass_misses"] == 0
    assert first["warm_pass_hits"] == 12 * cache["warm_passes"]
    assert set(report["targets"]) == {t[0] for t in bench.TARGETS}
    assert all(t["met"] in (True, False, None) for t in report["targets"].values())


def test_profile_breakdown(report: dict) -> None:
    for name in ("rgb", "detections"):
        rows = {r["part"]: r for r in report["profile"][name]["rows"]}
        assert rows["env step, all of it (profiled)"]["ms_per_step"] > 0
        assert report["profile"][name]["render_passes_per_step"] >= 1
        # The profile finds mjnav's functions by file and name: a move must not zero a row.
        for part in ("observation (_observe)", "info (_info)", "distance_to_success"):
            (row,) = [r for p, r in rows.items() if p.strip().startswith(part)]
            assert row["ms_per_step"] > 0, part
    dets = {r["part"].strip(): r for r in report["profile"]["detections"]["rows"]}
    assert dets["detections from segmentation"]["ms_per_step"] > 0


def test_bench_imports_neither_torch_nor_rerun_nor_miniworld() -> None:
    code = "import sys, mjnav.commands.bench; print([m for m in "
    code += "('torch', 'rerun', 'miniworld', 'pyglet') if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_bad_arguments_exit_2(capsys) -> None:
    assert bench.main(["--steps", "0", "--no-miniworld"]) == 2
    assert bench.main(["--scene", "garage_01", "--no-miniworld"]) == 2
    assert "error" in capsys.readouterr().err
