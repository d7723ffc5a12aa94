"""Named variants (paper Tables 1-2 and baselines) and ``make_policy`` from Gymnasium spaces."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from gymnasium import spaces

from agents.crest.model.config import CrestConfig
from agents.crest.model.policy import CrestPolicy
from agents.crest.model.visual import SAVNVisualEncoder, TransformerVisualEncoder

#: Each variant is ``CrestConfig`` defaults plus these fields. Every ``crest``-family variant
#: differs from ``crest`` in exactly one factor; the paper ran its Table 2 connection and mask
#: rows at 1 layer (Sec. 4.5), which is ``make_policy("no-mask", ..., num_layers=1)``.
_VARIANT_FIELDS: dict[str, dict[str, Any]] = {
    "crest": {},
    "crest-1layer": {"num_layers": 1},
    "crest-8layer": {"num_layers": 8},
    "no-connection": {"connections": ()},
    "no-mask": {"mask_threshold": 0.0},
    "vtnet": {
        "architecture": "vtnet",
        "connections": (),
        "mask_threshold": 0.0,
        "decoder_query": "pos",
    },
    "savn": {
        "architecture": "savn",
        "state_mlp": (),
        "lstm_layers": 1,
        "critic_hidden": None,
    },
}

#: Variant name -> its field overrides of ``CrestConfig`` (read-only).
VARIANT_FIELDS = MappingProxyType(_VARIANT_FIELDS)

#: The valid variant names, in the order of the README's table.
VARIANTS: tuple[str, ...] = tuple(_VARIANT_FIELDS)


def variant_config(variant: str, **overrides: Any) -> CrestConfig:
    """The configuration of a named variant, with field overrides.

    Args:
        variant: One of ``VARIANTS``.
        **overrides: ``CrestConfig`` fields to change (e.g. ``backbone="light"``, ``num_layers=1``).

    Returns:
        The validated, frozen config.

    Raises:
        ValueError: Unknown variant, unknown field, or an invalid value.
    """
    if variant not in _VARIANT_FIELDS:
        raise ValueError(f"unknown variant {variant!r}; valid variants: {list(VARIANTS)}")
    valid = CrestConfig.field_names()
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise ValueError(f"unknown override(s) {unknown}; valid fields: {list(valid)}")
    return CrestConfig(**{**_VARIANT_FIELDS[variant], **overrides})


@dataclass(frozen=True)
class SpaceInfo:
    """What the model needs to know from the env's spaces."""

    image_size: tuple[int, int]
    num_categories: int
    row_dim: int
    appearance_dim: int
    num_actions: int


def _space_info(config: CrestConfig, observation_space: Any, action_space: Any) -> SpaceInfo:
    if not isinstance(action_space, spaces.Discrete):
        raise ValueError(f"action_space must be gymnasium.spaces.Discrete, got {action_space!r}")
    if not isinstance(observation_space, spaces.Dict):
        raise ValueError(
            f"observation_space must be gymnasium.spaces.Dict, got {observation_space!r}"
        )
    num_actions = int(action_space.n)
    uses_rows = config.architecture != "savn" or config.target_shortcut > 0
    needed = ["rgb", "target"] + (["detections"] if uses_rows else [])
    missing = [k for k in needed if k not in observation_space.spaces]
    if missing:
        raise ValueError(
            f"variant architecture {config.architecture!r} needs observation keys {needed}; "
            f"the space lacks {missing} (has {list(observation_space.spaces)}); "
            f"create the env with observations including {missing}"
        )
    rgb = observation_space["rgb"]
    if not isinstance(rgb, spaces.Box) or len(rgb.shape) != 3 or rgb.shape[2] != 3:
        raise ValueError(f"'rgb' must be a Box of shape (H, W, 3), got {rgb!r}")
    target = observation_space["target"]
    if not isinstance(target, spaces.Discrete):
        raise ValueError(f"'target' must be Discrete, got {target!r}")
    n_cat = int(target.n)
    row_dim = 0
    appearance_dim = 0
    if uses_rows:
        det = observation_space["detections"]
        if not isinstance(det, spaces.Box) or len(det.shape) != 2 or det.shape[0] != n_cat:
            raise ValueError(
                f"'detections' must be a Box of shape ({n_cat}, k), one row per target "
                f"category, got {det!r}"
            )
        row_dim = int(det.shape[1])
        app = observation_space.spaces.get(config.appearance_key)
        if app is not None and config.architecture != "savn":
            if not isinstance(app, spaces.Box) or len(app.shape) != 2 or app.shape[0] != n_cat:
                raise ValueError(
                    f"{config.appearance_key!r} must be a Box of shape ({n_cat}, A), got {app!r}"
                )
            appearance_dim = int(app.shape[1])
    return SpaceInfo(
        (int(rgb.shape[0]), int(rgb.shape[1])), n_cat, row_dim, appearance_dim, num_actions
    )


def build_policy(
    config: CrestConfig,
    observation_space: spaces.Dict,
    action_space: spaces.Discrete,
    variant: str = "custom",
) -> CrestPolicy:
    """Build the torch policy of ``config`` for the given spaces.

    Args:
        config: A ``CrestConfig`` (e.g. restored from a checkpoint with ``CrestConfig(**d)``).
        observation_space: The env's ``observation_space``.
        action_space: The env's ``action_space``.
        variant: Name recorded on the policy.

    Returns:
        A ``CrestPolicy``.

    Raises:
        ValueError: Spaces the architecture cannot use.
    """
    info = _space_info(config, observation_space, action_space)
    if config.architecture == "savn":
        encoder: Any = SAVNVisualEncoder(config, info.image_size, info.num_categories)
        keys: tuple[str, ...] = ("rgb", "target")
        if config.target_shortcut:
            keys += ("detections",)
    else:
        encoder = TransformerVisualEncoder(
            config, info.image_size, info.num_categories, info.row_dim, info.appearance_dim
        )
        keys = ("rgb", "target", "detections")
        if info.appearance_dim:
            keys += (config.appearance_key,)
    return CrestPolicy(config, encoder, info.num_actions, keys, variant, row_dim=info.row_dim)


def make_policy(
    variant: str,
    observation_space: spaces.Dict,
    action_space: spaces.Discrete,
    **overrides: Any,
) -> CrestPolicy:
    """Build a named variant for an env's spaces.

    Args:
        variant: One of ``VARIANTS``: ``crest``, ``crest-1layer``, ``crest-8layer``,
            ``no-connection``, ``no-mask``, ``vtnet``, ``savn``.
        observation_space: The env's ``observation_space`` (a ``spaces.Dict`` with ``rgb``,
            ``target`` and, for the transformer variants, ``detections``).
        action_space: The env's ``Discrete`` action space.
        **overrides: ``CrestConfig`` fields, e.g. ``backbone="light"``, ``num_layers=1``.

    Returns:
        The policy module (``policy.config`` holds the full configuration).

    Raises:
        ValueError: Unknown variant or field, invalid value, or unusable spaces.
    """
    config = variant_config(variant, **overrides)
    return build_policy(config, observation_space, action_space, variant)


def config_dict(config: CrestConfig) -> dict[str, Any]:
    """The config as a plain dict (checkpoints); ``CrestConfig(**d)`` restores it."""
    return dataclasses.asdict(config)
