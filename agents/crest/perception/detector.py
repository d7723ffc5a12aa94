"""``Detector``: the learned stand-in for the env's ground-truth ``detections``.

    from agents.crest.perception import Detector
    det = Detector.load("models/perception/detector64.pt")
    rows = det(rgb)               # uint8 [N, H, W, 3] -> float32 [N, 22, 6]
    feats = det.features(rgb)     # -> float32 [N, 22, A] appearance vectors
    rows, feats = det.predict(rgb)  # both from one forward pass

A row has the ground-truth layout (``mjnav.observations.detections``): score, x1, y1, x2, y2
(normalised), area fraction of the category's largest connected region in the predicted
category map; a detection is a row with score >= 0.5 (the score is the mean predicted
probability of the category over that region). Categories without a predicted pixel give a row
of zeros and a zero appearance vector. Images of another size are resized to the detector's
(area interpolation), as the agent resizes its own inputs.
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
from agents.crest.perception.model import DetectorConfig, DetectorNet

#: ``format`` of a detector file (weights and config only; loads with ``weights_only=True``).
FORMAT = "mjnav-detector"
#: A row with at least this score is a detection.
SCORE_THRESHOLD = 0.5
#: 8-connectivity for the connected regions (an occluder often cuts an object diagonally).
_EIGHT = np.ones((3, 3), dtype=bool)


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


def rows_from_logits(logits: Tensor) -> tuple[np.ndarray, list[dict[int, np.ndarray]]]:
    """``rows_from_probs`` from full-resolution logits, computing the softmax only where needed.

    The labels are the logits' argmax (the softmax's, since it is monotonic), and a row's score
    is the softmax of its region's pixels only: at 96 px this skips the exponentials of the ~98 %
    of pixels that are background, the largest part of the post-processing. Values agree with
    ``rows_from_probs(softmax(logits))`` up to float rounding (tested).

    Args:
        logits: float [N, C + 1, H, W] (background last).

    Returns:
        rows float32 [N, C, 6], and per frame {category: its region as a bool [H, W] mask}.
    """
    n, c1, h, w = logits.shape
    c = c1 - 1
    label_t = logits.argmax(1)
    label = label_t.numpy()
    rows = np.zeros((n, c, 6), np.float32)
    regions: list[dict[int, np.ndarray]] = []
    for i in range(n):
        found: dict[int, np.ndarray] = {}
        fg = label[i] != c
        if fg.any():
            for cat in np.unique(label[i][fg]):
                comps, k = ndimage.label(label[i] == cat, structure=_EIGHT)
                counts = np.bincount(comps.ravel(), minlength=k + 1)[1:]
                region = comps == int(np.argmax(counts)) + 1  # the largest (first on ties)
                ys, xs = np.nonzero(region)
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
    def _forward(self, rgb: Any) -> tuple[Tensor, Tensor, Tensor]:
        """Logits at full resolution [N, 23, S, S], the appearance map (stride 2) and the
        backbone map."""
        logits, appearance, grid = self.net(self._input(rgb))
        s = self.config.image_size
        full = F.interpolate(logits, size=(s, s), mode="bilinear", align_corners=False)
        return full, appearance, grid

    def probabilities(self, rgb: Any) -> tuple[Tensor, Tensor]:
        """Per-pixel category probabilities [N, 23, S, S] and the appearance map at stride 2."""
        logits, appearance, _ = self._forward(rgb)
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
        full, appearance, grid = self._forward(rgb)
        s = self.config.image_size
        rows, regions = rows_from_logits(full)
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
