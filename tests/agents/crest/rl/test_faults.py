"""Issue 32: the trainer under faults. A full disk stops it with a clear message, its last
complete checkpoint intact and the resume command; a resume tidies what a killed part left (stale
temporaries, log rows past the checkpoint, partial recordings) and chains the recordings under one
Rerun recording id; and SIGKILLs at random moments, many landing inside a checkpoint write, never
keep ``--resume`` from continuing from the last complete checkpoint.

``MJNAV_KILLS`` sets the kill loop's length (3 by default; ``make soak`` runs 50)."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

torch = pytest.importorskip("torch")

from crest_helpers import TINY_TRAIN_ARGV, FullDisk  # noqa: E402
from testpaths import REPO  # noqa: E402

from agents.crest import train  # noqa: E402
from agents.crest.rl import checkpoint as ckpt  # noqa: E402
from agents.crest.rl import trainer  # noqa: E402
from mjnav import fileio  # noqa: E402

KILLS = int(os.environ.get("MJNAV_KILLS", "3"))


def _metrics(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]


def test_a_full_disk_stops_the_run_with_its_last_checkpoint_and_the_resume_command(
    tmp_path, monkeypatch, capsys
):
    out = tmp_path / "run"
    real_fdopen = os.fdopen
    saves = {"n": 0}
    real_save = ckpt.save

    def save(path, payload):
        saves["n"] += 1
        if saves["n"] == 3:  # the third checkpoint finds the disk full at its first write
            monkeypatch.setattr(
                fileio.os, "fdopen", lambda *a, **k: FullDisk(real_fdopen(*a, **k), 1, [0])
            )
        try:
            return real_save(path, payload)
        finally:
            monkeypatch.setattr(fileio.os, "fdopen", real_fdopen)

    monkeypatch.setattr(ckpt, "save", save)
    status = train.main([*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "96"])
    err = capsys.readouterr().err
    assert status == trainer.DISK_FULL_STATUS
    assert "no space left on the device at step 48" in err
    assert "cannot write checkpoint" in err and "No space left on device" in err
    assert f"the last complete checkpoint is {out / 'last.pt'} at step 32" in err
    assert f"--out {out} --resume" in err
    assert ckpt.load(out / "last.pt")["step"] == 32
    assert not list(out.glob("*.tmp"))
    monkeypatch.setattr(ckpt, "save", real_save)
    assert train.main([*TINY_TRAIN_ARGV, "--out", str(out), "--resume", "--total-steps", "64"]) == 0
    assert ckpt.load(out / "last.pt")["step"] == 64
    steps = [r["step"] for r in _metrics(out) if "policy_loss" in r]
    assert steps == [16, 32, 48, 64]  # the row of step 48, logged before the failed save, went


def test_a_resume_tidies_what_a_killed_part_left_and_chains_its_recordings(tmp_path, capsys):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    out = tmp_path / "run"
    assert train.main([*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "48"]) == 0
    run_id = ckpt.load(out / "last.pt")["run_id"]
    # What a SIGKILL leaves: a temporary of a checkpoint write, log rows of updates past the
    # checkpoint (the last one torn) and a recording that was never finished.
    (out / "last.pt.k1ll3d.tmp").write_bytes(b"half a checkpoint")
    with open(out / "metrics.jsonl", "a") as f:
        f.write(json.dumps({"step": 64, "update": 4}) + "\n" + '{"step": 80, "upd')
    with open(out / "log.csv", "a") as f:
        f.write("64,4," + "," * 10 + "\n")
    (out / "train.rrd").rename(out / "train.resume9.rrd.partial")
    capsys.readouterr()
    assert train.main([*TINY_TRAIN_ARGV, "--out", str(out), "--resume", "--total-steps", "80"]) == 0
    err = capsys.readouterr().err
    assert "removed 1 temporary file(s)" in err and "cut 3 log row(s)" in err
    assert "kept 1 recording(s) of a killed part" in err
    assert not list(out.glob("*.tmp")) and not list(out.glob("*.partial"))
    steps = [r["step"] for r in _metrics(out) if "policy_loss" in r]
    assert steps == [16, 32, 48, 64, 80]
    csv_steps = [line.split(",")[0] for line in (out / "log.csv").read_text().splitlines()[1:]]
    assert csv_steps == ["16", "32", "48", "64", "80"]
    # Both parts carry the run's recording id: the viewer shows them as one history.
    parts = sorted(out.glob("*.rrd"))
    assert [p.name for p in parts] == ["train.resume3.rrd", "train.resume9.rrd"]
    ids = {e.recording_id for p in parts for e in RrdReader(p).recordings()}
    assert ids == {run_id}
    assert ckpt.load(out / "last.pt")["run_id"] == run_id


def _start(out: Path, resume: bool, total: int, **popen: Any) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "MJNAV_CACHE_DIR": ""}
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", str(total)]
    argv += ["--resume"] if resume else []
    return subprocess.Popen(
        [sys.executable, "-m", "agents.crest.train", *argv],
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        **popen,
    )


def test_sigint_stops_a_run_started_with_sigint_ignored(tmp_path):
    """A script's background job (`nohup python -m agents.crest.train ... &`) starts with SIGINT
    ignored, so Python raises no KeyboardInterrupt; the trainer installs its own handler, and
    `kill -INT` saves `last.pt` and exits 130 as Ctrl-C does."""
    out = tmp_path / "run"
    ignore = lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)  # noqa: E731
    proc = _start(out, resume=False, total=10**6, preexec_fn=ignore)
    try:
        _wait_for_updates(proc, out)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted at step" in err and "--resume" in err
    assert ckpt.load(out / "last.pt")["step"] > 0


def _wait_for_updates(proc: subprocess.Popen, out: Path, timeout: float = 120.0) -> None:
    """Until the run logs an update of its own (its start-up is over)."""
    path = out / "metrics.jsonl"
    before = path.stat().st_size if path.exists() else 0
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        if path.exists() and path.stat().st_size > before:
            return
        time.sleep(0.01)
    raise AssertionError(f"no update logged; stderr:\n{proc.stderr.read() if proc.stderr else ''}")


def test_sigkills_at_random_moments_never_keep_resume_from_the_last_checkpoint(tmp_path):
    out, rng = tmp_path / "run", random.Random(32)
    total = 10**6  # never reached: every part is killed, then one last part runs to a limit
    step, in_write = 0, 0
    for k in range(KILLS):
        proc = _start(out, resume=k > 0, total=total)
        try:
            _wait_for_updates(proc, out)
            while k == 0 and not (out / "last.pt").exists():  # a first checkpoint to resume
                time.sleep(0.01)
            if k % 2 == 0:  # inside a checkpoint write: when its temporary appears
                end = time.monotonic() + 5.0
                while time.monotonic() < end and not list(out.glob("last.pt.*.tmp")):
                    time.sleep(0.0005)
            else:  # anywhere
                time.sleep(rng.uniform(0.0, 1.0))
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        in_write += bool(list(out.glob("last.pt.*.tmp")))
        doc = ckpt.load(out / "last.pt")  # always loadable: the last complete one
        assert doc["step"] >= step, (k, doc["step"], step)
        step = doc["step"]
    stop = step + 32
    proc = _start(out, resume=True, total=stop)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert ckpt.load(out / "last.pt")["step"] == stop
    steps = [r["step"] for r in _metrics(out) if "policy_loss" in r]
    assert steps == list(range(16, stop + 1, 16))  # every update once, none lost or doubled
    assert not list(out.glob("*.tmp")) and not list(out.glob("*.partial"))
    print(f"{KILLS} kills, {in_write} inside a checkpoint write; resumed to step {stop}")


class _RunsCode:
    """A pickle that would create ``marker`` when loaded without ``weights_only``."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_a_checkpoint_that_would_run_code_is_refused_and_runs_nothing(tmp_path):
    marker = tmp_path / "it-ran"
    evil = tmp_path / "last.pt"
    torch.save({"format": ckpt.FORMAT, "version": ckpt.VERSION, "model": _RunsCode(marker)}, evil)
    with pytest.raises(ckpt.CheckpointError, match=str(evil)):
        ckpt.load(evil)
    assert not marker.exists()
