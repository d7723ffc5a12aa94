"""Score a detector on a dataset split: AP@0.5 per category and the two ObjectNav numbers.

    python -m agents.crest.perception.evaluate --detector models/perception/detector64.pt \\
        --data runs/perception/data64 --split test --json docs/perception_test.json

- **AP@0.5** (pycocotools' ``COCOeval``: COCO's bbox protocol at IoU 0.5, all areas, 101
  recall points; torchmetrics' wrapper of it needs torchvision, which this project avoids):
  the ground truth of a frame is the env's ground-truth detector (one box per category
  present: its largest instance), the predictions are the detector's rows with a
  score > 0, ranked by score. mAP is the mean over the categories with ground truth.
- **Target recall at the success distance**: over (frame, category) pairs where the category
  passes the 1.5 m visibility rule of DONE (docs/spec.md §4), the fraction with a detection
  (score >= 0.5). This is what a learned agent needs to stop in the right place.
- **False-detection rate**: over (frame, category) pairs with not a single pixel of the
  category, the fraction with a detection.
- **Per category** (``per_category``): AP@0.5, recall at the success distance and the
  false-detection rate of each category; **by size** (``recall_by_size``): recall at the success
  distance by the target's pixel count in the frame (``SIZE_BINS``, at the data's image size).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agents.crest.perception import dataset
from agents.crest.perception.detector import SCORE_THRESHOLD, Detector

#: Upper edges (inclusive) of the target-size bins of ``recall_by_size``, in pixels of the
#: frame; the last bin is open.
SIZE_BINS: tuple[int, ...] = (8, 32, 128, 512)


def predict_all(det: Detector, rgb: np.ndarray, batch: int = 256) -> np.ndarray:
    """Rows [N, 22, 6] for all frames, in batches."""
    return np.concatenate([det(rgb[i : i + batch]) for i in range(0, len(rgb), batch)])


def average_precision(
    rows: np.ndarray, gt: np.ndarray, size: int
) -> tuple[float, dict[int, float]]:
    """mAP@0.5 and AP@0.5 per category with pycocotools' ``COCOeval`` (bbox, all areas).

    Args:
        rows: Predicted rows [N, C, 6].
        gt: Ground-truth rows [N, C, 6] (score 1 where the category is in the frame).
        size: Image side in pixels (boxes are scored in pixels).

    Returns:
        mAP over the categories with ground truth, and {category index: AP}.
    """
    import contextlib
    import io

    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    def xywh(r: np.ndarray) -> list[float]:
        x1, y1, x2, y2 = (float(v) * size for v in r[1:5])
        return [x1, y1, x2 - x1, y2 - y1]

    n, c = gt.shape[:2]
    anns, dets = [], []
    for i in range(n):
        for k in np.flatnonzero(gt[i, :, 0] > 0):
            box = xywh(gt[i, k])
            anns.append(
                {
                    "id": len(anns) + 1,
                    "image_id": i,
                    "category_id": int(k),
                    "bbox": box,
                    "area": box[2] * box[3],
                    "iscrowd": 0,
                }
            )
        for k in np.flatnonzero(rows[i, :, 0] > 0):
            dets.append(
                {
                    "image_id": i,
                    "category_id": int(k),
                    "bbox": xywh(rows[i, k]),
                    "score": float(rows[i, k, 0]),
                }
            )
    coco = COCO()
    coco.dataset = {
        "images": [{"id": i, "width": size, "height": size} for i in range(n)],
        "annotations": anns,
        "categories": [{"id": k} for k in range(c)],
    }
    with contextlib.redirect_stdout(io.StringIO()):  # pycocotools prints progress
        coco.createIndex()
        result = coco.loadRes(dets) if dets else COCO()
        if not dets:
            result.dataset = {"images": coco.dataset["images"], "annotations": []}
            result.createIndex()
        ev = COCOeval(coco, result, "bbox")
        ev.params.iouThrs = np.array([0.5])
        ev.evaluate()
        ev.accumulate()
    # precision[T, R, K, A, M]: IoU 0.5, 101 recall points, categories, area "all", 100 dets.
    precision = ev.eval["precision"][0, :, :, 0, -1]
    has_gt = {a["category_id"] for a in anns}
    per = {}
    for k in range(c):
        if k in has_gt:
            p = precision[:, k]
            per[k] = float(p[p > -1].mean()) if (p > -1).any() else 0.0
    mean = float(np.mean(list(per.values()))) if per else float("nan")
    return mean, per


def objectnav_rates(
    rows: np.ndarray,
    visible: np.ndarray,
    segmentation: np.ndarray,
    threshold: float = SCORE_THRESHOLD,
) -> dict[str, float]:
    """Target recall at the success distance and the false-detection rate.

    Args:
        rows: Predicted rows [N, C, 6].
        visible: [N, C] the 1.5 m rule per category.
        segmentation: [N, H, W] category per pixel (-1 elsewhere).
        threshold: A row with at least this score is a detection.

    Returns:
        ``recall_at_success``, its pair count, ``false_detection_rate`` and its pair count.
    """
    n, c = visible.shape
    detected = rows[:, :, 0] >= threshold
    present = np.zeros((n, c), bool)
    for i in range(n):
        cats = np.unique(segmentation[i])
        present[i, cats[cats >= 0]] = True
    absent = ~present
    return {
        "recall_at_success": float(detected[visible].mean()) if visible.any() else float("nan"),
        "visible_pairs": int(visible.sum()),
        "false_detection_rate": float(detected[absent].mean()),
        "absent_pairs": int(absent.sum()),
    }


def breakdown(
    rows: np.ndarray,
    visible: np.ndarray,
    segmentation: np.ndarray,
    threshold: float = SCORE_THRESHOLD,
) -> tuple[dict[int, dict[str, Any]], list[dict[str, Any]]]:
    """Recall at the success distance and false detections per category, and recall by size.

    Args:
        rows: Predicted rows [N, C, 6].
        visible: [N, C] the 1.5 m rule per category.
        segmentation: [N, H, W] category per pixel (-1 elsewhere).

    Returns:
        {category: {recall_at_success, visible_pairs, false_detection_rate, absent_pairs}} and
        one dict per ``SIZE_BINS`` bin: {pixels (a label such as "9-32"), recall, pairs}.
    """
    n, c = visible.shape
    detected = rows[:, :, 0] >= threshold
    pixels = np.zeros((n, c), np.int64)
    for i in range(n):
        counts = np.bincount(segmentation[i].ravel().astype(np.int64) + 1, minlength=c + 1)
        pixels[i] = counts[1:]
    absent = pixels == 0
    per: dict[int, dict[str, Any]] = {}
    for k in range(c):
        v, a = visible[:, k], absent[:, k]
        per[k] = {
            "recall_at_success": float(detected[v, k].mean()) if v.any() else None,
            "visible_pairs": int(v.sum()),
            "false_detection_rate": float(detected[a, k].mean()) if a.any() else None,
            "absent_pairs": int(a.sum()),
        }
    sizes = []
    lo = 0
    for hi in (*SIZE_BINS, None):
        sel = visible & (pixels >= lo) & (pixels <= (hi if hi is not None else pixels.max()))
        label = f"{lo}-{hi}" if hi is not None else f">{lo - 1}"
        sizes.append(
            {
                "pixels": label,
                "recall": float(detected[sel].mean()) if sel.any() else None,
                "pairs": int(sel.sum()),
            }
        )
        lo = (hi or 0) + 1
    return per, sizes


def evaluate(det: Detector, data: dict[str, Any]) -> dict[str, Any]:
    """All numbers of the module docstring for one loaded split (``dataset.load``)."""
    from mjnav.catalog import CATEGORIES

    rows = predict_all(det, data["rgb"])
    size = int(data["size"])
    m, per = average_precision(rows, data["detections"], size)
    gt_rates = objectnav_rates(data["detections"], data["visible"], data["segmentation"])
    thr = det.score_threshold
    per_cat, by_size = breakdown(rows, data["visible"], data["segmentation"], thr)
    return {
        "frames": len(rows),
        "scenes": [str(s) for s in data["scenes"]],
        "map50": m,
        "ap50": {CATEGORIES[c]: a for c, a in sorted(per.items())},
        **objectnav_rates(rows, data["visible"], data["segmentation"], thr),
        "score_threshold": thr,
        "gt_detector_recall_at_success": gt_rates["recall_at_success"],
        "image_size": size,
        "per_category": {
            CATEGORIES[k]: {"ap50": per.get(k), **v} for k, v in per_cat.items() if k in per
        },
        "recall_by_size": by_size,
    }


#: The thresholds ``calibrate`` tries, lowest first.
THRESHOLDS: tuple[float, ...] = tuple(round(0.5 + 0.05 * k, 2) for k in range(9))


def calibrate(det: Detector, data: dict[str, Any], max_false_rate: float = 0.02) -> float:
    """The lowest score threshold (``THRESHOLDS``) whose false-detection rate on ``data`` (the
    val frames) is at most ``max_false_rate``; the highest one if none is."""
    rows = predict_all(det, data["rgb"])
    for thr in THRESHOLDS:
        rates = objectnav_rates(rows, data["visible"], data["segmentation"], thr)
        if rates["false_detection_rate"] <= max_false_rate:
            return thr
    return THRESHOLDS[-1]


def format_table(result: dict[str, Any]) -> str:
    """Markdown: the headline numbers, the categories, then recall by target size."""

    def num(v: float | None, digits: int = 3) -> str:
        return "-" if v is None else f"{v:.{digits}f}"

    lines = [
        f"score threshold {result.get('score_threshold', SCORE_THRESHOLD)}",
        "",
        "| frames | mAP@0.5 | target recall at 1.5 m | false-detection rate |",
        "|---:|---:|---:|---:|",
        f"| {result['frames']} | {result['map50']:.3f} | {result['recall_at_success']:.3f} "
        f"({result['visible_pairs']} pairs) | {result['false_detection_rate']:.4f} "
        f"({result['absent_pairs']} pairs) |",
        "",
        "| category | AP@0.5 | recall at 1.5 m (pairs) | false-detection rate |",
        "|---|---:|---:|---:|",
    ]
    for name, row in result["per_category"].items():
        lines.append(
            f"| {name} | {num(row['ap50'])} | {num(row['recall_at_success'])} "
            f"({row['visible_pairs']}) | {num(row['false_detection_rate'], 4)} |"
        )
    lines += [
        "",
        f"| target pixels (of {result['image_size']}x{result['image_size']}) | recall at 1.5 m "
        "| pairs |",
        "|---|---:|---:|",
    ]
    lines += [
        f"| {b['pixels']} | {num(b['recall'])} | {b['pairs']} |" for b in result["recall_by_size"]
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m agents.crest.perception.evaluate", description=__doc__.split("\n")[0]
    )
    p.add_argument("--detector", default="models/perception/detector64.pt")
    p.add_argument("--data", default="runs/perception/data64")
    p.add_argument("--split", default="test", choices=("train", "val", "test"))
    p.add_argument("--json", default=None, help="also write the result here")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument(
        "--calibrate",
        type=float,
        default=None,
        metavar="MAX_FALSE_RATE",
        help="choose the detector's score threshold on the val split: the lowest with a "
        "false-detection rate <= MAX_FALSE_RATE; writes it into the detector file's meta, which "
        "changes the file's SHA-256 (checkpoints trained on the file before then refuse it: "
        "calibrate before training on it)",
    )
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    try:
        det = Detector.load(args.detector)
        data = dataset.load(Path(args.data) / f"{args.split}.npz")
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.calibrate is not None:
        if args.split != "val":
            print("error: --calibrate chooses the threshold on --split val", file=sys.stderr)
            return 2
        det.meta["score_threshold"] = calibrate(det, data, args.calibrate)
        det.meta["score_threshold_from"] = f"{args.split}, false-detection rate <= {args.calibrate}"
        det.save(args.detector)
        print(f"score threshold {det.meta['score_threshold']} -> {args.detector}")
    result = {"split": args.split, "detector": args.detector, **evaluate(det, data)}
    print(format_table(result))
    if args.json:
        from mjnav.fileio import atomic_write

        with atomic_write(args.json) as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
