"""A still image of a recording, read back from the ``.rrd``: ego RGB, depth, segmentation, map.

``python -m viz.snapshot FILE.rrd OUT.png [--tick N]`` - used for the README picture where the
Rerun viewer cannot run (it needs a GPU or a Vulkan software driver that can present to X).
"""

from __future__ import annotations

import argparse
import io
import os
import sys
from typing import Any

import numpy as np
from PIL import Image, ImageDraw
from rerun.chunk import RrdReader

from mjnav.fileio import BadFileError
from viz.scene import category_colors

_EXPECTED = "a recording of episodes made by viz (mjnav record, RerunRecorder)"

_COLUMNS = {
    "/world/agent/camera/rgb": "EncodedImage:blob",
    "/world/agent/camera/depth": "DepthImage:buffer",
    "/world/agent/camera/segmentation": "SegmentationImage:buffer",
    "/map/image": "EncodedImage:blob",
    "/map/path": "LineStrips2D:strips",
}


def _latest(path: str | os.PathLike[str], tick: int | None) -> dict[str, Any]:
    """Per entity of interest, the latest value at or before `tick` on the ``step`` timeline."""
    best: dict[str, tuple[int, Any]] = {}
    try:
        chunks = list(RrdReader(path).stream())  # a truncated file reads up to its last message
    except (RuntimeError, ValueError) as err:  # empty, not an .rrd, no recording in it
        raise BadFileError(path, str(err).splitlines()[0], _EXPECTED) from None
    for chunk in chunks:
        column = _COLUMNS.get(chunk.entity_path)
        if column is None:
            continue
        batch = chunk.to_record_batch()
        if column not in batch.schema.names or "step" not in batch.schema.names:
            continue
        for step, value in zip(
            batch.column("step").to_pylist(), batch.column(column).to_pylist(), strict=True
        ):
            if value is None or (tick is not None and step > tick):
                continue
            if chunk.entity_path not in best or step >= best[chunk.entity_path][0]:
                best[chunk.entity_path] = (step, value[0])
    missing = [e for e in ("/world/agent/camera/rgb", "/map/image") if e not in best]
    if missing:
        at = "" if tick is None else f" at or before step tick {tick}"
        raise BadFileError(path, f"no {missing} in the recording{at}", _EXPECTED)
    return {k: v for k, (_, v) in best.items()}


def composite(
    path: str | os.PathLike[str], tick: int | None = None, *, panel: int = 384
) -> Image.Image:
    """Ego RGB | depth | segmentation over RGB, and the top-down map with the path so far.

    Args:
        path: A recording written by ``viz``.
        tick: Tick of the ``step`` timeline to show (default: the last one).
        panel: Side of each image panel in pixels.
    """
    data = _latest(path, tick)
    rgb = np.asarray(Image.open(io.BytesIO(bytes(data["/world/agent/camera/rgb"]))).convert("RGB"))
    size = rgb.shape[0]
    tiles = [rgb]
    if "/world/agent/camera/depth" in data:
        mm = np.frombuffer(bytes(data["/world/agent/camera/depth"]), dtype=np.uint16).reshape(
            size, size
        )
        d = np.clip(mm / 1000.0 / 5.0, 0, 1)  # 0-5 m, near = bright
        tiles.append(np.repeat(((1 - d) * 255).astype(np.uint8)[..., None], 3, axis=2))
    if "/world/agent/camera/segmentation" in data:
        cls = np.frombuffer(
            bytes(data["/world/agent/camera/segmentation"]), dtype=np.uint8
        ).reshape(size, size)
        lut = np.vstack([[0, 0, 0], category_colors()]).astype(np.float32)
        mask = (cls > 0)[..., None]
        tiles.append(np.where(mask, 0.4 * rgb + 0.6 * lut[cls], 0.5 * rgb).astype(np.uint8))
    map_img = Image.open(io.BytesIO(bytes(data["/map/image"]))).convert("RGB")
    draw = ImageDraw.Draw(map_img)
    strip = [tuple(p) for p in data.get("/map/path", [])]
    if len(strip) > 1:
        draw.line(strip, fill=(30, 115, 240), width=max(2, map_img.width // 128))
    if strip:
        r = map_img.width // 60
        x, y = strip[-1]
        draw.ellipse([x - r, y - r, x + r, y + r], fill=(30, 115, 240), outline=(255, 255, 255))
    panels = [Image.fromarray(t).resize((panel, panel), Image.NEAREST) for t in tiles]
    panels.append(map_img.resize((panel, panel), Image.BILINEAR))
    out = Image.new("RGB", (panel * len(panels) + 8 * (len(panels) - 1), panel), (255, 255, 255))
    for i, p in enumerate(panels):
        out.paste(p, (i * (panel + 8), 0))
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m viz.snapshot FILE.rrd OUT.png [--tick N]``."""
    p = argparse.ArgumentParser(prog="python -m viz.snapshot", description=__doc__.splitlines()[0])
    p.add_argument("rrd")
    p.add_argument("out")
    p.add_argument("--tick", type=int, default=None, help="step-timeline tick (default: last)")
    args = p.parse_args(argv)
    try:
        image = composite(args.rrd, args.tick)
    except (OSError, ValueError) as err:  # BadFileError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    image.save(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
