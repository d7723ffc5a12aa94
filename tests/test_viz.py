"""Tests for viz: recordings read back with rerun.chunk, interrupts, bad paths, training logs."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rerun")

from rerun.chunk import RrdReader

import mjnav
from viz import RecordingPathError, RerunRecorder, TrainingLogger
from viz import record as record_cli
from viz.episode import camera_rotation
from viz.snapshot import composite

REPO = Path(__file__).resolve().parents[1]
RERUN_CLI = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
INDEXES = ("episode", "step", "train_step")
ALL_OBS = ("rgb", "target", "depth", "segmentation", "detections")


def make_env(**kw) -> gym.Env:
    kw.setdefault("scenes", "kitchen_01")
    return gym.make("mjnav/ObjectNav-v0", observations=ALL_OBS, render_size=64, **kw)


def read_rrd(path: Path) -> dict[str, dict[str, list]]:
    """Per entity path: every column (index and data) over all its chunks, rows sorted by step."""
    out: dict[str, dict[str, list]] = {}
    rows: dict[str, int] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        cols = out.setdefault(chunk.entity_path, {})
        before, n = rows.get(chunk.entity_path, 0), chunk.num_rows
        # Index columns (timelines) and component columns ("Archetype:field"), not row ids.
        names = [f.name for f in batch.schema if f.name in INDEXES or ":" in f.name]
        for name in names:
            cols.setdefault(name, [None] * before).extend(batch.column(name).to_pylist())
        for name in set(cols) - set(names):
            cols[name].extend([None] * n)
        rows[chunk.entity_path] = before + n
    for cols in out.values():
        if "step" in cols and all(s is not None for s in cols["step"]):
            order = np.argsort(cols["step"], kind="stable")
            for name in cols:
                cols[name] = [cols[name][i] for i in order]
    return out


def verify(path: Path) -> None:
    if RERUN_CLI is None:
        pytest.skip("rerun CLI not found")
    res = subprocess.run(
        [RERUN_CLI, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stdout + res.stderr


def run_episode(env, agent, seed=None):
    obs, info = env.reset(seed=seed)
    agent.reset()
    infos = [info]
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        infos.append(info)
        if terminated or truncated:
            return infos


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


class InterruptingAgent:
    """An oracle that raises KeyboardInterrupt (a simulated Ctrl-C) at its n-th action."""

    def __init__(self, env, n: int):
        self.inner, self.n, self.calls = mjnav.ShortestPathAgent(env), n, 0

    def reset(self):
        self.inner.reset()

    def act(self, obs, info):
        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return self.inner.act(obs, info)


def test_ctrl_c_keeps_completed_episodes(tmp_path, monkeypatch, capsys):
    path = tmp_path / "interrupted.rrd"
    made = {}

    def fake_make_agent(spec, env, seed=None):
        probe = mjnav.ShortestPathAgent(env)
        env.reset(seed=0)
        # Interrupt three actions into the second episode.
        first = len(run_episode(env, probe, seed=0)) - 1
        made["first_len"] = first
        made["agent"] = InterruptingAgent(env, first + 3)
        return made["agent"]

    monkeypatch.setattr(record_cli, "make_agent", fake_make_agent)
    args = [
        "--scenes",
        "kitchen_01",
        "--episodes",
        "3",
        "--out",
        str(path),
        "--size",
        "64",
        "--quiet",
    ]
    status = record_cli.main(args)
    assert status == 130
    assert "interrupted" in capsys.readouterr().err
    assert path.exists() and not Path(str(path) + ".partial").exists()
    data = read_rrd(path)
    rgb = data["/world/agent/camera/rgb"]
    # Exactly the first episode: its reset frame and its steps, nothing of the second.
    assert set(rgb["episode"]) == {0}
    assert len(rgb["step"]) == made["first_len"] + 1
    assert len(data["/episodes/success"]["step"]) == 1
    verify(path)


def test_hard_kill_leaves_recoverable_partial(tmp_path):
    path = tmp_path / "killed.rrd"
    script = textwrap.dedent(
        f"""
        import os, gymnasium as gym, mjnav
        from viz import RerunRecorder
        env = RerunRecorder(gym.make("mjnav/ObjectNav-v0", scenes="kitchen_01", render_size=32),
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
    if RERUN_CLI is None:
        pytest.skip("rerun CLI not found")
    fixed = tmp_path / "fixed.rrd"
    subprocess.run(
        [RERUN_CLI, "rrd", "merge", "--continue-on-error", str(partial), "-o", str(fixed)],
        check=True,
        capture_output=True,
        timeout=120,
    )
    verify(fixed)


def test_unwritable_path_fails_before_work(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    bad = blocker / "out.rrd"
    with pytest.raises(RecordingPathError, match="cannot write"):
        RerunRecorder(make_env(), bad)
    with pytest.raises(RecordingPathError, match=r"\.rrd"):
        RerunRecorder(make_env(), tmp_path / "out.mp4")
    # The CLI reports it before building any scene (a bad scene name would fail later).
    status = record_cli.main(["--scenes", "no_such_scene", "--out", str(bad), "--quiet"])
    assert status == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and str(bad) in err


def test_cli_random_agent_and_bad_checkpoint(tmp_path, capsys):
    out = tmp_path / "random.rrd"
    args = ["--scenes", "bathroom_01", "--agent", "random", "--episodes", "2", "--out", str(out)]
    assert (
        record_cli.main(
            [*args, "--size", "32", "--max-steps", "4", "--jpeg-quality", "0", "--quiet"]
        )
        == 0
    )
    data = read_rrd(out)
    assert set(data["/world/agent/camera/rgb"]["episode"]) == {0, 1}
    assert "wrote 2 episode(s)" in capsys.readouterr().err
    status = record_cli.main(
        ["--agent", "checkpoint:/no/such.pt", "--out", str(tmp_path / "c.rrd")]
    )
    assert status == 2
    assert "checkpoint file not found" in capsys.readouterr().err


def test_python_m_entry_point(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "viz.record", "--help"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0 and "--jpeg-quality" in res.stdout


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
    verify(path)
