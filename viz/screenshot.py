"""Screenshots of recordings in the real Rerun viewer, headless: what a user sees on opening a file.

The native viewer needs a display and a GPU API. On a headless Linux machine an Xvfb display and
Mesa's lavapipe (Vulkan on the CPU, ``WGPU_BACKEND=vulkan``) provide both; the OpenGL backend
refuses llvmpipe ("does not support drawing to texture format R32Float"). The Debian packages are
``xvfb`` and ``mesa-vulkan-drivers``; ``ensure_packages()`` installs them with apt-get when run as
root. ``rerun FILE.rrd --window-size WxH --screenshot-to OUT.png`` then saves the window and quits.

    python -m viz.screenshot runs/demo/episodes.rrd episode.png [--size 1600x1000] [--install]

``check_picture()`` is the test suite's judgement of a screenshot: the viewer drew coloured data
(images, plot lines), not just its grey panels.
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

#: Debian packages the headless viewer needs: the X display and Mesa's CPU Vulkan driver.
APT_PACKAGES = ("xvfb", "mesa-vulkan-drivers")
#: How to get them, for error and skip messages.
INSTALL_HINT = f"apt-get install -y {' '.join(APT_PACKAGES)} (as root), or run `make viewer-check`"


class ViewerUnavailableError(RuntimeError):
    """The headless viewer cannot run here (no Xvfb, no lavapipe, no rerun executable)."""


class ViewerError(RuntimeError):
    """The viewer ran but failed: non-zero exit, errors in its log, or no screenshot."""


def missing_packages() -> list[str]:
    """The entries of ``APT_PACKAGES`` that are not installed (checked by their files)."""
    missing = []
    if shutil.which("Xvfb") is None:
        missing.append("xvfb")
    if not glob.glob("/usr/share/vulkan/icd.d/lvp_icd*.json"):
        missing.append("mesa-vulkan-drivers")
    return missing


def ensure_packages(*, install: bool = True) -> None:
    """Make sure Xvfb and lavapipe are present, installing them with apt-get if allowed.

    Raises:
        ViewerUnavailableError: they are missing and cannot be installed (not root, no apt-get, or
            `install` is False); the message says how to install them.
    """
    missing = missing_packages()
    if not missing:
        return
    can_install = install and shutil.which("apt-get") is not None and os.geteuid() == 0
    if not can_install:
        raise ViewerUnavailableError(
            f"the headless viewer needs {', '.join(missing)}: {INSTALL_HINT}"
        )
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", *missing]):
        res = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if res.returncode != 0:
            raise ViewerUnavailableError(f"{' '.join(cmd)} failed: {res.stderr.strip()[-500:]}")
    if missing_packages():
        raise ViewerUnavailableError(f"still missing after apt-get: {missing_packages()}")


def rerun_executable() -> str:
    """The ``rerun`` viewer of this Python environment (the rerun-sdk wheel ships it)."""
    exe = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if exe is None:
        raise ViewerUnavailableError("no `rerun` executable: pip install 'mjnav[viz]'")
    return exe


def _free_display() -> int:
    for n in range(90, 200):
        if not os.path.exists(f"/tmp/.X{n}-lock") and not os.path.exists(f"/tmp/.X11-unix/X{n}"):
            return n
    raise ViewerUnavailableError("no free X display number in :90..:199")


def screenshot(
    rrd: str | os.PathLike[str],
    png: str | os.PathLike[str],
    *,
    size: str = "1600x1000",
    blueprint: str | os.PathLike[str] | None = None,
    timeout: float = 180.0,
    install: bool = True,
) -> Path:
    """Open `rrd` in the native viewer on a private Xvfb display and save its window to `png`.

    Args:
        rrd: The recording.
        png: Where the screenshot goes (the viewer renders at 2 pixels per point).
        size: Window size in logical points, ``WIDTHxHEIGHT``.
        blueprint: An ``.rbl`` file to open with the recording instead of its default layout.
        timeout: Seconds before the viewer is killed.
        install: Install missing apt packages (as root) instead of failing.

    Returns:
        The path of the PNG.

    Raises:
        ViewerUnavailableError: the viewer cannot run here (message says what to install).
        ViewerError: the viewer failed or left no picture; the message holds its log.
    """
    ensure_packages(install=install)
    exe = rerun_executable()
    png = Path(png).absolute()
    png.parent.mkdir(parents=True, exist_ok=True)
    png.unlink(missing_ok=True)
    width, height = (int(v) for v in size.lower().split("x"))
    display = _free_display()
    # The screen is over twice the window's size (it draws 2 px per point), so the pointer,
    # which Xvfb puts in the screen's centre, rests outside it: no hover tooltips in the picture.
    xvfb = subprocess.Popen(
        ["Xvfb", f":{display}", "-screen", "0", f"{5 * width}x{5 * height}x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(50):  # wait for the display's socket
            if os.path.exists(f"/tmp/.X11-unix/X{display}") or xvfb.poll() is not None:
                break
            time.sleep(0.1)
        if xvfb.poll() is not None:
            raise ViewerUnavailableError(f"Xvfb :{display} did not start (exit {xvfb.returncode})")
        with tempfile.TemporaryDirectory(prefix="mjnav-viewer-") as home:
            env = {
                **os.environ,
                "DISPLAY": f":{display}",
                "WGPU_BACKEND": "vulkan",
                "XDG_DATA_HOME": home,  # a fresh viewer state: no layout remembered from before
                "XDG_CONFIG_HOME": home,
            }
            env.pop("WAYLAND_DISPLAY", None)
            cmd = [exe, str(rrd), *([str(blueprint)] if blueprint else [])]
            cmd += ["--window-size", f"{width}x{height}", "--screenshot-to", str(png)]
            try:
                res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
            except subprocess.TimeoutExpired as err:
                raise ViewerError(f"the viewer did not finish in {timeout:.0f} s") from err
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    log = (res.stdout + res.stderr).strip()
    errors = [line for line in log.splitlines() if " ERROR " in line or "panicked" in line]
    if res.returncode != 0 or errors or not png.exists():
        raise ViewerError(
            f"{' '.join(cmd)} exited {res.returncode}"
            + ("" if png.exists() else ", no screenshot")
            + f"; log:\n{log[-3000:]}"
        )
    return png


@dataclass(frozen=True)
class Picture:
    """What a screenshot shows, in numbers: share of coloured and of bright pixels."""

    colored: float
    """Share of pixels with clear colour (images, plot lines, labels), not counting the viewer's
    own accent blues (selection, active tab, JSON keys: hue 200-230 deg)."""
    lit: float
    """Share of pixels brighter than the viewer's dark panels."""


def picture_stats(png: str | os.PathLike[str]) -> Picture:
    """Measure a screenshot (see ``Picture``)."""
    image = Image.open(png).convert("RGB")
    rgb = np.asarray(image, dtype=np.int16)
    hue = np.asarray(image.convert("HSV"))[..., 0].astype(np.float32) * (360.0 / 255.0)
    chroma = rgb.max(axis=2) - rgb.min(axis=2)
    accent = (hue >= 200.0) & (hue <= 230.0)
    return Picture(
        colored=float(((chroma > 40) & ~accent).mean()), lit=float((rgb.max(axis=2) > 60).mean())
    )


def check_picture(png: str | os.PathLike[str], *, min_colored: float) -> Picture:
    """Fail unless the screenshot shows data: at least `min_colored` of it in colour.

    The viewer's own chrome is grey on black with blue accents; measured at 1600x1000: a
    recording with nothing to draw 0.02 % coloured pixels, the training layout of a tiny run
    0.4 %, an episode with ego images and the map 11 %.

    Raises:
        ViewerError: the picture is blank (too few coloured pixels).
    """
    stats = picture_stats(png)
    if stats.colored < min_colored:
        raise ViewerError(
            f"{png}: looks blank ({stats.colored:.2%} coloured pixels, need {min_colored:.2%})"
        )
    return stats


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m viz.screenshot``."""
    p = argparse.ArgumentParser(
        prog="python -m viz.screenshot",
        description="Screenshot a .rrd in the real Rerun viewer, headless (Xvfb + lavapipe).",
    )
    p.add_argument("rrd", help="recording to open")
    p.add_argument("png", help="output PNG")
    p.add_argument("--size", default="1600x1000", help="window size in points (default 1600x1000)")
    p.add_argument("--blueprint", default=None, help="an .rbl layout to use instead of the file's")
    p.add_argument(
        "--no-install", action="store_true", help=f"never apt-get install {' '.join(APT_PACKAGES)}"
    )
    args = p.parse_args(argv)
    try:
        out = screenshot(
            args.rrd,
            args.png,
            size=args.size,
            blueprint=args.blueprint,
            install=not args.no_install,
        )
    except (ViewerUnavailableError, ViewerError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    stats = picture_stats(out)
    print(f"{out}  ({stats.colored:.1%} coloured, {stats.lit:.1%} lit pixels)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
