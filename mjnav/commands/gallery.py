"""Pictures of scenes: contact sheets with a top-down view and egocentric views."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from mjnav.navigation import NavMesh
from mjnav.scenes import build
from mjnav.sim import Simulator


def contact_sheet(name: str, out: Path, *, size: int = 256) -> Path:
    """A top-down view plus four egocentric views of scene `name`, written as a PNG."""
    scene = build(name)
    sim = Simulator(scene, size=size)
    try:
        nav = NavMesh(sim)
        views = []
        for inst in range(len(sim.instance_names)):
            spot = nav.view_spot(inst)
            if spot is not None and not any(
                abs(spot.x - v[1].x) + abs(spot.y - v[1].y) < 1.0 for v in views
            ):
                views.append((sim.instance_names[inst], spot))
        rng = np.random.default_rng(0)
        picks = [
            views[i] for i in sorted(rng.choice(len(views), size=min(4, len(views)), replace=False))
        ]
        # The map shows the agent marker at the first view.
        top = Image.fromarray(sim.render_map(picks[0][1].pose() if picks else None, size=2 * size))
        sheet = Image.new("RGB", (4 * size, 2 * size + 18), "white")
        sheet.paste(top, (0, 18))
        draw = ImageDraw.Draw(sheet)
        draw.text(
            (4, 3),
            f"{name} ({scene.kind}, {scene.layout.size[0]:.2f} x {scene.layout.size[1]:.2f} m)",
            fill="black",
        )
        for k, (label, lp) in enumerate(picks):
            sim.set_pose(lp.pose())
            img = Image.fromarray(sim.render()["rgb"])
            x, y = 2 * size + (k % 2) * size, 18 + (k // 2) * size
            sheet.paste(img, (x, y))
            draw.text((x + 4, y + 4), label, fill="white")
            col, row = sim.map_pixel(lp.x, lp.y, size=2 * size)
            draw.ellipse((col - 5, row - 5 + 18, col + 5, row + 5 + 18), outline="red", width=2)
            draw.text((col + 6, row + 18), str(k + 1), fill="red")
            draw.text((x + 4, y + size - 14), f"view {k + 1}", fill="white")
        out.parent.mkdir(parents=True, exist_ok=True)
        sheet.save(out)
    finally:
        sim.close()
    return out
