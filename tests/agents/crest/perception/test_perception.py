"""agents.crest.perception: the dataset, the detector's layout and file, its training and resume,
its scores on known cases, the fast post-processing (in the env and the trainer:
test_from_pixels.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from testpaths import REPO

torch = pytest.importorskip("torch")

from crest_helpers import random_detector  # noqa: E402

pytest.importorskip("pycocotools")

import gymnasium as gym  # noqa: E402

import mjnav  # noqa: E402
from agents.crest.model.factory import make_policy  # noqa: E402
from agents.crest.perception import (  # noqa: E402
    Detector,
    dataset,
)
from agents.crest.perception import evaluate as det_eval  # noqa: E402
from agents.crest.perception import train as det_train  # noqa: E402
from agents.crest.perception.detector import rows_from_probs  # noqa: E402
from mjnav.observations import detections as gt_detections  # noqa: E402

ROOT = REPO
SHIPPED = ROOT / "models" / "perception" / "detector64.pt"


@pytest.fixture(scope="module")
def frames() -> dict:
    return dataset.generate(
        "val", frames_per_scene=6, size=32, scenes=["kitchen_21"], seed=3, progress=False
    )


def _train_and_val(tmp_path: Path, frames: dict) -> Path:
    """A data folder whose train and val splits are both ``frames``."""
    data = tmp_path / "data"
    dataset.save(data / "train.npz", frames)
    dataset.save(data / "val.npz", frames)
    return data


def test_dataset_is_deterministic_and_its_labels_agree(frames, tmp_path):
    again = dataset.generate(
        "val", frames_per_scene=6, size=32, scenes=["kitchen_21"], seed=3, progress=False
    )
    for key in dataset.ARRAYS:
        np.testing.assert_array_equal(frames[key], again[key], err_msg=key)
    assert frames["rgb"].shape == (6, 32, 32, 3) and frames["rgb"].dtype == np.uint8
    assert frames["visible"].shape == (6, 22) and frames["depth"].dtype == np.float16
    other = dataset.generate(
        "val", frames_per_scene=6, size=32, scenes=["kitchen_21"], seed=4, progress=False
    )
    assert not np.array_equal(frames["pose"], other["pose"])
    # Every heading and horizon is on the action grid; every frame's labels agree.
    assert set(np.unique(frames["pose"][:, 3])) <= {-30.0, 0.0, 30.0, 60.0}
    assert np.all(frames["pose"][:, 2] % 45 == 0)
    for i in range(6):
        inst, seg = frames["instance"][i], frames["segmentation"][i]
        assert np.array_equal(inst < 0, seg < 0)
        cats = {int(c) for c in np.unique(seg) if c >= 0}
        assert cats == set(np.flatnonzero(frames["detections"][i, :, 0]).tolist())
    path = tmp_path / "val.npz"
    dataset.save(path, frames)
    back = dataset.load(path)
    np.testing.assert_array_equal(back["segmentation"], frames["segmentation"])
    assert int(back["size"]) == 32 and list(back["scenes"]) == ["kitchen_21"]


def test_dataset_bad_input_is_refused_clearly(tmp_path):
    with pytest.raises(ValueError, match="split must be one of"):
        dataset.generate("training")
    with pytest.raises(ValueError, match="not in the val split"):
        dataset.generate("val", scenes=["kitchen_01"], progress=False)
    with pytest.raises(FileNotFoundError, match=r"python -m agents\.crest\.perception\.dataset"):
        dataset.load(tmp_path / "nope.npz")
    for bad in ({"split": "val", "procedural": 2}, {"split": "train", "procedural": 0}):
        with pytest.raises(ValueError, match="procedural rooms"):
            dataset.generate(bad.pop("split"), progress=False, **bad)


def test_train_frames_from_procedural_rooms_are_reproducible_and_never_catalogue_rooms():
    kw = dict(size=32, frames_per_scene=3, seed=5, progress=False, procedural=2)
    data = dataset.generate("train", **kw)
    names = [str(s) for s in data["scenes"]]
    assert names == [
        f"{k}_p{i}" for k in ("kitchen", "living_room", "bedroom", "bathroom") for i in range(2)
    ]
    assert data["rgb"].shape == (24, 32, 32, 3)
    again = dataset.generate("train", **kw)
    for key in dataset.ARRAYS:
        np.testing.assert_array_equal(data[key], again[key], err_msg=key)
    # Two rooms of one kind are two rooms: their frames differ.
    assert not np.array_equal(data["rgb"][:3], data["rgb"][3:6])
    for i in range(len(data["rgb"])):  # every frame's labels agree, as for catalogue rooms
        cats = {int(c) for c in np.unique(data["segmentation"][i]) if c >= 0}
        assert cats == set(np.flatnonzero(data["detections"][i, :, 0]).tolist())


def test_rows_follow_the_ground_truth_layout_for_the_largest_region():
    h = w = 16
    label = np.full((h, w), 22)
    label[1:4, 1:6] = 3  # the larger region of category 3
    label[10:12, 10:12] = 3  # a smaller one, elsewhere
    label[6:9, 12:15] = 5
    probs = np.full((1, 23, h, w), 0.01)
    probs[0, label, np.arange(h)[:, None], np.arange(w)[None, :]] = 0.8
    probs[0, 3, 1, 1] = 0.6  # the score is the mean probability over the chosen region
    rows, regions = rows_from_probs(probs)
    # The same frame as instances through the env's own ground-truth detector.
    inst = np.full((h, w), -1)
    inst[1:4, 1:6], inst[10:12, 10:12], inst[6:9, 12:15] = 0, 1, 2
    gt = gt_detections(inst, np.array([3, 3, 5]))
    np.testing.assert_allclose(rows[0, :, 1:], gt[:, 1:], atol=1e-6)
    assert rows[0, 3, 0] == pytest.approx((14 * 0.8 + 0.6) / 15, abs=1e-6)
    assert rows[0, 5, 0] == pytest.approx(0.8) and rows[0, 0, 0] == 0.0
    assert regions[0, 3].sum() == 15 and not regions[0, 3, 10, 10]


def test_detector_api_shapes_determinism_and_file_round_trip(tmp_path):
    det = random_detector()
    rgb = np.random.default_rng(0).integers(0, 256, (3, 32, 32, 3), dtype=np.uint8)
    rows, feats = det.predict(rgb)
    assert rows.shape == (3, 22, 6) and rows.dtype == np.float32
    assert feats.shape == (3, 22, det.appearance_dim) and feats.dtype == np.float32
    np.testing.assert_array_equal(det(rgb), rows)
    np.testing.assert_array_equal(det.features(rgb), feats)
    assert np.all(feats[rows[:, :, 0] == 0] == 0)  # no row, no appearance vector
    assert np.all((rows >= 0) & (rows <= 1))
    # Other image sizes are resized to the detector's.
    assert det(np.repeat(np.repeat(rgb, 2, 1), 2, 2)).shape == (3, 22, 6)
    path = det.save(tmp_path / "det.pt")
    doc = torch.load(path, weights_only=True)  # weights and config only
    assert doc["format"] == "mjnav-detector" and "optimizer" not in doc
    back = Detector.load(path)
    np.testing.assert_array_equal(back(rgb), rows)
    with pytest.raises(ValueError, match=r"uint8 \[N, H, W, 3\]"):
        det(rgb[0])
    (tmp_path / "junk.pt").write_bytes(b"not a detector")
    with pytest.raises(ValueError, match="not a readable detector file"):
        Detector.load(tmp_path / "junk.pt")
    with pytest.raises(FileNotFoundError, match=r"perception\.train"):
        Detector.load(tmp_path / "missing.pt")


def test_backbone_weights_load_into_the_agents_light_cnn(tmp_path):
    det = random_detector()
    path = tmp_path / "backbone.pt"
    torch.save(det.backbone_state_dict(), path)
    env_space = mjnav.observations.observation_space(("rgb", "target", "detections"), 32)
    policy = make_policy(
        "crest",
        env_space,
        gym.spaces.Discrete(6),
        backbone="light",
        backbone_weights=str(path),
        d_model=32,
        nhead=2,
        dim_feedforward=32,
        lstm_hidden=32,
        num_layers=1,
    )
    cnn = policy.encoder.global_feature.backbone
    for k, v in det.backbone_state_dict().items():
        assert torch.equal(cnn.state_dict()[k], v), k


def test_detector_training_writes_a_loadable_file_and_resumes(tmp_path, frames, monkeypatch):
    data = _train_and_val(tmp_path, frames)
    work, out = tmp_path / "work", tmp_path / "det.pt"
    kw = {"epochs": 2, "batch_size": 4, "threads": 1, "work": work, "progress": False}
    real_val_loss, calls = det_train.val_loss, []

    def interrupted_in_epoch_2(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real_val_loss(*args, **kwargs)

    monkeypatch.setattr(det_train, "val_loss", interrupted_in_epoch_2)
    with pytest.raises(KeyboardInterrupt):
        det_train.train(data, out, **kw)
    assert not out.exists() and (work / "log.jsonl").read_text().count("\n") == 1
    monkeypatch.setattr(det_train, "val_loss", real_val_loss)
    with pytest.raises(ValueError, match="give the same values"):
        det_train.train(data, out, **{**kw, "epochs": 3}, resume=True)
    det = det_train.train(data, out, **kw, resume=True)
    assert (work / "log.jsonl").read_text().count("\n") == 2  # epoch 2 only, after epoch 1
    back = Detector.load(out)
    assert back.meta["train_frames"] == 6 and back.config.image_size == 32
    for k, v in det.net.state_dict().items():
        assert torch.equal(back.net.state_dict()[k], v), k
    # The interrupted and resumed run ends where one uninterrupted run ends.
    whole = det_train.train(data, tmp_path / "whole.pt", **{**kw, "work": tmp_path / "w2"})
    for k, v in whole.net.state_dict().items():
        assert torch.equal(det.net.state_dict()[k], v), k


def test_average_precision_and_objectnav_rates_on_known_cases(frames):
    gt = frames["detections"]
    m, per = det_eval.average_precision(gt, gt, 32)
    assert m == pytest.approx(1.0) and set(per) == set(np.flatnonzero(gt[:, :, 0].any(0)))
    assert det_eval.average_precision(np.zeros_like(gt), gt, 32)[0] == 0.0
    rates = det_eval.objectnav_rates(gt, frames["visible"], frames["segmentation"])
    assert rates["false_detection_rate"] == 0.0  # the ground truth never reports an absent one
    flooded = gt.copy()
    flooded[:, :, 0] = 1.0
    assert (
        det_eval.objectnav_rates(flooded, frames["visible"], frames["segmentation"])[
            "false_detection_rate"
        ]
        == 1.0
    )


def test_near_target_frames_are_deterministic_and_see_more_targets():
    kw = {"frames_per_scene": 12, "size": 32, "scenes": ["bedroom_21"], "seed": 5}
    near = dataset.generate("val", near=1.0, progress=False, **kw)
    again = dataset.generate("val", near=1.0, progress=False, **kw)
    uniform = dataset.generate("val", progress=False, **kw)
    np.testing.assert_array_equal(near["rgb"], again["rgb"])
    assert float(near["near"]) == 1.0 and float(uniform["near"]) == 0.0
    assert near["visible"].sum() > uniform["visible"].sum()
    with pytest.raises(ValueError, match="near must be a fraction"):
        dataset.generate("val", near=1.5, progress=False, **kw)


def test_breakdown_per_category_and_by_size(frames):
    gt, vis, seg = frames["detections"], frames["visible"], frames["segmentation"]
    per, sizes = det_eval.breakdown(gt, vis, seg)
    assert sum(b["pairs"] for b in sizes) == int(vis.sum())
    assert sum(v["visible_pairs"] for v in per.values()) == int(vis.sum())
    for row in per.values():  # the ground truth finds every category it sees, and no other
        assert row["false_detection_rate"] in (None, 0.0)
    silent = np.zeros_like(gt)
    per0, sizes0 = det_eval.breakdown(silent, vis, seg)
    assert all(b["recall"] in (None, 0.0) for b in sizes0)
    assert all(v["recall_at_success"] in (None, 0.0) for v in per0.values())


def test_the_fast_post_processing_matches_the_softmax_everywhere_path(frames):
    """``predict`` computes the softmax only on detected regions; its rows and appearance
    vectors equal those of the full softmax (``rows_from_probs``) up to float rounding."""
    import torch.nn.functional as F

    det = random_detector()
    rgb = frames["rgb"]
    with torch.inference_mode():
        probs, appearance = det.probabilities(rgb)
    rows0, regions = rows_from_probs(probs.numpy())
    n, c = rows0.shape[:2]
    reg = torch.from_numpy(regions).float()
    h, w = appearance.shape[-2:]
    reg = F.adaptive_avg_pool2d(reg.view(n * c, 1, *reg.shape[-2:]), (h, w)).view(n, c, -1)
    mass = reg.sum(-1, keepdim=True)
    feats0 = torch.bmm(reg, appearance.flatten(2).transpose(1, 2)) / mass.clamp_min(1e-6)
    feats0 = (feats0 * (mass > 0)).numpy()
    rows1, feats1 = det.predict(rgb)
    assert (rows0[..., 0] > 0).sum() > 0  # a random detector reports plenty
    np.testing.assert_array_equal(rows1[..., 1:], rows0[..., 1:])
    np.testing.assert_allclose(rows1[..., 0], rows0[..., 0], atol=1e-6)
    np.testing.assert_allclose(feats1, feats0, atol=1e-5)


def test_favoured_categories_are_drawn_more_often_by_the_near_frames():
    from mjnav.catalog import CATEGORIES

    kw = {"frames_per_scene": 24, "size": 32, "scenes": ["bedroom_21"], "seed": 5, "near": 1.0}
    plain = dataset.generate("val", progress=False, **kw)
    present = np.flatnonzero(plain["visible"].any(0))
    cat = int(present[np.argmin(plain["visible"][:, present].sum(0))])  # the least seen one
    favoured = dataset.generate("val", progress=False, favour=[CATEGORIES[cat]], **kw)
    assert list(favoured["favour"]) == [CATEGORIES[cat]] and list(plain["favour"]) == []
    assert favoured["visible"][:, cat].sum() > plain["visible"][:, cat].sum()
    with pytest.raises(ValueError, match="favour: unknown categories \\['Teapot'\\]"):
        dataset.generate("val", progress=False, favour=["Teapot"], **kw)


def test_detector_training_can_start_from_another_detectors_weights(tmp_path, frames):
    data = _train_and_val(tmp_path, frames)
    start = tmp_path / "start.pt"
    random_detector(32, seed=7).save(start)
    kw = {"epochs": 1, "batch_size": 4, "threads": 1, "progress": False}
    # At a learning rate of ~0 the fine-tune ends where it started; from scratch it would not.
    tuned = det_train.train(
        data, tmp_path / "t.pt", lr=1e-12, work=tmp_path / "w", init_from=start, **kw
    )
    for k, v in Detector.load(start).net.state_dict().items():
        torch.testing.assert_close(tuned.net.state_dict()[k], v, atol=1e-6, rtol=0, msg=k)
    assert tuned.meta["init_from"]["path"] == str(start)
    assert len(tuned.meta["init_from"]["sha256"]) == 64
    # --resume refuses a run that started from other weights (or from none).
    with pytest.raises(ValueError, match="give the same values"):
        det_train.train(data, tmp_path / "t.pt", lr=1e-12, work=tmp_path / "w", resume=True, **kw)
    random_detector(64).save(tmp_path / "d64.pt")
    with pytest.raises(ValueError, match="data is 32 px but the config wants 64"):
        det_train.train(
            data, tmp_path / "x.pt", work=tmp_path / "x", init_from=tmp_path / "d64.pt", **kw
        )


def test_a_detector_fine_tuned_at_another_size_keeps_its_weights(tmp_path, frames):
    """``resize=True``: a 64 px detector's weights start a 32 px one (the network is fully
    convolutional); at a learning rate of ~0 it ends with the same weights, now at 32 px."""
    data = _train_and_val(tmp_path, frames)
    start = tmp_path / "d64.pt"
    random_detector(64, seed=3).save(start)
    kw = {"epochs": 1, "batch_size": 4, "threads": 1, "progress": False, "lr": 1e-12}
    tuned = det_train.train(
        data, tmp_path / "r.pt", work=tmp_path / "w", init_from=start, resize=True, **kw
    )
    assert tuned.config.image_size == 32 and tuned.meta["resized_from"] == 64
    for k, v in Detector.load(start).net.state_dict().items():
        torch.testing.assert_close(tuned.net.state_dict()[k], v, atol=1e-6, rtol=0, msg=k)
    rows, _ = Detector.load(tmp_path / "r.pt").predict(frames["rgb"][:2])
    assert rows.shape == (2, 22, 6)
    # The same size needs no resize and records none.
    same = det_train.train(
        data, tmp_path / "s.pt", work=tmp_path / "s", init_from=tmp_path / "r.pt", **kw
    )
    assert same.meta["resized_from"] is None


def test_a_detector_on_the_pretrained_efficientnet_trunk(tmp_path):
    """``DetectorConfig(backbone="efficientnet_lite0")``: the wheel's ImageNet weights in the
    trunk, the same outputs as the light CNN's at its own widths (stride-16 map of 112
    channels), a file that loads back to the same rows, and no backbone for the agent's light
    CNN."""
    from agents.crest.model.backbones import EfficientNetLite0
    from agents.crest.perception import DetectorConfig, DetectorNet

    torch.manual_seed(0)
    net = DetectorNet(DetectorConfig(image_size=32, backbone="efficientnet_lite0"))
    pretrained = EfficientNetLite0(pretrained=True).state_dict()
    for k, v in net.backbone.state_dict().items():
        assert torch.equal(v, pretrained[k]), k
    det = Detector(net)
    assert det.map_shape() == (112, 2, 2)
    rgb = np.random.default_rng(1).integers(0, 256, (2, 32, 32, 3), dtype=np.uint8)
    rows, feats = det.predict(rgb)
    assert rows.shape == (2, 22, 6) and feats.shape == (2, 22, det.appearance_dim)
    back = Detector.load(det.save(tmp_path / "eff.pt"))
    assert back.config.backbone == "efficientnet_lite0"
    np.testing.assert_array_equal(back(rgb), rows)
    with pytest.raises(ValueError, match="only a 'light' one loads"):
        det.backbone_state_dict()
    with pytest.raises(ValueError, match="backbone must be one of"):
        DetectorConfig(backbone="resnet50")


def test_instance_boxes_are_the_ground_truths_boxes_and_a_perfect_head_has_no_loss(frames):
    """``instance_boxes`` gives each target pixel the box that ``mjnav.observations.detections``
    draws for its instance (checked at each category's largest instance, the one the ground
    truth reports); raw outputs that encode exactly those boxes give a box loss of ~0, and a
    shifted head a positive one."""
    inst = torch.from_numpy(frames["instance"])
    fg, boxes, weight = det_train.instance_boxes(inst)
    assert fg.sum() == len(boxes) == len(weight) and float(weight.sum()) == pytest.approx(1.0)
    assert torch.equal(fg, inst >= 0)
    n, s = inst.shape[0], inst.shape[-1]
    per_pixel = torch.zeros(n, s, s, 4)
    per_pixel[fg] = boxes
    checked = 0
    for i in range(n):
        gt, inst_i, seg = (frames[k][i] for k in ("detections", "instance", "segmentation"))
        for cat in np.flatnonzero(gt[:, 0]):
            ids, counts = np.unique(inst_i[seg == cat], return_counts=True)
            largest = ids[np.argmax(counts)]  # the ground truth's choice (the first on ties)
            ys, xs = np.nonzero(inst_i == largest)
            np.testing.assert_allclose(per_pixel[i, ys[0], xs[0]].numpy(), gt[cat, 1:5], atol=1e-6)
            checked += 1
    assert checked >= 6
    # Raw outputs that encode the true distances (the inverse of box_edges' softplus).
    cx = (torch.arange(s) + 0.5) / s
    x, y = cx.view(1, 1, s).expand(n, s, s), cx.view(1, s, 1).expand(n, s, s)
    dist = torch.stack(
        [
            x - per_pixel[..., 0],
            y - per_pixel[..., 1],
            per_pixel[..., 2] - x,
            per_pixel[..., 3] - y,
        ],
        1,
    ).clamp_min(1e-4)
    raw = torch.log(torch.expm1(dist.double())).float()  # full resolution: no upsampling blur
    assert float(det_train.box_loss(raw, inst)) < 1e-4
    assert float(det_train.box_loss(raw + 1.0, inst)) > 0.1
    assert float(det_train.box_loss(raw, torch.full_like(inst, -1))) == 0.0


def test_a_box_head_reports_the_largest_instance_where_regions_merge_two():
    """Two instances of one category that touch make one connected region: without a box head
    the row's box spans both; with one (each pixel predicting its own instance's box) the row is
    the larger instance, with its box and its pixel share, as the ground truth's row is."""
    from agents.crest.perception.detector import rows_from_logits

    s, cat = 16, 4
    logits = torch.zeros(1, 23, s, s)
    logits[0, 22] = 5.0  # background
    big = (slice(2, 8), slice(2, 10))  # rows 2-7, columns 2-9: 48 pixels
    small = (slice(4, 6), slice(10, 12))  # touches the big one on its right: 4 pixels
    instance = np.full((s, s), -1, np.int16)
    instance[big], instance[small] = 0, 1
    for part in (big, small):
        logits[0, cat][part] = 10.0
    boxes = torch.zeros(1, 4, s, s)
    for ys, xs in (big, small):
        box = torch.tensor([xs.start / s, ys.start / s, xs.stop / s, ys.stop / s])
        boxes[0, :, ys, xs] = box.view(4, 1, 1)
    merged, _ = rows_from_logits(logits)
    np.testing.assert_allclose(merged[0, cat, 1:5], [2 / s, 2 / s, 12 / s, 8 / s])
    rows, regions = rows_from_logits(logits, boxes)
    truth = gt_detections(instance, np.array([cat, cat]))
    np.testing.assert_allclose(rows[0, cat, 1:], truth[cat, 1:], atol=1e-6)
    assert regions[0][cat].sum() == 48 and rows[0, cat, 0] > 0.99
    assert np.count_nonzero(rows[0, :, 0]) == 1


def test_a_box_head_starts_fresh_on_a_detectors_weights_and_round_trips(tmp_path, frames):
    data = _train_and_val(tmp_path, frames)
    start = tmp_path / "start.pt"
    random_detector(32, seed=7).save(start)
    kw = {"epochs": 1, "batch_size": 4, "threads": 1, "progress": False}
    det = det_train.train(
        data, tmp_path / "b.pt", lr=1e-12, work=tmp_path / "w", init_from=start, box_head=True, **kw
    )
    assert det.config.box_head and det.meta["box_head"] is True
    assert torch.all(det.net.boxes.bias == -3.0)  # the head is fresh: lr ~0 left its init
    for k, v in Detector.load(start).net.state_dict().items():  # the rest is the start's
        torch.testing.assert_close(det.net.state_dict()[k], v, atol=1e-6, rtol=0, msg=k)
    log = [json.loads(line) for line in (tmp_path / "w" / "log.jsonl").read_text().splitlines()]
    assert np.isfinite(log[-1]["val_box_loss"]) and log[-1]["val_box_loss"] > 0
    back = Detector.load(tmp_path / "b.pt")
    assert back.config.box_head and back.fingerprint == det.fingerprint
    rows, _ = back.predict(frames["rgb"][:3])
    again, _ = det.predict(frames["rgb"][:3])
    np.testing.assert_array_equal(rows, again)
    assert rows.shape == (3, 22, 6) and np.all(rows[..., 1:5] >= 0) and np.all(rows[..., 1:5] <= 1)
    from agents.crest.perception import DetectorConfig

    with pytest.raises(ValueError, match="box_head must be a bool"):
        DetectorConfig(box_head=1)
    with pytest.raises(ValueError, match="the given config has no box head"):
        det_train.train(
            data,
            tmp_path / "c.pt",
            work=tmp_path / "c",
            config=DetectorConfig(image_size=32),
            box_head=True,
            **kw,
        )
    # Files made before the option existed have no box head (their config lacks the key).
    doc = torch.load(SHIPPED, map_location="cpu", weights_only=True)
    assert "box_head" not in doc["config"] and not Detector.load(SHIPPED).config.box_head


def test_the_vote_finds_the_largest_instance_also_past_the_sample_and_for_point_boxes():
    """``largest_instance``: 700 pixels of one box against 300 of another (more than
    ``VOTE_PIXELS``, so the vote runs on a sample) picks the 700; zero-area boxes (a one-pixel
    wide object's, IoU 0 with anything) still agree with their own copies."""
    from agents.crest.perception.detector import VOTE_PIXELS, largest_instance

    a, b = [0.1, 0.1, 0.3, 0.3], [0.5, 0.5, 0.9, 0.9]
    boxes = np.array([a] * 300 + [b] * 700, np.float32)
    assert len(boxes) > VOTE_PIXELS
    members = largest_instance(boxes)
    assert members.sum() == 700 and members[300:].all()
    line = [0.1, 0.1, 0.1, 0.2]  # zero width
    members = largest_instance(np.array([line, line, [0.3, 0.3, 0.4, 0.4]], np.float32))
    assert members.tolist() == [True, True, False]
