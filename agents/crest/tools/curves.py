"""``python -m agents.crest.tools.curves RUN ...``: learning curves from ``log.csv`` as a
Markdown table, and with ``--png OUT`` as a picture (training success, return and val SR against
env steps, one line per run; needs matplotlib, in the ``agent`` extra)."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path


def read_log(run: str | Path) -> list[dict[str, float]]:
    """Rows of ``RUN/log.csv`` (or a CSV path) as floats; empty cells are NaN.

    Raises:
        FileNotFoundError: no such file.
        BadFileError: not UTF-8, no ``step`` column, no rows, or a cell that is not a number
            (its line named).
    """
    from mjnav.fileio import BadFileError

    path = Path(run)
    path = path / "log.csv" if path.is_dir() else path
    expected = "a training log.csv (agents.crest.train writes one per run)"
    rows = []
    try:
        with open(path, encoding="utf-8", newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            for row in reader:
                rows.append(
                    {k: float(v) if v not in ("", None) else math.nan for k, v in row.items()}
                )
    except UnicodeDecodeError as err:
        raise BadFileError(path, f"not UTF-8 text (byte {err.start})", expected) from None
    except (ValueError, TypeError) as err:  # a cell that is not a number, or a ragged row
        raise BadFileError(path, f"line {reader.line_num}: {err}", expected) from None
    if "step" not in header:
        raise BadFileError(path, f"no 'step' column (header {header})", expected)
    if not rows:
        raise BadFileError(path, "no rows after the header", expected)
    return rows


def at_steps(rows: list[dict[str, float]], every: int) -> list[tuple[int, dict[str, float]]]:
    """For each multiple of ``every``: the last training row at or before it and the latest val."""
    out = []
    train = [r for r in rows if not math.isnan(r.get("policy_loss", math.nan))]
    if not train:
        return out
    last = int(train[-1]["step"])
    for target in range(every, last + every, every):
        before = [r for r in train if r["step"] <= target]
        if not before:
            continue
        row = dict(before[-1])
        vals = [
            r
            for r in rows
            if r["step"] <= target and not math.isnan(r.get("val_success", math.nan))
        ]
        row["val_success"] = vals[-1]["val_success"] if vals else math.nan
        out.append((min(target, last), row))
    return out


def _num(v: float, d: int = 3) -> str:
    return "-" if math.isnan(v) else f"{v:.{d}f}"


def plot(runs: dict[str, list[dict[str, float]]], out: str | Path, title: str = "") -> Path:
    """Write a PNG of three panels (training success of the last 100 episodes, mean return,
    val SR) against env steps, one line per run; written atomically.

    Args:
        runs: Run label -> ``read_log`` rows.
        out: The PNG to write.
        title: Figure title.
    """
    import matplotlib

    matplotlib.use("Agg")  # headless
    import matplotlib.pyplot as plt

    from mjnav.fileio import atomic_write

    panels = (
        ("success", "training success (last 100 episodes)"),
        ("reward", "training return (last 100 episodes)"),
        ("val_success", "val SR (periodic eval)"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (key, label) in zip(axes, panels, strict=True):
        for name, rows in runs.items():
            pts = [(r["step"], r[key]) for r in rows if not math.isnan(r.get(key, math.nan))]
            if pts:
                xs, ys = zip(*pts, strict=True)
                ax.plot(xs, ys, marker="o" if key == "val_success" else None, ms=3, label=name)
        ax.set_xlabel("env steps")
        ax.set_title(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    with atomic_write(out, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)
    return Path(out)


def main(argv: list[str] | None = None) -> int:
    """Print a Markdown table: steps x (train SR of the last 100 episodes, return, val SR)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.curves", description=main.__doc__
    )
    p.add_argument("runs", nargs="+", help="run folders (with log.csv)")
    p.add_argument("--every", type=int, default=10_000, help="step interval (default 10000)")
    p.add_argument("--png", default=None, help="also draw the curves into this PNG")
    p.add_argument("--labels", default=None, help="comma-separated run labels for the PNG")
    p.add_argument("--title", default="", help="title of the PNG")
    p.add_argument(
        "--max-step",
        type=int,
        default=None,
        help="leave out log rows past this env step (to compare runs at a shared budget)",
    )
    args = p.parse_args(argv)
    if args.max_step is not None and args.max_step < 1:
        p.error(f"--max-step must be a positive number of env steps, got {args.max_step}")
    try:
        logs = {r: read_log(r) for r in args.runs}
    except (OSError, ValueError) as err:  # BadFileError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.max_step is not None:
        logs = {
            r: [row for row in rows if row["step"] <= args.max_step] for r, rows in logs.items()
        }
    if args.png:
        labels = args.labels.split(",") if args.labels else [Path(r).name for r in args.runs]
        if len(labels) != len(args.runs):
            p.error(f"--labels has {len(labels)} names for {len(args.runs)} runs")
        plot(
            {lab: logs[r] for lab, r in zip(labels, args.runs, strict=True)},
            args.png,
            args.title,
        )
    curves = {Path(r).name: dict(at_steps(logs[r], args.every)) for r in args.runs}
    steps = sorted({s for c in curves.values() for s in c})
    head = "| steps | " + " | ".join(f"{n} SR / return / val SR" for n in curves) + " |"
    print(head)
    print("|" + "---|" * (len(curves) + 1))
    for s in steps:
        cells = []
        for c in curves.values():
            r = c.get(s)
            keys = ("success", "reward", "val_success")
            cells.append("" if r is None else " / ".join(_num(r[k], 2) for k in keys))
        print(f"| {s} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
