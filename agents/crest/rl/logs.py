"""Rank 0's training logs: `log.csv`, `metrics.jsonl`, and TensorBoard and Rerun if installed."""

from __future__ import annotations

import csv
import json
import math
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


class TrainLogs:
    """The writers of one run folder; ``notes`` collects what was skipped and why."""

    def __init__(
        self, out: Path, cfg: TrainConfig, resumed_update: int, quiet_notes: list[str]
    ) -> None:
        """Open (append to) the logs in ``out``; a resumed run writes ``train.resumeN.rrd``."""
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

            name = "train.rrd" if resumed_update == 0 else f"train.resume{resumed_update}.rrd"
            self.rr = TrainingLogger(out / name, config=cfg.to_dict(), run_name=out.name)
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
