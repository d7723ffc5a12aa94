"""Packaging: env-only imports, and a non-editable wheel install that builds and renders a scene."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: What a wheel build from a copy of the checkout leaves out (caches, venvs, build outputs).
_NOT_SOURCES = (".git", ".venv", "build", "dist", "runs", "*.egg-info", "__pycache__", "*.rrd")
_NOT_SOURCES += (".pytest_cache", ".ruff_cache")


def test_import_mjnav_pulls_in_neither_torch_nor_rerun():
    code = (
        "import sys, gymnasium as gym, mjnav\n"
        "env = gym.make(mjnav.ENV_ID, scenes='bathroom_01', render_size=32)\n"
        "env.reset(seed=0); env.step(mjnav.Action.MOVE_AHEAD); env.close()\n"
        "bad = [m for m in ('torch', 'rerun', 'agents', 'viz') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_wheel_installs_into_a_fresh_venv_and_renders(tmp_path):
    # Build from a copy: setuptools writes build/ and *.egg-info next to the sources, which must
    # not land in the checkout under test.
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*_NOT_SOURCES))
    dist = tmp_path / "dist"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(dist),
            str(src),
        ],
        check=True,
    )
    (wheel,) = dist.glob("mjnav-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "mjnav/xml/Fridge.xml" in names and "mjnav/data/episodes_test.json" in names
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    site = Path(
        subprocess.run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(py),
            "install",
            "--no-deps",
            "--no-index",
            "-q",
            str(wheel),
        ],
        check=True,
    )
    # Third-party dependencies come from this interpreter's site-packages (appended, so the wheel's
    # mjnav wins); torch and rerun are blocked, as on an env-only install.
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    code = (
        "import sys\n"
        "for m in ('torch', 'rerun', 'agents', 'viz'): sys.modules[m] = None\n"
        "import mjnav, mjnav.scenes, mjnav.sim\n"
        f"assert mjnav.__file__.startswith({str(env_dir)!r}), mjnav.__file__\n"
        "scene = mjnav.scenes.build('kitchen_01')\n"
        "sim = mjnav.sim.Simulator(scene, size=32)\n"
        "sim.set_pose(mjnav.sim.Pose(1.0, 1.0, 45.0, 0.0))\n"
        "assert sim.render()['rgb'].std() > 5\n"
        "sim.close()\n"
        "assert len(mjnav.episodes.load('val')) == 1000\n"
        "print(mjnav.scenes.xml_dir())\n"
    )
    out = subprocess.run(
        [str(py), "-c", code], check=True, cwd=tmp_path, capture_output=True, text=True
    )
    assert str(env_dir) in out.stdout


def test_missing_egl_gives_a_clear_message():
    env = {
        **os.environ,
        "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json",
        "MUJOCO_GL": "egl",
    }
    res = subprocess.run(
        [sys.executable, "-c", "import mjnav.scenes"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    assert res.returncode != 0
    assert "apt-get install libegl1 libgl1-mesa-dri" in res.stderr
