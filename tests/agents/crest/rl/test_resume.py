"""agents.crest.train --resume: weights, Adam state, RNG and best val come from the checkpoint.

A resumed run cannot be compared step for step with an uninterrupted one (the resumed run
re-seeds its env resets from the update index), so these tests check what ``--resume`` must
carry: the trainer built from a checkpoint holds the checkpoint's weights, optimiser moments,
RNG streams and counters (not the fresh ones of ``cfg.seed``), and ``best.pt`` holds the best
val score over the whole run, across a resume.
"""

from __future__ import annotations

import json
import random

import numpy as np
import pytest
import torch
from crest_helpers import TINY_TRAIN_ARGV, FullDisk, close_trainer, trainer_from

from agents.crest import train
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl import trainer as trainer_mod

TINY = TINY_TRAIN_ARGV


def test_resume_restores_weights_adam_state_rng_and_counters(tmp_path):
    out = tmp_path / "run"
    base = [*TINY, "--variant", "savn", "--out", str(out)]
    assert train.main([*base, "--total-steps", "16"]) == 0
    doc = ckpt.load(out / "last.pt")
    # Disturb every stream the checkpoint holds: a resume must not depend on the caller's state.
    torch.manual_seed(999)
    random.seed(999)

    fresh = trainer_from([*base, "--total-steps", "64"])  # no --resume: seeded from cfg.seed
    fresh_model = {k: v.clone() for k, v in fresh.policy.state_dict().items()}
    fresh_rng = torch.get_rng_state().clone()
    close_trainer(fresh)
    t = trainer_from([*base, "--resume", "--total-steps", "64"])
    try:
        # The weights are the checkpoint's, and they differ from a fresh init of the same seed
        # (one PPO update moved them), so a restore that skips the weights fails here.
        model = t.policy.state_dict()
        assert set(model) == set(doc["model"])
        for k, v in model.items():
            assert torch.equal(v, doc["model"][k]), k
        moved = [k for k in model if not torch.equal(fresh_model[k], doc["model"][k])]
        assert moved, "an update left every weight at its initial value"

        # Adam's moments and step counts: a fresh Adam has none.
        opt = t.optimizer.state_dict()
        saved = doc["optimizer"]
        assert opt["state"], "the resumed optimiser has no Adam state"
        assert set(opt["state"]) == set(saved["state"])
        for i, s in saved["state"].items():
            assert set(opt["state"][i]) == set(s)
            for name, val in s.items():
                assert torch.equal(torch.as_tensor(opt["state"][i][name]), torch.as_tensor(val)), (
                    i,
                    name,
                )
        # One update of one minibatch (the quick preset's frozen CNN has no Adam state).
        assert {float(s["step"]) for s in saved["state"].values()} == {1.0}

        # RNG streams: torch, numpy's Generator and `random` continue the checkpoint's.
        rng = doc["rng"]
        assert torch.equal(torch.get_rng_state(), rng["torch"])
        assert not torch.equal(rng["torch"], fresh_rng)
        assert t.np_rng.bit_generator.state == json.loads(rng["numpy"])
        assert list(random.getstate()[1]) == rng["python"].tolist()

        assert (t.step, t.update_idx, t.episodes) == (16, 1, doc["episodes"])
        assert t.best_val == doc["best_val"]
    finally:
        close_trainer(t)


def _scripted_validate(monkeypatch, successes: list[float]) -> list[int]:
    """Replace the val eval by a script of success rates; returns the steps it ran at."""
    it = iter(successes)
    steps: list[int] = []

    def validate(self):
        steps.append(self.step)
        s = next(it)
        return {"success": s, "spl": s / 2, "dts": 1.0 - s}

    monkeypatch.setattr(trainer_mod.Trainer, "validate", validate)
    return steps


def test_best_checkpoint_holds_the_best_val_also_across_a_resume(tmp_path, monkeypatch):
    out = tmp_path / "run"
    base = [*TINY, "--variant", "savn", "--out", str(out), "--eval-every", "1"]
    # Val after each update (16 steps): the best is the second, not the first or the last.
    steps = _scripted_validate(monkeypatch, [0.25, 0.75, 0.5])
    assert train.main([*base, "--total-steps", "48"]) == 0
    assert steps == [16, 32, 48]
    best = ckpt.load(out / "best.pt")
    assert best["step"] == 32 and best["best_val"] == {"success": 0.75, "spl": 0.375}
    best_model = best["model"]
    last = ckpt.load(out / "last.pt")
    assert last["best_val"] == {"success": 0.75, "spl": 0.375}

    # After a resume, val scores below the earlier best must not replace best.pt ...
    steps = _scripted_validate(monkeypatch, [0.5, 0.7])
    assert train.main([*base, "--resume", "--total-steps", "80"]) == 0
    assert steps == [64, 80]
    best = ckpt.load(out / "best.pt")
    assert best["step"] == 32 and best["best_val"]["success"] == 0.75
    assert all(torch.equal(best["model"][k], v) for k, v in best_model.items())

    # ... and a better one does (an equal one does not).
    steps = _scripted_validate(monkeypatch, [0.75, 0.9])
    assert train.main([*base, "--resume", "--total-steps", "112"]) == 0
    best = ckpt.load(out / "best.pt")
    assert best["step"] == 112 and best["best_val"] == {"success": 0.9, "spl": 0.45}


def test_equal_success_with_better_spl_replaces_best_an_exact_tie_does_not(tmp_path, monkeypatch):
    out = tmp_path / "run"
    calls = iter([(0.5, 0.2), (0.5, 0.3), (0.5, 0.3)])

    def validate(self):
        s, p = next(calls)
        return {"success": s, "spl": p, "dts": 0.0}

    monkeypatch.setattr(trainer_mod.Trainer, "validate", validate)
    argv = [*TINY, "--variant", "savn", "--out", str(out), "--eval-every", "1"]
    assert train.main([*argv, "--total-steps", "48"]) == 0
    best = ckpt.load(out / "best.pt")
    assert best["step"] == 32 and best["best_val"] == pytest.approx({"success": 0.5, "spl": 0.3})
    assert np.isclose(ckpt.load(out / "last.pt")["best_val"]["spl"], 0.3)


def test_a_checkpoint_write_that_runs_out_of_space_keeps_the_last_one(tmp_path, monkeypatch):
    """A full disk at every one of a checkpoint's writes, in turn (issue 32): the save raises,
    the previous ``last.pt`` loads as it was, and no temporary file is left behind."""
    import os

    from mjnav import fileio

    def payload(step: int) -> dict:
        g = torch.Generator().manual_seed(step)
        model = {f"w{i}": torch.randn(160, 160, generator=g) for i in range(4)}
        env = {"render_size": 32, "scenes": ["bathroom_07"]}
        return {"variant": "crest", "model_config": {}, "train_config": {}, "env": env,
                "model": model, "step": step}  # fmt: skip

    path = tmp_path / "last.pt"
    ckpt.save(path, payload(1))
    real_fdopen = os.fdopen
    counter = [0]
    monkeypatch.setattr(
        fileio.os, "fdopen", lambda *a, **k: FullDisk(real_fdopen(*a, **k), None, counter)
    )
    ckpt.save(tmp_path / "count.pt", payload(2))
    writes = counter[0]
    assert writes >= 5, writes
    for n in range(1, writes + 1):
        counter[0] = 0
        monkeypatch.setattr(
            fileio.os, "fdopen", lambda *a, n=n, **k: FullDisk(real_fdopen(*a, **k), n, counter)
        )
        # torch's zip writer may report the failed write as its own RuntimeError.
        with pytest.raises((OSError, RuntimeError)):
            ckpt.save(path, payload(2))
        monkeypatch.setattr(fileio.os, "fdopen", real_fdopen)
        doc = ckpt.load(path)
        assert doc["step"] == 1 and torch.equal(doc["model"]["w0"], payload(1)["model"]["w0"]), n
        assert sorted(p.name for p in tmp_path.iterdir()) == ["count.pt", "last.pt"], n
