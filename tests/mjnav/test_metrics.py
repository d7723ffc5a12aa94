"""Metrics (docs/spec.md §6) against hand-computed cases: SPL, SR, DTS, the L>=5 subset, per
kind, and the table."""

from __future__ import annotations

import math

import pytest

from mjnav import metrics


def ep(success, taken, optimal, dts=0.0, scene="kitchen_21"):
    return {
        "success": success,
        "episode_length": taken,
        "optimal_length": optimal,
        "distance_to_success": dts,
        "scene": scene,
    }


def test_spl_hand_cases():
    # Success with the optimal path: 1; success with twice the optimal: 0.5; failure: 0.
    assert metrics.spl([True], [10], [10]) == 1.0
    assert metrics.spl([True], [10], [20]) == 0.5
    assert metrics.spl([False], [10], [10]) == 0.0
    # A path shorter than "optimal" (cannot happen, but the formula caps at 1).
    assert metrics.spl([True], [10], [5]) == 1.0
    assert metrics.spl([True, False, True], [4, 6, 8], [8, 6, 10]) == pytest.approx(
        (0.5 + 0 + 0.8) / 3
    )


def test_spl_errors_and_empty():
    with pytest.raises(ValueError, match="same length"):
        metrics.spl([True], [1, 2], [1])
    with pytest.raises(ValueError, match="positive"):
        metrics.spl([True], [0], [3])
    assert math.isnan(metrics.spl([], [], []))
    assert math.isnan(metrics.success_rate([]))


def test_summary_long_subset_and_dts():
    eps = [ep(True, 3, 3, 0.0), ep(True, 12, 6, 0.0), ep(False, 100, 9, 2.5), ep(False, 5, 4, 1.5)]
    s = metrics.summarize(eps)
    assert s["success"] == 0.5
    assert s["spl"] == pytest.approx((1.0 + 0.5 + 0 + 0) / 4)
    assert s["episodes_l5"] == 2  # optimal 6 and 9
    assert s["success_l5"] == 0.5
    assert s["spl_l5"] == pytest.approx(0.25)
    assert s["dts"] == pytest.approx(1.0)


def test_per_kind_and_table():
    eps = [ep(True, 5, 5, scene="kitchen_21"), ep(False, 9, 5, 1.0, scene="bathroom_22")]
    s = metrics.summarize_by_kind(eps)
    assert set(s["per_kind"]) == {"kitchen", "bathroom"}
    assert s["per_kind"]["kitchen"]["success"] == 1.0
    assert s["per_kind"]["bathroom"]["spl"] == 0.0
    table = metrics.format_table({"oracle": s, "none": metrics.summarize([])})
    lines = table.splitlines()
    assert "Success" in lines[0] and "SPL(L>=5)" in lines[0] and "DTS" in lines[0]
    assert lines[2].split()[:3] == ["oracle", "0.5000", "0.5000"]
    assert "-" in lines[3]


# ----------------------------------------------------------------------------- docs/spec.md §6


def rec(success, optimal, taken, dts, scene="kitchen_01"):
    return {"success": success, "optimal_length": optimal, "episode_length": taken,
            "distance_to_success": dts, "scene": scene}  # fmt: skip


def test_summary_hand_computed():
    eps = [
        rec(True, 5, 10, 0.0),  # S*l/max(p,l) = 0.5, in L>=5
        rec(True, 4, 4, 0.0),  # 1.0, not in L>=5
        rec(False, 8, 3, 2.0),  # 0, in L>=5
        rec(True, 6, 3, 0.0),  # p < l (cannot happen with a true optimum) caps at 1
    ]
    s = metrics.summarize(eps)
    assert s["success"] == pytest.approx(3 / 4)
    assert s["spl"] == pytest.approx((0.5 + 1.0 + 0.0 + 1.0) / 4)
    assert s["episodes_l5"] == 3
    assert s["success_l5"] == pytest.approx(2 / 3)
    assert s["spl_l5"] == pytest.approx((0.5 + 0.0 + 1.0) / 3)
    assert s["dts"] == pytest.approx(0.5)


def test_mean_basics():
    assert metrics.mean([1.0, 3.0]) == pytest.approx(2.0)
    assert math.isnan(metrics.mean([]))


def test_mean_of_finite_values_ignores_infinity():
    """``metrics.mean`` says it is the "mean of finite values"; DTS is inf when no success
    position is reachable. The documented behaviour averages only the finite ones."""
    assert metrics.mean([1.0, 3.0, math.inf]) == pytest.approx(2.0)


def test_summary_dts_with_an_unreachable_episode_is_finite():
    s = metrics.summarize([rec(False, 5, 5, 1.0), rec(False, 5, 5, math.inf)])
    assert s["dts"] == pytest.approx(1.0)  # the finite one
