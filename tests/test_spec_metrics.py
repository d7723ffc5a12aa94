"""docs/spec.md §6 metrics on hand-computed records: SR, SPL (lengths include DONE), the L>=5 subset
(l_i >= 5, so l = 5 is in and l = 4 is out), and DTS with an unreachable (infinite) distance."""

from __future__ import annotations

import math

import pytest

from mjnav import metrics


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
    assert math.isfinite(s["dts"])
