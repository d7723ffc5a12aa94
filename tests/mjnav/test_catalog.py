"""Scene names, splits and the resolution of ``scenes=`` (pure Python)."""

from __future__ import annotations

import pytest

from mjnav.catalog import KINDS, parse_name, resolve_scenes, scene_names, scene_seed, split_of


def test_split_sizes_and_names():
    assert len(scene_names()) == 120
    sizes = {s: len(scene_names(s)) for s in ("train", "val", "test")}
    assert sizes == {"train": 80, "val": 20, "test": 20}
    assert set(scene_names("train")) | set(scene_names("val")) | set(scene_names("test")) == set(
        scene_names()
    )
    assert scene_names("val", "kitchen") == [f"kitchen_{i}" for i in range(21, 26)]
    assert split_of("bathroom_26") == "test"
    for kind in KINDS:
        assert len(scene_names(kind=kind)) == 30


@pytest.mark.parametrize(
    "bad", ["kitchen_1", "kitchen_31", "garage_01", "kitchen_00", "", "kitchen"]
)
def test_bad_names_raise(bad):
    with pytest.raises(ValueError, match="scene"):
        parse_name(bad)


def test_bad_split_and_kind_raise():
    with pytest.raises(ValueError, match="valid splits"):
        scene_names("training")
    with pytest.raises(ValueError, match="valid kinds"):
        scene_names(kind="garage")


def test_resolve_scenes_and_seeds():
    assert resolve_scenes("val") == tuple(scene_names("val"))
    assert len(resolve_scenes("all")) == 120
    assert resolve_scenes("kitchen_07") == ("kitchen_07",)
    assert resolve_scenes(["bathroom_01", "bedroom_02"]) == ("bathroom_01", "bedroom_02")
    with pytest.raises(ValueError, match="unknown scenes"):
        resolve_scenes("garage")
    with pytest.raises(ValueError, match="empty"):
        resolve_scenes([])
    assert scene_seed("kitchen_01") == scene_seed("kitchen_01", 0) != scene_seed("kitchen_01", 1)
