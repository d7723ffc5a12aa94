"""agents.crest.train --init-from: a new run that starts from another run's weights
(``agents.crest.rl.checkpoint.initialise``), among them a ground-truth run starting a run from
pixels."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from crest_helpers import TINY_TRAIN_ARGV, close_trainer, random_detector, trainer_from

import mjnav
from agents.crest import train
from agents.crest.agent import policy_space
from agents.crest.repo import file_sha256
from agents.crest.rl import checkpoint as ckpt

TINY = TINY_TRAIN_ARGV


@pytest.fixture(scope="module")
def gt_run(tmp_path_factory) -> Path:
    """A ground-truth run of one update: its last.pt."""
    out = tmp_path_factory.mktemp("gt") / "run"
    assert train.main([*TINY, "--out", str(out), "--total-steps", "16"]) == 0
    return out / "last.pt"


def test_a_ground_truth_run_starts_a_run_from_pixels_that_acts_as_it_did(gt_run, tmp_path):
    """The pixel run's network, started from the ground-truth weights, gives the ground-truth
    network's LSTM inputs on the same detection rows whatever the appearance vectors are: the
    appearance columns start at zero and every other weight is copied."""
    det_path = random_detector().save(tmp_path / "det.pt")
    out = tmp_path / "pixels"
    argv = [*TINY, "--out", str(out), "--total-steps", "32", "--perception", str(det_path)]
    t = trainer_from([*argv, "--init-from", str(gt_run)])
    try:
        src = ckpt.load(gt_run)
        gt_policy = ckpt.build_from_checkpoint(
            src, policy_space(src), gym.spaces.Discrete(len(mjnav.Action))
        )
        weights = t.policy.state_dict()
        for name, w in src["model"].items():
            if name == "encoder.local_feature.proj.weight":
                extra = weights[name].shape[1] - w.shape[1]
                assert extra == t.detector.appearance_dim
                assert torch.equal(
                    weights[name][:, :extra], torch.zeros_like(weights[name][:, :extra])
                )
                assert torch.equal(weights[name][:, extra:], w)
            else:
                assert torch.equal(weights[name], w), name
        assert t.init["sha256"] == file_sha256(gt_run)
        assert (t.step, t.update_idx, t.episodes) == (0, 0, 0)  # a new run, not a resume

        keys = ("rgb", "target", "detections")
        env = gym.make(mjnav.ENV_ID, scenes="bathroom_07", render_size=32, observations=keys)
        try:
            obs, _ = env.reset(seed=3)
        finally:
            env.close()
        rng = np.random.default_rng(0)  # any appearance vectors
        pixel_obs = {k: obs[k] for k in ("rgb", "target", "detections")}
        pixel_obs["detection_features"] = rng.normal(
            size=t.envs.single_observation_space["detection_features"].shape
        ).astype(np.float32)
        gt_obs = {k: obs[k] for k in ("rgb", "target", "detections")}
        batch = lambda o: {k: np.asarray(v)[None] for k, v in o.items()}  # noqa: E731
        gt_policy.eval()
        t.policy.eval()
        with torch.no_grad():
            want = gt_policy.encode(batch(gt_obs))
            got = t.policy.encode(batch(pixel_obs))
        torch.testing.assert_close(got, want, rtol=0, atol=1e-6)
    finally:
        close_trainer(t)
    # The run trains, records where it started, and a resume keeps that record.
    assert train.main([*argv, "--init-from", str(gt_run)]) == 0
    doc = ckpt.load(out / "last.pt")
    assert doc["init"]["path"] == str(gt_run) and doc["init"]["perception"] == "gt"
    assert doc["train_config"]["init_from"] == str(gt_run)
    assert train.main([*argv, "--resume", "--total-steps", "48"]) == 0
    assert ckpt.load(out / "last.pt")["init"] == doc["init"]


def test_init_from_a_checkpoint_of_another_network_says_what_differs(gt_run, tmp_path, capsys):
    base = [*TINY, "--out", str(tmp_path / "r"), "--total-steps", "16", "--init-from", str(gt_run)]
    assert train.main([*base, "--variant", "savn"]) == 2
    assert "is a 'crest' checkpoint; this run trains 'savn'" in capsys.readouterr().err
    assert train.main([*base, "--model", "lstm_layers=2"]) == 2
    err = capsys.readouterr().err
    assert "is another network" in err and "lstm" in err
    assert train.main([*base, "--model", "lstm_hidden=48"]) == 2
    assert "the model settings must match" in capsys.readouterr().err
    missing = [*TINY, "--out", str(tmp_path / "m"), "--init-from", str(tmp_path / "nope.pt")]
    assert train.main(missing) == 2
    assert "nope.pt" in capsys.readouterr().err


def test_a_resume_cannot_change_where_the_run_started(gt_run, tmp_path, capsys):
    out = tmp_path / "run"
    assert train.main([*TINY, "--out", str(out), "--total-steps", "16"]) == 0
    resume = [*TINY, "--out", str(out), "--resume", "--init-from", str(gt_run)]
    assert train.main(resume) == 2
    err = capsys.readouterr().err
    assert "cannot resume" in err and "init_from" in err


def test_a_learned_run_starts_only_a_run_of_the_same_detector_width(tmp_path, capsys):
    """Learned to learned copies every weight when the detectors' appearance widths agree, and
    refuses, naming both perceptions' widths, when they do not (no silent column shift)."""
    from agents.crest.perception import Detector, DetectorConfig, DetectorNet

    torch.manual_seed(0)
    narrow = Detector(DetectorNet(DetectorConfig(image_size=32, appearance_dim=16)))
    narrow_path = narrow.save(tmp_path / "narrow.pt")
    wide_path = random_detector().save(tmp_path / "wide.pt")
    src = tmp_path / "src"
    base = [*TINY, "--total-steps", "16"]
    assert train.main([*base, "--out", str(src), "--perception", str(narrow_path)]) == 0
    same = [*base, "--out", str(tmp_path / "same"), "--perception", str(narrow_path)]
    assert train.main([*same, "--init-from", str(src / "last.pt")]) == 0
    other = [*base, "--out", str(tmp_path / "other"), "--perception", str(wide_path)]
    assert train.main([*other, "--init-from", str(src / "last.pt")]) == 2
    err = capsys.readouterr().err
    assert "narrow.pt" in err and "start from a ground-truth run or one of the same detector" in err


def test_a_run_with_the_pretrained_global_backbone_takes_all_but_that_feature(gt_run, tmp_path):
    """The paper's ImageNet global feature from a trained run: a network whose global-feature
    backbone is EfficientNet-Lite0 takes every weight of the light-CNN run but that backbone
    (its pretrained ImageNet weights stay) and the 1x1 conv after it (a fresh draw), and says
    so in its record."""
    pytest.importorskip("efficientnet_lite_pytorch")
    from agents.crest.model.backbones import EfficientNetLite0

    src = ckpt.load(gt_run)
    assert src["train_config"]["model"]["backbone"] != "efficientnet_lite0"
    det_path = random_detector().save(tmp_path / "det.pt")
    out = tmp_path / "imagenet"
    argv = [*TINY, "--out", str(out), "--total-steps", "16", "--init-from", str(gt_run)]
    argv += ["--perception", str(det_path)]  # from pixels, as the comparison runs
    model = ["--model", "backbone=efficientnet_lite0", "--model", "backbone_weights=None"]
    t = trainer_from([*argv, *model])
    try:
        weights = t.policy.state_dict()
        own = ("encoder.global_feature.backbone.", "encoder.global_feature.conv.")
        for name, w in src["model"].items():
            if name == "encoder.local_feature.proj.weight":  # appearance columns at zero
                assert torch.equal(weights[name][:, -w.shape[1] :], w)
            elif not name.startswith(own):
                assert torch.equal(weights[name], w), name
        pretrained = EfficientNetLite0(pretrained=True).state_dict()
        for name, w in pretrained.items():
            assert torch.equal(weights[f"encoder.global_feature.backbone.{name}"], w), name
        conv = weights["encoder.global_feature.conv.weight"]
        assert conv.shape[1] == EfficientNetLite0.out_channels
        assert t.init["not_taken"] == [
            "encoder.global_feature.backbone",
            "encoder.global_feature.conv",
        ]
        # A source whose backbone is its preset's default (no --model override: the paper
        # preset's resnet18, say) is told apart by its resolved config, not its overrides.
        bare = dict(src, train_config={**src["train_config"], "model": {}})
        bare_path = ckpt.save(tmp_path / "bare.pt", bare)
        assert ckpt.initialise(t.policy, bare_path, "crest")["not_taken"] == t.init["not_taken"]
    finally:
        close_trainer(t)
    assert train.main([*argv, *model]) == 0  # and it trains
    assert ckpt.load(out / "last.pt")["step"] == 16


def test_a_frozen_backbone_keeps_the_run_s_own_weights_file(gt_run, tmp_path):
    """A frozen backbone is its ``backbone_weights`` file: a run that names another file than
    its source's keeps its own file's weights, and says so; the same file gives the source's
    tensors and nothing is reported."""
    other = random_detector(seed=5).save(tmp_path / "other.pt")
    argv = [*TINY, "--out", str(tmp_path / "r"), "--total-steps", "16", "--init-from", str(gt_run)]
    src = ckpt.load(gt_run)["model"]
    prefix = "encoder.global_feature.backbone."
    t = trainer_from([*argv, "--model", f"backbone_weights={other}"])
    try:
        mine = {n: w for n, w in t.policy.state_dict().items() if n.startswith(prefix)}
        assert mine and any(not torch.equal(w, src[n]) for n, w in mine.items())
        from agents.crest.perception import Detector

        detector = Detector.load(other).net.state_dict()
        for n, w in mine.items():
            assert torch.equal(w, detector[f"backbone.{n[len(prefix) :]}"]), n
        assert t.init["not_taken"] == ["encoder.global_feature.backbone"]
    finally:
        close_trainer(t)
    t = trainer_from(argv)  # the source's own file
    try:
        assert t.init["not_taken"] == []
        weights = t.policy.state_dict()
        assert all(torch.equal(weights[n], w) for n, w in src.items() if n.startswith(prefix))
    finally:
        close_trainer(t)
