"""Default viewer layouts: what a newcomer sees on opening a recording."""

from __future__ import annotations

import inspect
from typing import Any

import rerun.blueprint as rrb

#: rerun-sdk 0.41-0.45 let a blueprint set the time panel's play state; 0.46 dropped it (its
#: viewer opens a file playing from the first tick: seen in the headless viewer, viz/README.md).
_HAS_PLAY_STATE = "play_state" in inspect.signature(rrb.TimePanel.__init__).parameters


def _time_panel(play_state: str, **kwargs: Any) -> rrb.TimePanel:
    """``rrb.TimePanel`` with ``play_state`` where this rerun-sdk still takes it."""
    if _HAS_PLAY_STATE:
        kwargs["play_state"] = play_state
    return rrb.TimePanel(**kwargs)


def _episode_views() -> tuple[rrb.Container, rrb.Container]:
    scene = rrb.Vertical(
        rrb.Spatial3DView(
            origin="world",
            name="3D scene",
            # The ego images are shown on their own; in 3D they would hide the frustum's view.
            contents=[
                "+ $origin/**",
                "- $origin/agent/camera/depth",
                "- $origin/agent/camera/segmentation",
            ],
        ),
        rrb.Horizontal(
            rrb.TextDocumentView(origin="episode/info", name="Episode"),
            rrb.TextLogView(origin="log", name="Actions"),
        ),
        row_shares=[3, 1],
    )
    ego = rrb.Vertical(
        rrb.Horizontal(
            rrb.Spatial2DView(
                origin="world/agent/camera",
                name="Ego view (RGB + detections)",
                contents=["+ $origin/rgb", "+ $origin/detections"],
            ),
            rrb.Spatial2DView(origin="map", name="Top-down map"),
        ),
        rrb.Horizontal(
            rrb.Spatial2DView(
                origin="world/agent/camera", name="Depth", contents=["+ $origin/depth"]
            ),
            rrb.Spatial2DView(
                origin="world/agent/camera",
                name="Segmentation",
                contents=["+ $origin/rgb", "+ $origin/segmentation"],
            ),
        ),
        rrb.Horizontal(
            rrb.TimeSeriesView(
                origin="metrics",
                name="Reward / success",
                contents=[
                    "+ $origin/reward",
                    "+ $origin/return",
                    "+ $origin/success",
                    "+ $origin/last_action_success",
                ],
            ),
            rrb.TimeSeriesView(
                origin="metrics",
                name="Distance to success",
                contents=["+ $origin/distance_to_success"],
            ),
        ),
        row_shares=[2, 2, 1.5],
    )
    return scene, ego


#: Playback speed of episodes in actions (``step`` ticks) per second: slow enough to follow.
EPISODE_FPS = 5.0


def episode_blueprint(*, follow: bool = False) -> rrb.Blueprint:
    """3D scene, ego view, top-down map, depth, segmentation, reward plots and the action log.

    With rerun-sdk < 0.46 the file opens playing the ``step`` timeline at ``EPISODE_FPS``, and
    with `follow` on the last frame instead (the whole path drawn: what the README's screenshot
    shows); from 0.46 the viewer chooses (it opens a file playing from the first tick).
    """
    scene, ego = _episode_views()
    return rrb.Blueprint(
        rrb.Horizontal(scene, ego, column_shares=[1, 1]),
        _time_panel(
            "following" if follow else "playing",
            state="expanded",
            timeline="step",
            fps=EPISODE_FPS,
        ),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


#: Curves of the training tab: (view title, ``train/<name>`` series, fixed y range or None).
#: Names are the trainer's ``log.csv`` columns (``agents/crest/rl/logs.py``); each plot groups
#: series of one scale, so no curve lies flat under another's range.
TRAINING_PLOTS: tuple[tuple[str, tuple[str, ...], tuple[float, float] | None], ...] = (
    ("Success / SPL", ("success", "val_success", "val_spl"), (0.0, 1.0)),
    ("Val distance to success (m)", ("val_dts",), None),
    ("Return (reward per episode)", ("reward",), None),
    ("Episode length (actions)", ("episode_length",), None),
    ("Policy loss", ("policy_loss",), None),
    ("Value loss", ("value_loss",), None),
    ("Entropy", ("entropy",), None),
    ("Approx. KL", ("approx_kl",), None),
    ("Clip fraction", ("clip_frac",), (0.0, 1.0)),
    ("Grad norm (before clipping)", ("grad_norm",), None),
    ("Learning rate", ("lr",), None),
    ("Env steps / s", ("steps_per_s",), None),
)

#: Counters the trainer logs that grow without bound; kept in the file, left off every plot.
TRAINING_COUNTERS: tuple[str, ...] = ("episodes", "time_s", "update")


def _training_curves() -> rrb.Container:
    plots = [
        rrb.TimeSeriesView(
            origin="train",
            name=title,
            contents=[f"+ $origin/{name}" for name in names],
            axis_y=rrb.ScalarAxis(range=y_range) if y_range is not None else None,
            plot_legend=rrb.PlotLegend(visible=len(names) > 1),
        )
        for title, names, y_range in TRAINING_PLOTS
    ]
    return rrb.Horizontal(
        rrb.Grid(*plots, grid_columns=4),
        rrb.Vertical(
            rrb.TextDocumentView(origin="train/config", name="Config"),
            rrb.TextLogView(origin="train/log", name="Run log"),
            row_shares=[2, 1],
        ),
        column_shares=[5, 1],
        name="Training",
    )


def _other_curves() -> rrb.View:
    """Every ``train/*`` series the training tab does not plot (e.g. a custom ``log_scalars``)."""
    known = [name for _, names, _ in TRAINING_PLOTS for name in names]
    return rrb.TimeSeriesView(
        origin="train",
        name="Other curves",
        contents=[
            "+ $origin/**",
            *(f"- $origin/{name}" for name in (*known, *TRAINING_COUNTERS)),
            "- $origin/config",
            "- $origin/log",
        ],
    )


def training_blueprint() -> rrb.Blueprint:
    """A training run: the curves tab (one plot per scale), recorded episodes, other curves.

    The time panel opens on the ``train_step`` timeline, following the latest data, so a file
    opens on the end of the run (the last recorded episode's final frame) rather than playing
    from step 0. Switch the timeline to ``step`` to play the recorded episodes.
    """
    scene, ego = _episode_views()
    return rrb.Blueprint(
        rrb.Tabs(
            _training_curves(),
            rrb.Horizontal(scene, ego, column_shares=[1, 1], name="Episodes"),
            _other_curves(),
            active_tab=0,
        ),
        _time_panel("following", state="collapsed", timeline="train_step"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )
