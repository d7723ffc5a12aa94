"""Tests for viz: recordings read back with rerun.chunk, interrupts, bad paths, training logs."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rerun")

from rrd_helpers import (
    REPO,
    RERUN_CLI,
    make_env,
    read_rrd,
    rerun_cli_missing,
    run_episode,
    verify,
)

import mjnav
from viz import RecordingPathError, RerunRecorder, TrainingLogger, episode_blueprint
from viz.blueprint import TRAINING_COUNTERS, TRAINING_PLOTS, training_blueprint
from viz.episode import camera_rotation
from viz.snapshot import composite


def test_recording_reads_back(tmp_path):
    path = tmp_path / "run.rrd"
    env = RerunRecorder(make_env(max_episode_steps=6), path, jpeg_quality=80, map_size=128)
    agent = mjnav.RandomAgent(6, seed=1)
    episodes = [run_episode(env, mjnav.ShortestPathAgent(env), seed=0), run_episode(env, agent)]
    assert not path.exists()  # still the .partial file until close()
    env.close()
    infos = [i for ep in episodes for i in ep]

    data = read_rrd(path)
    for entity in (
        "/world/agent",
        "/world/agent/camera",
        "/world/agent/camera/rgb",
        "/world/agent/camera/depth",
        "/world/agent/camera/segmentation",
        "/world/agent/camera/detections",
        "/world/trajectory",
        "/world/room/walls",
        "/world/room/furniture",
        "/world/room/objects",
        "/world/room/targets",
        "/map/image",
        "/map/path",
        "/metrics/reward",
        "/metrics/success",
        "/metrics/last_action_success",
        "/log/actions",
        "/episode/info",
    ):
        assert entity in data, f"missing {entity}; have {sorted(data)}"
    # One ego frame per observation: the reset frame plus one per step, on distinct step ticks.
    rgb = data["/world/agent/camera/rgb"]
    assert len(rgb["step"]) == len(infos) == sum(len(ep) for ep in episodes)
    assert sorted(rgb["step"]) == list(range(len(infos)))
    assert rgb["episode"] == [e for e, ep in enumerate(episodes) for _ in ep]
    assert len(data["/world/agent/camera/depth"]["step"]) == len(infos)
    # The logged floor pose matches the env's info at every tick.
    agent_cols = data["/world/agent"]
    trans = np.array([t[0] for t in agent_cols["Transform3D:translation"]])
    angles = np.degrees([r[0]["angle"] for r in agent_cols["Transform3D:rotation_axis_angle"]])
    poses = np.array([i["pose"] for i in infos])
    np.testing.assert_allclose(trans[:, :2], poses[:, :2], atol=1e-5)
    np.testing.assert_allclose(angles, poses[:, 2], atol=1e-3)
    # The eye transform carries the pitch: forward = third column of the logged rotation.
    cam = data["/world/agent/camera"]
    mats = [m for m in cam["Transform3D:mat3x3"] if m is not None]
    assert len(mats) == len(infos)
    for m, p in zip(mats, poses, strict=True):
        fwd = np.asarray(m[0]).reshape(3, 3, order="F")[:, 2]
        assert np.isclose(-np.degrees(np.arcsin(fwd[2])), p[3], atol=1e-3)
    # Reward and success scalars per tick; the room once per episode.
    assert len(data["/metrics/reward"]["step"]) == len(infos)
    success = [s[0] for s in data["/metrics/success"]["Scalars:scalars"]]
    assert success == [float(i["success"]) for i in infos]
    assert len(data["/world/room/walls"]["step"]) == len(episodes)
    assert len(data["/episodes/success"]["step"]) == len(episodes)
    verify(path)
    # The still used for the README decodes the logged frames.
    img = composite(path, panel=32)
    assert img.size == (4 * 32 + 3 * 8, 32)


def test_camera_rotation_points_forward():
    np.testing.assert_allclose(camera_rotation(0.0) @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(
        camera_rotation(0.0) @ [0, 1, 0], [0, 0, -1], atol=1e-12
    )  # image down
    down = camera_rotation(30.0) @ [0, 0, 1]
    assert down[2] < 0  # positive pitch looks down (AI2-THOR horizon)


def test_hard_kill_leaves_recoverable_partial(tmp_path):
    path = tmp_path / "killed.rrd"
    script = textwrap.dedent(
        f"""
        import os, gymnasium as gym, mjnav
        from viz import RerunRecorder
        env = RerunRecorder(gym.make(mjnav.ENV_ID, scenes="kitchen_01", render_size=32),
                            {str(path)!r}, map_size=64)
        agent = mjnav.ShortestPathAgent(env)
        obs, info = env.reset(seed=0)
        agent.reset()
        while True:
            obs, r, te, tr, info = env.step(agent.act(obs, info))
            if te or tr:
                break
        obs, info = env.reset()
        agent.reset()
        env.step(agent.act(obs, info))
        os._exit(9)  # no cleanup at all, like SIGKILL
        """
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    res = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, timeout=120)
    assert res.returncode == 9, res.stderr.decode()
    partial = Path(str(path) + ".partial")
    assert partial.exists() and not path.exists()
    with pytest.warns(match="no footer"):  # rerun reads a footerless file by scanning it
        data = read_rrd(partial)
    assert set(data["/world/agent/camera/rgb"]["episode"]) == {0}
    if rerun_cli_missing():
        return
    fixed = tmp_path / "fixed.rrd"
    subprocess.run(
        [RERUN_CLI, "rrd", "merge", "--continue-on-error", str(partial), "-o", str(fixed)],
        check=True,
        capture_output=True,
        timeout=120,
    )
    verify(fixed)


def test_unwritable_path_fails_before_work(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    bad = blocker / "out.rrd"
    with pytest.raises(RecordingPathError, match="cannot write"):
        RerunRecorder(make_env(), bad)
    with pytest.raises(RecordingPathError, match=r"\.rrd"):
        RerunRecorder(make_env(), tmp_path / "out.mp4")


def test_training_logger(tmp_path):
    path = tmp_path / "train.rrd"
    env = make_env(scenes="bathroom_01", max_episode_steps=5)
    with TrainingLogger(path, config={"lr": 1e-4}, flush_every=3) as tlog:
        for step in range(0, 70, 10):
            tlog.log_scalars(step, loss=1.0 / (step + 1), entropy=float("nan"))
        info = tlog.record_episode(env, mjnav.RandomAgent(6, seed=0), step=60, seed=0)
        tlog.log_text(60, "done")
    env.close()
    data = read_rrd(path)
    assert data["/train/loss"]["train_step"] == list(range(0, 70, 10))
    assert "/train/entropy" not in data  # non-finite values are skipped
    assert "/train/config" in data
    rgb = data["/world/agent/camera/rgb"]
    assert len(rgb["step"]) == info["episode_length"] + 1
    assert set(rgb["train_step"]) == {60}
    lines = [t[0] for t in data["/train/log"]["TextLog:text"]]
    assert lines[0].startswith("recorded episode 0: bathroom_01, find ") and lines[1] == "done"
    verify(path)


def _views(container):
    """Every view below a blueprint container, depth first."""
    for part in container.contents:
        if hasattr(part, "class_identifier"):
            yield part
        else:
            yield from _views(part)


def test_training_blueprint_one_plot_per_scale(tmp_path):
    bp = training_blueprint()
    tabs = bp.root_container
    assert [t.name for t in tabs.contents] == ["Training", "Episodes", "Other curves"]
    assert tabs.active_tab == 0
    plots = {
        v.name: [c.removeprefix("+ $origin/") for c in v.contents]
        for v in _views(tabs.contents[0])
        if v.class_identifier == "TimeSeries"
    }
    assert plots["Success / SPL"] == ["success", "val_success", "val_spl"]
    plotted = [name for names in plots.values() for name in names]
    assert len(plotted) == len(set(plotted))  # each curve in one plot
    for counter in TRAINING_COUNTERS:
        assert counter not in plotted
        assert f"- $origin/{counter}" in tabs.contents[2].contents
    # The time panel opens on the training timeline, following the newest data (the run's end).
    assert bp.time_panel.timeline == "train_step"
    if hasattr(bp.time_panel, "play_state"):  # rerun-sdk < 0.46 (0.46 lets the viewer choose)
        assert str(bp.time_panel.play_state).lower().endswith("following")
    # It serializes (the viewer-side checks, e.g. a valid active tab, run on save).
    bp.save("mjnav-train", tmp_path / "train.rbl")
    episode_blueprint(follow=True).save("mjnav", tmp_path / "episode.rbl")
    assert (tmp_path / "train.rbl").stat().st_size > 0


def test_training_blueprint_plots_every_trainer_column():
    logs = pytest.importorskip("agents.crest.rl.logs", reason="needs the agent extra (torch)")
    plotted = {name for _, names, _ in TRAINING_PLOTS for name in names}
    columns = set(logs.CSV_FIELDS) - {"step", "update"} - set(TRAINING_COUNTERS)
    assert columns == plotted, "viz.blueprint.TRAINING_PLOTS is out of step with the trainer's log"
