"""``Detector``: the learned stand-in for the env's ground-truth ``detections``.

    from agents.crest.perception import Detector
    det = Detector.load("models/perception/detector64.pt")
    rows = det(rgb)               # uint8 [N, H, W, 3] -> float32 [N, 22, 6]
    feats = det.features(rgb)     # -> float32 [N, 22, A] appearance vectors
    rows, feats = det.predict(rgb)  # both from one forward pass

A row has the ground-truth layout (``mjnav.observations.detections``): score, x1, y1, x2, y2
(normalised), area fraction of the category's largest connected region in the predicted
category map (with a box head: of its largest instance, below); a detection is a row with
score >= 0.5 (the score is the mean predicted probability of the category over that region).

With a box head (``DetectorConfig.box_head``) every pixel of the category map also predicts
its instance's box, and a row is the category's largest instance as the ground truth's is: the
largest group of the category's pixels whose boxes agree (IoU above ``AGREE_IOU`` with the
box that most of them agree with), its box the group's extent. The predicted boxes only group
the pixels: their mean box scored about 0.04 mAP below the group's extent on val (0.353 against
0.397; docs/perception.md, detector64f), where a box a pixel off costs a small target its IoU of
0.5.

Categories without a predicted pixel give a row of zeros and a zero appearance vector. Images
of another size are resized to the detector's (area interpolation), as the agent resizes its
own inputs.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from scipy import ndimage
from torch import Tensor

from agents.crest.model.global_feature import rgb_to_input
from agents.crest.perception.model import DetectorConfig, DetectorNet, box_edges

#: ``format`` of a detector file (weights and config only; loads with ``weights_only=True``).
FORMAT = "mjnav-detector"
#: A row with at least this score is a detection.
SCORE_THRESHOLD = 0.5
#: 8-connectivity for the connected regions (an occluder often cuts an object diagonally).
_EIGHT = np.ones((3, 3), dtype=bool)
#: With a box head, two pixels belong to one instance when their boxes overlap by more (IoU):
#: chosen on val (detector64f's val mAP@0.5 at 0.1, 0.2, 0.3, 0.4, 0.5: 0.399, 0.399, 0.397,
#: 0.390, 0.368: a plateau below 0.3, of which the stricter end is kept).
AGREE_IOU = 0.2
#: With a box head, the vote for a category's largest instance samples at most this many of its
#: pixels (evenly, in raster order); membership is then decided for every pixel.
VOTE_PIXELS = 256


def _iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box of ``a`` [P, 4] with every box of ``b`` [Q, 4] (x1, y1, x2, y2)."""
    x1 = np.maximum(a[:, None, 0], b[None, :, 0])
    y1 = np.maximum(a[:, None, 1], b[None, :, 1])
    x2 = np.minimum(a[:, None, 2], b[None, :, 2])
    y2 = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(x2 - x1, 0, None) * np.clip(y2 - y1, 0, None)
    area = lambda r: np.clip(r[:, 2] - r[:, 0], 0, None) * np.clip(r[:, 3] - r[:, 1], 0, None)  # noqa: E731
    union = area(a)[:, None] + area(b)[None, :] - inter
    return inter / np.maximum(union, 1e-12)


def largest_instance(boxes: np.ndarray) -> np.ndarray:
    """Which of a category's pixels belong to its largest instance, from their predicted boxes.

    The pixel whose box agrees (IoU > ``AGREE_IOU``) with the most others' (over an even sample
    of ``VOTE_PIXELS``) names the instance; its members are the pixels whose box agrees with
    that one's. Pixel counts stand for instance sizes, as in the ground truth's choice.

    Args:
        boxes: [P, 4] predicted boxes of the category's pixels (P >= 1).

    Returns:
        bool [P]: the members (the naming pixel always among them).
    """
    p = len(boxes)
    sample = boxes if p <= VOTE_PIXELS else boxes[np.linspace(0, p - 1, VOTE_PIXELS).astype(int)]
    same = np.all(sample[:, None] == sample[None, :], axis=2)  # a zero-area box has IoU 0
    votes = ((_iou(sample, sample) > AGREE_IOU) | same).sum(1)
    centre = sample[int(np.argmax(votes))]  # the first on ties
    members = _iou(boxes, centre[None])[:, 0] > AGREE_IOU
    members |= np.all(boxes == centre, axis=1)  # a degenerate box agrees with itself
    return members


def _as_batch(rgb: Any) -> Tensor:
    t = torch.as_tensor(np.asarray(rgb) if not isinstance(rgb, Tensor) else rgb)
    if t.dim() != 4 or t.shape[-1] != 3 or t.dtype != torch.uint8:
        raise ValueError(
            f"rgb must be uint8 [N, H, W, 3] (a batch; use rgb[None] for one image), "
            f"got {t.dtype} {tuple(t.shape)}"
        )
    return t


def rows_from_probs(probs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Detection rows from per-pixel category probabilities.

    Args:
        probs: float [N, C + 1, H, W], softmax over C categories and background (last).

    Returns:
        rows float32 [N, C, 6] in the ground-truth layout, and the region of each detected
        category as a bool mask [N, C, H, W] (False for categories with no row).
    """
    n, c1, h, w = probs.shape
    c = c1 - 1
    label = probs.argmax(1)
    rows = np.zeros((n, c, 6), np.float32)
    regions = np.zeros((n, c, h, w), bool)
    for i in range(n):
        for cat in np.unique(label[i]):
            if cat == c:
                continue
            comps, k = ndimage.label(label[i] == cat, structure=_EIGHT)
            counts = np.bincount(comps.ravel(), minlength=k + 1)[1:]
            region = comps == int(np.argmax(counts)) + 1  # the largest region (first on ties)
            ys, xs = np.nonzero(region)
            rows[i, cat] = (
                float(probs[i, cat][region].mean()),
                xs.min() / w,
                ys.min() / h,
                (xs.max() + 1) / w,
                (ys.max() + 1) / h,
                len(ys) / (h * w),
            )
            regions[i, cat] = region
    return rows, regions


def rows_from_logits(
    logits: Tensor, boxes: Tensor | None = None
) -> tuple[np.ndarray, list[dict[int, np.ndarray]]]:
    """``rows_from_probs`` from full-resolution logits, computing the softmax only where needed.

    The labels are the logits' argmax (the softmax's, since it is monotonic), and a row's score
    is the softmax of its region's pixels only: at 96 px this skips the exponentials of the ~98 %
    of pixels that are background, the largest part of the post-processing. Values agree with
    ``rows_from_probs(softmax(logits))`` up to float rounding (tested).

    Args:
        logits: float [N, C + 1, H, W] (background last).
        boxes: The box head's boxes at the same resolution, [N, 4, H, W] (``box_edges``), or
            None. With them a row is the category's largest instance (``largest_instance``),
            its box the members' extent; without, the category's largest connected region
            and that region's extent.

    Returns:
        rows float32 [N, C, 6], and per frame {category: its region as a bool [H, W] mask}.
    """
    n, c1, h, w = logits.shape
    c = c1 - 1
    label_t = logits.argmax(1)
    label = label_t.numpy()
    pixel_boxes = None if boxes is None else boxes.permute(0, 2, 3, 1).numpy()  # [N, H, W, 4]
    rows = np.zeros((n, c, 6), np.float32)
    regions: list[dict[int, np.ndarray]] = []
    for i in range(n):
        found: dict[int, np.ndarray] = {}
        fg = label[i] != c
        if fg.any():
            for cat in np.unique(label[i][fg]):
                if pixel_boxes is None:
                    comps, k = ndimage.label(label[i] == cat, structure=_EIGHT)
                    counts = np.bincount(comps.ravel(), minlength=k + 1)[1:]
                    region = comps == int(np.argmax(counts)) + 1  # the largest (first on ties)
                    ys, xs = np.nonzero(region)
                else:
                    ys, xs = np.nonzero(label[i] == cat)
                    members = largest_instance(pixel_boxes[i, ys, xs])
                    ys, xs = ys[members], xs[members]
                    region = np.zeros((h, w), bool)
                    region[ys, xs] = True
                pix = logits[i][:, torch.from_numpy(ys), torch.from_numpy(xs)]  # [C + 1, P]
                score = pix.softmax(0)[int(cat)].mean()
                rows[i, cat] = (
                    float(score),
                    xs.min() / w,
                    ys.min() / h,
                    (xs.max() + 1) / w,
                    (ys.max() + 1) / h,
                    len(ys) / (h * w),
                )
                found[int(cat)] = region
        regions.append(found)
    return rows, regions


class Detector:
    """A trained ``DetectorNet`` with its pre- and post-processing (CPU inference)."""

    def __init__(self, net: DetectorNet, meta: dict[str, Any] | None = None) -> None:
        """Wrap a network.

        Args:
            net: The network (put in eval mode here).
            meta: What made it (command, commit, data, scores), saved with the weights.
        """
        self.net = net.eval()
        self.config: DetectorConfig = net.config
        self.meta = dict(meta or {})
        self._fingerprint: str | None = None

    @property
    def fingerprint(self) -> str:
        """SHA-256 (hex, 16 digits) of the config and weights: equal detectors, equal outputs.
        Keys caches of its outputs (``PoseCache``) so that two detectors never share entries."""
        if self._fingerprint is None:
            import hashlib

            h = hashlib.sha256(repr(sorted(self.config.to_dict().items())).encode())
            for k, v in self.net.state_dict().items():
                h.update(k.encode())
                h.update(v.detach().cpu().contiguous().numpy().tobytes())
            self._fingerprint = h.hexdigest()[:16]
        return self._fingerprint

    @property
    def score_threshold(self) -> float:
        """The score from which a row counts as a detection: the operating point chosen on val
        (``meta["score_threshold"]``, ``evaluate --calibrate``), else ``SCORE_THRESHOLD``. It
        only scores the detector: an agent reads every row's score."""
        return float(self.meta.get("score_threshold", SCORE_THRESHOLD))

    @property
    def appearance_dim(self) -> int:
        """Width A of the appearance vectors."""
        return self.config.appearance_dim

    @property
    def num_categories(self) -> int:
        """Rows per frame (22)."""
        return self.config.num_categories

    # -- files ----------------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Detector:
        """Load a detector file (``torch.load(..., weights_only=True)``).

        Raises:
            FileNotFoundError: no such file.
            ValueError: not a detector file, or weights that do not fit its config.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(
                f"no detector at {path}; train one with python -m agents.crest.perception.train"
            )
        try:
            doc = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as err:  # pickle errors, truncated files, foreign formats
            raise ValueError(f"{path} is not a readable detector file: {err}") from err
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError(f"{path} is not a detector file (format {FORMAT!r})")
        try:
            net = DetectorNet(DetectorConfig(**doc["config"]))
            net.load_state_dict(doc["state_dict"])
        except (TypeError, KeyError, RuntimeError) as err:
            raise ValueError(f"{path}: weights do not fit its config: {err}") from err
        return cls(net, doc.get("meta"))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write weights, config and meta atomically (no optimiser state)."""
        from mjnav.fileio import atomic_write

        doc = {
            "format": FORMAT,
            "config": self.config.to_dict(),
            "state_dict": {k: v.detach().cpu() for k, v in self.net.state_dict().items()},
            "meta": self.meta,
        }
        with atomic_write(path, "wb") as f:
            torch.save(doc, f)
        return Path(path)

    def backbone_state_dict(self) -> dict[str, Tensor]:
        """The backbone's weights, keyed for the agent's ``LightCNN`` (``backbone_weights``).

        Raises:
            ValueError: the detector's backbone is not the light CNN.
        """
        if self.config.backbone != "light":
            raise ValueError(
                f"this detector's backbone is {self.config.backbone!r}: only a 'light' one loads "
                "into the agent's LightCNN (backbone_weights)"
            )
        return {k: v.detach().cpu().clone() for k, v in self.net.backbone.state_dict().items()}

    # -- inference ------------------------------------------------------------------------------
    def _input(self, rgb: Any) -> Tensor:
        t = _as_batch(rgb)
        s = self.config.image_size
        x = rgb_to_input(t)
        if tuple(x.shape[-2:]) != (s, s):
            x = F.interpolate(x, size=(s, s), mode="area")
        return x

    @torch.inference_mode()
    def _forward(self, rgb: Any) -> tuple[Tensor, Tensor, Tensor, Tensor | None]:
        """Logits at full resolution [N, 23, S, S], the appearance map (stride 2), the
        backbone map, and the box head's boxes at full resolution [N, 4, S, S] (or None)."""
        out = self.net(self._input(rgb))
        s = self.config.image_size
        up = lambda t: F.interpolate(t, size=(s, s), mode="bilinear", align_corners=False)  # noqa: E731
        boxes = None if out.boxes is None else box_edges(up(out.boxes))
        return up(out.logits), out.appearance, out.grid, boxes

    def probabilities(self, rgb: Any) -> tuple[Tensor, Tensor]:
        """Per-pixel category probabilities [N, 23, S, S] and the appearance map at stride 2."""
        logits, appearance, _, _ = self._forward(rgb)
        return logits.softmax(1), appearance

    @torch.inference_mode()
    def predict(self, rgb: Any) -> tuple[np.ndarray, np.ndarray]:
        """Rows [N, 22, 6] and appearance vectors [N, 22, A] (float32) from one forward pass.

        The appearance vector of a category is the average of the appearance map over its
        region (the row's pixels), zero when the category has no row.
        """
        return self.predict_with_map(rgb)[:2]

    @torch.inference_mode()
    def predict_with_map(self, rgb: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``predict``'s rows and appearance vectors, plus the backbone's stride-16 map
        [N, 256, S/16, S/16] (float32): the frozen global feature of an agent whose CNN is this
        detector's backbone (``CrestConfig.backbone_weights``), from the same forward pass."""
        full, appearance, grid, boxes = self._forward(rgb)
        s = self.config.image_size
        rows, regions = rows_from_logits(full, boxes)
        n, c = rows.shape[:2]
        a, h, w = appearance.shape[1:]
        feats = np.zeros((n, c, a), np.float32)
        for i, found in enumerate(regions):
            for cat, region in found.items():
                # The region at the appearance map's resolution (stride 2): the share of each
                # 2 x 2 block it covers; the vector is the appearance map averaged with it.
                share = torch.from_numpy(region).float().view(h, s // h, w, s // w).mean((1, 3))
                mass = share.sum()
                vec = (appearance[i] * share).sum((1, 2)) / mass
                feats[i, cat] = vec.numpy()
        return rows, feats, grid.numpy().astype(np.float32)

    def map_shape(self) -> tuple[int, int, int]:
        """(C, h, w) of ``predict_with_map``'s backbone map at the detector's image size."""
        s = self.config.image_size // 16
        return (self.net.backbone.out_channels, s, s)

    def __call__(self, rgb: Any) -> np.ndarray:
        """Detection rows float32 [N, 22, 6] for uint8 images [N, H, W, 3]."""
        return self.predict(rgb)[0]

    def features(self, rgb: Any) -> np.ndarray:
        """Appearance vectors float32 [N, 22, A] for uint8 images [N, H, W, 3]."""
        return self.predict(rgb)[1]
