"""``python -m agents.crest.tools.curves RUN ...``: learning curves from ``log.csv`` as Markdown."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path


def read_log(run: str | Path) -> list[dict[str, float]]:
    """Rows of ``RUN/log.csv`` (or a CSV path) as floats; empty cells are NaN."""
    path = Path(run)
    path = path / "log.csv" if path.is_dir() else path
    with open(path) as f:
        return [
            {k: float(v) if v not in ("", None) else math.nan for k, v in row.items()}
            for row in csv.DictReader(f)
        ]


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


def _f(v: float, d: int = 3) -> str:
    return "-" if math.isnan(v) else f"{v:.{d}f}"


def main(argv: list[str] | None = None) -> int:
    """Print a Markdown table: steps x (train SR of the last 100 episodes, return, val SR)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.tools.curves", description=main.__doc__
    )
    p.add_argument("runs", nargs="+", help="run folders (with log.csv)")
    p.add_argument("--every", type=int, default=10_000, help="step interval (default 10000)")
    args = p.parse_args(argv)
    curves = {Path(r).name: dict(at_steps(read_log(r), args.every)) for r in args.runs}
    steps = sorted({s for c in curves.values() for s in c})
    head = "| steps | " + " | ".join(f"{n} SR / return / val SR" for n in curves) + " |"
    print(head)
    print("|" + "---|" * (len(curves) + 1))
    for s in steps:
        cells = []
        for c in curves.values():
            r = c.get(s)
            cells.append(
                ""
                if r is None
                else f"{_f(r['success'], 2)} / {_f(r['reward'], 2)} / {_f(r['val_success'], 2)}"
            )
        print(f"| {s} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
