"""agents.crest.perception in the env and the trainer: the wrapper, a checkpoint that carries its
detector, a run that never reads ground truth, the pose cache and the backbone map."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from testpaths import REPO

torch = pytest.importorskip("torch")
pytest.importorskip("pycocotools")

import gymnasium as gym  # noqa: E402
from crest_helpers import TINY_TRAIN_ARGV, random_detector  # noqa: E402

import mjnav  # noqa: E402
from agents.crest import evaluate as crest_eval  # noqa: E402
from agents.crest import train  # noqa: E402
from agents.crest.agent import load_agent  # noqa: E402
from agents.crest.model.factory import make_policy  # noqa: E402
from agents.crest.perception import (  # noqa: E402
    Detector,
    LearnedDetections,
)
from agents.crest.rl import checkpoint as ckpt  # noqa: E402

ROOT = REPO
SHIPPED = ROOT / "models" / "perception" / "detector64.pt"


def test_wrapper_spaces_and_observations():
    det = random_detector()
    env = gym.make(
        mjnav.ENV_ID, scenes="bathroom_07", observations=("rgb", "target"), render_size=32
    )
    wrapped = LearnedDetections(env, det)
    try:
        space = wrapped.observation_space
        assert space["detections"].shape == (22, 6)
        assert space["detection_features"].shape == (22, det.appearance_dim)
        obs, _ = wrapped.reset(seed=0)
        assert space.contains(obs)
        np.testing.assert_array_equal(obs["detections"], det(obs["rgb"][None])[0])
        obs, *_ = wrapped.step(2)
        assert space.contains(obs)
        policy = make_policy(
            "crest",
            space,
            wrapped.action_space,
            backbone="light",
            d_model=32,
            nhead=2,
            dim_feedforward=32,
            lstm_hidden=32,
        )
        assert policy.encoder.local_feature.appearance_dim == det.appearance_dim
    finally:
        wrapped.close()


def test_training_with_a_learned_detector_travels_with_the_checkpoint(tmp_path, capsys):
    det_path = random_detector().save(tmp_path / "det.pt")
    out = tmp_path / "run"
    argv = [
        *TINY_TRAIN_ARGV,
        "--out",
        str(out),
        "--total-steps",
        "32",
        "--perception",
        str(det_path),
    ]
    assert train.main(argv) == 0
    doc = ckpt.load(out / "last.pt")
    assert doc["env"]["perception"] == str(det_path)
    assert len(doc["env"]["perception_sha256"]) == 64
    # The agent runs the detector on rgb itself: an env without detection labels suffices.
    env = gym.make(
        mjnav.ENV_ID, scenes="bathroom_07", observations=("rgb", "target"), render_size=32
    )
    try:
        agent = load_agent(out / "last.pt", env)
        obs, info = env.reset(seed=1)
        assert agent.act(obs, info) in range(6)
    finally:
        env.close()
    ev = ["--checkpoint", str(out / "last.pt"), "--episodes", "1", "--max-steps", "3", "--quiet"]
    assert crest_eval.main(ev) == 0
    # Another file at the same path is refused: the inputs would not be the training inputs.
    random_detector(seed=1).save(det_path)
    with pytest.raises(ValueError, match="not the file this checkpoint was trained with"):
        load_agent(out / "last.pt")
    resume = [*TINY_TRAIN_ARGV, "--out", str(out), "--resume", "--total-steps", "48"]
    assert train.main(resume) == 2
    assert "not the file this checkpoint was trained with" in capsys.readouterr().err
    bad = [*TINY_TRAIN_ARGV, "--out", str(tmp_path / "r2"), "--perception", "nope.pt"]
    assert train.main(bad) == 2
    assert "no such detector file" in capsys.readouterr().err


def test_a_run_from_pixels_never_asks_the_env_for_ground_truth(tmp_path, monkeypatch):
    """Training (its envs and its periodic eval) and ``mjnav eval`` of a learned-perception run
    observe rgb and target only: any request for depth, segmentation or ground-truth detections
    fails the run here."""
    from mjnav.observations import Sensors

    real = Sensors.observe
    asked: set[str] = set()

    def observe(self, pose, keys, target):
        asked.update(keys)
        privileged = set(keys) - {"rgb", "target"}
        assert not privileged, f"a from-pixels run asked the env for {sorted(privileged)}"
        return real(self, pose, keys, target)

    monkeypatch.setattr(Sensors, "observe", observe)
    det_path = random_detector().save(tmp_path / "det.pt")
    out = tmp_path / "run"
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "32", "--perception"]
    argv += [str(det_path), "--eval-every", "1", "--eval-episodes", "1", "--eval-max-steps", "3"]
    assert train.main(argv) == 0
    ev = ["--checkpoint", str(out / "last.pt"), "--episodes", "2", "--max-steps", "3", "--quiet"]
    assert crest_eval.main(ev) == 0
    assert asked == {"rgb", "target"}


def got_bytes(obs: dict) -> int:
    return obs["detections"].nbytes + obs["detection_features"].nbytes


def test_the_pose_cache_changes_nothing_but_the_work(monkeypatch):
    """With a ``PoseCache`` the observations are bit-identical to the detector's on every
    frame; a pose seen again is a hit and skips the network."""
    from agents.crest.perception.wrapper import PoseCache

    det = random_detector()  # the cached env's (the plain env has its own, with the same weights)
    calls = {"n": 0}
    real = det.predict

    def predict(rgb):
        calls["n"] += 1
        return real(rgb)

    monkeypatch.setattr(det, "predict", predict)
    make = lambda: gym.make(  # noqa: E731
        mjnav.ENV_ID, scenes="bathroom_07", observations=("rgb", "target"), render_size=32
    )
    cache = PoseCache(2**20)
    plain, cached = (
        LearnedDetections(make(), random_detector()),
        LearnedDetections(make(), det, cache),
    )
    try:
        # Left, right, left, right, then a full turn twice: poses seen again and again.
        actions = [1, 2, 1, 2, 0, 2, 2, 2, 2, 2, 2, 2, 2]
        a, _ = plain.reset(seed=4)
        b, _ = cached.reset(seed=4)
        for action in actions:
            for key in ("detections", "detection_features"):
                np.testing.assert_array_equal(a[key], b[key])
            a, *_ = plain.step(action)
            b, *_ = cached.step(action)
        assert cache.hits >= 4 and calls["n"] == cache.misses < len(actions) + 1
        b["detections"][:] = 7  # an observation never shares memory with the cache
        assert not (cache.get(next(iter(cache._data)))[0] == 7).any()
    finally:
        plain.close()
        cached.close()
    with pytest.raises(ValueError, match="max_bytes"):
        PoseCache(0)
    # Two detectors sharing one cache never read each other's outputs.
    other = LearnedDetections(make(), random_detector(seed=1), cache)
    try:
        c, _ = other.reset(seed=4)
        np.testing.assert_array_equal(
            c["detections"], random_detector(seed=1).predict(c["rgb"][None])[0][0]
        )
        assert random_detector(seed=1).fingerprint != det.fingerprint
        assert random_detector().fingerprint == random_detector().fingerprint
    finally:
        other.close()
    small = PoseCache(3 * got_bytes(b))  # room for three poses: the oldest goes first
    for i in range(5):
        small.put((i,), (b["detections"].copy(), b["detection_features"].copy()))
    assert len(small) == 3 and small.get((0,)) is None and small.get((4,)) is not None
    assert small.nbytes <= small.max_bytes


def test_workers_hand_the_policy_the_detectors_backbone_map(tmp_path):
    """With the policy's frozen CNN being the detector's backbone, the env's ``rgb_features``
    equal the map the policy would compute itself, and a run trains on them."""
    from agents.crest.perception.wrapper import MAP_KEY
    from agents.crest.rl.envs import shares_backbone_map
    from agents.crest.rl.presets import resolve

    det_path = random_detector().save(tmp_path / "det.pt")
    model = {"backbone_weights": str(det_path), "freeze_backbone": True, "backbone": "light"}
    cfg = resolve("quick", {"render_size": 32, "perception": str(det_path), "model": model})
    det = Detector.load(det_path)
    assert shares_backbone_map(cfg, det)
    assert not shares_backbone_map(dataclasses.replace(cfg, render_size=64), det)
    other = {**cfg.model, "global_grid": 2}
    assert not shares_backbone_map(dataclasses.replace(cfg, model=other), det)
    env = LearnedDetections(
        gym.make(
            mjnav.ENV_ID, scenes="bathroom_07", observations=("rgb", "target"), render_size=32
        ),
        det,
        backbone_map=True,
    )
    try:
        obs, _ = env.reset(seed=2)
        assert env.observation_space.contains(obs)
        policy = make_policy("crest", env.observation_space, env.action_space, **cfg.model)
        batch = {k: np.asarray(v)[None] for k, v in obs.items()}
        given = policy.precompute(batch)
        own = policy.precompute({k: v for k, v in batch.items() if k != MAP_KEY})
        assert "rgb" not in given and "rgb" not in own
        torch.testing.assert_close(
            torch.as_tensor(given[MAP_KEY]), own[MAP_KEY], rtol=1e-5, atol=1e-5
        )
    finally:
        env.close()
    out = tmp_path / "run"
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "32", "--perception"]
    argv += [str(det_path), "--model", f"backbone_weights={det_path}"]
    assert train.main(argv) == 0
    assert ckpt.load(out / "last.pt")["step"] == 32


def test_a_detector_can_read_more_pixels_than_the_policy(tmp_path, capsys):
    """``--policy-size``: the env renders at ``render_size`` for the detector, and the policy
    reads that frame area-resized (``resize_rgb``) in training, in the checkpoint's agent and in
    ``mjnav eval``; the detector's rows are those of the full-size frame."""
    from agents.crest.model.global_feature import resize_rgb
    from agents.crest.rl.presets import resolve

    det = random_detector(64)
    env = gym.make(
        mjnav.ENV_ID, scenes="bathroom_07", observations=("rgb", "target"), render_size=64
    )
    try:
        full = LearnedDetections(env, det)
        obs_full, _ = full.reset(seed=0)
        small = LearnedDetections(env, det, policy_size=32)
        assert small.observation_space["rgb"].shape == (32, 32, 3)
        obs, _ = small.reset(seed=0)
        assert small.observation_space.contains(obs)
        np.testing.assert_array_equal(obs["detections"], obs_full["detections"])
        want = resize_rgb(torch.as_tensor(obs_full["rgb"])[None], (32, 32))[0].numpy()
        np.testing.assert_array_equal(obs["rgb"], want)
        with pytest.raises(ValueError, match=r"policy_size must be in 1\.\.64"):
            LearnedDetections(env, det, policy_size=65)
    finally:
        env.close()
    with pytest.raises(ValueError, match="must be at most render_size"):
        resolve("quick", {"render_size": 32, "policy_size": 64})
    with pytest.raises(ValueError, match="learned detector's larger input"):
        resolve("quick", {"render_size": 64, "policy_size": 32})

    det_path = det.save(tmp_path / "det64.pt")
    out = tmp_path / "run"
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "32", "--render-size", "64"]
    argv += ["--policy-size", "32", "--perception", str(det_path)]
    assert train.main(argv) == 0
    doc = ckpt.load(out / "last.pt")
    assert (doc["env"]["render_size"], doc["env"]["policy_size"]) == (64, 32)
    agent = load_agent(out / "last.pt")
    assert agent.image_size == (32, 32)
    ev = ["--checkpoint", str(out / "last.pt"), "--episodes", "1", "--max-steps", "3", "--quiet"]
    assert crest_eval.main(ev) == 0
    # A resume keeps the policy's size: it fixes the network's input.
    again = [*TINY_TRAIN_ARGV, "--out", str(out), "--resume", "--render-size", "64"]
    again += ["--policy-size", "16"]
    assert train.main(again) == 2
    assert "different policy_size" in capsys.readouterr().err
