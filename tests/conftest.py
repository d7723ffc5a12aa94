"""Shared fixtures: headless rendering and a cache of built scenes.

Under CI (the ``CI`` env var set, as CI services do; ``.ci/run`` installs every extra) a
``pytest.importorskip`` that would skip a whole file for a missing extra (torch, rerun) fails
instead, so a broken install cannot pass as green with those files skipped.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
# The compiled-model disk cache of this run, empty at its start: a test never reads a model that
# an earlier run or another checkout stored (subprocesses inherit it).
if "MJNAV_CACHE_DIR" not in os.environ:
    import tempfile

    os.environ["MJNAV_CACHE_DIR"] = tempfile.mkdtemp(prefix="mjnav-test-cache-")

import pytest
from ci import import_or_fail, in_ci

if in_ci():
    pytest.importorskip = import_or_fail


@pytest.fixture(scope="session")
def world_cache():
    """Build each scene's simulator and navmesh once per test session."""
    from mjnav.env import World

    worlds: dict[tuple[str, int], World] = {}

    def get(name: str, size: int = 64) -> World:
        key = (name, size)
        if key not in worlds:
            worlds[key] = World(name, size)
        return worlds[key]

    yield get
    for w in worlds.values():
        w.close()
