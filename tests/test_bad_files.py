"""Every file mjnav and its agent read, given bad contents: an error that names the file and the
problem, or, for a cache, a silent rebuild; never a traceback from inside a library.

docs/files.md lists the files, their readers and what each does with a bad one; this module
holds one case per file (``READERS``) and ``test_docs_list_every_reader_tested_here`` keeps the
two lists the same. Every reader gets the same three damaged versions of a good file (empty, cut
in half, bytes of something else) and its own hand edits.
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from testpaths import REPO

torch = pytest.importorskip("torch")

from mjnav.episodes import lists  # noqa: E402
from mjnav.fileio import BadFileError  # noqa: E402

CHECKPOINT = REPO / "models" / "checkpoints" / "crest.pt"
DETECTOR = REPO / "models" / "perception" / "detector64.pt"
RESULT = REPO / "models" / "checkpoints" / "crest_test.json"


def _torch_bytes(obj) -> bytes:
    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


def _edited_checkpoint(edit: Callable[[dict], None]) -> bytes:
    doc = torch.load(CHECKPOINT, map_location="cpu", weights_only=True)
    edit(doc)
    return _torch_bytes(doc)


def _read_checkpoint(path: Path) -> None:
    from agents.crest.agent import load_agent

    load_agent(path)


def _read_detector(path: Path) -> None:
    from agents.crest.perception import Detector

    Detector.load(path)


def _read_backbone(path: Path) -> None:
    from agents.crest.model.backbones import build_backbone

    build_backbone("light", "group", str(path))


def _dataset_arrays() -> dict[str, np.ndarray]:
    from agents.crest.perception import dataset

    arrays = {k: np.zeros((2, 4, 4), np.uint8) for k in dataset.ARRAYS}
    return {**arrays, "scenes": np.array(["bathroom_07"]), "size": np.array(4)}


def _good_dataset() -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **_dataset_arrays())
    return buf.getvalue()


def _read_dataset(path: Path) -> None:
    from agents.crest.perception import dataset

    dataset.load(path)


def _detector_training_parts():
    net = torch.nn.Linear(2, 2)
    opt = torch.optim.Adam(net.parameters())
    return net, opt, torch.optim.lr_scheduler.StepLR(opt, 1)


def _good_detector_state() -> bytes:
    net, opt, sched = _detector_training_parts()
    return _torch_bytes(
        {
            "net": net.state_dict(),
            "opt": opt.state_dict(),
            "sched": sched.state_dict(),
            "epoch": 1,
            "torch_rng": torch.get_rng_state(),
        }
    )


def _read_detector_state(path: Path) -> None:
    from agents.crest.perception import train

    train._resume(path, *_detector_training_parts(), {})


_LOG = b"step,update,success,val_success\n512,1,0.1,\n1024,2,0.2,0.15\n"


def _read_log(path: Path) -> None:
    from agents.crest.tools.curves import read_log

    read_log(path)


def _read_result(path: Path) -> None:
    from agents.crest.tools.table import load_row

    load_row(f"row={path}")


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> bytes:
    """A real two-episode recording of ``mjnav record``."""
    pytest.importorskip("rerun")
    from mjnav.commands.record import record

    out = tmp_path_factory.mktemp("rrd") / "good.rrd"
    record(out, episodes=2, scenes="bathroom_07", size=32, map_size=64, quiet=True, max_steps=4)
    return out.read_bytes()


def _read_recording(path: Path) -> None:
    pytest.importorskip("rerun")
    from viz.snapshot import composite

    composite(path)


@dataclass(frozen=True)
class Reader:
    """One file mjnav reads: a good one, its reader, the error a bad one raises, and hand edits
    (name: the bytes of an edited good file)."""

    name: str
    suffix: str
    good: Callable[[], bytes] | None  # None: the ``recording`` fixture
    read: Callable[[Path], None]
    error: type[Exception]
    edits: dict[str, Callable[[], bytes]]


def _episode_list() -> bytes:
    return lists.path_for("val").read_bytes()


def _edited_list(edit: Callable[[dict], None]) -> Callable[[], bytes]:
    def make() -> bytes:
        doc = json.loads(_episode_list())
        edit(doc)
        return json.dumps(doc).encode()

    return make


def _set(doc: dict, path: tuple, value) -> None:
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


READERS: tuple[Reader, ...] = (
    Reader(
        "episode list",
        ".json",
        _episode_list,
        lists.read,
        BadFileError,
        {
            "format 9": _edited_list(lambda d: d.update(format=9)),
            "no episodes": _edited_list(lambda d: d.pop("episodes")),
            "a field renamed": _edited_list(
                lambda d: d["episodes"][3].update(scen=d["episodes"][3].pop("scene"))
            ),
            "a pose of 3 numbers": _edited_list(
                lambda d: _set(d, ("episodes", 5, "start_pose"), [1.0, 2.0, 90.0])
            ),
            "an unknown scene": _edited_list(
                lambda d: _set(d, ("episodes", 7, "scene"), "kitchen_99")
            ),
            "a length of zero": _edited_list(
                lambda d: _set(d, ("episodes", 9, "optimal_length"), 0)
            ),
            "a list, not a document": lambda: b"[1, 2, 3]",
        },
    ),
    Reader(
        "CResT checkpoint",
        ".pt",
        CHECKPOINT.read_bytes,
        _read_checkpoint,
        ValueError,  # CheckpointError
        {
            "version 99": lambda: _edited_checkpoint(lambda d: d.update(version=99)),
            "another variant": lambda: _edited_checkpoint(lambda d: d.update(variant="nope")),
            "no render size": lambda: _edited_checkpoint(lambda d: d["env"].pop("render_size")),
            "a weight gone": lambda: _edited_checkpoint(
                lambda d: d["model"].pop(next(iter(d["model"])))
            ),
            "a model setting of the wrong type": lambda: _edited_checkpoint(
                lambda d: d["model_config"].update(d_model="wide")
            ),
            "a detector that is not there": lambda: _edited_checkpoint(
                lambda d: d["env"].update(perception="models/perception/none.pt")
            ),
            "a list": lambda: _torch_bytes([1, 2]),
        },
    ),
    Reader(
        "detector",
        ".pt",
        DETECTOR.read_bytes,
        _read_detector,
        ValueError,
        {
            "no format marker": lambda: _torch_bytes({"config": {}, "state_dict": {}}),
            "weights of another config": lambda: _torch_bytes(
                {
                    **torch.load(DETECTOR, weights_only=True),
                    "config": {"image_size": 64, "width": 3},
                }
            ),
        },
    ),
    Reader(
        "backbone weights",
        ".pt",
        DETECTOR.read_bytes,
        _read_backbone,
        ValueError,
        {
            "a list": lambda: _torch_bytes([1, 2]),
            "weights of another network": lambda: _torch_bytes({"w": torch.zeros(2)}),
        },
    ),
    Reader(
        "perception dataset",
        ".npz",
        _good_dataset,
        _read_dataset,
        BadFileError,
        {
            "an array missing": lambda: _npz(rgb=np.zeros(2)),
            "pickled objects": lambda: _npz(
                **{**_dataset_arrays(), "rgb": np.array([{"a": 1}], dtype=object)},
                allow_pickle=True,
            ),
        },
    ),
    Reader(
        "detector training state",
        ".pt",
        _good_detector_state,
        _read_detector_state,
        BadFileError,
        {
            "no epoch": lambda: _torch_bytes({"net": {}, "opt": {}, "sched": {}}),
            "a net of another shape": lambda: _torch_bytes(
                {
                    "net": {"weight": torch.zeros(3, 3)},
                    "opt": {},
                    "sched": {},
                    "epoch": 1,
                    "torch_rng": torch.get_rng_state(),
                }
            ),
        },
    ),
    Reader(
        "training log",
        ".csv",
        lambda: _LOG,
        _read_log,
        BadFileError,
        {
            "a cell that is not a number": lambda: _LOG.replace(b"0.2,", b"lots,"),
            "no step column": lambda: _LOG.replace(b"step,", b"stop,"),
            "a header only": lambda: _LOG.split(b"\n")[0] + b"\n",
        },
    ),
    Reader(
        "eval result",
        ".json",
        RESULT.read_bytes,
        _read_result,
        ValueError,  # TableError
        {
            "no success rate": lambda: json.dumps(
                {k: v for k, v in json.loads(RESULT.read_bytes()).items() if k != "success"}
            ).encode(),
            "a list": lambda: b"[0.5]",
        },
    ),
    Reader(
        "recording",
        ".rrd",
        None,
        _read_recording,
        BadFileError,
        {"the first bytes only": lambda: b"RRF2" + bytes(60)},
    ),
)


#: What the error of each hand edit says (beyond naming the file): the check that caught it.
SAYS: dict[tuple[str, str], str] = {
    ("episode list", "format 9"): "format 9",
    ("episode list", "no episodes"): "no 'episodes' list",
    ("episode list", "a field renamed"): "episode 3 has fields",
    ("episode list", "a pose of 3 numbers"): "episode 5 has start_pose",
    ("episode list", "an unknown scene"): "names scene 'kitchen_99'",
    ("episode list", "a length of zero"): "optimal_length 0",
    ("episode list", "a list, not a document"): "format 'list'",
    ("CResT checkpoint", "version 99"): "version 99",
    ("CResT checkpoint", "another variant"): "variant 'nope'",
    ("CResT checkpoint", "no render size"): "render_size is None",
    ("CResT checkpoint", "a weight gone"): "Missing key(s)",
    ("CResT checkpoint", "a model setting of the wrong type"): "d_model must be a positive int",
    ("CResT checkpoint", "a detector that is not there"): "no such detector file",
    ("CResT checkpoint", "a list"): "not an mjnav CResT checkpoint",
    ("detector", "no format marker"): "is not a detector file",
    ("detector", "weights of another config"): "do not fit its config",
    ("backbone weights", "a list"): "holds a list",
    ("backbone weights", "weights of another network"): "do not fit light",
    ("perception dataset", "an array missing"): "lacks the arrays",
    ("perception dataset", "pickled objects"): "unreadable",
    ("detector training state", "no epoch"): "lacks ['epoch'",
    ("detector training state", "a net of another shape"): "does not fit this run",
    ("training log", "a cell that is not a number"): "line 3",
    ("training log", "no step column"): "no 'step' column",
    ("training log", "a header only"): "no rows",
    ("eval result", "no success rate"): "missing success",
    ("eval result", "a list"): "a JSON list",
    ("recording", "the first bytes only"): "",
}


def _npz(allow_pickle: bool = False, **arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=allow_pickle, **arrays)
    return buf.getvalue()


DAMAGE: dict[str, Callable[[bytes], bytes]] = {
    "empty": lambda good: b"",
    "cut in half": lambda good: good[: len(good) // 2],
    "bytes of something else": lambda good: bytes(range(256)) * 4,
}

CASES = [(r, kind, None) for r in READERS for kind in DAMAGE] + [
    (r, None, edit) for r in READERS for edit in r.edits
]


def _id(case) -> str:
    reader, kind, edit = case
    return f"{reader.name}: {kind or edit}".replace(" ", "-")


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_a_bad_file_gets_an_error_that_names_it_and_says_what_is_wrong(case, tmp_path, request):
    reader, kind, edit = case
    good = request.getfixturevalue("recording") if reader.good is None else reader.good()
    reader.read(_write(tmp_path / f"good{reader.suffix}", good))  # the good file reads
    data = DAMAGE[kind](good) if kind else reader.edits[edit]()
    if reader.name == "recording" and kind == "cut in half":
        # A recording cut short (a killed writer) keeps what it holds: it still reads.
        reader.read(_write(tmp_path / f"bad{reader.suffix}", data))
        return
    path = _write(tmp_path / f"bad{reader.suffix}", data)
    with pytest.raises(reader.error) as err:
        reader.read(path)
    message = str(err.value)
    assert str(path) in message, f"the error does not name the file: {message}"
    assert len(message) > len(str(path)) + 10, f"the error says nothing more: {message}"
    if edit:
        assert SAYS[reader.name, edit] in message, message


def test_every_hand_edit_says_what_its_error_says():
    assert set(SAYS) == {(r.name, e) for r in READERS for e in r.edits}


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def test_a_cached_model_whose_bytes_changed_is_compiled_again(tmp_path, monkeypatch):
    """The model cache is the one file mjnav reads without an error for bad contents: a stored
    model that is damaged, cut, emptied, or edited by one byte (which MuJoCo itself would load
    without a word, as another model) is not used; the scene compiles again and replaces it."""
    from mjnav import _gl, _model_cache
    from mjnav.scenes import build

    monkeypatch.setenv("MJNAV_CACHE_DIR", str(tmp_path))
    scene = build("bathroom_07")
    compiled = _gl._load_or_compile(scene)
    (stored,) = tmp_path.rglob("*.mjb")
    good = stored.read_bytes()
    flipped = bytearray(good)
    flipped[len(good) // 3] ^= 0x10
    for data in (b"", good[: len(good) // 2], bytes(range(256)), bytes(flipped), good[:-1]):
        stored.write_bytes(data)
        assert _model_cache.load(scene.key) is None
    stored.write_bytes(good)
    loaded = _model_cache.load(scene.key)
    np.testing.assert_array_equal(loaded.geom_size, compiled.geom_size)
    stored.write_bytes(bytes(flipped))
    monkeypatch.setattr(_gl, "_MODELS", _gl.LRU(4))
    again = _gl._load_or_compile(scene)
    np.testing.assert_array_equal(again.geom_pos, compiled.geom_pos)
    assert stored.read_bytes() == good  # replaced by the compiled model


def test_damaged_log_lines_survive_a_resume_tidy_byte_for_byte(tmp_path):
    """``--resume`` cuts the log rows past its checkpoint and keeps every other line, also one
    that is not UTF-8 or not a log row (a hand edit): the run goes on, the file is not lost."""
    from agents.crest.rl.logs import tidy_run_folder

    odd = b"\xff\xfe not a row\n"
    (tmp_path / "metrics.jsonl").write_bytes(
        b'{"update": 1}\n' + odd + b'{"update": 2}\n{"update": 3}\n{"upd'
    )
    (tmp_path / "log.csv").write_bytes(_LOG + odd + b"1536,3,0.3,\n")
    tidy_run_folder(tmp_path, update=2)
    assert (tmp_path / "metrics.jsonl").read_bytes() == b'{"update": 1}\n' + odd + (
        b'{"update": 2}\n'
    )
    assert (tmp_path / "log.csv").read_bytes() == _LOG + odd


def test_mjnav_eval_reports_a_bad_checkpoint_without_a_traceback(tmp_path, capsys):
    from mjnav.commands.evaluate import main

    bad = _write(tmp_path / "bad.pt", CHECKPOINT.read_bytes()[:1000])
    assert main(["--checkpoint", str(bad), "--episodes", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(bad) in err and "Traceback" not in err


def test_docs_list_every_reader_tested_here():
    doc = (REPO / "docs" / "files.md").read_text()
    listed = set(re.findall(r"^\| \*\*([^*]+)\*\*", doc, flags=re.M))
    # The two caches and the logs on --resume have tests of their own (named in the doc).
    tested = {r.name for r in READERS} | {
        "compiled model cache",
        "navmesh cache",
        "run logs on --resume",
    }
    assert listed == tested, f"docs/files.md lists {sorted(listed)}, tests hold {sorted(tested)}"
