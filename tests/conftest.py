"""Shared fixtures: headless rendering and a cache of built scenes."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest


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
