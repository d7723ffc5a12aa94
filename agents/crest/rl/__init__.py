"""Recurrent-PPO training of the CResT variants.

``presets`` (``TrainConfig``, the ``quick``, ``cpu`` and ``paper`` presets and their CLI flags),
``envs`` (the training envs' factory and the eval env), ``vector`` (the worker-process vector env),
``rollout`` (collecting a rollout), ``ppo`` (rollout storage, GAE, the clipped update),
``acting`` (a policy as a single-env agent), ``periodic_eval`` (the val eval and recordings),
``monitors`` (lost targets, a blind pathway, the pose cache), ``profiler`` (``--profile``),
``distributed`` (ranks under torchrun, the device), ``logs`` (CSV, JSONL, TensorBoard, Rerun,
the progress bar), ``checkpoint`` (atomic save, checked load, the resume payload) and ``trainer``
(one rank's loop). The command line is ``agents.crest.train``.
"""
