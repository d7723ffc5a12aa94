"""Research scripts on the CResT model, each a ``python -m agents.crest.tools.<name>`` command.

``probe_done`` (can a network learn where DONE succeeds?), ``diagnose_gradients`` (gradient at
the transformer inputs, Residual vs standard), ``diagnose_policy`` (what a trained policy sees,
and PPO's noise), ``curves`` (learning curves from ``log.csv``), ``table`` (eval results as a
Markdown table), ``export`` (a shippable copy of a checkpoint), ``benchmark`` (parameter
counts and timings), ``detector_boxes`` (the mAP of other ways to take a detection's box)
and ``detector_tta`` (a mirrored pass and a background bias at inference); the last two share
``_detector_cli``.
"""
