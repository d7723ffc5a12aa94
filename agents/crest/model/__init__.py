"""The CResT network and its baselines: one module per paper component, the head and the policy.

Paper components (the sections of *CResT: Cross-Query Residual Transformer for Object Goal
Navigation*): ``backbones`` and ``global_feature`` (Sec. 3.2, the CNN map as tokens),
``local_feature`` (Sec. 3.2, the detections as tokens),
``random_mask`` (Sec. 3.4, eq. 1), ``residual_transformer`` (Sec. 3.3, Fig. 2), ``cross_query``
(Sec. 3.2, Fig. 1) and ``visual`` (Sec. 3.1, observation -> tokens per architecture). Then
``head`` (VTNet's A3C-LSTM, docs/spec.md §7), ``recurrent`` (the interface RL code uses), ``policy``
(encoder + head), ``config`` (``CrestConfig``) and ``factory`` (named variants, ``make_policy``).
The public names are re-exported by ``agents.crest``.
"""
