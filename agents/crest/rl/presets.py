"""Training presets as frozen dataclasses (``quick`` and ``cpu``: 2-core CPU, ``paper``: GPUs)
and their CLI."""

from __future__ import annotations

import argparse
import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any

from agents.crest.model.factory import VARIANTS
from agents.crest.rl.argtypes import argtype, literal
from mjnav.catalog import stream_kinds

#: Small scenes, one per kind except the large living rooms (smallest floor area of each kind's
#: train scenes): the ``quick`` preset learns on these.
QUICK_SCENES: tuple[str, ...] = ("bathroom_07", "bathroom_13", "bedroom_20", "kitchen_01")

#: Fixed episode lists the periodic eval may score (``mjnav.episodes``): the room val list, or
#: the house val list for an agent trained on houses. Test lists only ever give final scores.
EVAL_SPLITS = ("val", "houses:val")

#: The detector whose backbone is the CPU presets' frozen global-feature CNN.
DETECTOR = "models/perception/detector64.pt"

#: Model overrides of the ``quick`` preset: light CNN, one layer, narrow tokens, one LSTM layer.
#: About 2 M parameters. The CNN is the shipped detector's backbone, frozen, as the paper's
#: global feature is a frozen pretrained ResNet18: the rollout stores its maps and the PPO
#: epochs skip it (docs/performance.md: the update's cost with and without).
QUICK_MODEL: dict[str, Any] = {
    "target_shortcut": 64,
    "backbone": "light",
    "backbone_weights": DETECTOR,
    "freeze_backbone": True,
    "num_layers": 1,
    "d_model": 64,
    "nhead": 4,
    "dim_feedforward": 128,
    "lstm_hidden": 256,
    "lstm_layers": 1,
}


def option(default: Any, help: str) -> Any:
    """A dataclass field with its help text (the CLI is built from these)."""
    if isinstance(default, dict | list):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """Everything a training run needs; the defaults are the paper's settings (Sec. 4.1).

    RL is PPO with GAE on a recurrent policy (DD-PPO's recipe, Wijmans et al. 2020) with the
    paper's reward (-0.001 per step, +5 for a successful DONE), trained in one stage from scratch.
    """

    variant: str = option("crest", f"model variant, one of {list(VARIANTS)}")
    model: dict[str, Any] = field(
        default_factory=dict,
        metadata={"help": "CrestConfig overrides (CLI: --model KEY=VALUE, repeatable)"},
    )
    scenes: str | tuple[str, ...] = option(
        "train",
        "training scenes: a split, comma-separated names, or a stream of new rooms "
        "('procedural', 'procedural:KIND', 'houses'; needs --pin-scenes false)",
    )
    procedural_episodes: int = option(
        4,
        "on a stream of new rooms: episodes each env plays in a room before it draws the next "
        "(a new room costs ~200 ms to build, half a 50-step training episode here)",
    )
    render_size: int = option(224, "egocentric image side in pixels")
    policy_size: int | None = option(
        None,
        "side of the rgb the policy reads (None: render_size). Smaller, with a learned "
        "detector: the env renders at render_size, the detector reads that frame, and the "
        "policy gets it area-resized to policy_size (a detector input above the policy's)",
    )
    pin_scenes: bool = option(
        False,
        "env i trains on scenes[i::num_envs] only and keeps them all compiled, so a reset "
        "switches to a compiled scene (~35 ms here) instead of compiling one (~220 ms): for "
        "many scenes and few envs",
    )
    perception: str = option(
        "gt",
        "detections the agent reads: gt (the env's ground-truth detector) or the path of a "
        "learned detector file (agents.crest.perception), which also adds detection_features",
    )
    perception_cache_mb: int = option(
        2048,
        "with a learned detector: MB of detector outputs by pose that each env process keeps "
        "(agents.crest.perception.wrapper.PoseCache; the observations are the same with or "
        "without it); 0 runs the detector on every frame",
    )
    init_from: str | None = option(
        None,
        "start the weights from this checkpoint (a run's last.pt or an exported file) instead "
        "of from scratch; optimiser and counters start fresh. A ground-truth run's checkpoint "
        "starts a learned-perception run too: the appearance inputs start at zero weight; a "
        "network with another global-feature backbone (--model backbone=efficientnet_lite0 "
        "--model backbone_weights=None) takes all but that backbone and its 1x1 conv, a start "
        "measured to collapse the policy (agents.crest.rl.checkpoint.initialise)",
    )
    max_episode_steps: int | None = option(
        None, "step limit per episode (None: 100, 200 in living rooms)"
    )
    num_envs: int = option(
        8, "envs per rank, in ceil(num_envs / envs_per_worker) worker processes (rl.vector)"
    )
    vectorization: str = option(
        "async", "async (worker processes, envs_per_worker each) or sync (in-process, for tests)"
    )
    envs_per_worker: int = option(
        1,
        "envs each worker process steps in turn (async): fewer processes than envs, so a "
        "2-core machine does not spend its time switching between 8+ processes",
    )
    worker_restarts: int = option(
        3,
        "env workers that die (killed, renderer crash) are replaced this many times in all; "
        "one more death saves last.pt and exits with status 3 (continue with --resume)",
    )
    rollout_steps: int = option(128, "steps per env per rollout (PPO horizon T)")
    total_steps: int | None = option(None, "stop after this many env steps over all ranks")
    total_episodes: int | None = option(2_000_000, "stop after this many episodes over all ranks")
    time_limit_min: float | None = option(None, "stop after this many minutes of wall time")
    lr: float = option(1e-4, "Adam learning rate (VTNet 1e-4)")
    lr_decay: bool = option(
        False,
        "decay lr linearly to 0 over the budget: the most used of total_steps, total_episodes "
        "and time_limit_min (DD-PPO, habitat-lab use_linear_lr_decay)",
    )
    adam_eps: float = option(1e-5, "Adam epsilon")
    gamma: float = option(0.99, "discount (VTNet 0.99)")
    gae_lambda: float = option(0.95, "GAE lambda (DD-PPO 0.95)")
    clip: float = option(0.2, "PPO ratio clip (DD-PPO 0.2)")
    epochs: int = option(4, "PPO epochs per rollout (DD-PPO 4)")
    minibatches: int = option(2, "minibatches per epoch, split over envs (DD-PPO 2)")
    value_coef: float = option(0.5, "value-loss coefficient")
    entropy_coef: float = option(0.01, "entropy bonus (VTNet 0.01)")
    max_grad_norm: float = option(0.5, "gradient-norm clip (DD-PPO 0.5)")
    seed: int = option(0, "seed of torch, numpy and the envs")
    checkpoint_every: int = option(50, "write last.pt every this many updates")
    snapshot_every: int = option(
        0,
        "also keep the full checkpoint as step_N.pt when the run passes a multiple of this many "
        "env steps (for comparisons at an equal budget, e.g. the ablations' 1 M); 0 = never",
    )
    eval_every: int = option(100, "val eval (keeps best.pt) every this many updates; 0 = never")
    eval_episodes: int = option(40, "fixed val episodes of the periodic eval")
    eval_max_steps: int | None = option(None, "step limit of the periodic eval (None: the env's)")
    eval_split: str = option(
        "val",
        "fixed list of the periodic eval (and of best.pt): val (rooms) or houses:val (a house "
        "agent); never a test list",
    )
    record_every: int = option(200, "record a sampled episode to train.rrd every this many updates")
    log_every: int = option(1, "write scalars every this many updates")
    torch_threads: int | None = option(
        None, "torch intra-op threads per rank (None: torch's default)"
    )
    rollout_threads: int | None = option(
        1,
        "torch threads while collecting rollouts (None: as torch_threads): a batch of a few "
        "observations gains nothing from more, and idle OpenMP threads spin on the cores the "
        "env workers need",
    )
    device: str = option("auto", "auto (cuda when available), cpu or cuda")

    @property
    def policy_image_size(self) -> int:
        """The side of the rgb the policy reads: ``policy_size``, or ``render_size``."""
        return self.render_size if self.policy_size is None else self.policy_size

    @property
    def is_stream(self) -> bool:
        """Whether ``scenes`` is a stream of new rooms (``mjnav.catalog.stream_kinds``): each
        env draws its rooms at reset from its own seed, never a catalogue scene."""
        return isinstance(self.scenes, str) and stream_kinds(self.scenes) is not None

    def __post_init__(self) -> None:
        """Validate the fields and normalise ``scenes``."""
        if self.variant not in VARIANTS:
            raise ValueError(
                f"unknown variant {self.variant!r}; valid: {list(VARIANTS)} (the random "
                "baseline needs no training: python -m agents.crest.evaluate --agent random)"
            )
        scenes = self.scenes
        if isinstance(scenes, list | tuple):
            scenes = tuple(scenes)
            if not scenes:
                raise ValueError("scenes must not be empty")
        elif "," in scenes:
            scenes = tuple(s.strip() for s in scenes.split(",") if s.strip())
        elif stream_kinds(scenes) is not None and self.pin_scenes:
            raise ValueError(
                f"scenes {scenes!r} is a stream of new rooms, and pin_scenes (on in the cpu "
                "preset) keeps a fixed list of named scenes compiled: add --pin-scenes false"
            )
        object.__setattr__(self, "scenes", scenes)
        object.__setattr__(self, "model", dict(self.model))
        if self.init_from is not None and (
            not isinstance(self.init_from, str) or not self.init_from
        ):
            raise ValueError(f"init_from must be a checkpoint path or None, got {self.init_from!r}")
        if not isinstance(self.perception, str) or not self.perception:
            raise ValueError(
                f"perception must be 'gt' or a detector file path, got {self.perception!r}"
            )
        for name in (
            "render_size",
            "num_envs",
            "rollout_steps",
            "epochs",
            "minibatches",
            "log_every",
            "envs_per_worker",
            "procedural_episodes",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be a positive int, got {v!r}")
        for name in (
            "perception_cache_mb",
            "checkpoint_every",
            "snapshot_every",
            "eval_every",
            "eval_episodes",
            "record_every",
            "worker_restarts",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be an int >= 0, got {v!r}")
        for name in (
            "total_steps",
            "total_episodes",
            "max_episode_steps",
            "eval_max_steps",
            "rollout_threads",
            "policy_size",
        ):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
                raise ValueError(f"{name} must be a positive int or None, got {v!r}")
        if self.policy_size is not None:
            if self.policy_size > self.render_size:
                raise ValueError(
                    f"policy_size ({self.policy_size}) must be at most render_size "
                    f"({self.render_size}): a policy reads the rendered frame or a smaller one"
                )
            if self.policy_size < self.render_size and self.perception == "gt":
                raise ValueError(
                    f"policy_size {self.policy_size} < render_size {self.render_size} serves a "
                    "learned detector's larger input (--perception FILE); with ground-truth "
                    "detections render at the policy's size instead"
                )
        if self.num_envs % self.minibatches:
            raise ValueError(
                f"num_envs ({self.num_envs}) must be divisible by minibatches "
                f"({self.minibatches}): "
                "recurrent PPO splits minibatches over whole env sequences"
            )
        if not 0.0 < self.gamma <= 1.0 or not 0.0 <= self.gae_lambda <= 1.0:
            raise ValueError(
                "gamma must be in (0, 1] and gae_lambda in [0, 1], "
                f"got {self.gamma}, {self.gae_lambda}"
            )
        if self.lr <= 0 or self.clip <= 0:
            raise ValueError(f"lr and clip must be positive, got {self.lr}, {self.clip}")
        for name in ("lr_decay", "pin_scenes"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        budgets = (self.total_steps, self.total_episodes, self.time_limit_min)
        if self.lr_decay and all(b is None for b in budgets):
            raise ValueError(
                "lr_decay decays over the budget; give total_steps, total_episodes or "
                "time_limit_min"
            )
        if self.eval_split not in EVAL_SPLITS:
            raise ValueError(
                f"eval_split must be one of {list(EVAL_SPLITS)} (test lists are for the final "
                f"score, never for choosing a checkpoint), got {self.eval_split!r}"
            )
        if self.vectorization not in ("async", "sync"):
            raise ValueError(f"vectorization must be async or sync, got {self.vectorization!r}")
        if self.device not in ("auto", "cpu", "cuda"):
            raise ValueError(f"device must be auto, cpu or cuda, got {self.device!r}")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (lists, not tuples) for JSON and ``torch.load(weights_only=True)``."""
        d = dataclasses.asdict(self)
        if isinstance(d["scenes"], tuple):
            d["scenes"] = list(d["scenes"])
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> TrainConfig:
        """Inverse of ``to_dict``; unknown keys raise ``ValueError``."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f"unknown TrainConfig field(s) {unknown}; valid: {sorted(names)}")
        return cls(**d)


#: ``paper``: the paper's settings (Sec. 4.1: 80 train scenes, 6 layers, mask 0.1, 2e6 episodes,
#: 224 px, ResNet18) for GPUs; 8 envs per rank, scale out with torchrun.
PAPER = TrainConfig()

#: ``quick``: learns something visible in ~20 minutes on 2 CPU cores: 4 small scenes, 64 px,
#: 50-step episodes, the ground-truth detections and a ~2 M-parameter 1-layer CResT.
QUICK = TrainConfig(
    model=QUICK_MODEL,
    scenes=QUICK_SCENES,
    render_size=64,
    max_episode_steps=50,
    num_envs=8,
    envs_per_worker=4,
    rollout_steps=64,
    total_steps=120_000,
    total_episodes=None,
    lr=1e-3,
    lr_decay=True,
    gamma=0.95,
    epochs=2,
    minibatches=4,
    checkpoint_every=20,
    eval_every=40,
    eval_episodes=24,
    eval_max_steps=50,
    record_every=100,
    torch_threads=2,
    device="cpu",
)

#: ``cpu``: the whole benchmark on a 2-core CPU: the quick network and recipe on all
#: 80 train scenes (pinned: 10 compiled scenes per env), 50-step training episodes, and the
#: periodic eval at the env's own limits (100 steps, 200 in living rooms) on 40 val episodes.
#: A 2 M-step budget takes hours on 2 cores: runs here use --time-limit-min or --stop-at and
#: resume (docs/results.md).
CPU = dataclasses.replace(
    QUICK,
    scenes="train",
    pin_scenes=True,
    total_steps=2_000_000,
    eval_every=100,
    eval_episodes=40,
    eval_max_steps=None,
    checkpoint_every=50,
    snapshot_every=500_000,
    record_every=200,
)


def budget_used(cfg: TrainConfig, step: int, episodes: int, minutes: float) -> float:
    """Fraction of a run's budget used: the largest of steps, episodes and minutes (0 to 1)."""
    used = [0.0]
    if cfg.total_steps is not None:
        used.append(step / cfg.total_steps)
    if cfg.total_episodes is not None:
        used.append(episodes / cfg.total_episodes)
    if cfg.time_limit_min is not None:
        used.append(minutes / cfg.time_limit_min)
    return min(1.0, max(used))


PRESETS: dict[str, TrainConfig] = {"quick": QUICK, "cpu": CPU, "paper": PAPER}

#: Fields that fix the network or its inputs: a checkpoint cannot be resumed with others.
STRUCTURAL_FIELDS: tuple[str, ...] = (
    "variant",
    "model",
    "render_size",
    "policy_size",
    "perception",
    "init_from",
)

#: Fields that fix the list ``best.pt`` is chosen on: a resume keeps them, so that the restored
#: best score and the new ones are scores of one list.
EVAL_LIST_FIELDS: tuple[str, ...] = ("eval_split", "eval_episodes", "eval_max_steps")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """One ``--field-name`` option per ``TrainConfig`` field; absent ones keep the preset's."""
    hints = typing.get_type_hints(TrainConfig)
    group = parser.add_argument_group("overrides (default: the preset's value)")
    for f in dataclasses.fields(TrainConfig):
        flag = "--" + f.name.replace("_", "-")
        help_text = f.metadata.get("help", "")
        if f.name == "model":
            group.add_argument(
                flag,
                action="append",
                metavar="KEY=VALUE",
                default=argparse.SUPPRESS,
                help=help_text,
            )
            continue
        group.add_argument(
            flag,
            type=argtype(hints[f.name]),
            default=argparse.SUPPRESS,  # absent != an explicit "none"
            metavar=f.name.upper(),
            help=f"{help_text} (paper: {getattr(PAPER, f.name)!r}, "
            f"quick: {getattr(QUICK, f.name)!r}, cpu: {getattr(CPU, f.name)!r})",
        )


def overrides_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The fields given on the command line (``--model`` entries merged into a dict).

    Raises:
        ValueError: for a ``--model`` entry without ``=``.
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(TrainConfig):
        if not hasattr(args, f.name):
            continue
        value = getattr(args, f.name)
        out[f.name] = parse_model_overrides(value) if f.name == "model" else value
    return out


def parse_model_overrides(items: list[str]) -> dict[str, Any]:
    """``--model KEY=VALUE`` entries as a dict; values are Python literals where they parse.

    Raises:
        ValueError: for an entry without ``=``.
    """
    model: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--model takes KEY=VALUE, got {item!r}")
        model[key.strip()] = literal(text.strip())
    return model


def resolve(preset: str, overrides: dict[str, Any]) -> TrainConfig:
    """A preset with CLI overrides applied (``model`` overrides merge into the preset's).

    Raises:
        ValueError: unknown preset or invalid values.
    """
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; valid: {list(PRESETS)}")
    base = PRESETS[preset]
    overrides = dict(overrides)
    if "model" in overrides:
        overrides["model"] = {**base.model, **overrides["model"]}
    return dataclasses.replace(base, **overrides)
