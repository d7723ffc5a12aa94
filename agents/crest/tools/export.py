"""``python -m agents.crest.tools.export SRC DST``: a shippable copy of a training checkpoint.

Weights, configs, counters and ``meta`` (the command, the commit, the budget) only: no
optimiser or RNG state, so it is small and loads for ``mjnav eval`` / ``mjnav record --agent
checkpoint:``, but ``--resume`` refuses it (resume from the run's ``last.pt``).
"""

from __future__ import annotations

import argparse
import sys

from agents.crest.repo import source_commit
from agents.crest.rl import checkpoint as ckpt


def main(argv: list[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    p = argparse.ArgumentParser(prog="python -m agents.crest.tools.export", description=__doc__)
    p.add_argument("src", help="a last.pt or best.pt")
    p.add_argument("dst", help="the file to write, e.g. models/checkpoints/NAME.pt")
    p.add_argument("--note", default="", help="how it was made (stored in meta)")
    args = p.parse_args(argv)
    try:
        doc = ckpt.load(args.src)
        meta = {
            "source": args.src,
            "commit": source_commit(),
            "step": int(doc.get("step", 0)),
            "train_config": doc["train_config"],
            "note": args.note,
        }
        out = ckpt.export(args.src, args.dst, meta)
    except ckpt.CheckpointError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({out.stat().st_size / 2**20:.1f} MiB, step {meta['step']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
