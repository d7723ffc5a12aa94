"""``mjnav eval`` and ``mjnav.evaluate_agent`` for any agent: a user's ``PKG.MODULE:NAME`` callable,
the reference agents without torch, and clear refusals of what does not fit."""

from __future__ import annotations

import json
import sys
import textwrap

import pytest

import mjnav
from mjnav.cli import main
from mjnav.episodes.registry import make_agent, parse_agent_kwargs

USER_AGENTS = '''
import os

import mjnav


class Forward:
    """Walks ahead; calls DONE after `patience` steps."""

    def __init__(self, env, patience=3):
        self.patience, self.t, self.resets = patience, 0, 0

    def reset(self):
        self.t, self.resets = 0, self.resets + 1

    def act(self, obs, info):
        assert set(obs) == {"rgb", "target"} and obs["rgb"].shape == (32, 32, 3)
        self.t += 1
        return mjnav.Action.DONE if self.t > self.patience else mjnav.Action.MOVE_AHEAD


def make(env, patience=3):
    return Forward(env, patience)


def no_act(env):
    return object()


def buggy(env):
    raise TypeError("a bug inside the factory")


class Dies:
    """Ends its process at its first action, as a crash in native code would."""

    def act(self, obs, info):
        os._exit(3)


def dies(env):
    return Dies()


class Torn:
    """Dies in the middle of a message to its parent, as a process killed mid-write does: a
    length header for 1000 bytes, 10 of them, then the end (into every pipe it can write)."""

    def act(self, obs, info):
        import gc
        import struct
        from multiprocessing.connection import Connection

        for conn in [o for o in gc.get_objects() if isinstance(o, Connection)]:
            if not conn.closed and conn.writable:
                os.write(conn.fileno(), struct.pack("!i", 1000) + b"x" * 10)
        os._exit(4)


def torn(env):
    return Torn()


NOT_CALLABLE = 3
'''

#: A short list at a small render size: 4 episodes (one per kind), at most 5 steps each.
SHORT = ["--episodes", "4", "--size", "32", "--max-steps", "5", "--quiet"]


@pytest.fixture()
def user_module(tmp_path, monkeypatch):
    (tmp_path / "my_mjnav_agents.py").write_text(textwrap.dedent(USER_AGENTS))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "my_mjnav_agents"
    sys.modules.pop("my_mjnav_agents", None)


def test_eval_scores_a_users_agent_by_entry_point(user_module, tmp_path, capsys):
    out = tmp_path / "row.json"
    argv = ["eval", "--agent", f"{user_module}:make", "--agent-kwargs", "patience=1", *SHORT]
    assert main([*argv, "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Success" in printed and f"{user_module}:make" in printed
    doc = json.loads(out.read_text())
    assert doc["episodes"] == 4 and doc["agent"] == f"{user_module}:make"
    # patience=1: one move, then DONE on the second action (unless the move ended it first).
    assert all(r["episode_length"] <= 2 for r in doc["records"])
    assert {r["scene"].rsplit("_", 1)[0] for r in doc["records"]} == set(mjnav.KINDS)


def test_evaluate_agent_takes_an_object_a_factory_or_a_spec(user_module):
    import importlib

    mod = importlib.import_module(user_module)
    kw = {"split": "val", "episodes": 4, "render_size": 32, "max_steps": 5}
    by_spec = mjnav.evaluate_agent(f"{user_module}:make", **kw)
    by_factory = mjnav.evaluate_agent(mod.make, **kw)
    by_class = mjnav.evaluate_agent(mod.Forward, **kw)  # a class taking the env is a factory
    agent = mod.Forward(None)
    by_object = mjnav.evaluate_agent(agent, **kw)
    assert agent.resets == 4  # reset() before every episode
    rows = [by_spec, by_factory, by_class, by_object]
    assert [r["name"] for r in rows] == [f"{user_module}:make", "make", "Forward", "Forward"]
    lengths = [[e["episode_length"] for e in r["records"]] for r in rows]
    assert lengths[0] == lengths[1] == lengths[2] == lengths[3]
    for key in ("success", "spl", "success_l5", "spl_l5", "dts", "episodes", "per_kind"):
        assert key in by_spec


@pytest.mark.parametrize(
    ("spec", "kwargs", "message"),
    [
        ("no_such_module_xyz:make", [], "cannot import module 'no_such_module_xyz'"),
        ("{m}:missing", [], "has no attribute 'missing'"),
        ("{m}:NOT_CALLABLE", [], "not a callable"),
        ("{m}:no_act", [], "without act(obs, info)"),
        ("{m}:make", ["speed=2"], "callable as NAME(env, **kwargs)"),
        ("random", ["patience=2"], "--agent-kwargs is for PKG.MODULE:NAME agents"),
        ("sideways", [], "unknown agent 'sideways'"),
    ],
)
def test_eval_refuses_what_does_not_fit_clearly(user_module, capsys, spec, kwargs, message):
    spec = spec.format(m=user_module)
    argv = ["eval", "--agent", spec, *(["--agent-kwargs", *kwargs] if kwargs else []), *SHORT]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err, err


def test_a_bug_inside_a_factory_reaches_the_user_as_it_is(user_module):
    with pytest.raises(TypeError, match="a bug inside the factory"):
        mjnav.evaluate_agent(f"{user_module}:buggy", episodes=1, render_size=32, max_steps=2)


def test_two_worker_processes_give_the_rows_of_one(user_module, tmp_path):
    # The oracle and a deterministic user agent act on their episode alone: the same records,
    # in the list's order, whichever process played them.
    for agent, extra in (("oracle", []), (f"{user_module}:make", ["--agent-kwargs", "patience=2"])):
        docs = []
        for workers in ("1", "2"):
            out = tmp_path / f"{workers}.json"
            argv = ["eval", "--agent", agent, *extra, *SHORT, "--workers", workers]
            assert main([*argv, "--json", str(out)]) == 0
            docs.append(json.loads(out.read_text()))
        assert docs[0]["records"] == docs[1]["records"], agent
        assert len({r["scene"] for r in docs[0]["records"]}) == 4


def test_a_worker_that_dies_is_named_and_a_bug_in_one_reaches_the_user(user_module):
    kw = {"episodes": 4, "render_size": 32, "max_steps": 3, "workers": 2}
    with pytest.raises(mjnav.episodes.runner.EvalWorkerError, match="died with exit code 3"):
        mjnav.evaluate_agent(f"{user_module}:dies", **kw)
    with pytest.raises(TypeError, match="a bug inside the factory") as raised:
        mjnav.evaluate_agent(f"{user_module}:buggy", **kw)
    assert any("in eval worker" in note for note in raised.value.__notes__)


def test_a_worker_killed_in_the_middle_of_a_message_is_named_not_waited_for(user_module):
    """A torn message (a process killed while writing one) ends in its own pipe: the parent
    reads its end of file and names the worker; with one queue shared by every worker it waited
    for the message's missing bytes for ever."""
    import threading

    kw = {"episodes": 4, "render_size": 32, "max_steps": 3, "workers": 2}
    caught: list[BaseException] = []

    def run() -> None:
        try:
            mjnav.evaluate_agent(f"{user_module}:torn", **kw)
        except BaseException as err:
            caught.append(err)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(timeout=120)
    assert not thread.is_alive(), "the parent waits for the rest of a torn message"
    assert isinstance(caught[0], mjnav.episodes.runner.EvalWorkerError), caught
    assert "died with exit code 4" in str(caught[0])


def test_workers_refuse_what_cannot_reach_a_process(user_module, capsys):
    import importlib

    mod = importlib.import_module(user_module)
    with pytest.raises(ValueError, match="does not pickle"):
        mjnav.evaluate_agent(lambda env: mod.Forward(env), episodes=2, workers=2)
    with pytest.raises(ValueError, match="workers must be >= 1"):
        mjnav.evaluate_agent("random", episodes=2, workers=0)
    assert main(["eval", "--agent", "random", *SHORT, "--workers", "0"]) == 2
    assert "--workers must be >= 1, got 0" in capsys.readouterr().err


def test_train_scenes_as_a_comma_separated_list(capsys):
    argv = ["eval", "--agent", "random", "--split", "train", "--scenes", "bathroom_07,bedroom_20"]
    assert main([*argv, "--episodes", "2", "--max-steps", "2", "--quiet"]) == 0
    assert "bathroom" in capsys.readouterr().out


def test_reference_rows_keep_the_layout_of_a_checkpoints(tmp_path):
    out = tmp_path / "random.json"
    assert main(["eval", "--agent", "random", *SHORT, "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    for key in ("agent", "greedy", "checkpoint", "checkpoint_sha256", "step", "max_steps"):
        assert key in doc
    assert doc["agent"] == "random" and doc["checkpoint"] is None


def test_agent_kwargs_parse_literals_and_refuse_bad_keys():
    got = parse_agent_kwargs(["a=1", "b=0.5", "c=[1, 2]", "d=text", "e=True"])
    assert got == {"a": 1, "b": 0.5, "c": [1, 2], "d": "text", "e": True}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_agent_kwargs(["no_equals"])
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_agent_kwargs(["1x=3"])


def test_reference_agents_score_without_torch(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "torch", None)  # an env-only install: no torch at all
    assert main(["eval", "--agent", "random", *SHORT]) == 0
    assert "random" in capsys.readouterr().out
    fake = tmp_path / "crest.pt"
    fake.write_bytes(b"not a checkpoint")
    assert main(["eval", "--checkpoint", str(fake), *SHORT]) == 2
    assert "pip install 'mjnav[agent]'" in capsys.readouterr().err


def test_make_agent_needs_an_existing_checkpoint():
    with pytest.raises(ValueError, match="checkpoint file not found"):
        make_agent("checkpoint:/no/such/file.pt", None)
