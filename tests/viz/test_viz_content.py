"""What a recording holds, value for value against the env: RGB pixels, depth in metres,
segmentation ids, detection boxes in pixels, reward / return / DTS per step and the episode SPL
(against ``mjnav.metrics.spl``)."""

from __future__ import annotations

import numpy as np
import pytest
from rrd_helpers import make_env, read_rrd

import mjnav
from mjnav import metrics
from mjnav.rules import Action
from viz import RerunRecorder

SIZE = 64


class DetourOracle:
    """Two left turns, then the oracle (which replans): a success with a longer path than the
    optimal one, so its SPL is below 1."""

    def __init__(self, env):
        self.inner, self.n = mjnav.ShortestPathAgent(env), 0

    def act(self, obs, info):
        self.n += 1
        return Action.ROTATE_LEFT if self.n <= 2 else self.inner.act(obs, info)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """One recorded episode (raw RGB) and what the env returned at each tick."""
    path = tmp_path_factory.mktemp("content") / "ep.rrd"
    env = RerunRecorder(make_env(), path, jpeg_quality=None, map_size=64)
    obs, info = env.reset(seed=3)
    agent = DetourOracle(env)
    ticks = [(obs, info, 0.0)]
    while True:
        obs, reward, term, trunc, info = env.step(agent.act(obs, info))
        ticks.append((obs, info, float(reward)))
        if term or trunc:
            break
    env.close()
    return read_rrd(path), ticks


def _buffers(cols: dict, prefix: str) -> list[np.ndarray]:
    return [np.asarray(b[0], dtype=np.uint8) for b in cols[f"{prefix}:buffer"]]


def test_rgb_frames_are_the_envs_pixels(recorded):
    data, ticks = recorded
    frames = _buffers(data["/world/agent/camera/rgb"], "Image")
    assert len(frames) == len(ticks)
    for frame, (obs, _, _) in zip(frames, ticks, strict=True):
        np.testing.assert_array_equal(frame.reshape(SIZE, SIZE, 3), obs["rgb"])


def test_depth_is_millimetres_of_the_envs_metres(recorded):
    data, ticks = recorded
    cols = data["/world/agent/camera/depth"]
    assert all(m == [1000.0] for m in cols["DepthImage:meter"])
    for buf, (obs, _, _) in zip(_buffers(cols, "DepthImage"), ticks, strict=True):
        mm = buf.view("<u2").reshape(SIZE, SIZE)
        metres = mm.astype(np.float64) / 1000.0
        depth = obs["depth"].astype(np.float64)
        near = depth < 65.535  # uint16 millimetres: clipped at 65.535 m (the far plane beyond)
        assert (mm[~near] == 65535).all()
        # At most 1 mm below the float depth (truncation), never above.
        diff = depth[near] - metres[near]
        assert diff.min() >= -1e-6 and diff.max() < 1e-3 + 1e-6
        assert 0.05 < np.median(metres) < 20.0  # metres, not millimetres or a normalised depth


def test_segmentation_is_the_category_id_plus_one(recorded):
    data, ticks = recorded
    cols = data["/world/agent/camera/segmentation"]
    seen = set()
    for buf, (obs, _, _) in zip(_buffers(cols, "SegmentationImage"), ticks, strict=True):
        cls = buf.reshape(SIZE, SIZE).astype(np.int16) - 1  # class 0 = no category (-1)
        np.testing.assert_array_equal(cls, obs["segmentation"])
        seen |= set(np.unique(cls).tolist())
    assert len(seen - {-1}) >= 1  # the episode sees some category


def test_detection_boxes_are_the_rows_scaled_to_pixels(recorded):
    data, ticks = recorded
    cols = data["/world/agent/camera/detections"]
    boxes_seen = 0
    for centers, halves, ids, (obs, _, _) in zip(
        cols["Boxes2D:centers"], cols["Boxes2D:half_sizes"], cols["Boxes2D:class_ids"], ticks,
        strict=True,
    ):  # fmt: skip
        rows = obs["detections"]
        hit = np.flatnonzero(rows[:, 0] > 0)
        assert list(ids or []) == (hit + 1).tolist()
        if not len(hit):
            continue
        x1, y1, x2, y2 = (rows[hit, k] * SIZE for k in (1, 2, 3, 4))
        want_c = np.stack([(x1 + x2) / 2, (y1 + y2) / 2], axis=1)
        want_h = np.stack([(x2 - x1) / 2, (y2 - y1) / 2], axis=1)
        np.testing.assert_allclose(np.asarray(centers), want_c, atol=1e-3)
        np.testing.assert_allclose(np.asarray(halves), want_h, atol=1e-3)
        boxes_seen += len(hit)
    assert boxes_seen > 0  # the oracle ends with its target in view


def test_reward_return_and_dts_per_step_match_the_env(recorded):
    data, ticks = recorded

    def series(entity):
        return [s[0] for s in data[entity]["Scalars:scalars"]]

    rewards = [r for _, _, r in ticks]
    assert series("/metrics/reward") == pytest.approx(rewards, abs=1e-6)
    assert series("/metrics/return") == pytest.approx(np.cumsum(rewards).tolist(), abs=1e-5)
    dts = [float(i["distance_to_success"]) for _, i, _ in ticks]
    assert series("/metrics/distance_to_success") == pytest.approx(dts, abs=1e-6)
    assert dts[-1] == 0.0 and max(dts) > 0.0


def test_episode_spl_is_mjnav_metrics_spl(recorded):
    data, ticks = recorded
    last = ticks[-1][1]
    assert last["success"]
    optimal, length = int(ticks[0][1]["optimal_length"]), int(last["episode_length"])
    want = metrics.spl([True], [optimal], [length])
    assert want < 1.0  # the detour makes the path longer than the optimal one
    (logged,) = [s[0] for s in data["/episodes/spl"]["Scalars:scalars"]]
    assert logged == pytest.approx(want, rel=1e-9)
    assert [s[0] for s in data["/episodes/length"]["Scalars:scalars"]] == [float(length)]
