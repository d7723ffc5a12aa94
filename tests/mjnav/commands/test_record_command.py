"""``mjnav record``: Ctrl-C keeps the completed episodes, bad paths and agents fail early."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rerun")

from rrd_helpers import REPO, read_rrd, run_episode, verify

import mjnav
from mjnav.commands import record as record_cli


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

    def fake_make_agent(spec, env, seed=None, kwargs=None):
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


def test_unwritable_path_fails_before_work(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    bad = blocker / "out.rrd"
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
        [sys.executable, "-m", "mjnav.commands.record", "--help"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0 and "--jpeg-quality" in res.stdout


def test_min_optimal_records_only_long_episodes(tmp_path, monkeypatch, capsys):
    out = tmp_path / "long.rrd"
    args = ["--scenes", "kitchen_01", "--agent", "oracle", "--episodes", "2", "--out", str(out)]
    status = record_cli.main([*args, "--min-optimal", "5", "--size", "32", "--map-size", "64"])
    assert status == 0, capsys.readouterr().err
    data = read_rrd(out)
    episodes = data["/world/agent/camera/rgb"]["episode"]
    assert set(episodes) == {0, 1}
    # The oracle walks a shortest path, so its actions (frames - 1) are the optimal length.
    for ep in (0, 1):
        assert episodes.count(ep) - 1 >= 5
    verify(out)
    # A length no start reaches fails with a message, keeping the file valid.
    monkeypatch.setattr(record_cli, "MAX_DRAWS", 3)
    bad = tmp_path / "none.rrd"
    status = record_cli.main(
        ["--scenes", "bathroom_01", "--out", str(bad), "--min-optimal", "500", "--size", "32"]
    )
    assert status == 2
    assert "no start with optimal length >= 500 in 3 draws" in capsys.readouterr().err
    verify(bad)
    assert record_cli.main(["--out", str(bad), "--min-optimal", "-1"]) == 2


@pytest.mark.slow  # it still hangs now and then inside rerun (issue 32): not in the default run
def test_a_full_disk_keeps_the_committed_episodes_and_says_so(tmp_path):
    """The disk fills mid-recording (a file-size limit stands in for it): ``mjnav record`` stops
    with exit status 1 and a message naming the file (Rerun's sink would otherwise wait forever
    on a flush it can no longer finish), and the episodes committed before are readable."""
    import os
    import resource
    import signal
    import warnings

    path = tmp_path / "full.rrd"

    def limited() -> None:  # in the child, before exec: writes past 250 kB fail with EFBIG
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (250_000, 250_000))

    env = {**os.environ, "PYTHONPATH": str(REPO), "MJNAV_RRD_FLUSH_TIMEOUT": "5"}
    env["MJNAV_CACHE_DIR"] = ""  # no other file of the run may meet the limit
    argv = ["record", "--scenes", "kitchen_01", "--episodes", "8", "--size", "32", "--quiet"]
    res = subprocess.run(
        [sys.executable, "-m", "mjnav", *argv, "--out", str(path)],
        env=env,
        preexec_fn=limited,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 1, res.stderr[-2000:]
    assert f"cannot write the recording {path}.partial" in res.stderr
    partial = Path(f"{path}.partial")
    assert partial.exists() and not path.exists()
    committed = int(res.stderr.split("the ")[-1].split(" episodes committed")[0])
    assert committed >= 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a file cut short: rerun reads what is whole
        data = read_rrd(partial)
    episodes = set(data["/world/agent/camera/rgb"]["episode"])
    assert set(range(committed)) <= episodes


def test_sigkills_at_random_moments_keep_every_committed_episode(tmp_path):
    """``mjnav record`` SIGKILLed at random moments, ``MJNAV_KILLS`` times (3 here, 50 in ``make
    soak``): each ``.partial`` file reads back, and every episode in it but the last (the one
    being written when the kill came) has exactly the frames of the same episode recorded
    without a kill."""
    import os
    import random
    import signal
    import time
    import warnings

    kills = int(os.environ.get("MJNAV_KILLS", "3"))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    argv = ["record", "--scenes", "kitchen_01", "--episodes", "40", "--size", "32"]
    argv += ["--map-size", "64", "--quiet", "--seed", "5"]
    cmd = [sys.executable, "-m", "mjnav", *argv]

    def frames(path: Path) -> dict[int, int]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a killed file has no footer
            data = read_rrd(path)  # the file reads back, whenever the kill came
        rgb = data.get("/world/agent/camera/rgb", {}).get("episode", [])
        return {e: rgb.count(e) for e in set(rgb)}

    def start(
        path: Path, stderr: int | None = subprocess.DEVNULL
    ) -> tuple[subprocess.Popen, float]:
        """The recording, and the moment its ``.partial`` file got its first bytes."""
        partial = Path(f"{path}.partial")
        proc = subprocess.Popen([*cmd, "--out", str(path)], env=env, stderr=stderr)
        end = time.monotonic() + 120
        while time.monotonic() < end and not (partial.exists() and partial.stat().st_size):
            time.sleep(0.01)
        return proc, time.monotonic()

    whole = tmp_path / "whole.rrd"
    proc, began = start(whole, stderr=None)  # its errors show
    assert proc.wait(timeout=600) == 0
    # The kills land inside the writing window that this machine took for the whole run (a
    # fixed delay let a fast machine finish first every time, and the test fail).
    window = time.monotonic() - began
    want = frames(whole)
    rng, cut, finished = random.Random(33), 0, 0
    for k in range(kills):
        path = tmp_path / f"killed{k}.rrd"
        partial = Path(f"{path}.partial")
        proc, _ = start(path)
        time.sleep(rng.uniform(0.0, 0.6 * window))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if path.exists():  # it finished before the kill
            finished += 1
            continue
        got = frames(partial)
        if not got:  # killed before its first episode was committed
            continue
        last = max(got)
        assert {e: n for e, n in got.items() if e < last} == {e: want[e] for e in range(last)}, k
        assert got[last] <= want[last]
        cut += got[last] < want[last]
    print(f"{kills} kills of mjnav record: {finished} came after the end, {cut} cut an episode")
    assert finished < kills
