"""The policy diagnostics: the live share of the visual pathway, and the train/eval mode gap
of PPO's ratio (each mode switches exactly what it names)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from crest_helpers import TINY_TRAIN_ARGV
from torch import nn

from agents.crest import train
from agents.crest.model.policy import pathway_stats
from agents.crest.model.random_mask import RandomMask
from agents.crest.rl import checkpoint as ckpt
from agents.crest.rl import trainer as trainer_mod
from agents.crest.tools import diagnose_policy as dp


def _tiny_checkpoint(tmp_path: Path, variant: str) -> Path:
    """A fresh tiny policy saved as a run checkpoint (weights perturbed away from init)."""
    args = train.build_parser().parse_args(
        [*TINY_TRAIN_ARGV, "--variant", variant, "--out", str(tmp_path / "run")]
    )
    cfg, doc = train._resolve_config(args)
    t = trainer_mod.Trainer(cfg, Path(args.out), doc, quiet=True)
    try:
        torch.manual_seed(3)
        with torch.no_grad():  # sharper logits than at init, so the noise shows in the ratio
            for p in t.policy.parameters():
                p.add_(0.05 * torch.randn_like(p))
        return ckpt.save(tmp_path / f"{variant}.pt", t.payload(0.0))
    finally:
        t.envs.close()
        t.dist.close()


def test_gap_stats_counts_ratios_outside_the_clip():
    log_ratio = torch.log(torch.tensor([1.0, 1.1, 1.25, 0.7]))
    s = dp.gap_stats(log_ratio, 0.2)
    assert s["clip_frac"] == pytest.approx(0.5)  # 1.25 and 0.7
    assert s["abs_log_ratio"] == pytest.approx(float(log_ratio.abs().mean()))
    assert s["approx_kl"] > 0.0
    assert dp.gap_stats(torch.zeros(5), 0.2) == {
        "clip_frac": 0.0,
        "approx_kl": 0.0,
        "abs_log_ratio": 0.0,
    }


def test_scoring_mode_switches_the_mask_and_dropout_separately_and_restores_eval():
    net = nn.Sequential(RandomMask(0.1), nn.Linear(3, 3), nn.Dropout(0.1))
    for mask in (False, True):
        for dropout in (False, True):
            with dp.scoring_mode(net, mask, dropout):
                assert net[0].training is mask
                assert net[2].training is dropout
            assert not any(m.training for m in net.modules())


def test_measure_eval_mode_reproduces_the_collected_log_probs_train_mode_does_not(tmp_path):
    res = dp.measure(_tiny_checkpoint(tmp_path, "crest"), rollouts=1, num_envs=2, draws=2, seed=1)
    assert res["variant"] == "crest" and res["samples"] == 16
    modes = res["modes"]
    assert set(modes) == {name for name, _, _ in dp.MODES}
    assert modes["eval"]["abs_log_ratio"] < 1e-4 and modes["eval"]["clip_frac"] == 0.0
    assert modes["train"]["abs_log_ratio"] > 1e-3
    assert modes["mask only"]["abs_log_ratio"] > 1e-3
    assert res["pathway"]["live_units"] > 0.2 and res["pathway"]["token_spread"] > 0.01
    t = res["targets"]  # a few episodes of an untrained policy: nothing to judge
    assert t["episodes"] >= 0 and 0.0 <= t["success"] <= 1.0 and t["lost"] == []
    lost = {**res, "targets": {"episodes": 416, "success": 0.72, "worst": ("GarbageCan", 0.0)}}
    lost["targets"]["lost"] = ["GarbageCan"]
    row = dp.format_table([lost]).splitlines()[-1]
    assert row.split()[-4:] == ["0.72", "GarbageCan", "0.00", "GarbageCan"]
    assert row.split()[-5] == "416"


def test_a_blinded_copy_has_no_live_units_and_is_a_loadable_checkpoint(tmp_path):
    src = _tiny_checkpoint(tmp_path, "crest")
    dst = dp.blind_copy(src, tmp_path / "crest-blind.pt")
    doc, before = ckpt.load(dst), ckpt.load(src)
    assert "optimizer" not in doc and doc["meta"]["blinded_from"] == str(src)
    changed = sorted(
        k for k in doc["model"] if not torch.equal(doc["model"][k], before["model"][k])
    )
    assert changed == ["head.state_embedding.2.bias", "head.state_embedding.2.weight"]
    res = dp.measure(dst, rollouts=1, num_envs=2, draws=1, seed=1)
    assert res["pathway"]["live_units"] == 0.0 and res["pathway"]["embedding_mean"] == 0.0
    assert dp.measure(src, rollouts=1, num_envs=2, draws=1, seed=1)["pathway"]["live_units"] > 0
    row = next(line for line in dp.format_table([res]).splitlines() if "crest-blind.pt" in line)
    assert row.split()[3] == "0.000"  # checkpoint, variant, step, live units


def test_rollouts_zero_needs_write_blind(capsys):
    with pytest.raises(SystemExit):
        dp.main(["x.pt", "--rollouts", "0"])
    assert "--rollouts 0 measures nothing" in capsys.readouterr().err


def test_pathway_stats_on_known_values():
    tokens = torch.tensor([[[1.0, 2.0]], [[3.0, 2.0]]])  # [N=2, n=1, d=2]
    emb = torch.tensor([[0.0, 0.5, 0.0], [0.0, 0.0, 0.0]])
    s = pathway_stats(tokens, emb)
    assert s["live_units"] == pytest.approx(1 / 3)  # only the middle unit is ever > 0
    # std over observations: sqrt(2) and 0, mean sqrt(2)/2; mean |token| 2
    assert s["token_spread"] == pytest.approx(2**0.5 / 2 / 2)
    assert s["embedding_mean"] == pytest.approx(0.5 / 6)
    with pytest.raises(ValueError, match="at least 2 observations"):
        pathway_stats(tokens[:1], emb[:1])


def test_measure_no_mask_has_no_mask_gap(tmp_path):
    modes = dp.measure(
        _tiny_checkpoint(tmp_path, "no-mask"), rollouts=1, num_envs=2, draws=2, seed=1
    )["modes"]
    assert modes["mask only"]["abs_log_ratio"] < 1e-4
    assert modes["dropout only"]["abs_log_ratio"] > 1e-4


def test_checkpoint_without_train_config_is_refused(tmp_path, capsys):
    bare = tmp_path / "bare.pt"
    doc = ckpt.load(_tiny_checkpoint(tmp_path, "crest"))
    del doc["train_config"]
    ckpt.save(bare, doc)
    with pytest.raises(SystemExit):
        dp.main([str(bare), "--rollouts", "1", "--envs", "2"])
    err = capsys.readouterr().err
    assert "bare.pt" in err and "train_config" in err
