"""Research scripts on the CResT model, each a ``python -m agents.crest.tools.<name>`` command.

``probe_done`` (can a network learn where DONE succeeds?), ``diagnose_gradients`` (gradient at
the transformer inputs, Residual vs standard), ``curves`` (learning curves from ``log.csv``) and
``benchmark`` (parameter counts and timings).
"""
