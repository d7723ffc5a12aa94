"""Issue 32: the perception dataset writer SIGKILLed at random moments, ``MJNAV_KILLS`` times (3
here, more in a soak), some of them inside the split's write: the split file is either absent or
whole, and the next run removes the temporary that a kill left and writes it whole."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("torch")

from testpaths import REPO

from agents.crest.perception import dataset

ARGV = ["--size", "16", "--splits", "val", "--frames-per-scene", "10"]


def _run(out, *, popen: bool = False):
    cmd = [sys.executable, "-m", "agents.crest.perception.dataset", "--out", str(out), *ARGV]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    if popen:
        return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600, check=False)


def test_a_killed_dataset_writer_leaves_a_whole_split_or_none(tmp_path):
    kills = int(os.environ.get("MJNAV_KILLS", "3"))
    out, rng, in_write = tmp_path / "data", random.Random(32), 0
    split = out / "val.npz"
    for k in range(kills):
        split.unlink(missing_ok=True)
        proc = _run(out, popen=True)
        end = time.monotonic() + 300
        if k % 2 == 0:  # inside the write: when its temporary appears
            while time.monotonic() < end and not list(out.glob("val.npz.*.tmp")):
                time.sleep(0.0005)
        else:
            time.sleep(rng.uniform(2.0, 8.0))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        in_write += bool(list(out.glob("val.npz.*.tmp")))
        if split.exists():  # whole, or not there at all
            assert len(dataset.load(split)["rgb"]) == 200
    res = _run(out)
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(dataset.load(split)["rgb"]) == 200  # 20 val scenes x 10 frames
    assert not list(out.glob("*.tmp"))
    print(f"{kills} kills of the dataset writer, {in_write} inside its write")
