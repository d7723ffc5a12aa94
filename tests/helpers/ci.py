"""Whether the suite runs under CI, and ``pytest.importorskip`` that fails there instead of
skipping (tests/conftest.py installs it under CI)."""

from __future__ import annotations

import os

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
