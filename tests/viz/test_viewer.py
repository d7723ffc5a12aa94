"""Recordings in the real Rerun viewer (headless: Xvfb + Mesa lavapipe): it opens them and draws.

Slow (about a minute per screenshot on 2 CPU cores): ``pytest -m slow tests/viz/test_viewer.py`` or
``make viewer-check``. Needs the apt packages xvfb and mesa-vulkan-drivers, installed here when
the tests run as root, else skipped with the command that installs them.
"""

from __future__ import annotations

import pytest

pytest.importorskip("rerun")

import rerun as rr
from crest_helpers import TINY_TRAIN_ARGV
from rrd_helpers import read_rrd, verify

from mjnav.commands.record import record
from viz.screenshot import (
    INSTALL_HINT,
    ViewerError,
    ViewerUnavailableError,
    check_picture,
    ensure_packages,
    screenshot,
)

pytestmark = pytest.mark.slow

#: Coloured share a screenshot must reach (nothing drawn: ~0.02 %; see ``check_picture``).
MIN_EPISODE_COLOURED = 0.05
MIN_TRAINING_COLOURED = 0.001


@pytest.fixture(scope="module")
def viewer():
    try:
        ensure_packages(install=True)
    except ViewerUnavailableError as err:
        pytest.skip(f"headless Rerun viewer unavailable: {err} ({INSTALL_HINT})")
    return screenshot


def test_episode_recording_in_viewer(viewer, tmp_path):
    rrd = tmp_path / "episode.rrd"
    done = record(rrd, scenes="kitchen_01", agent="oracle", min_optimal=5, size=64, map_size=128)
    assert done.episodes == 1 and done.steps >= 6  # a search: >= 5 actions, plus the reset frame
    png = viewer(rrd, tmp_path / "episode.png")
    stats = check_picture(png, min_colored=MIN_EPISODE_COLOURED)
    print(f"episode screenshot {png}: {stats}")


def test_training_recording_in_viewer(viewer, tmp_path):
    pytest.importorskip("torch", reason="the training run needs the agent extra (torch)")
    from agents.crest.train import main as train

    out = tmp_path / "run"
    argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--variant", "crest", "--total-steps", "48"]
    argv += ["--eval-every", "1", "--eval-episodes", "2", "--eval-max-steps", "6"]
    argv += ["--record-every", "1", "--log-every", "1"]
    assert train(argv) == 0
    rrd = out / "train.rrd"
    verify(rrd)
    data = read_rrd(rrd)
    assert "/train/val_success" in data and "/world/agent/camera/rgb" in data
    png = viewer(rrd, tmp_path / "train.png")
    stats = check_picture(png, min_colored=MIN_TRAINING_COLOURED)
    print(f"training screenshot {png}: {stats}")


def test_blank_picture_fails(viewer, tmp_path):
    """The check has teeth: a recording with nothing to draw is judged blank."""
    rrd = tmp_path / "empty.rrd"
    rec = rr.RecordingStream("mjnav-empty")
    rec.save(rrd)
    rec.log("nothing", rr.TextLog("no views, no data to draw"), static=True)
    rec.flush()
    rec.disconnect()
    png = viewer(rrd, tmp_path / "empty.png")
    with pytest.raises(ViewerError, match="looks blank"):
        check_picture(png, min_colored=MIN_TRAINING_COLOURED)
