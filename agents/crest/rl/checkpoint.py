"""Training checkpoints: atomic writes, ``weights_only`` loading, and clear errors for bad files."""

from __future__ import annotations

import dataclasses
import io
import json
import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from agents.crest.model.config import CrestConfig
from agents.crest.model.factory import build_policy, config_dict
from agents.crest.model.policy import CrestPolicy
from agents.crest.repo import file_sha256
from mjnav.fileio import atomic_write

#: Marks a file as ours (a stray ``.pt`` gets a clear error, not a KeyError).
FORMAT = "mjnav-crest-checkpoint"
VERSION = 1
_REQUIRED = ("format", "version", "variant", "model_config", "train_config", "env", "model")


class CheckpointError(ValueError):
    """A checkpoint that cannot be read, is not ours, or does not fit the requested run."""


def rng_state(np_rng: np.random.Generator) -> dict[str, Any]:
    """torch, numpy-Generator and ``random`` states as tensors and strings (weights_only-safe)."""
    state: dict[str, Any] = {
        "torch": torch.get_rng_state(),
        "numpy": json.dumps(np_rng.bit_generator.state),
        "python": torch.tensor(random.getstate()[1], dtype=torch.int64),
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any], np_rng: np.random.Generator) -> None:
    """Restore what ``rng_state`` saved."""
    torch.set_rng_state(state["torch"])
    np_rng.bit_generator.state = json.loads(state["numpy"])
    random.setstate((3, tuple(int(v) for v in state["python"].tolist()), None))
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


#: Bytes per write of a checkpoint file (a fault in any one of them must leave the old file).
_WRITE_CHUNK = 1 << 16


def save(path: str | os.PathLike[str], payload: dict[str, Any]) -> Path:
    """Write ``payload`` to ``path`` atomically: a temp file next to it, then ``os.replace``.

    A crash mid-write leaves the previous checkpoint intact (never a truncated file). The file is
    serialised in memory first, so that a write that fails (a full disk) raises the system's
    ``OSError`` (its ``errno``, e.g. ENOSPC, kept) naming the file, not torch's own error.
    """
    path = Path(path)
    buf = io.BytesIO()
    torch.save({"format": FORMAT, "version": VERSION, **payload}, buf)
    try:
        with atomic_write(path, "wb", fsync=True) as f:
            view = buf.getbuffer()
            for at in range(0, len(view), _WRITE_CHUNK):
                f.write(view[at : at + _WRITE_CHUNK])
    except OSError as err:
        raise OSError(
            err.errno, f"cannot write checkpoint {path}: {err.strerror or err} (it is unchanged)"
        ) from err
    return path


def load(path: str | os.PathLike[str], map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Read a checkpoint with ``torch.load(weights_only=True)`` and check its layout.

    Raises:
        CheckpointError: missing, unreadable/corrupt, not an mjnav CResT checkpoint, or a newer
            format version.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        doc = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises many kinds for a damaged file
        raise CheckpointError(
            f"cannot read checkpoint {path}: the file is corrupt, truncated or not a torch "
            f"checkpoint ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})"
        ) from err
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CheckpointError(
            f"{path} is not an mjnav CResT checkpoint (no format={FORMAT!r} marker); "
            "give a last.pt or best.pt written by agents.crest.train"
        )
    if not isinstance(doc.get("version"), int) or doc["version"] > VERSION:
        raise CheckpointError(
            f"{path} has checkpoint version {doc.get('version')!r}; this code reads <= {VERSION}"
        )
    missing = [k for k in _REQUIRED if k not in doc]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {missing}")
    problem = _layout_problem(doc)
    if problem:
        raise CheckpointError(f"checkpoint {path} was damaged or hand-edited: {problem}")
    return doc


def _layout_problem(doc: dict[str, Any]) -> str | None:
    """What is wrong with a checkpoint's parts that every reader uses (None: nothing)."""
    from agents.crest.model.factory import VARIANTS

    if not isinstance(doc["variant"], str) or doc["variant"] not in VARIANTS:
        return f"variant {doc['variant']!r} is none of {list(VARIANTS)}"
    for part in ("model_config", "train_config", "env", "model"):
        if not isinstance(doc[part], dict):
            return f"its {part} is a {type(doc[part]).__name__}, not a dict"
    env = doc["env"]
    size = env.get("render_size")
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        return f"env render_size is {size!r}, not a positive int"
    policy = env.get("policy_size", size)
    if isinstance(policy, bool) or not isinstance(policy, int) or not 1 <= policy <= size:
        return f"env policy_size is {policy!r}, not a positive int up to render_size {size}"
    scenes = env.get("scenes")
    if not isinstance(scenes, list | tuple) or not all(isinstance(n, str) for n in scenes):
        return f"env scenes is {scenes!r}, not a list of scene names"
    if not isinstance(env.get("perception", "gt"), str):
        return f"env perception is {env['perception']!r}, not 'gt' or a detector path"
    bad = [k for k, v in doc["model"].items() if not isinstance(v, torch.Tensor)][:3]
    if bad:
        return f"model entries {bad} are not tensors"
    return None


@dataclasses.dataclass
class Progress:
    """A run's counters: saved in every checkpoint, restored by ``--resume``."""

    step: int = 0
    update: int = 0
    episodes: int = 0
    best_val: dict[str, float] = dataclasses.field(
        default_factory=lambda: {"success": -1.0, "spl": -1.0}
    )
    elapsed_s: float = 0.0


def resume_payload(
    *,
    train_config: dict[str, Any],
    policy: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    env: dict[str, Any],
    progress: Progress,
    world_size: int,
    np_rng: np.random.Generator,
) -> dict[str, Any]:
    """Everything ``--resume`` needs: config, weights, optimiser, counters and RNG states."""
    model_cfg = {
        k: list(v) if isinstance(v, tuple) else v for k, v in config_dict(policy.config).items()
    }
    return {
        "variant": train_config["variant"],
        "model_config": model_cfg,
        "train_config": train_config,
        "env": env,
        "model": policy.state_dict(),
        "optimizer": optimizer.state_dict(),
        **dataclasses.asdict(progress),
        "world_size": world_size,
        "rng": rng_state(np_rng),
    }


def restore(
    doc: dict[str, Any], policy: torch.nn.Module, optimizer: torch.optim.Optimizer, variant: str
) -> Progress:
    """Load a ``resume_payload`` into ``policy`` and ``optimizer``; returns its counters (the RNG
    states are the caller's: ``set_rng_state``).

    Raises:
        CheckpointError: an exported (weights-only) file, or one of another network.
    """
    if "optimizer" not in doc:
        raise CheckpointError(
            "this checkpoint holds weights only (made by python -m agents.crest.tools.export, "
            "e.g. under models/checkpoints/): it cannot be resumed; resume from the run's "
            "last.pt"
        )
    try:
        policy.load_state_dict(doc["model"])
        optimizer.load_state_dict(doc["optimizer"])
    except (RuntimeError, ValueError, KeyError) as err:
        raise CheckpointError(
            f"checkpoint does not match the {variant!r} network: {str(err).splitlines()[0]}"
        ) from err
    return Progress(
        step=int(doc["step"]),
        update=int(doc["update"]),
        episodes=int(doc["episodes"]),
        best_val=dict(doc.get("best_val", Progress().best_val)),
        elapsed_s=float(doc.get("elapsed_s", 0.0)),
    )


#: What ``export`` keeps: enough to evaluate, record and fine-tune from (not to ``--resume``).
_EXPORTED = (
    *_REQUIRED,
    "step",
    "update",
    "episodes",
    "best_val",
    "elapsed_s",
    "world_size",
    "init",
)


def export(
    src: str | os.PathLike[str], dst: str | os.PathLike[str], meta: dict[str, Any] | None = None
) -> Path:
    """Write a shippable copy of a checkpoint: weights and configs only, no optimiser or RNG
    state (``mjnav eval`` and ``mjnav record --agent checkpoint:`` read it like any other).

    Args:
        src: A ``last.pt`` or ``best.pt``.
        dst: The file to write (atomically).
        meta: How it was made (command, commit, budget), stored under ``"meta"``.

    Raises:
        CheckpointError: ``src`` is not a readable checkpoint.
    """
    return save(dst, exported(load(src), meta))


def exported(doc: dict[str, Any], meta: dict[str, Any] | None = None) -> dict[str, Any]:
    """The payload ``export`` writes for a loaded checkpoint ``doc``: its weights, configs and
    counters, without optimiser and RNG state, and ``meta`` under ``"meta"``."""
    out = {k: doc[k] for k in _EXPORTED if k in doc and k not in ("format", "version")}
    out["meta"] = dict(meta or {})
    return out


def snapshot_due(before: int, after: int, every: int) -> bool:
    """Whether the step count went past (or onto) a multiple of ``every`` (0: never): a
    ``step_N.pt`` snapshot is due."""
    return every > 0 and after // every > before // every


#: ``CrestConfig`` fields that older checkpoints hold and this code no longer has, each with the
#: one value it ever took (the field did nothing at that value): dropped on load.
RETIRED_MODEL_FIELDS: dict[str, Any] = {"mask_rescale": False, "state_dropout": 0.0}


def model_config(doc: dict[str, Any]) -> CrestConfig:
    """The ``CrestConfig`` stored in a checkpoint.

    Raises:
        CheckpointError: fields this code does not know or invalid values.
    """
    d = dict(doc["model_config"])
    for key, value in RETIRED_MODEL_FIELDS.items():
        if key in d and d[key] == value:
            del d[key]
    for key in ("connections", "state_mlp"):
        if key in d:
            d[key] = tuple(d[key])
    try:
        return CrestConfig(**d)
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"checkpoint model config does not fit this code: {err}") from err


def build_from_checkpoint(
    doc: dict[str, Any], observation_space: spaces.Dict, action_space: spaces.Discrete
) -> CrestPolicy:
    """Rebuild the policy of a checkpoint for the given spaces and load its weights.

    Raises:
        CheckpointError: the weights do not match the network (shapes or names differ).
    """
    # The checkpoint holds every weight: the backbone file it started from is not needed (and
    # may be absent where the checkpoint is used, e.g. outside a source checkout).
    config = dataclasses.replace(model_config(doc), backbone_weights=None)
    policy = build_policy(config, observation_space, action_space, doc["variant"])
    try:
        policy.load_state_dict(doc["model"])
    except RuntimeError as err:
        detail = " ".join(line.strip() for line in str(err).splitlines()[1:3])
        raise CheckpointError(
            f"checkpoint weights do not match the {doc['variant']!r} network built from its own "
            f"config: {detail[:300] or str(err)}"
        ) from err
    return policy


#: The one weight a learned-detector network has wider than a ground-truth one: the detection
#: tokens' projection, whose input is ``[appearance, row, indicator]`` (appearance first:
#: ``LocalFeatureEmbedding``). The ground-truth detector has no appearance vectors.
_TOKEN_PROJECTION = "encoder.local_feature.proj.weight"
#: The weights a network with another global-feature backbone keeps as its own (``initialise``).
_GLOBAL_FEATURE_OWN = ("encoder.global_feature.backbone.", "encoder.global_feature.conv.")


def initialise(policy: CrestPolicy, path: str | os.PathLike[str], variant: str) -> dict[str, Any]:
    """Start ``policy``'s weights from another run's checkpoint (``--init-from``).

    Every weight is copied by name. A ground-truth run's checkpoint also starts a network that
    reads a learned detector: its token projection gets zero weights for the appearance
    columns, so the new network computes exactly what the old one did on the same detection
    rows, and learns from there what the appearance vectors add. A network with another
    global-feature backbone (``model.backbone``, e.g. the pretrained ``efficientnet_lite0``
    for the paper's ImageNet feature) takes everything but that backbone and the 1x1 conv
    after it, which keep their own start (the backbone its pretrained weights, the conv a
    fresh draw); measured, that start collapses the policy (agents/crest/README.md), so it
    is for experiments, not a recipe. A frozen backbone loaded from a file
    (``backbone_weights``) keeps the run's file, never the source's copy of another file.
    The optimiser, counters and RNG start fresh: this is a new run, not a resume.

    Returns:
        What the run records about its start (path, sha256, variant and step of the source,
        and the weights it did not take).

    Raises:
        CheckpointError: unreadable file, another variant, or a network of other names or shapes.
    """
    doc = load(path)
    if doc["variant"] != variant:
        raise CheckpointError(
            f"--init-from {path} is a {doc['variant']!r} checkpoint; this run trains {variant!r}"
        )
    src, dst = doc["model"], policy.state_dict()
    from_gt = doc["env"].get("perception", "gt") == "gt"
    # The resolved config (a preset's defaults included), not the run's overrides alone.
    other_backbone = model_config(doc).backbone != policy.config.backbone
    own = _GLOBAL_FEATURE_OWN if other_backbone else ()
    if not other_backbone and policy.config.freeze_backbone and policy.config.backbone_weights:
        # A frozen backbone is its weights file, never learnt: the run's own file defines it
        # (the same tensors as the source's when both name the same file).
        own = (_GLOBAL_FEATURE_OWN[0],)
    kept_own = sorted(n for n in dst if n.startswith(own))  # startswith(()) is False
    missing = sorted(set(dst) - set(src) - set(kept_own))
    extra = sorted(n for n in set(src) - set(dst) if not n.startswith(own))
    if missing or extra:
        raise CheckpointError(
            f"--init-from {path} is another network: it lacks {missing[:3]} and has {extra[:3]} "
            "(the model settings must match the run's, e.g. num_layers, lstm_layers)"
        )
    weights: dict[str, torch.Tensor] = {name: dst[name] for name in kept_own}
    for name, want in dst.items():
        if name in weights:
            continue
        have = src[name]
        if have.shape == want.shape:
            weights[name] = have
        elif (
            name == _TOKEN_PROJECTION
            and from_gt
            and have.dim() == want.dim() == 2
            and have.shape[0] == want.shape[0]
            and want.shape[1] - have.shape[1] == policy.encoder.local_feature.appearance_dim
        ):
            pad = torch.zeros(want.shape[0], want.shape[1] - have.shape[1], dtype=have.dtype)
            weights[name] = torch.cat([pad, have], dim=1)
        elif name == _TOKEN_PROJECTION:
            raise CheckpointError(
                f"--init-from {path} reads perception {doc['env'].get('perception', 'gt')!r} "
                f"with detection tokens of width {have.shape[1]}; this run's are "
                f"{want.shape[1]} wide: start from a ground-truth run or one of the same detector"
            )
        else:
            raise CheckpointError(
                f"--init-from {path}: weight {name} is {tuple(have.shape)} there and "
                f"{tuple(want.shape)} in this run's network (the model settings must match)"
            )
    policy.load_state_dict(weights)
    return {
        "path": str(path),
        "sha256": file_sha256(path),
        "variant": doc["variant"],
        "step": int(doc.get("step", 0)),
        "perception": doc["env"].get("perception", "gt"),
        "not_taken": [p.rstrip(".") for p in own if _differs(src, dst, p)],
    }


def _differs(src: dict[str, torch.Tensor], dst: dict[str, torch.Tensor], prefix: str) -> bool:
    """Whether the weights under `prefix` of the run's network are not the source's."""
    names = [n for n in dst if n.startswith(prefix)]
    return any(n not in src or not torch.equal(src[n], dst[n]) for n in names)
