"""``mjnav bench`` in a tiny configuration, so the benchmark cannot rot."""

from __future__ import annotations

import copy
import json
import math
import statistics
import subprocess
import sys

import pytest

from mjnav.cli import main as cli_main
from mjnav.commands import bench
from mjnav.commands.bench.report import check_targets, format_table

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
#: The figures of issue 11's user loop, switches and training observations.
NEW_KEYS = (
    "loop_sps",
    "loop64_sps",
    "switch_ms",
    "switch_cold_ms",
    "switch_kept_ms",
    "train_obs64_sps",
    "env_rgb64_sps",
    "detections_time_over_rgb",
)
#: Five bathrooms: one more than the switch measurement's cache of 4 holds, so every timed
#: switch rebuilds.
LOOP_SCENES = ",".join(f"bathroom_{i}" for i in range(21, 26))
#: Past the 100-step limit of a bathroom episode: the loop resets once.
LOOP_STEPS = 120


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    argv = ["--size", "32", "--steps", "12", "--repeats", "1", "--no-miniworld"]
    argv += ["--loop-steps", str(LOOP_STEPS), "--loop-scenes", LOOP_SCENES]
    argv += ["--train-size", "16", "--switches", "2", "--json"]
    assert cli_main(["bench", *argv, str(out)]) == 0  # `mjnav bench`, through the CLI's hand-off
    return json.loads(out.read_text())


def test_report_has_every_figure_and_they_are_positive(report: dict) -> None:
    for key in KEYS:
        assert isinstance(report[key], float) and report[key] > 0, key
    # Each figure is what its samples and its definition say (a figure that is merely > 0
    # could be anything).
    for key, samples in report["samples"].items():
        if isinstance(report.get(key), float) and samples:
            assert report[key] == pytest.approx(statistics.median(samples), rel=0.01, abs=0.01), key
    env = report["env_rgb_sps"]
    assert report["env_over_raw"] == pytest.approx(env / report["raw_fps"])
    assert report["step_time_over_raw"] == pytest.approx(report["raw_fps"] / env)
    assert report["vec2_over_env"] == pytest.approx(report["vec2_sps"] / env)
    assert report["detections_time_over_rgb"] == pytest.approx(env / report["env_detections_sps"])
    assert report["size"] == 32
    assert report["steps"] == 12
    assert report["miniworld_oneroom_sps"] is None
    assert report["miniworld_maze_sps"] is None
    assert report["cpu_count"] >= 1
    assert len(report["load_avg_start"]) == 3


def test_loop_switch_and_train_figures_are_positive_and_finite(report: dict) -> None:
    for key in NEW_KEYS:
        value = report[key]
        assert isinstance(value, float) and value > 0 and math.isfinite(value), key
    assert report["train_size"] == 16
    assert report["loop_steps"] == LOOP_STEPS
    assert len(report["samples"]["switch_ms"]) == 2
    loops = report["loop"], report["loop64"]
    assert [loop["size"] for loop in loops] == [32, 16]
    for loop in loops:
        assert loop["steps"] == LOOP_STEPS
        assert loop["scenes"] == 5
        assert loop["episodes"] == 2
        assert loop["step_s"] > 0 and loop["reset_s"] > 0
        assert loop["step_s"] + loop["reset_s"] <= loop["seconds"]
    # Same seed, same scenes: the episodes do not depend on the image size.
    for key in ("episodes", "resets_to_another_scene", "scenes_visited"):
        assert loops[0][key] == loops[1][key], key


def test_house_figures_against_the_room(report: dict) -> None:
    """The house row: steps/s of house_p4 and of the bench's room (same actions), their time
    ratio, the resets and switches, and memory per kept house."""
    assert report["house"] == "house_p4"
    for key in ("house_rgb_sps", "house_rgb64_sps", "room_rgb_sps", "room_rgb64_sps"):
        assert isinstance(report[key], float) and report[key] > 0, key
    for tag in ("", "64"):
        assert report[f"house{tag}_step_over_room"] == pytest.approx(
            report[f"room_rgb{tag}_sps"] / report[f"house_rgb{tag}_sps"]
        )
    for key in ("house_first_reset_ms", "house_reset_optimal_ms", "house_switch_kept_ms"):
        assert isinstance(report[key], float) and report[key] > 0, key
    assert report["house_first_reset_ms"] > report["house_switch_kept_ms"]
    assert isinstance(report["house_kept_mb"], float)


def _passing(report: dict) -> dict:
    """`report` with every target's figure set to a value that meets it."""
    out = copy.deepcopy(report)
    for key, _, op, threshold in bench.TARGETS:
        out[key] = threshold * (2.0 if op == ">=" else 0.5)
    return out


#: Each target's row in the printed table (the row's name column).
TARGET_ROWS = {
    "loop_over_miniworld_oneroom": "user loop, 5 scenes, 32 px (resets in)",
    "loop_over_miniworld_maze": "the same loop against Miniworld Maze",
    "step_time_over_raw": "env rgb",
    "detections_time_over_rgb": "env rgb + detections",
    "cached_sps": "env rgb, obs cache warm (hits)",
    "train_obs64_sps": "env rgb + target + detections, 16 px",
    "reset_ms": "reset in a compiled scene (median)",
    "switch_ms": "reset building a scene not cached (median)",
    "switch_kept_ms": "reset into another kept scene (median)",
    "switch_cold_ms": "reset into a first-built scene",
    "nvec8_over_one": "mjnav vector env, 8 envs, 32 px (total)",
    "nvec8_64_over_one": "mjnav vector env, 8 envs, 16 px (total)",
    "house64_step_over_room": "house house_p4, rgb, 16 px",
}


def _flags(table: str) -> dict[str, str]:
    """Row name -> its ok/MISS mark, for the rows of the table that have one."""
    out = {}
    for line in table.splitlines():
        if line.endswith((" ok", " MISS")) and len(line) > 42:
            out[line[:42].strip()] = line.rsplit(" ", 1)[1]
    return out


def test_targets_read_the_figures_and_a_miss_marks_exactly_its_row(report: dict) -> None:
    assert set(TARGET_ROWS) == {t[0] for t in bench.TARGETS}
    ok = _passing(report)
    ok["targets"] = check_targets(ok)
    assert all(t["met"] is True for t in ok["targets"].values())
    rows = TARGET_ROWS
    assert _flags(format_table(ok)) == dict.fromkeys(rows.values(), "ok")
    for key, _, op, threshold in bench.TARGETS:
        bad = _passing(report)
        bad[key] = threshold * (0.5 if op == ">=" else 2.0)
        bad["targets"] = check_targets(bad)
        assert [k for k, t in bad["targets"].items() if not t["met"]] == [key]
        assert bad["targets"][key]["value"] == bad[key]
        flags = _flags(format_table(bad))
        assert [name for name, flag in flags.items() if flag == "MISS"] == [rows[key]], key
        assert len(flags) == len(rows)


def test_a_missing_figure_is_neither_ok_nor_miss(report: dict) -> None:
    # --no-miniworld: the loop's ratios to Miniworld have no figure to check.
    for key in ("loop_over_miniworld_oneroom", "loop_over_miniworld_maze"):
        assert report[key] is None
        assert report["targets"][key]["met"] is None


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
    for key, _what, op, threshold in bench.TARGETS:
        t = report["targets"][key]
        value = t["value"]
        if value is None:
            assert t["met"] is None, key
        else:
            expected = (
                value >= threshold
                if op == ">="
                else value <= threshold
                if op == "<="
                else value < threshold
            )
            assert t["met"] is expected, (key, value, op, threshold)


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
    assert cli_main(["bench", "--steps", "0", "--no-miniworld"]) == 2
    assert bench.main(["--scene", "garage_01", "--no-miniworld"]) == 2
    assert bench.main(["--loop-steps", "-1", "--no-miniworld"]) == 2
    assert bench.main(["--train-size", "8", "--no-miniworld"]) == 2
    assert bench.main(["--loop-scenes", "kitchen_21,garage_01", "--no-miniworld"]) == 2
    assert "error" in capsys.readouterr().err
