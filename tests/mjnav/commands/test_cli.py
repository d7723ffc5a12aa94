"""The command line."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import pytest
from PIL import Image

from mjnav.cli import main


def test_scenes_list(capsys):
    assert main(["scenes", "list", "--split", "val", "--kind", "bedroom"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == [f"bedroom_{i}" for i in range(21, 26)]


def test_scenes_show_and_export(tmp_path):
    png = tmp_path / "sheet.png"
    assert main(["scenes", "show", "kitchen_01", "--out", str(png), "--size", "64"]) == 0
    img = Image.open(png)
    assert img.size == (256, 146)
    assert main(["scenes", "export", "kitchen_01", "--out", str(tmp_path / "x")]) == 0
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "x" / "kitchen_01.xml"))
    assert model.ngeom > 50


def test_unknown_scene_is_a_clear_error(capsys):
    assert main(["scenes", "export", "kitchen_77", "--out", "/tmp"]) == 2
    assert "valid scene names" in capsys.readouterr().err


def test_python_dash_m_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "mjnav", "scenes", "list"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert len(out.stdout.splitlines()) == 120


def test_scenes_check(capsys):
    assert main(["scenes", "check", "--split", "test", "--kind", "bathroom", "--size", "32"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("5 scenes: build") and "every target instance is visible" in out


def test_train_and_eval_help_name_the_mjnav_command(capsys):
    for command in ("train", "eval", "record", "bench"):
        with pytest.raises(SystemExit) as exit_info:
            main([command, "--help"])
        assert exit_info.value.code == 0
        assert capsys.readouterr().out.startswith(f"usage: mjnav {command} ")


def test_a_missing_extra_is_named(capsys, monkeypatch):
    from mjnav import cli

    monkeypatch.setitem(cli._EXTRAS, "viz", ("no_such_module_for_mjnav",))
    assert main(["record", "--help"]) == 2
    err = capsys.readouterr().err
    assert "'viz' extra" in err and "no_such_module_for_mjnav" in err and "mjnav[viz]" in err
