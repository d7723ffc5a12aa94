"""The agent and detector shipped in models/: they load, and they do what docs/results.md and
docs/perception.md say, on unseen scenes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from testpaths import REPO

torch = pytest.importorskip("torch")

from agents.crest.evaluate import evaluate  # noqa: E402
from agents.crest.perception import Detector, dataset  # noqa: E402
from agents.crest.perception import evaluate as det_eval  # noqa: E402
from agents.crest.repo import file_sha256  # noqa: E402
from agents.crest.rl import checkpoint as ckpt  # noqa: E402

ROOT = REPO
AGENT_NAME = "models/checkpoints/crest.pt"
AGENT = ROOT / AGENT_NAME
DETECTOR = ROOT / "models" / "perception" / "detector64.pt"
#: The random agent's SR on the full val list at the env's step limits (docs/results.md,
#: issue 13's table).
RANDOM_VAL_SR = 0.022


def test_shipped_agent_is_weights_only_small_and_beats_random_3x_on_val():
    assert AGENT.stat().st_size <= 25 * 2**20
    doc = ckpt.load(AGENT)
    assert "optimizer" not in doc and doc["meta"]["commit"]
    torch.set_num_threads(1)
    result = evaluate("checkpoint", split="val", checkpoint=str(AGENT), episodes=40)
    assert result["episodes"] == 40
    assert result["success"] >= 3 * RANDOM_VAL_SR, result["success"]
    # The stored test row the demo prints is this checkpoint's.
    test = json.loads(AGENT.with_name("crest_test.json").read_text())
    assert test["split"] == "test" and test["episodes"] == 1000
    assert Path(test["checkpoint"]).name == AGENT.name
    assert test["checkpoint_sha256"] == file_sha256(AGENT), "crest_test.json is another file's"
    assert test["step"] == doc["step"]


@pytest.mark.parametrize(
    ("name", "min_recall"),
    # detector64: the earlier agents' (all 2 000 test frames: recall 0.882, false 0.016; here
    # 0.825); detector64q: stage 4's (0.957, 0.014; here 0.95, 38 of 40); detector96q: the
    # shipped pixel agent's, at 96 px (all 2 000 test frames: 0.986, 0.017).
    [("detector64.pt", 0.7), ("detector64q.pt", 0.9), ("detector96q.pt", 0.9)],
)
def test_shipped_detector_on_unseen_test_scene_frames(name, min_recall):
    path = DETECTOR.with_name(name)
    det = Detector.load(path)
    assert path.stat().st_size <= 20 * 2**20 and det.meta["commit"]
    size = det.config.image_size
    frames = dataset.generate(
        "test",
        frames_per_scene=40,
        scenes=["kitchen_26", "bedroom_27", "bathroom_28"],
        seed=7,
        size=size,
        progress=False,
    )
    rows = det(frames["rgb"])
    rates = det_eval.objectnav_rates(rows, frames["visible"], frames["segmentation"])
    assert rates["false_detection_rate"] <= 0.05
    assert rates["visible_pairs"] >= 30  # these 120 frames hold 40 (seed 7)
    assert rates["recall_at_success"] >= min_recall
    m, _ = det_eval.average_precision(rows, frames["detections"], size)
    assert m >= 0.2


def test_result_files_of_the_docs_tables_name_the_shipped_weights():
    """docs/results/ holds one eval result per table row of docs/results.md; a row of a file in
    models/ carries that file's hash, so a replaced checkpoint cannot keep a stale row."""
    from agents.crest.tools import table

    files = sorted((ROOT / "docs" / "results").glob("*.json"))
    assert len(files) >= 8
    rows = [table.load_row(str(path))[1] for path in files]
    for path, result in zip(files, rows, strict=True):
        assert result["episodes"] == len(result["records"]), path.name
        # Room rows are the whole list; house rows (issue 31) its first 200 episodes.
        whole = 200 if str(result["split"]).startswith("houses:") else 1000
        assert result["episodes"] == whole, path.name
        named = str(result.get("checkpoint") or "")
        if named.startswith("models/") and (ROOT / named).is_file():
            ckpt_path = ROOT / named
            assert result["checkpoint_sha256"] == file_sha256(ckpt_path), path.name
    # The docs' row of the shipped file on the test list is the one the demo prints.
    shipped = [r for r in rows if r["split"] == "test" and r.get("checkpoint") == AGENT_NAME]
    assert len(shipped) == 1, [r.get("checkpoint") for r in rows]
    stored = json.loads(AGENT.with_name("crest_test.json").read_text())
    assert shipped[0]["success"] == stored["success"]
    assert shipped[0]["records"] == stored["records"]


RGB_AGENT_NAME = "models/checkpoints/crest_rgb.pt"
RGB_AGENT = ROOT / RGB_AGENT_NAME


def test_shipped_pixel_agent_sees_only_rgb_and_target_and_beats_random_3x_on_val(monkeypatch):
    """``crest_rgb.pt`` (issue 28): its detector is the shipped file, bound by its hash; scored
    on an env whose only observations are rgb and target (any request for more fails here), it
    beats 3x random on 40 val episodes; its stored test row is this file's."""
    from mjnav.observations import Sensors

    assert RGB_AGENT.stat().st_size <= 25 * 2**20
    doc = ckpt.load(RGB_AGENT)
    assert "optimizer" not in doc and doc["meta"]["commit"]
    detector = ROOT / doc["env"]["perception"]
    assert detector.parent == DETECTOR.parent
    assert doc["env"]["perception_sha256"] == file_sha256(detector)
    real = Sensors.observe
    asked: set[str] = set()

    def observe(self, pose, keys, target):
        asked.update(keys)
        return real(self, pose, keys, target)

    monkeypatch.setattr(Sensors, "observe", observe)
    torch.set_num_threads(1)
    result = evaluate("checkpoint", split="val", checkpoint=str(RGB_AGENT), episodes=40)
    assert asked == {"rgb", "target"} and result["observations"] == ["rgb", "target"]
    assert result["episodes"] == 40
    assert result["success"] >= 3 * RANDOM_VAL_SR, result["success"]
    test = json.loads((ROOT / "docs" / "results" / "test_crest_rgb.json").read_text())
    assert test["split"] == "test" and test["episodes"] == 1000
    assert test["checkpoint"] == RGB_AGENT_NAME
    assert test["checkpoint_sha256"] == file_sha256(RGB_AGENT), "its test row is another file's"
    assert test["observations"] == ["rgb", "target"]
