"""A fingerprint of mjnav's behaviour, for refactors that must change nothing (issue 30).

Run it before and after a change and compare the two files::

    MUJOCO_GL=egl python tests/proofs/behaviour_fingerprint.py --out /tmp/before.json
    ...change...
    MUJOCO_GL=egl python tests/proofs/behaviour_fingerprint.py --out /tmp/after.json
    python tests/proofs/behaviour_fingerprint.py --compare /tmp/before.json /tmp/after.json

What it hashes: the MJCF of all 120 catalogue scenes; the step-by-step traces (action, pose,
reward, flags, every scalar of ``info``, the rgb frame) of the oracle and of the random agent on
val and test episodes; the parameters and log of a seeded tiny training run; and the eval rows
of the shipped checkpoints. Not collected by pytest (no ``test_`` prefix): it takes minutes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "helpers"))


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def scenes() -> dict[str, str]:
    from mjnav import catalog
    from mjnav.scenes import build

    return {name: _sha(build(name).to_xml().encode()) for name in catalog.scene_names()}


def _scalar(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return _sha(np.ascontiguousarray(v).tobytes())
    if isinstance(v, float):
        return round(v, 9)
    return v


def traces(episodes_per_split: int = 8) -> dict[str, str]:
    """Per agent and split: the hash of every step of ``episodes_per_split`` episodes."""
    from mjnav.episodes import scoring
    from mjnav.episodes.oracle import RandomAgent, ShortestPathAgent
    from mjnav.episodes.runner import run_episode

    out = {}
    for split in ("val", "test"):
        eps = scoring.episode_list(split, episodes_per_split)
        env = scoring.make_scoring_env(("rgb", "target", "detections"), 64, None)
        for name in ("oracle", "random"):
            h = hashlib.sha256()
            for i, ep in enumerate(eps):
                agent = ShortestPathAgent(env) if name == "oracle" else RandomAgent(seed=i)

                def on_step(obs, a, r, term, trunc, info, h=h) -> None:
                    row = {
                        "a": int(a),
                        "r": float(r),
                        "term": bool(term),
                        "trunc": bool(trunc),
                        "info": {k: _scalar(v) for k, v in sorted(info.items())},
                        "rgb": _sha(obs["rgb"].tobytes()),
                        "det": _sha(np.asarray(obs["detections"]).tobytes()),
                    }
                    h.update(json.dumps(row, sort_keys=True, default=str).encode())

                run_episode(env, agent, options=ep.reset_options(), on_step=on_step)
            out[f"{name}/{split}"] = h.hexdigest()[:16]
        env.close()
    return out


def tiny_training() -> dict[str, str]:
    """A seeded tiny training run: the hash of its final parameters and of its numeric log."""
    import torch
    from crest_helpers import TINY_TRAIN_ARGV

    from agents.crest import train

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        argv = [*TINY_TRAIN_ARGV, "--out", str(out), "--total-steps", "48", "--seed", "7"]
        assert train.main(argv) == 0
        doc = torch.load(out / "last.pt", map_location="cpu", weights_only=False)
        h = hashlib.sha256()
        state = doc["model"]
        for k in sorted(state):
            h.update(k.encode())
            h.update(state[k].detach().cpu().numpy().tobytes())
        rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
        keep = ("step", "episodes", "success", "reward", "policy_loss", "value_loss", "entropy")
        log = [{k: r.get(k) for k in keep} for r in rows]
        return {"params": h.hexdigest()[:16], "log": _sha(json.dumps(log).encode())}


def eval_rows(episodes: int = 40) -> dict[str, Any]:
    """The shipped checkpoints' ``mjnav eval`` rows on the first ``episodes`` val episodes."""
    from mjnav.commands import evaluate

    out = {}
    for ckpt in ("models/checkpoints/crest.pt", "models/checkpoints/crest_1m.pt"):
        with tempfile.TemporaryDirectory() as tmp:
            js = Path(tmp) / "row.json"
            argv = ["--checkpoint", str(ROOT / ckpt), "--split", "val", "--quiet"]
            argv += ["--episodes", str(episodes), "--json", str(js)]
            assert evaluate.main(argv) == 0
            res = json.loads(js.read_text())
        recs = res.pop("records", [])
        out[ckpt] = {
            "summary": _sha(json.dumps(res, sort_keys=True, default=str).encode()),
            "records": _sha(json.dumps(recs, sort_keys=True, default=str).encode()),
            "sr": res.get("success"),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="write the fingerprint here")
    p.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    p.add_argument("--only", nargs="*", default=["scenes", "traces", "training", "eval"])
    p.add_argument(
        "--slow-encoder",
        action="store_true",
        help="run torch's TransformerEncoderLayer without its fused inference kernel (the same "
        "arithmetic as a hand-written post-norm layer): isolates what the fused kernel changes",
    )
    args = p.parse_args(argv)
    if args.slow_encoder:
        from torch import nn

        def slow(self, src, src_mask=None, src_key_padding_mask=None, is_causal=False):
            x = self.norm1(src + self._sa_block(src, src_mask, src_key_padding_mask, is_causal))
            return self.norm2(x + self._ff_block(x))

        nn.TransformerEncoderLayer.forward = slow
    if args.compare:
        a, b = (json.loads(Path(f).read_text()) for f in args.compare)
        diff = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
        for k in diff:
            print(f"DIFFERS {k}:\n  before {a.get(k)}\n  after  {b.get(k)}")
        print("identical" if not diff else f"{len(diff)} part(s) differ")
        return 1 if diff else 0
    parts = {"scenes": scenes, "traces": traces, "training": tiny_training, "eval": eval_rows}
    doc = {}
    for name in args.only:
        doc[name] = parts[name]()
        print(name, "done", flush=True)
    Path(args.out).write_text(json.dumps(doc, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
