"""``python -m agents.crest.tools.detector_tta``: can inference alone buy the detector recall?

Two inference-time levers on a trained detector's label map, no training (docs/perception.md,
"Inference-time levers"):

- **flip**: the logits averaged with those of the mirrored frame, mirrored back (test-time
  augmentation; the network runs twice);
- **background bias**: a constant subtracted from the background logit before the argmax, so a
  pixel that the network calls background by a small margin takes its best category (the
  missed Pots and Books of the test frames are labelled background in plain view).

It prints mAP@0.5, target recall at the success distance and the false-detection rate for every
(flip, bias) on val and test, then the variant that val picks (the highest recall with a
false-detection rate of at most 0.02; the higher mAP on ties) with its test numbers. Rows are
the label map's (``rows_from_logits`` without boxes), so for a detector with a box head this
scores its label map, not its box head's grouping.

    python -m agents.crest.tools.detector_tta --detector models/perception/detector64b.pt \\
        --data runs/perception/data64
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
import torch.nn.functional as F

#: The background biases tried (logits; 0 is the detector as shipped).
BIASES: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5)
#: The largest false-detection rate a variant may have to be picked on val (issue 28's target).
MAX_FALSE_RATE = 0.02


@torch.inference_mode()
def logits(det: object, rgb: np.ndarray, flip: bool, bias: float) -> torch.Tensor:
    """Full-resolution logits [N, C + 1, S, S] of ``det`` (a ``Detector``) for uint8 frames
    [N, H, W, 3], averaged with the mirrored frame's when ``flip``, the background's (last)
    lowered by ``bias``."""
    x = det._input(rgb)  # type: ignore[attr-defined]
    s = det.config.image_size  # type: ignore[attr-defined]

    def full(inp: torch.Tensor) -> torch.Tensor:
        out = det.net(inp).logits  # type: ignore[attr-defined]
        return F.interpolate(out, size=(s, s), mode="bilinear", align_corners=False)

    out = full(x)
    if flip:
        out = 0.5 * (out + full(x.flip(-1)).flip(-1))
    if bias:
        out = out.clone()
        out[:, -1] -= bias
    return out


def pick(scores: dict[tuple[bool, float], dict[str, float]]) -> tuple[bool, float]:
    """The (flip, bias) with the highest recall among those with a false-detection rate of at
    most ``MAX_FALSE_RATE`` (ties: the higher mAP, then the first); the plain detector if none."""
    ok = [k for k, v in scores.items() if v["false_detection_rate"] <= MAX_FALSE_RATE]
    if not ok:
        return (False, 0.0)
    return max(ok, key=lambda k: (scores[k]["recall_at_success"], scores[k]["map50"]))


def main(argv: Sequence[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    from agents.crest.perception.detector import rows_from_logits
    from agents.crest.perception.evaluate import average_precision, objectnav_rates
    from agents.crest.tools import _detector_cli

    det, args = _detector_cli.parse("agents.crest.tools.detector_tta", __doc__, argv)
    scores: dict[str, dict[tuple[bool, float], dict[str, float]]] = {}
    for split, data in _detector_cli.splits(args.data):
        scores[split] = {}
        for flip in (False, True):
            for bias in BIASES:
                rows = np.concatenate(
                    [
                        rows_from_logits(logits(det, data["rgb"][i : i + 256], flip, bias))[0]
                        for i in range(0, len(data["rgb"]), 256)
                    ]
                )
                m, _ = average_precision(rows, data["detections"], int(data["size"]))
                r = objectnav_rates(
                    rows, data["visible"], data["segmentation"], det.score_threshold
                )
                scores[split][flip, bias] = {"map50": m, **r}
                print(
                    f"{split} flip={'on' if flip else 'off'} bias={bias}: mAP@0.5 {m:.3f}, "
                    f"recall at 1.5 m {r['recall_at_success']:.3f}, false-detection rate "
                    f"{r['false_detection_rate']:.4f}",
                    flush=True,
                )
    flip, bias = pick(scores["val"])
    t = scores["test"][flip, bias]
    print(
        f"\nval picks flip={'on' if flip else 'off'} bias={bias}: test mAP@0.5 {t['map50']:.3f}, "
        f"recall at 1.5 m {t['recall_at_success']:.3f}, false-detection rate "
        f"{t['false_detection_rate']:.4f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
