"""The motion rules: one transition, exact lattice poses, the pitch limits (pure Python)."""

from __future__ import annotations

import math

import pytest

from mjnav.rules import (
    PITCH_LEVELS,
    STEP,
    Action,
    LatticePose,
    Pose,
    look_actions,
)


def test_after_moves_a_step_along_every_heading():
    for k in range(8):
        lp = LatticePose(1.0, 2.0, yaw=k)
        nxt = lp.after(Action.MOVE_AHEAD)
        assert math.hypot(nxt.x - lp.x, nxt.y - lp.y) == pytest.approx(STEP, abs=1e-12)
        assert math.atan2(nxt.y - lp.y, nxt.x - lp.x) == pytest.approx(
            math.atan2(math.sin(k * math.pi / 4), math.cos(k * math.pi / 4)), abs=1e-12
        )
        assert (nxt.yaw, nxt.pitch) == (k, 0)


def test_after_turns_wrap_and_done_keeps_the_pose():
    lp = LatticePose(0.5, 0.5, yaw=7)
    assert lp.after(Action.ROTATE_LEFT).yaw == 0
    assert LatticePose(0.5, 0.5, yaw=0).after(Action.ROTATE_RIGHT).yaw == 7
    assert lp.after(Action.DONE) is lp
    assert lp.after(int(Action.ROTATE_LEFT)) == lp.after(Action.ROTATE_LEFT)  # plain ints work


def test_after_stops_at_the_pitch_limits():
    top = LatticePose(0.0, 0.0, pitch=min(PITCH_LEVELS))  # -30 degrees
    assert top.after(Action.LOOK_UP) is top
    assert top.after(Action.LOOK_DOWN).pitch == 0
    bottom = LatticePose(0.0, 0.0, pitch=max(PITCH_LEVELS))  # 60 degrees
    assert bottom.after(Action.LOOK_DOWN) is bottom
    assert bottom.after(Action.LOOK_UP).pose().pitch_deg == 30.0
    assert list(PITCH_LEVELS) == [-1, 0, 1, 2]


def test_moves_are_exact_and_keys_ignore_the_origin():
    lp = LatticePose(1.0, 1.0, yaw=1)
    for a in [Action.MOVE_AHEAD] * 3 + [Action.ROTATE_LEFT] * 4 + [Action.MOVE_AHEAD] * 3:
        lp = lp.after(a)
    assert (lp.x, lp.y) == (1.0, 1.0)  # no drift
    assert LatticePose(0.5, 0.25, a=1).key() == LatticePose(0.75, 0.25).key()
    assert LatticePose(0.5, 0.25, a=1) != LatticePose(0.75, 0.25)  # dataclass equality is exact


def test_at_validates_the_angles():
    lp = LatticePose.at(1.0, 2.0, 315.0, -30.0)
    assert (lp.yaw, lp.pitch) == (7, -1)
    assert lp.pose() == Pose(1.0, 2.0, 315.0, -30.0)
    with pytest.raises(ValueError, match="multiple of 45"):
        LatticePose.at(1.0, 2.0, 30.0, 0.0)
    with pytest.raises(ValueError, match="pitch"):
        LatticePose.at(1.0, 2.0, 0.0, 90.0)


def test_look_actions():
    assert look_actions(0, 2) == [Action.LOOK_DOWN, Action.LOOK_DOWN]
    assert look_actions(1, -1) == [Action.LOOK_UP, Action.LOOK_UP]
    assert look_actions(1, 1) == []
