"""agents.crest.train and agents.crest.rl: presets, CLI, variants, checkpoints, resume, torchrun."""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from testpaths import REPO

torch = pytest.importorskip("torch")

from crest_helpers import TINY_TRAIN_ARGV  # noqa: E402

from agents.crest import evaluate, train  # noqa: E402
from agents.crest.model.factory import VARIANTS  # noqa: E402
from agents.crest.rl import checkpoint as ckpt  # noqa: E402
from agents.crest.rl import presets, trainer  # noqa: E402

ROOT = REPO

TINY = TINY_TRAIN_ARGV


def _log_rows(out: Path) -> list[dict[str, str]]:
    with open(out / "log.csv") as f:
        return list(csv.DictReader(f))


def test_the_cli_overrides_a_preset_and_leaves_the_preset_alone():
    assert presets.QUICK.render_size <= 96 and presets.PAPER.render_size == 224
    assert presets.PAPER.model == {} and presets.PAPER.scenes == "train"
    assert presets.PAPER.total_episodes == 2_000_000
    before = presets.QUICK.to_dict()
    args = train.build_parser().parse_args(
        [
            "--out",
            "x",
            "--total-steps",
            "1e4",
            "--num-envs",
            "4",
            "--scenes",
            "kitchen_01,bedroom_20",
            "--seed",
            "3",
            "--model",
            "num_layers=2",
            "--max-episode-steps",
            "none",
        ]
    )
    cfg = presets.resolve("quick", presets.overrides_from_args(args))
    assert cfg.total_steps == 10_000 and cfg.num_envs == 4 and cfg.seed == 3
    assert cfg.scenes == ("kitchen_01", "bedroom_20") and cfg.max_episode_steps is None
    assert cfg.model["num_layers"] == 2 and cfg.model["backbone"] == "light"  # merged
    assert presets.TrainConfig.from_dict(cfg.to_dict()) == cfg
    assert presets.QUICK.to_dict() == before  # the merged model dict is a new one
    with pytest.raises(ValueError, match="divisible"):
        presets.resolve("quick", {"num_envs": 3, "minibatches": 2})
    with pytest.raises(ValueError, match="unknown variant"):
        presets.resolve("quick", {"variant": "nope"})


def test_cpu_preset_is_the_whole_benchmark_with_the_quick_network(capsys):
    from mjnav.catalog import resolve_scenes, scene_names

    cpu = presets.CPU
    assert cpu.scenes == "train" and cpu.pin_scenes and not presets.QUICK.pin_scenes
    assert len(resolve_scenes(cpu.scenes)) == len(scene_names("train")) == 80
    assert cpu.model == presets.QUICK.model and cpu.total_steps == 2_000_000
    assert cpu.eval_max_steps is None  # the periodic eval at the env's own limits
    # The CPU presets' global feature is the shipped detector's backbone, frozen.
    assert cpu.model["freeze_backbone"] and (ROOT / cpu.model["backbone_weights"]).is_file()
    assert train.main(["--preset", "cpu", "--out", "x", "--print-config"]) == 0
    assert json.loads(capsys.readouterr().out)["pin_scenes"] is True


def test_paper_preset_is_the_papers_setting(capsys):
    from agents.crest.model.factory import variant_config

    mc = variant_config("crest", **presets.PAPER.model)
    assert (mc.num_layers, mc.mask_threshold, mc.backbone) == (6, 0.1, "resnet18")
    assert train.main(["--preset", "paper", "--out", "x", "--print-config", "--seed", "5"]) == 0
    cfg = json.loads(capsys.readouterr().out)
    assert cfg["render_size"] == 224 and cfg["scenes"] == "train" and cfg["seed"] == 5


@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_trains_a_few_updates(tmp_path, variant):
    out = tmp_path / variant
    code = train.main([*TINY, "--variant", variant, "--out", str(out), "--total-steps", "32"])
    assert code == 0
    rows = _log_rows(out)
    assert [int(r["step"]) for r in rows] == [16, 32]
    for r in rows:
        for k in ("policy_loss", "value_loss", "entropy"):
            assert math.isfinite(float(r[k])) and abs(float(r[k])) < 1e6
    doc = ckpt.load(out / "last.pt")
    assert doc["variant"] == variant and doc["step"] == 32 and doc["update"] == 2
    assert (out / "metrics.jsonl").read_text().count("\n") == 2


def test_lr_decays_linearly_over_the_step_budget(tmp_path):
    out = tmp_path / "decay"
    assert presets.QUICK.lr_decay
    argv = [*TINY, "--out", str(out), "--total-steps", "64", "--lr", "0.001"]
    assert train.main(argv) == 0
    lrs = [float(r["lr"]) for r in _log_rows(out)]  # 16 steps per update: 0, 16, 32, 48 done
    assert lrs == pytest.approx([1e-3, 7.5e-4, 5e-4, 2.5e-4])
    out2 = tmp_path / "flat"
    assert train.main([*TINY, "--out", str(out2), "--total-steps", "32", "--lr-decay", "no"]) == 0
    assert {float(r["lr"]) for r in _log_rows(out2)} == {presets.QUICK.lr}
    with pytest.raises(ValueError, match="lr_decay decays over the budget"):
        presets.resolve("quick", {"total_steps": None})


def test_snapshots_keep_the_checkpoint_at_each_multiple_of_the_step_budget(tmp_path):
    out = tmp_path / "snap"
    argv = [*TINY, "--out", str(out), "--total-steps", "64", "--snapshot-every", "24"]
    assert train.main(argv) == 0  # 16 steps per update: 16, 32 (passes 24), 48 (onto 48), 64
    assert sorted(p.name for p in out.glob("step_*.pt")) == ["step_32.pt", "step_48.pt"]
    for step in (32, 48):
        doc = ckpt.load(out / f"step_{step}.pt")
        assert doc["step"] == step and doc["update"] == step // 16 and "optimizer" in doc
    assert presets.CPU.snapshot_every == 500_000 and presets.QUICK.snapshot_every == 0
    with pytest.raises(ValueError, match="snapshot_every must be an int >= 0"):
        presets.resolve("quick", {"snapshot_every": -1})


def test_stop_at_ends_the_run_early_without_changing_the_lr_schedule(tmp_path, capsys):
    out = tmp_path / "stop"
    argv = [*TINY, "--out", str(out), "--total-steps", "64", "--lr", "0.001"]
    assert train.main([*argv, "--stop-at", "24"]) == 0  # 16 steps per update: stops at 32
    assert "stopped at step 32 (--stop-at 24)" in capsys.readouterr().err
    doc = ckpt.load(out / "last.pt")
    assert doc["step"] == 32 and doc["train_config"]["total_steps"] == 64
    # The stop's checkpoint is kept under its step: the resume below overwrites last.pt.
    kept = ckpt.load(out / "step_32.pt")
    assert kept["step"] == 32
    assert all(torch.equal(kept["model"][k], v) for k, v in doc["model"].items())
    # The schedule is the 64-step budget's, so the first half equals the full run's first half.
    assert [float(r["lr"]) for r in _log_rows(out)] == pytest.approx([1e-3, 7.5e-4])
    assert train.main(["--out", str(out), "--resume", "--quiet", "--stop-at", "16"]) == 2
    assert "--stop-at 16 is not ahead of the checkpoint, which is at step 32" in (
        capsys.readouterr().err
    )
    assert train.main(["--out", str(out), "--resume", "--quiet"]) == 0
    assert [float(r["lr"]) for r in _log_rows(out)] == pytest.approx([1e-3, 7.5e-4, 5e-4, 2.5e-4])
    assert ckpt.load(out / "last.pt")["step"] == 64
    assert ckpt.load(out / "step_32.pt")["step"] == 32
    assert not (out / "step_64.pt").exists()  # the budget's end is last.pt, as before
    with pytest.raises(ValueError, match="stop_at must be a positive number of env steps"):
        trainer.Trainer(presets.QUICK, tmp_path / "x", None, stop_at=0)


def test_random_variant_is_refused_with_a_pointer_to_evaluate(tmp_path, capsys):
    assert train.main([*TINY, "--variant", "random", "--out", str(tmp_path / "r")]) == 2
    assert "--agent random" in capsys.readouterr().err


def test_onehot_previous_action_trains_end_to_end(tmp_path):
    out = tmp_path / "onehot"
    argv = [*TINY, "--out", str(out), "--total-steps", "32", "--model", "prev_action_input=onehot"]
    assert train.main(argv) == 0
    doc = ckpt.load(out / "last.pt")
    assert doc["model_config"]["prev_action_input"] == "onehot" and doc["step"] == 32
    # The single-env agent feeds its own previous action too (the periodic eval, mjnav eval).
    ev = ["--checkpoint", str(out / "last.pt"), "--episodes", "1", "--max-steps", "3", "--quiet"]
    assert evaluate.main(ev) == 0


def test_checkpoint_resume_continues_and_keeps_best(tmp_path):
    out = tmp_path / "run"
    base = [*TINY, "--variant", "vtnet", "--out", str(out)]
    assert (
        train.main(
            [
                *base,
                "--total-steps",
                "32",
                "--eval-every",
                "2",
                "--eval-episodes",
                "2",
                "--eval-max-steps",
                "5",
            ]
        )
        == 0
    )
    assert (out / "best.pt").exists()
    # The file loads with weights_only=True (plain config, RNG states as tensors).
    raw = torch.load(out / "last.pt", weights_only=True)
    assert isinstance(raw["train_config"], dict) and isinstance(raw["rng"]["torch"], torch.Tensor)
    assert raw["optimizer"]["state"]  # the optimiser state travels too
    assert train.main([*base, "--resume", "--total-steps", "64"]) == 0
    steps = [int(r["step"]) for r in _log_rows(out) if r["policy_loss"]]
    assert steps == [16, 32, 48, 64]
    doc = ckpt.load(out / "last.pt")
    assert doc["step"] == 64 and doc["update"] == 4
    # Resume restores the RNG: two resumes from the same checkpoint take the same first update.
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        d.mkdir()
        shutil.copy(out / "last.pt", d / "last.pt")
        assert train.main([*base[:-1], str(d), "--resume", "--total-steps", "80"]) == 0
    wa, wb = ckpt.load(a / "last.pt")["model"], ckpt.load(b / "last.pt")["model"]
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_resume_with_another_variant_or_model_is_a_clear_error(tmp_path, capsys):
    out = tmp_path / "run"
    assert train.main([*TINY, "--variant", "savn", "--out", str(out), "--total-steps", "16"]) == 0
    assert train.main([*TINY, "--variant", "crest", "--out", str(out), "--resume"]) == 2
    assert "different variant" in capsys.readouterr().err
    assert (
        train.main(
            [*TINY, "--variant", "savn", "--out", str(out), "--resume", "--model", "lstm_hidden=64"]
        )
        == 2
    )
    assert "different model" in capsys.readouterr().err
    # best.pt's list: the restored best score and new ones must be scores of one list.
    savn = [*TINY, "--variant", "savn", "--out", str(out), "--resume"]
    for flag, value in (("--eval-split", "houses:val"), ("--eval-episodes", "7")):
        assert train.main([*savn, flag, value]) == 2
        err = capsys.readouterr().err
        assert f"different {flag[2:].replace('-', '_')}" in err and "best.pt was chosen" in err
    assert train.main([*TINY, "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "not found" in capsys.readouterr().err


def test_corrupt_foreign_and_mismatched_checkpoints_raise_clear_errors(tmp_path):
    out = tmp_path / "run"
    assert train.main([*TINY, "--variant", "savn", "--out", str(out), "--total-steps", "16"]) == 0
    good = (out / "last.pt").read_bytes()
    (tmp_path / "garbage.pt").write_bytes(b"not a checkpoint at all")
    with pytest.raises(ckpt.CheckpointError, match="corrupt"):
        ckpt.load(tmp_path / "garbage.pt")
    (tmp_path / "cut.pt").write_bytes(good[: len(good) // 2])
    with pytest.raises(ckpt.CheckpointError, match="corrupt"):
        ckpt.load(tmp_path / "cut.pt")
    torch.save({"state_dict": {}}, tmp_path / "foreign.pt")
    with pytest.raises(ckpt.CheckpointError, match="not an mjnav CResT checkpoint"):
        ckpt.load(tmp_path / "foreign.pt")
    doc = ckpt.load(out / "last.pt")
    from gymnasium import spaces

    from agents.crest.agent import policy_space
    from mjnav import Action

    doc["model_config"] = {**doc["model_config"], "lstm_hidden": 48}
    with pytest.raises(ckpt.CheckpointError, match="do not match"):
        ckpt.build_from_checkpoint(doc, policy_space(doc), spaces.Discrete(len(Action)))
    doc["model_config"] = {**doc["model_config"], "no_such_field": 1}
    with pytest.raises(ckpt.CheckpointError, match="does not fit"):
        ckpt.build_from_checkpoint(doc, policy_space(doc), spaces.Discrete(len(Action)))
    # A failed write never replaces the previous file.
    with pytest.raises(Exception, match="pickle"):
        ckpt.save(out / "last.pt", {"bad": lambda: None})
    assert (out / "last.pt").read_bytes() == good
    assert not [p for p in out.iterdir() if p.suffix == ".tmp"]


def test_ctrl_c_saves_a_checkpoint_and_exits_130(tmp_path, monkeypatch):
    calls = {"n": 0}
    real = trainer.update

    def interrupted(*a, **k):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(trainer, "update", interrupted)
    out = tmp_path / "run"
    code = train.main(
        [
            *TINY,
            "--variant",
            "savn",
            "--out",
            str(out),
            "--total-steps",
            "1000",
            "--checkpoint-every",
            "100",
        ]
    )
    assert code == 130
    assert ckpt.load(out / "last.pt")["step"] == 16  # the finished update, not the half one


def test_torchrun_two_processes_train_data_parallel(tmp_path):
    torchrun = Path(sys.executable).with_name("torchrun")
    if not torchrun.exists():
        pytest.skip("torchrun not installed next to the interpreter")
    out = tmp_path / "ddp"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    cmd = [
        str(torchrun),
        # --standalone: a local rendezvous on a port the OS picks while torchrun holds it (a
        # port probed free and released first could be taken before torchrun binds it).
        "--standalone",
        "--nproc-per-node",
        "2",
        "-m",
        "agents.crest.train",
        *TINY,
        "--num-envs",
        "1",
        "--variant",
        "savn",
        "--out",
        str(out),
        "--total-steps",
        "48",
    ]
    res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-3000:]
    doc = ckpt.load(out / "last.pt")
    assert doc["world_size"] == 2
    # 2 ranks x 1 env x 8 steps per update: 16 steps per update over all ranks.
    assert doc["step"] == 48 and doc["update"] == 3
    assert [int(r["step"]) for r in _log_rows(out)] == [16, 32, 48]


def test_exported_checkpoint_evaluates_but_does_not_resume(tmp_path, capsys):
    out = tmp_path / "run"
    assert train.main([*TINY, "--out", str(out), "--total-steps", "16"]) == 0
    shipped = ckpt.export(out / "last.pt", tmp_path / "ship.pt", {"command": "test"})
    doc = ckpt.load(shipped)
    assert "optimizer" not in doc and "rng" not in doc and doc["meta"] == {"command": "test"}
    assert shipped.stat().st_size < (out / "last.pt").stat().st_size
    ev = ["--checkpoint", str(shipped), "--episodes", "1", "--max-steps", "3", "--quiet"]
    assert evaluate.main(ev) == 0
    assert train.main([*TINY, "--out", str(tmp_path / "r2"), "--resume", str(shipped)]) == 2
    assert "cannot be resumed" in capsys.readouterr().err
    from agents.crest.tools import export

    assert export.main([str(out / "last.pt"), str(tmp_path / "cli.pt"), "--note", "n"]) == 0
    meta = ckpt.load(tmp_path / "cli.pt")["meta"]
    assert meta["step"] == 16 and meta["note"] == "n" and meta["commit"]
    assert export.main([str(tmp_path / "nope.pt"), str(tmp_path / "x.pt")]) == 2


def test_training_on_a_stream_of_new_rooms(tmp_path, monkeypatch):
    """``--scenes procedural:bathroom``: every training env draws procedural rooms from its own
    seed (never a catalogue room) and keeps each for ``procedural_episodes`` episodes; the
    recordings come from the stream too; pinning a stream is refused, naming the flag."""
    from mjnav.catalog import is_procedural
    from mjnav.env import ObjectNavEnv

    resets: list[tuple[int, int, str]] = []  # (env, its procedural_episodes, room) per reset
    real = ObjectNavEnv.reset

    def reset(self, *a, **k):
        out = real(self, *a, **k)
        resets.append((id(self), self.config.procedural_episodes, out[1]["scene"]))
        return out

    monkeypatch.setattr(ObjectNavEnv, "reset", reset)
    argv = [a for a in TINY_TRAIN_ARGV]
    argv[argv.index("--scenes") + 1] = "procedural:bathroom"
    argv[argv.index("--record-every") + 1] = "2"
    out = tmp_path / "run"
    code = train.main(
        [*argv, "--out", str(out), "--total-steps", "96", "--procedural-episodes", "2"]
    )
    assert code == 0
    assert resets and all(is_procedural(r) and r.startswith("bathroom_p") for *_, r in resets)
    training = [(e, r) for e, n, r in resets if n == 2]  # the recorder's env keeps the default
    recorded = [r for _, n, r in resets if n == 1]
    assert recorded and len({e for e, _ in training}) == 2  # both training envs
    for env in {e for e, _ in training}:
        rooms = [r for e, r in training if e == env]
        runs = [len(list(g)) for _, g in itertools.groupby(rooms)]
        assert len(runs) >= 2 and all(n == 2 for n in runs[:-1]), rooms  # 2 episodes a room
    assert ckpt.load(out / "last.pt")["env"]["scenes"] == ["procedural:bathroom"]
    with pytest.raises(ValueError, match="--pin-scenes false"):
        presets.TrainConfig(scenes="procedural", pin_scenes=True)


def test_periodic_eval_on_the_house_val_list(tmp_path, monkeypatch):
    """``--eval-split houses:val`` (a house agent): the periodic eval replays the first episodes
    of the house val list (one per house), and best.pt is chosen on them; a test list is
    refused, since it must never choose a checkpoint."""
    from mjnav.env import ObjectNavEnv
    from mjnav.episodes import episode_list

    scenes: list[str] = []
    real = ObjectNavEnv.reset

    def reset(self, *a, **k):
        out = real(self, *a, **k)
        scenes.append(out[1]["scene"])
        return out

    monkeypatch.setattr(ObjectNavEnv, "reset", reset)
    argv = list(TINY_TRAIN_ARGV)
    argv[argv.index("--eval-every") + 1] = "1"
    out = tmp_path / "run"
    code = train.main(
        [
            *argv,
            "--out",
            str(out),
            "--total-steps",
            "16",
            "--eval-split",
            "houses:val",
            "--eval-episodes",
            "2",
            "--eval-max-steps",
            "3",
        ]
    )
    assert code == 0
    houses = [e.scene for e in episode_list("houses:val", 2)]
    assert len(set(houses)) == 2 and all(h.startswith("house_p") for h in houses)
    assert [s for s in scenes if s.startswith("house_p")] == houses  # one eval (one update)
    (row,) = [r for r in _log_rows(out) if r["val_success"]]
    best = ckpt.load(out / "best.pt")
    assert best["train_config"]["eval_split"] == "houses:val"
    assert best["best_val"]["success"] == pytest.approx(float(row["val_success"]))
    with pytest.raises(ValueError, match="test lists are for the final score"):
        presets.TrainConfig(eval_split="houses:test")
