"""agents.crest.rl.monitors in a training run: the visual pathway's health and a blind policy,
lost targets in the training and the greedy val episodes."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from crest_helpers import TINY_TRAIN_ARGV, cut_state_embedding  # noqa: E402

from agents.crest import train  # noqa: E402
from agents.crest.rl import monitors, trainer  # noqa: E402
from mjnav.episodes.scoring import episode_list  # noqa: E402

TINY = TINY_TRAIN_ARGV


def test_val_evals_log_the_visual_pathway_and_a_blind_policy_is_warned_about(tmp_path, capsys):
    """Each val eval adds ``live_units``/``token_spread`` to metrics.jsonl (not log.csv, whose
    columns a resumed run keeps); a policy whose state embedding is dead gets one warning."""
    argv = [*TINY, "--variant", "crest", "--out", str(tmp_path / "run"), "--eval-every", "1"]
    argv += ["--total-steps", "32", "--eval-episodes", "2", "--eval-max-steps", "5"]
    args = train.build_parser().parse_args(argv)
    cfg, doc = train._resolve_config(args)
    t = trainer.Trainer(cfg, tmp_path / "run", doc, quiet=True)
    assert t.run() == 0
    rows = [json.loads(line) for line in (tmp_path / "run" / "metrics.jsonl").open()]
    evals = [r for r in rows if "val_success" in r and "live_units" in r]
    assert len(evals) == 2 and all(0.0 < r["live_units"] <= 1.0 for r in evals)
    assert "live_units" not in (tmp_path / "run" / "log.csv").read_text()
    assert "blind" not in capsys.readouterr().err

    blind = trainer.Trainer(cfg, tmp_path / "blind", None, quiet=True)
    assert cut_state_embedding(blind.policy)
    assert blind.run() == 0
    rows = [json.loads(line) for line in (tmp_path / "blind" / "metrics.jsonl").open()]
    assert [r["live_units"] for r in rows if "live_units" in r] == [0.0, 0.0]
    assert capsys.readouterr().err.count("the policy is blind") == 1


def test_lost_targets_names_a_category_that_never_succeeds_once_the_policy_works():
    from collections import deque

    from mjnav.catalog import CATEGORIES

    garbage, sink = CATEGORIES.index("GarbageCan"), CATEGORIES.index("Sink")
    windows = {garbage: deque([0.0] * 30), sink: deque([1.0, 0.0] * 20)}
    assert monitors.lost_targets(windows, overall=0.7) == ["GarbageCan"]
    assert monitors.lost_targets(windows, overall=0.2) == []  # not learnt yet: zeros say nothing
    windows[garbage] = deque([0.0] * 29)  # too few of its episodes to judge
    assert monitors.lost_targets(windows, overall=0.7) == []
    windows[garbage] = deque([0.0] * 29 + [1.0])  # one success in the window: not lost
    assert monitors.lost_targets(windows, overall=0.7) == []


def test_training_keeps_each_targets_episodes_and_warns_once_about_a_lost_target(tmp_path, capsys):
    from mjnav.catalog import CATEGORIES, TARGETS_BY_KIND

    args = train.build_parser().parse_args(
        [*TINY, "--out", str(tmp_path / "r"), "--total-steps", "64"]
    )
    cfg, doc = train._resolve_config(args)
    t = trainer.Trainer(cfg, tmp_path / "r", doc, quiet=True)

    class Spy:
        """The run's vector env, noting the target of each episode that ends (read before the
        step, which writes the next episode's observations into the same buffers)."""

        def __init__(self, envs):
            self.envs, self.ended = envs, Counter()

        def reset(self, *a, **k):
            self.obs, info = self.envs.reset(*a, **k)
            return self.obs, info

        def step(self, actions):
            before = np.array(self.obs["target"]).reshape(len(actions))
            out = self.envs.step(actions)
            self.obs = out[0]
            for i in np.flatnonzero(np.logical_or(out[2], out[3])):
                if not out[4]["restarted"][i]:
                    self.ended[CATEGORIES[int(before[i])]] += 1
            return out

        def __getattr__(self, name):
            return getattr(self.envs, name)

    t.envs = spy = Spy(t.envs)
    assert t.run() == 0
    kept = {CATEGORIES[k]: len(w) for k, w in t.targets.training.items()}
    assert sum(kept.values()) == t.episodes > 0
    assert kept == dict(spy.ended)  # every finished episode, under its own target
    allowed = {c for kind in TARGETS_BY_KIND for c in TARGETS_BY_KIND[kind]}
    assert set(kept) <= allowed

    garbage = CATEGORIES.index("GarbageCan")
    t.targets.training.clear()
    t.targets.training[garbage].extend([0.0] * 40)
    t.targets.training[CATEGORIES.index("Sink")].extend([1.0] * 40)
    t.targets.val.clear()  # the run's own evals: none here (no --eval-every)
    assert t.targets.health(t.step, overall=0.6, val_success=0.7) == {"target_success_min": 0.0}
    assert t.targets.health(t.step, overall=0.6, val_success=0.7) == {"target_success_min": 0.0}
    err = capsys.readouterr().err
    assert err.count("training episodes with target GarbageCan") == 1
    assert "does not find this target" in err and "greedy val" not in err

    # The greedy val episodes (unseen scenes) are watched on their own.
    t.targets.training[garbage].append(1.0)
    t.targets.val[garbage].extend([1.0] * 5 + [0.0] * 15)  # the last 15 are kept
    t.targets.val[CATEGORIES.index("Sink")].extend([1.0] * 9)  # too few to judge
    assert t.targets.health(t.step, overall=0.6, val_success=0.6)["val_target_success_min"] == 0.0
    err = capsys.readouterr().err
    assert err.count("greedy val episodes with target GarbageCan") == 1
    assert "training episodes" not in err
    # Found again, then lost again: warned again.
    t.targets.training[garbage].clear()
    t.targets.training[garbage].extend([0.0] * 30)
    t.targets.health(t.step, overall=0.6, val_success=0.6)
    assert capsys.readouterr().err.count("training episodes with target GarbageCan") == 1


def test_val_evals_fill_the_greedy_window_of_each_target(tmp_path):
    from mjnav.catalog import CATEGORIES

    argv = [*TINY, "--out", str(tmp_path / "r"), "--eval-every", "1", "--total-steps", "32"]
    argv += ["--eval-episodes", "40", "--eval-max-steps", "2"]
    cfg, doc = train._resolve_config(train.build_parser().parse_args(argv))
    t = trainer.Trainer(cfg, tmp_path / "r", doc, quiet=True)
    assert t.run() == 0
    episodes = episode_list("val", 40)  # the categories of 3+ episodes in the list
    kept = {c for c in {e.target for e in episodes} if sum(e.target == c for e in episodes) >= 3}
    assert kept and len(kept) < len({e.target for e in episodes})
    n = {c: 2 * sum(e.target == c for e in episodes) for c in kept}  # two evals
    want = {c: min(k, monitors.VAL_TARGET_WINDOW) for c, k in n.items()}
    got = {CATEGORIES[k]: len(w) for k, w in t.targets.val.items() if w}
    assert got == want
