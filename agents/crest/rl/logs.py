"""Rank 0's training logs: `log.csv`, `metrics.jsonl`, and TensorBoard and Rerun if installed."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from agents.crest.rl.monitors import Finished
from agents.crest.rl.presets import TrainConfig

#: Columns of ``log.csv`` (a row per logged update; val columns filled at val evals).
CSV_FIELDS: tuple[str, ...] = (
    "step",
    "update",
    "episodes",
    "time_s",
    "steps_per_s",
    "reward",
    "success",
    "episode_length",
    "policy_loss",
    "value_loss",
    "entropy",
    "approx_kl",
    "clip_frac",
    "grad_norm",
    "val_success",
    "val_spl",
    "val_dts",
    "lr",
)


def window_means(
    window: Sequence[Finished],
    n_finished: int,
    all_ranks: Callable[[list[float]], list[float]],
) -> tuple[int, dict[str, float | None]]:
    """The episodes finished in this update over all ranks, and ``success``, ``reward`` and
    ``episode_length`` averaged over every rank's window of recent episodes (None while empty).

    Args:
        all_ranks: sums a list of floats over the ranks (``DistInfo.sum``).
    """
    totals = [
        float(n_finished),
        sum(f.success for f in window),
        sum(f.ret for f in window),
        sum(f.length for f in window),
        float(len(window)),
    ]
    finished, success, ret, length, n = all_ranks(totals)
    if not n:
        return int(finished), {"success": None, "reward": None, "episode_length": None}
    return int(finished), {"success": success / n, "reward": ret / n, "episode_length": length / n}


#: ``mjnav.fileio.atomic_write``'s temporaries of the run folder's files (``last.pt.x1y2.tmp``).
_ATOMIC_TMP = re.compile(r"^.+\.(pt|json|jsonl|csv)\.[^.]+\.tmp$")


def _rows_up_to(path: Path, update: int, parse: Callable[[str], int | None]) -> int:
    """Rewrite ``path`` (atomically) without its lines whose update ``parse`` reads as past
    ``update``; returns how many went. Lines it cannot parse (a header, a torn last line) stay,
    except a torn last line, which a kill mid-write leaves and which goes too."""
    from mjnav.fileio import atomic_write

    if not path.is_file():
        return 0
    # Bytes, not text: a hand-edited or damaged line (not UTF-8) stays as it was.
    lines = path.read_bytes().splitlines(keepends=True)
    keep, cut = [], 0
    for i, line in enumerate(lines):
        torn = i == len(lines) - 1 and not line.endswith(b"\n")
        u = None if torn else parse(line.decode("utf-8", errors="replace"))
        if torn or (u is not None and u > update):
            cut += 1
        else:
            keep.append(line)
    if cut:
        with atomic_write(path, "wb") as f:
            f.write(b"".join(keep))
    return cut


def _jsonl_update(line: str) -> int | None:
    try:
        return int(json.loads(line)["update"])
    except (ValueError, KeyError, TypeError):
        return None


def _csv_update(line: str) -> int | None:
    fields = line.split(",")
    try:
        return int(fields[CSV_FIELDS.index("update")])
    except (ValueError, IndexError):
        return None  # the header


def recording_name(update: int) -> str:
    """The recording of the part of a run that starts at ``update`` (0: the first part)."""
    return "train.rrd" if update == 0 else f"train.resume{update}.rrd"


def tidy_run_folder(out: Path, update: int) -> list[str]:
    """What a killed run left in ``out``, tidied before a resume from update ``update``:
    temporaries of interrupted atomic writes (``last.pt.*.tmp``...), log rows past the
    checkpoint (the resumed run logs those updates again), and recordings left as
    ``*.rrd.partial`` (valid, with every committed chunk; renamed to ``.rrd``). A recording of
    a part that started at this same update saved no later checkpoint: everything it holds is
    logged again by this part, so it goes. Returns one note per kind of thing it tidied."""
    notes = []
    stale = sorted(p for p in out.glob("*.tmp") if _ATOMIC_TMP.match(p.name))
    for p in stale:
        p.unlink(missing_ok=True)
    if stale:
        notes.append(f"removed {len(stale)} temporary file(s) of an interrupted write")
    cut = _rows_up_to(out / "metrics.jsonl", update, _jsonl_update)
    cut += _rows_up_to(out / "log.csv", update, _csv_update)
    if cut:
        notes.append(f"cut {cut} log row(s) past the checkpoint's update {update}")
    mine = recording_name(update)
    redone = [p for p in (out / mine, out / f"{mine}.partial") if p.exists()]
    for p in redone:
        p.unlink()
    if redone:
        notes.append(f"removed {mine}: its part saved no checkpoint and this one logs it again")
    partial = sorted(out.glob("*.rrd.partial"))
    for p in partial:
        os.replace(p, p.with_name(p.name.removesuffix(".partial")))
    if partial:
        notes.append(f"kept {len(partial)} recording(s) of a killed part (*.rrd.partial -> .rrd)")
    return notes


class TrainLogs:
    """The writers of one run folder; ``notes`` collects what was skipped and why."""

    def __init__(
        self,
        out: Path,
        cfg: TrainConfig,
        resumed_update: int,
        quiet_notes: list[str],
        run_id: str | None = None,
    ) -> None:
        """Open (append to) the logs in ``out``; a resumed run writes ``train.resumeN.rrd``
        with the run's ``run_id`` as its Rerun recording id, so that the viewer shows the parts
        of one run (``rerun out/*.rrd``) as one training history."""
        self.out = out
        new = not (out / "log.csv").exists()
        self.csv_file = open(out / "log.csv", "a", newline="")  # noqa: SIM115 - closed in close()
        self.csv = csv.DictWriter(self.csv_file, fieldnames=CSV_FIELDS, extrasaction="ignore")
        if new:
            self.csv.writeheader()
        self.jsonl = open(out / "metrics.jsonl", "a")  # noqa: SIM115
        self.tb = None
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(out / "tb"))
        except ImportError:
            quiet_notes.append("TensorBoard not installed (pip install tensorboard): skipping tb/")
        self.rr = None
        try:
            from viz.training import TrainingLogger

            self.rr = TrainingLogger(
                out / recording_name(resumed_update),
                config=cfg.to_dict(),
                run_name=out.name,
                recording_id=run_id,
            )
        except ImportError:
            quiet_notes.append("rerun-sdk not installed (pip install 'mjnav[viz]'): no train.rrd")

    def scalars(self, row: dict[str, Any]) -> None:
        """Write one row (``None`` values: empty CSV cells, left out elsewhere)."""
        self.csv.writerow({k: ("" if v is None else v) for k, v in row.items()})
        self.csv_file.flush()
        self.jsonl.write(json.dumps({k: v for k, v in row.items() if v is not None}) + "\n")
        self.jsonl.flush()
        step = int(row["step"])
        values = {
            k: float(v) for k, v in row.items() if k not in ("step", "update") and v is not None
        }
        if self.tb is not None:
            for k, v in values.items():
                self.tb.add_scalar(f"train/{k}", v, step)
        if self.rr is not None:
            self.rr.log_scalars(step, **{k: v for k, v in values.items() if math.isfinite(v)})

    def close(self) -> None:
        """Close every writer."""
        self.csv_file.close()
        self.jsonl.close()
        if self.tb is not None:
            self.tb.close()
        if self.rr is not None:
            self.rr.close()


class ProgressBar:
    """tqdm on stderr: env steps of the budget, with steps/s, return, SR and episodes."""

    def __init__(self, cfg: TrainConfig, initial: int) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=cfg.total_steps,
            initial=initial,
            unit="step",
            file=sys.stderr,
            dynamic_ncols=True,
            mininterval=1.0 if sys.stderr.isatty() else 30.0,
            desc=f"{cfg.variant}",
        )

    def show(self, row: dict[str, Any], steps: int) -> None:
        """Advance by ``steps`` and show the update's ``row``."""
        self.bar.update(steps)
        self.bar.set_postfix(
            sps=row["steps_per_s"],
            R=f"{row['reward']:.2f}" if row["reward"] is not None else "-",
            SR=f"{row['success']:.2f}" if row["success"] is not None else "-",
            ep=row["episodes"],
            refresh=False,
        )

    def close(self) -> None:
        self.bar.close()
