"""The command line that the detector analysis tools share: a detector file scored on the val
and test frames of one dataset folder (``detector_boxes``, ``detector_tta``)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import torch

SPLITS: tuple[str, ...] = ("val", "test")


def parse(prog: str, doc: str, argv: Sequence[str] | None) -> tuple[Any, argparse.Namespace]:
    """``--detector``, ``--data`` and ``--threads`` parsed for ``python -m <prog>``; torch's
    threads set; the detector (an ``agents.crest.perception.Detector``) loaded."""
    from agents.crest.perception.detector import Detector

    p = argparse.ArgumentParser(prog=f"python -m {prog}", description=doc.split("\n")[0])
    p.add_argument("--detector", default="models/perception/detector64b.pt")
    p.add_argument("--data", default="runs/perception/data64", help="folder of val.npz, test.npz")
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    return Detector.load(args.detector), args


def splits(data: str) -> Iterator[tuple[str, dict[str, Any]]]:
    """(split, frames) for val then test, each loaded from ``data`` when its turn comes."""
    from agents.crest.perception import dataset

    for split in SPLITS:
        yield split, dataset.load(Path(data) / f"{split}.npz")
