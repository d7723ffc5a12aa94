"""mjnav: object-goal navigation in procedurally generated MuJoCo rooms."""

from __future__ import annotations

import importlib
import os
from typing import Any

# Headless rendering by default; must be set before dm_control or mujoco.gl is imported.
os.environ.setdefault("MUJOCO_GL", "egl")
if os.environ["MUJOCO_GL"] == "egl":
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import gymnasium

from mjnav.catalog import CATEGORIES, KINDS, TARGETS_BY_KIND
from mjnav.config import ENV_ID, ObjectNavConfig
from mjnav.observations import OBSERVATION_KEYS
from mjnav.rules import Action

__version__ = "0.1.0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        ENV_ID,
        entry_point="mjnav.env:ObjectNavEnv",
        vector_entry_point="mjnav.vector:ObjectNavVectorEnv",
    )

# Heavy parts (dm_control, rendering) load on first use, so `import mjnav` stays light.
_LAZY = {
    "ObjectNavEnv": "mjnav.env",
    "ShortestPathAgent": "mjnav.episodes",
    "RandomAgent": "mjnav.episodes",
    "evaluate_agent": "mjnav.episodes",
    "scenes": "mjnav.scenes",
    "episodes": "mjnav.episodes",
    "metrics": "mjnav.metrics",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(_LAZY[name])
        return module if module.__name__.endswith(name) else getattr(module, name)
    raise AttributeError(f"module 'mjnav' has no attribute {name!r}")


__all__ = [
    "CATEGORIES",
    "ENV_ID",
    "KINDS",
    "OBSERVATION_KEYS",
    "TARGETS_BY_KIND",
    "Action",
    "ObjectNavConfig",
    "ObjectNavEnv",
    "RandomAgent",
    "ShortestPathAgent",
    "episodes",
    "evaluate_agent",
    "metrics",
    "scenes",
]
