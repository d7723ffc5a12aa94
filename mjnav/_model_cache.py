"""Compiled scene models on disk, so that a process meeting a catalogue room for the first time
loads its model (a few ms) instead of composing and compiling its MJCF (about 250 ms).

A model is stored as MuJoCo's binary ``.mjb`` under ``$MJNAV_CACHE_DIR`` (default
``$XDG_CACHE_HOME/mjnav`` or ``~/.cache/mjnav``), in a folder named by a fingerprint of
everything that decides a scene's model: the MuJoCo and dm_control versions, the source of the
layout, composition and catalogue code, the prefab MJCF files and the rule values the composer
reads. Change any of them and the old folder is no longer read. ``MJNAV_CACHE_DIR=""`` turns
the cache off. Files are written atomically and end in a SHA-256 of the model bytes: one that
cannot be read, or whose bytes changed on disk (MuJoCo loads a flipped byte without a word), is
compiled again and replaced. Only scenes with a recipe (``Scene.key``) are stored.

Beside the models, ``navmesh/`` keeps each scene's navmesh arrays (``navigation``'s scene grid:
the free masks, the reachable lattice and the geodesic fields of the targets met so far), in a
folder that also names the navigation and visibility source, so that a cold reset loads what the
first one computed (distance fields: 20-60 ms a target) instead of computing it again.
"""

from __future__ import annotations

import functools
import hashlib
import io
import os
from pathlib import Path

import mujoco
import numpy as np

from mjnav.fileio import atomic_write

#: Version of the stored files' layout (2: the mjb bytes and their digest), in the fingerprint.
_FILE_FORMAT = 2

#: The modules whose source decides a composed scene (besides the prefab files).
_SOURCES = ("catalog.py", "rules.py", "scenes.py", "geometry.py", "_dm.py", "layout")


def cache_dir() -> Path | None:
    """The cache's root folder, or None when ``MJNAV_CACHE_DIR`` is set empty."""
    env = os.environ.get("MJNAV_CACHE_DIR")
    if env is not None:
        return Path(env).expanduser() if env.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "mjnav"


@functools.cache
def _source_digest() -> str:
    from mjnav.scenes import xml_dir

    root = Path(__file__).parent
    files = []
    for name in _SOURCES:
        p = root / name
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    files += sorted(xml_dir().glob("*.xml"))
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


@functools.cache
def _versions() -> str:
    """MuJoCo (the model format), dm_control (the composer) and numpy (the planner's random
    streams and float arithmetic decide the layout the model is of)."""
    from importlib.metadata import version

    return f"{mujoco.__version__}/{version('dm_control')}/{np.__version__}"


def fingerprint() -> str:
    """What the stored models were made with (the rule values read at call time: a changed
    value names another folder)."""
    from mjnav import rules, scenes

    values = (rules.FOV_Y_DEG, scenes.EYE_HEIGHT, scenes.AGENT_RADIUS, scenes.OFFSCREEN_SIZE)
    text = f"{_FILE_FORMAT}/{_versions()}/{_source_digest()}/{values!r}"
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _path(key: tuple) -> Path | None:
    root = cache_dir()
    if root is None:
        return None
    name, attempt = key
    return root / "models" / fingerprint() / f"{name}-{attempt}.mjb"


#: Marks the digest that ends every stored file (``<mjb bytes><_TRAILER><sha256 of them>``).
_TRAILER = b"MJNAV-SHA256"
_DIGEST = 32


def _read_blob(path: Path | None) -> bytes | None:
    """The body of a stored file whose digest matches (None: absent, unreadable or changed)."""
    if path is None or not path.is_file():
        return None
    data = path.read_bytes()
    cut = len(data) - _DIGEST - len(_TRAILER)
    body, mark, digest = data[:cut], data[cut:-_DIGEST], data[-_DIGEST:]
    if cut < 0 or mark != _TRAILER or hashlib.sha256(body).digest() != digest:
        return None  # truncated, edited, bit rot, or a file of an older mjnav
    return body


def _write_blob(path: Path, body: bytes) -> None:
    with atomic_write(path, "wb") as f:
        f.write(body + _TRAILER + hashlib.sha256(body).digest())


def load(key: tuple | None) -> mujoco.MjModel | None:
    """The stored model of recipe ``key``, or None (none stored, cache off, unreadable file, or
    bytes that no longer match their digest)."""
    try:
        body = _read_blob(_path(key) if key is not None else None)
        if body is None:
            return None
        return mujoco.MjModel.from_binary_path("model.mjb", {"model.mjb": body})
    except Exception:  # unreadable (permissions), truncated or foreign: compiled again
        return None


def store(key: tuple | None, model: mujoco.MjModel) -> None:
    """Keep ``model`` for recipe ``key`` (best effort: a read-only or full disk skips it)."""
    try:
        path = _path(key) if key is not None else None
        if path is None:
            return
        buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buffer)
        _write_blob(path, buffer.tobytes())
    except OSError:
        pass


#: The modules whose source decides a scene's navmesh arrays besides its model: the lattice,
#: the geodesic grids and the visibility rule's ray casts.
_NAV_SOURCES = ("navigation.py", "sim.py")


@functools.cache
def _nav_digest() -> str:
    root = Path(__file__).parent
    h = hashlib.sha256()
    for name in _NAV_SOURCES:
        h.update((root / name).read_bytes())
    return h.hexdigest()[:12]


def _grid_path(key: tuple, resolution: float) -> Path | None:
    root = cache_dir()
    if root is None:
        return None
    name, attempt = key
    folder = root / "navmesh" / f"{fingerprint()}-{_nav_digest()}"
    return folder / f"{name}-{attempt}-{resolution:g}.npz"


def load_arrays(key: tuple | None, resolution: float) -> dict[str, np.ndarray] | None:
    """The navmesh arrays stored for recipe ``key`` at ``resolution`` (``navigation``'s scene
    grid: lattice, free masks, reachable points, the geodesic fields computed so far), or None
    (none stored, cache off, or a file whose bytes changed: computed again)."""
    try:
        body = _read_blob(_grid_path(key, resolution) if key is not None else None)
        if body is None:
            return None
        with np.load(io.BytesIO(body), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception:  # unreadable or foreign: computed again
        return None


def store_arrays(key: tuple | None, resolution: float, arrays: dict[str, np.ndarray]) -> None:
    """Keep a scene grid's arrays (best effort, as ``store``); a later call replaces the file."""
    try:
        path = _grid_path(key, resolution) if key is not None else None
        if path is None:
            return
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        _write_blob(path, buffer.getvalue())
    except OSError:
        pass
