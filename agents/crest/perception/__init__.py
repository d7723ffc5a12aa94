"""Learned perception: a detector trained on mjnav's own renders (no ground truth at run time).

``Detector`` (``det(rgb)`` -> [N, 22, 6] rows in the ground-truth layout, ``det.features(rgb)``
-> [N, 22, A]), ``LearnedDetections`` (the Gymnasium wrapper), and the commands
``python -m agents.crest.perception.{dataset,train,evaluate}``. See docs/perception.md.
"""

from agents.crest.perception.detector import SCORE_THRESHOLD, Detector
from agents.crest.perception.model import DetectorConfig, DetectorNet
from agents.crest.perception.wrapper import LearnedDetections

__all__ = ["SCORE_THRESHOLD", "Detector", "DetectorConfig", "DetectorNet", "LearnedDetections"]
