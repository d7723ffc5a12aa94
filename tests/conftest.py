"""Shared fixtures: headless rendering and a cache of built scenes.

Under CI (the ``CI`` env var set, as CI services do; ``.ci/run`` installs every extra) a
``pytest.importorskip`` that would skip a whole file for a missing extra (torch, rerun) fails
instead, so a broken install cannot pass as green with those files skipped.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest

_importorskip = pytest.importorskip


def in_ci() -> bool:
    """True when the ``CI`` env var is set to anything but empty/0/false/no."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def import_or_fail(modname: str, *args, **kwargs):
    """``pytest.importorskip`` that fails the run (not skips) when the module is missing."""
    try:
        return _importorskip(modname, *args, **kwargs)
    except pytest.skip.Exception as err:
        pytest.fail(
            f"CI: {modname} cannot be imported ({err}); CI installs every extra, so this is a "
            "broken install, not an optional dependency to skip",
            pytrace=False,
        )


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
