"""Recurrent-PPO training of the CResT variants: presets, env factories, PPO, the trainer, logs.

``presets`` (``TrainConfig``, the ``quick`` and ``paper`` presets and their CLI flags), ``envs``
(the vector env for training, the single env for evaluation), ``ppo`` (rollout storage, GAE, the
clipped update), ``distributed`` (ranks under torchrun, the device), ``logs`` (CSV, JSONL,
TensorBoard, Rerun), ``checkpoint`` (atomic save, checked load) and ``trainer`` (one rank's
loop). The command line is ``agents.crest.train``.
"""
