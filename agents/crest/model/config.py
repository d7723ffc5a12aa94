"""The frozen, keyword-only configuration of every CResT variant (paper Sec. 3, 4.1, 4.5)."""

from __future__ import annotations

from dataclasses import dataclass, fields

ARCHITECTURES: tuple[str, ...] = ("crest", "vtnet", "savn")
BACKBONES: tuple[str, ...] = ("resnet18", "light", "efficientnet_lite0")
CNN_NORMS: tuple[str, ...] = ("group", "batch")
CONNECTION_NAMES: tuple[str, ...] = ("C1", "C2", "C3")
DECODER_QUERIES: tuple[str, ...] = ("tgt", "pos")
MASK_STAGES: tuple[str, ...] = ("tokens", "features")
FUSION_QUERIES: tuple[str, ...] = ("global", "local")
PREV_ACTION_INPUTS: tuple[str, ...] = ("probs", "onehot")


def _choice(name: str, value: str, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ValueError(f"{name} must be one of {list(valid)}, got {value!r}")


def _positive_int(name: str, value: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be a positive int, got {value!r}")


def _unit_interval(name: str, value: float) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value < 1.0:
        raise ValueError(f"{name} must be a number in [0, 1), got {value!r}")


@dataclass(frozen=True, kw_only=True)
class TransformerSettings:
    """What every Residual Transformer of a network shares (``CrestConfig.transformer``); the
    fields mean what the ``CrestConfig`` fields of the same names do."""

    d_model: int = 256
    nhead: int = 8
    dim_feedforward: int = 512
    dropout: float = 0.1
    num_layers: int = 6
    connections: tuple[str, ...] = CONNECTION_NAMES
    decoder_query: str = "tgt"

    def __post_init__(self) -> None:
        conns = tuple(self.connections)
        bad = [c for c in conns if c not in CONNECTION_NAMES]
        if bad:
            raise ValueError(f"connections must be from {list(CONNECTION_NAMES)}, got {bad}")
        object.__setattr__(self, "connections", conns)
        _choice("decoder_query", self.decoder_query, DECODER_QUERIES)


#: The paper's transformer settings (Sec. 4.1, VTNet).
PAPER_TRANSFORMER = TransformerSettings()


@dataclass(frozen=True, kw_only=True)
class CrestConfig:
    """Hyper-parameters of the CResT agent and its baselines.

    Defaults are the paper's CResT (Sec. 3, 4.1) on VTNet's sizes (docs/spec.md §7). Fields an
    architecture does not use are ignored by it (e.g. ``connections`` for ``savn``).
    """

    architecture: str = "crest"
    """Which network: ``crest`` (cross-query, Sec. 3.2), ``vtnet`` (one visual transformer),
    or ``savn`` (CNN + target embedding + LSTM)."""

    backbone: str = "resnet18"
    """Global-feature CNN: ``resnet18`` (512 x 7 x 7 at 224, VTNet), ``light`` (4 strided convs,
    stride 16, 256 channels; for CPU presets) or ``efficientnet_lite0`` (ImageNet-pretrained,
    shipped in its wheel, stride 16, 112 channels: the paper's pretrained global feature)."""

    cnn_norm: str = "group"
    """Normalisation in the CNN: ``group`` (GroupNorm, batch-size independent, the default for RL
    from scratch) or ``batch`` (BatchNorm, needed to load torchvision-format ImageNet weights)."""

    backbone_weights: str | None = None
    """Optional path to a local ``state_dict`` for the backbone (torchvision ResNet18 key names;
    ``fc.*`` keys are dropped). Nothing is ever downloaded."""

    freeze_backbone: bool = False
    """Keep the backbone fixed (no gradients, always in eval mode), as VTNet's precomputed
    ResNet18 features are."""

    global_grid: int | None = None
    """If set, adaptive-average-pool the CNN map to ``global_grid x global_grid`` tokens; by
    default the native grid is used (7 x 7 for ResNet18 at 224)."""

    d_model: int = 256
    """Token width d of all transformers (Sec. 3.2, VTNet)."""

    nhead: int = 8
    """Attention heads."""

    dim_feedforward: int = 512
    """Hidden width of the transformer feed-forward blocks (VTNet)."""

    dropout: float = 0.1
    """Dropout inside the transformer layers (VTNet)."""

    num_layers: int = 6
    """Encoder layers and decoder layers in each transformer (Sec. 4.1 default 6; Table 2 uses
    1, 6 and 8)."""

    connections: tuple[str, ...] = CONNECTION_NAMES
    """Residual connections of the Residual Transformer (Sec. 3.3): any of ``C1`` (encoder input
    to encoder output), ``C2`` (encoder output to decoder output through the token-axis 1x1
    convolution) and ``C3`` (decoder input to decoder output). Empty = standard transformer."""

    decoder_query: str = "tgt"
    """How the decoder input enters the decoder: ``tgt`` (as the decoder's token sequence, as in
    the standard Transformer of Fig. 2) or ``pos`` (DETR/VTNet: zero tokens with the input
    added to queries and keys in every layer)."""

    fusion_query: str = "global"
    """Which cross-query output queries RT(Embedding) (Sec. 3.2): ``global`` (RT(Local)'s output,
    one token per image cell, the shape of VTNet's state) or ``local`` (RT(Global)'s output, one
    token per category)."""

    mask_threshold: float = 0.1
    """Random Mask threshold (eq. 1): in training an element is zeroed when U < threshold,
    U ~ Uniform[0, 1). 0 disables the mask (Table 2 "No Mask")."""

    mask_stage: str = "tokens"
    """Where the Random Mask acts: ``tokens`` (the d-wide global and local tokens entering the
    transformers) or ``features`` (the CNN map and the raw detection rows, before embedding)."""

    state_mlp: tuple[int, ...] = (128, 64)
    """Per-token MLP after the visual network (VTNet 256-128-64, ReLU); its output is flattened
    into the state representation. Empty = tokens flattened as they are."""

    action_embed_dim: int = 64
    """Width of ReLU(Linear(previous action -> ...)) concatenated to the state (VTNet 64)."""

    prev_action_input: str = "probs"
    """What the previous-action embedding reads: ``probs`` (softmax of the previous step's logits,
    kept in the recurrent state, VTNet/SAVN) or ``onehot`` (the action taken, passed in)."""

    lstm_hidden: int = 512
    """LSTM hidden size (VTNet 512)."""

    lstm_layers: int = 2
    """Stacked LSTM layers (VTNet's code uses 2; SAVN 1)."""

    critic_hidden: int | None = 64
    """Critic as Linear(hidden -> critic_hidden) -> Linear(-> 1) (VTNet); ``None`` = one Linear
    (SAVN)."""

    savn_channels: int = 64
    """SAVN baseline: width of the 1x1-conv image, target and fused maps (SAVN 64)."""

    target_shortcut: int = 0
    """Width of a direct path from the target's own detection row to the LSTM input:
    ``ReLU(Linear(row -> width))`` of ``detections[target]``, concatenated to the state
    representation. 0 = off, as in the paper. Not in the paper: the ``quick`` CPU preset turns
    it on (64) because at ~1/1000 of the paper's budget the transformers do not learn to route
    the target's row to the policy in time (``docs/results.md``). Reads ``detections``, also
    for ``savn`` (which otherwise does not)."""

    appearance_key: str = "detection_features"
    """Observation key of per-category appearance features of a learned detector, shape
    (categories, A). Used by the local embedding when the space has it; the ground-truth
    detector has none."""

    @property
    def transformer(self) -> TransformerSettings:
        """The settings of this network's Residual Transformers."""
        names = [f.name for f in fields(TransformerSettings)]
        return TransformerSettings(**{n: getattr(self, n) for n in names})

    def __post_init__(self) -> None:
        """Validate every field and normalise the tuple-valued ones."""
        _choice("architecture", self.architecture, ARCHITECTURES)
        _choice("backbone", self.backbone, BACKBONES)
        _choice("cnn_norm", self.cnn_norm, CNN_NORMS)
        _choice("decoder_query", self.decoder_query, DECODER_QUERIES)
        _choice("fusion_query", self.fusion_query, FUSION_QUERIES)
        _choice("mask_stage", self.mask_stage, MASK_STAGES)
        _choice("prev_action_input", self.prev_action_input, PREV_ACTION_INPUTS)
        for name in (
            "d_model",
            "nhead",
            "dim_feedforward",
            "num_layers",
            "action_embed_dim",
            "lstm_hidden",
            "lstm_layers",
            "savn_channels",
        ):
            _positive_int(name, getattr(self, name))
        if self.d_model % self.nhead:
            raise ValueError(f"d_model ({self.d_model}) must be divisible by nhead ({self.nhead})")
        if self.d_model % 4:
            raise ValueError(
                f"d_model must be a multiple of 4 (2D sine embedding), got {self.d_model}"
            )
        _unit_interval("dropout", self.dropout)
        _unit_interval("mask_threshold", self.mask_threshold)
        if self.global_grid is not None:
            _positive_int("global_grid", self.global_grid)
        if self.critic_hidden is not None:
            _positive_int("critic_hidden", self.critic_hidden)
        if (
            isinstance(self.target_shortcut, bool)
            or not isinstance(self.target_shortcut, int)
            or self.target_shortcut < 0
        ):
            raise ValueError(
                f"target_shortcut must be an int >= 0 (0 = off), got {self.target_shortcut!r}"
            )
        if self.backbone_weights is not None and not isinstance(self.backbone_weights, str):
            raise ValueError(
                f"backbone_weights must be a path string or None, got {self.backbone_weights!r}"
            )

        if isinstance(self.connections, str):
            raise ValueError(
                f"connections must be a collection of {list(CONNECTION_NAMES)}, "
                f"got the string {self.connections!r}"
            )
        conns = tuple(self.connections)
        bad = [c for c in conns if c not in CONNECTION_NAMES]
        if bad or len(set(conns)) != len(conns):
            raise ValueError(
                f"connections must be distinct names from {list(CONNECTION_NAMES)}, got {conns!r}"
            )
        object.__setattr__(self, "connections", tuple(c for c in CONNECTION_NAMES if c in conns))

        mlp = tuple(self.state_mlp)
        for width in mlp:
            _positive_int("state_mlp entries", width)
        object.__setattr__(self, "state_mlp", mlp)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, for validating overrides."""
        return tuple(f.name for f in fields(cls))
