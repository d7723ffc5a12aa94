"""agents.crest.tools.seen: the per-stage loss analysis of a pixel agent (issue 28)."""

from __future__ import annotations

import pytest
from testpaths import REPO

pytest.importorskip("torch")

from agents.crest.tools import seen

PIXEL_AGENT = REPO / "models" / "checkpoints" / "crest_rgb.pt"
GT_AGENT = REPO / "models" / "checkpoints" / "crest.pt"


def test_groups_agree_with_the_success_rule_and_add_up():
    result = seen.analyse(str(PIXEL_AGENT), split="val", episodes=6, progress=False)
    records, overall = result["records"], result["summary"]["overall"]
    assert len(records) == 6 and overall["episodes"] == 6
    assert sum(overall[g]["episodes"] for g in seen.GROUPS) == 6
    for r in records:
        assert r["group"] in seen.GROUPS
        assert r["steps_seen_in_zone"] <= min(r["steps_in_zone"], r["steps_seen"])
        if r["success"]:  # DONE succeeded, so the agent stood in the zone at that step
            assert r["steps_in_zone"] >= 1 and r["group"] != "never in the zone"
    assert sum(r["success"] for r in records) / 6 == pytest.approx(overall["success"])
    table = seen.format_summary(result["summary"])
    assert table.splitlines()[2].startswith("| all |")
    assert len(table.splitlines()) == 3 + len(result["summary"]["per_target"])


def test_a_ground_truth_checkpoint_is_refused():
    with pytest.raises(ValueError, match="reads ground-truth detections: nothing to watch"):
        seen.analyse(str(GT_AGENT), split="val", episodes=1, progress=False)
