"""CResT agent for mjnav: model, RL training and evaluation (needs the `agent` extra)."""

try:
    import torch  # noqa: F401
except ImportError as err:  # pragma: no cover - depends on the install
    raise ImportError(
        "agents.crest needs PyTorch; install the agent extra: pip install 'mjnav[agent]'"
    ) from err

from agents.crest.model.config import CrestConfig
from agents.crest.model.factory import (
    VARIANT_FIELDS,
    VARIANTS,
    build_policy,
    config_dict,
    make_policy,
    variant_config,
)
from agents.crest.model.policy import CrestPolicy
from agents.crest.model.recurrent import ActResult, RecurrentPolicy, RecurrentState

__all__ = [
    "VARIANTS",
    "VARIANT_FIELDS",
    "ActResult",
    "CrestConfig",
    "CrestPolicy",
    "RecurrentPolicy",
    "RecurrentState",
    "build_policy",
    "config_dict",
    "make_policy",
    "variant_config",
]
