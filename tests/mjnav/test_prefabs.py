"""Every prefab in models/xml/ compiles, has no joints, and matches its size in mjnav/catalog.py."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from dm_control import mjcf
from testpaths import REPO

from mjnav.catalog import PREFABS

XML_DIR = REPO / "models" / "xml"
TOL = 0.015  # metres, on each face of the bounding box
NAMES = sorted(PREFABS)


def _path(name: str) -> Path:
    return XML_DIR / f"{name}.xml"


def _geom_boxes(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned boxes (lo, hi), one row per geom, after mj_forward.

    ``model.geom_aabb`` holds each geom's box (centre, half-size) in the geom frame; rotating it
    by ``geom_xmat`` and taking ``|R| @ half`` gives the world box around it.
    """
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    rot = data.geom_xmat.reshape(-1, 3, 3)
    center = data.geom_xpos + np.einsum("gij,gj->gi", rot, model.geom_aabb[:, :3])
    half = np.einsum("gij,gj->gi", np.abs(rot), model.geom_aabb[:, 3:])
    return center - half, center + half


def _world_aabb(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned world bounding box (lo, hi) of the whole prefab."""
    lo, hi = _geom_boxes(model)
    return lo.min(axis=0), hi.max(axis=0)


@pytest.fixture(scope="module", params=NAMES)
def prefab(request) -> tuple[str, mujoco.MjModel]:
    name = request.param
    assert _path(name).is_file(), f"missing {_path(name)}"
    return name, mujoco.MjModel.from_xml_path(str(_path(name)))


def test_every_file_is_a_catalog_prefab():
    on_disk = {p.stem for p in XML_DIR.glob("*.xml")}
    assert on_disk == set(PREFABS), (
        f"missing: {sorted(set(PREFABS) - on_disk)}, extra: {sorted(on_disk - set(PREFABS))}"
    )


def test_compiles_static_and_primitive(prefab):
    name, model = prefab
    assert model.ngeom > 0, name
    assert model.njnt == 0, f"{name} has joints"
    assert model.nmesh == 0, f"{name} uses meshes"
    assert model.nlight == 0 and model.ncam == 0, f"{name} has lights or cameras"
    assert not np.any(model.geom_contype) and not np.any(model.geom_conaffinity), (
        f"{name} has colliding geoms"
    )


def test_bounding_box_matches_catalog(prefab):
    name, model = prefab
    p = PREFABS[name]
    lo, hi = _world_aabb(model)
    want_lo = np.array([-p.depth / 2, -p.width / 2, 0.0])
    want_hi = np.array([p.depth / 2, p.width / 2, p.height])
    np.testing.assert_allclose(lo, want_lo, atol=TOL, err_msg=f"{name}: bbox min (x, y, z)")
    np.testing.assert_allclose(hi, want_hi, atol=TOL, err_msg=f"{name}: bbox max (x, y, z)")


@pytest.mark.parametrize("name", [n for n in NAMES if PREFABS[n].surface is not None])
def test_surface_is_the_top(name):
    p = PREFABS[name]
    model = mujoco.MjModel.from_xml_path(str(_path(name)))
    # The highest geom over the footprint's centre is what small objects stand on.
    lo, hi = _geom_boxes(model)
    over_centre = (lo[:, 0] <= 0) & (hi[:, 0] >= 0) & (lo[:, 1] <= 0) & (hi[:, 1] >= 0)
    top = hi[over_centre, 2].max()
    assert abs(top - p.surface) <= TOL, f"{name}: top at {top:.3f}, catalog surface {p.surface}"


def test_has_main_material(prefab):
    name, model = prefab
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "main") >= 0, (
        f"{name} has no material named 'main'"
    )
    main_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "main")
    assert np.any(model.geom_matid == main_id), f"{name}: no geom uses material 'main'"


@pytest.mark.parametrize("name", NAMES)
def test_loads_and_attaches_with_dm_control(name):
    child = mjcf.from_path(str(_path(name)))
    assert child.model == name
    parent = mjcf.RootElement(model="scene")
    spot = parent.worldbody.add("site", name="spot", pos=[1.0, 2.0, 0.5], euler=[0, 0, 90])
    frame = spot.attach(child)
    assert frame is not None
    parent.attach(mjcf.from_path(str(_path(name))))  # a second instance, namespaced apart
    physics = mjcf.Physics.from_mjcf_model(parent)
    assert physics.model.ngeom == 2 * mujoco.MjModel.from_xml_path(str(_path(name))).ngeom
    assert physics.model.njnt == 0
    assert f"{name}/main" in {
        physics.model.id2name(i, "material") for i in range(physics.model.nmat)
    }
