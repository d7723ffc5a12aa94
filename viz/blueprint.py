"""Default viewer layouts: what a newcomer sees on opening a recording."""

from __future__ import annotations

import rerun.blueprint as rrb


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


def episode_blueprint() -> rrb.Blueprint:
    """3D scene, ego view, top-down map, depth, segmentation, reward plots and the action log."""
    scene, ego = _episode_views()
    return rrb.Blueprint(
        rrb.Horizontal(scene, ego, column_shares=[1, 1]),
        rrb.TimePanel(expanded=True),
        rrb.SelectionPanel(expanded=False),
        rrb.BlueprintPanel(expanded=False),
    )


def training_blueprint() -> rrb.Blueprint:
    """Training curves (``train/**``) in one tab, recorded evaluation episodes in the other."""
    scene, ego = _episode_views()
    return rrb.Blueprint(
        rrb.Tabs(
            rrb.TimeSeriesView(origin="train", name="Training curves"),
            rrb.Horizontal(scene, ego, column_shares=[1, 1], name="Episodes"),
        ),
        rrb.TimePanel(expanded=True),
        rrb.SelectionPanel(expanded=False),
        rrb.BlueprintPanel(expanded=False),
    )
