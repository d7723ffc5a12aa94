"""Score any agent on a fixed episode list: the paper's Table 1 row, overall and per scene kind.

    import mjnav
    row = mjnav.evaluate_agent(MyAgent, split="val", episodes=40, render_size=64)
    print(mjnav.episodes.format_result(row))

Episode lists: ``val`` and ``test`` are mjnav's shipped lists (``mjnav.episodes.load``, 250 per
scene kind), ``houses:val`` and ``houses:test`` those of the fixed house sets (5 per house, 1000
each); ``train`` is a fixed, seeded sample from given training scenes (250 per kind spread
over those scenes, the rule of ``mjnav.episodes.generate``). ``episodes=N`` takes the first N of a
list *spread across kinds*: the kinds' sub-lists (in list order) are interleaved round-robin, so
N = 40 gives 10 per kind. Every episode runs at the env's own step limits unless ``max_steps``
says otherwise (docs/spec.md §6).
"""

from __future__ import annotations

import functools
import json
import math
import pickle
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from mjnav.catalog import kind_of, resolve_scenes, stream_kinds
from mjnav.episodes.lists import HOUSE_LISTS, generate, load
from mjnav.episodes.runner import Builder, run_episodes, run_episodes_parallel, spread
from mjnav.fileio import atomic_write

#: Seed of the train-split sample (the shipped val/test lists use mjnav.episodes.SEED).
TRAIN_SAMPLE_SEED = 7


def _as_list(scenes: Sequence[str] | str) -> list[str]:
    return [scenes] if isinstance(scenes, str) else list(scenes)


def episode_list(
    split: str, n: int | None = None, *, train_scenes: Sequence[str] | str | None = None
) -> list[Any]:
    """The fixed episodes of ``split`` (first ``n`` spread across kinds).

    Raises:
        ValueError: unknown split, or ``train`` without ``train_scenes``.
    """
    if isinstance(train_scenes, str) and "," in train_scenes:
        train_scenes = [name.strip() for name in train_scenes.split(",") if name.strip()]
    if split == "train":
        if not train_scenes:
            raise ValueError(
                "split 'train' needs the training scenes (from the checkpoint or --scenes)"
            )
        streams = [s for s in _as_list(train_scenes) if stream_kinds(s) is not None]
        if streams:
            raise ValueError(
                f"the training scenes are a stream of new rooms ({streams[0]!r}): no fixed train "
                "list comes from it; score on val or test, or give --scenes with named rooms "
                "(e.g. kitchen_p1,bedroom_p2)"
            )
        names = resolve_scenes(
            list(train_scenes) if not isinstance(train_scenes, str) else train_scenes
        )
        kinds = {kind_of(s) for s in names}
        per_kind = 250 if n is None else max(1, math.ceil(n / len(kinds)))
        sample = generate(
            "train", per_kind=min(per_kind, 250), seed=TRAIN_SAMPLE_SEED, scenes=names
        )
        return spread(sample, n)
    if split in HOUSE_LISTS:
        return spread(load(split), n)  # index-major: the first n visit n different houses
    if split not in ("val", "test"):
        raise ValueError(
            f"unknown split {split!r}; valid: train, val, test, {', '.join(HOUSE_LISTS)}"
        )
    try:
        eps = load(split)
    except FileNotFoundError:
        per_kind = 250 if n is None else math.ceil(n / 4)
        print(
            f"warning: no shipped {split} episode list; generating {per_kind} per kind",
            file=sys.stderr,
        )
        eps = generate(split, per_kind=per_kind)
    return spread(eps, n)


def make_scoring_env(
    observations: Sequence[str], render_size: int, max_steps: int | None, scenes: Any = "all"
) -> gym.Env:
    """An env for replaying fixed episodes (their optimal lengths come from the list)."""
    from mjnav import ENV_ID  # registers the env

    return gym.make(
        ENV_ID,
        scenes=scenes,
        observations=tuple(observations),
        render_size=render_size,
        step_limit=max_steps,
        compute_optimal_length=False,
        disable_env_checker=True,
    )


def score(
    env: gym.Env,
    agent: Any,
    episodes: Sequence[Any],
    *,
    name: str,
    split: str,
    max_steps: int | None = None,
    progress_bar: bool = False,
) -> dict[str, Any]:
    """Run ``agent`` over ``episodes`` in ``env``: the summary with its records.

    Returns:
        ``mjnav.metrics.summarize_by_kind`` of the records, plus ``split``, ``name``,
        ``max_steps`` and ``records``.
    """
    return _scored(
        lambda progress: run_episodes(env, agent, episodes, progress=progress),
        len(episodes),
        name=name,
        split=split,
        max_steps=max_steps,
        progress_bar=progress_bar,
    )


def score_in_workers(
    build: Builder,
    episodes: Sequence[Any],
    *,
    workers: int,
    name: str,
    split: str,
    max_steps: int | None = None,
    progress_bar: bool = False,
) -> dict[str, Any]:
    """``score`` with the episodes split by scene across ``workers`` processes, each replaying
    its share with the env and agent that ``build`` makes there (``run_episodes_parallel``: the
    same records for an agent whose actions depend on its episode alone)."""
    return _scored(
        lambda progress: run_episodes_parallel(build, episodes, workers, progress=progress),
        len(episodes),
        name=name,
        split=split,
        max_steps=max_steps,
        progress_bar=progress_bar,
    )


def _scored(
    run: Any, n: int, *, name: str, split: str, max_steps: int | None, progress_bar: bool
) -> dict[str, Any]:
    """The summary of the records that ``run(progress)`` returns, with a bar over ``n``."""
    from mjnav.metrics import summarize_by_kind

    bar = ProgressBar(n, f"eval {split}") if progress_bar else None
    try:
        records = run(bar)
    finally:
        if bar is not None:
            bar.close()
    return {
        **summarize_by_kind(records),
        "split": split,
        "name": name,
        "max_steps": max_steps,
        "records": records,
    }


def check_picklable(build: Builder, what: Any) -> None:
    """Refuse, before any process starts, a ``build`` that cannot be sent to a worker.

    Raises:
        ValueError: it does not pickle (a lambda, a local class, an open handle...).
    """
    try:
        pickle.dumps(build)
    except Exception as err:
        raise ValueError(
            f"workers > 1 sends the agent to each worker process, and {what!r} does not pickle "
            f"({type(err).__name__}: {err}); give a spec ('random', 'oracle', 'checkpoint:PATH', "
            "'PKG.MODULE:NAME'), a module-level factory or class, or workers=1"
        ) from None


def evaluate_agent(
    agent: Any,
    *,
    split: str = "val",
    episodes: int | None = None,
    scenes: Sequence[str] | str | None = None,
    observations: Sequence[str] = ("rgb", "target"),
    render_size: int = 224,
    max_steps: int | None = None,
    name: str | None = None,
    seed: int = 0,
    agent_kwargs: dict[str, Any] | None = None,
    progress_bar: bool = False,
    workers: int = 1,
) -> dict[str, Any]:
    """Score any agent on a fixed episode list, with the env's limits: the Table 1 row.

    Args:
        agent: An object with ``act(obs, info)`` (and optionally ``reset()``), a callable
            ``factory(env, **agent_kwargs)`` that returns one (a class taking the env is one),
            or an agent spec string (``random``, ``oracle``, ``checkpoint:PATH``,
            ``PKG.MODULE:NAME``: ``mjnav.episodes.registry``). A checkpoint is scored in the
            env it was trained for (its render size and perception; ``observations`` and
            ``render_size`` do not apply).
        split: ``train``, ``val``, ``test``, ``houses:val`` or ``houses:test``.
        episodes: First N episodes of the list, spread across kinds (None: all 1000).
        scenes: Training scenes for ``split="train"``.
        observations: The env's observation keys (what the agent reads).
        render_size: Image side in pixels.
        max_steps: Step limit per episode (None: the env's own, 100 / 200 in living rooms).
        name: Row name (default: the spec, or the agent's class name).
        seed: Seed of the random agent.
        agent_kwargs: Keyword arguments for a factory or a ``PKG.MODULE:NAME`` spec.
        progress_bar: A tqdm bar on stderr.
        workers: Processes that replay the list, split by scene, each with its own env and
            agent (``run_episodes_parallel``): a greedy or deterministic agent scores exactly as
            with 1; the random agent and a sampled checkpoint draw per process. The agent
            must pickle for more than 1 (a spec, a module-level factory or class).

    Returns:
        SR, SPL, the L>=5 SR and SPL, DTS and N overall, ``per_kind`` (the same per scene
        kind), ``split``, ``name``, ``max_steps`` and one record per episode.

    Raises:
        ValueError: a bad split, scenes, agent or ``workers``, or an agent that does not
            pickle with ``workers > 1``.
    """
    import importlib

    if isinstance(agent, str) and agent.startswith("checkpoint:"):
        # A CResT checkpoint brings its own env (render size, perception): its evaluation does.
        crest = importlib.import_module("agents.crest.evaluate")
        return crest.evaluate(
            "checkpoint",
            split=split,
            checkpoint=agent.split(":", 1)[1],
            episodes=episodes,
            scenes=scenes,
            max_steps=max_steps,
            seed=seed,
            name=name,
            progress_bar=progress_bar,
            workers=workers,
        )
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    eps = episode_list(split, episodes, train_scenes=scenes)
    build = functools.partial(
        _build_actor, agent, tuple(observations), render_size, max_steps, seed, agent_kwargs
    )
    name = name or (agent if isinstance(agent, str) else None)
    name = name or getattr(agent, "__name__", None)
    if workers > 1:
        check_picklable(build, agent)
        return score_in_workers(
            build,
            eps,
            workers=workers,
            name=name or type(agent).__name__,
            split=split,
            max_steps=max_steps,
            progress_bar=progress_bar,
        )
    env, actor = build()
    try:
        name = name or type(actor).__name__
        return score(
            env, actor, eps, name=name, split=split, max_steps=max_steps, progress_bar=progress_bar
        )
    finally:
        env.close()


def _build_actor(
    agent: Any,
    observations: tuple[str, ...],
    render_size: int,
    max_steps: int | None,
    seed: int,
    agent_kwargs: dict[str, Any] | None,
) -> tuple[gym.Env, Any]:
    """The scoring env and what acts in it (``evaluate_agent``'s builder, in each worker)."""
    env = make_scoring_env(observations, render_size, max_steps)
    try:
        return env, _actor(agent, env, seed, agent_kwargs)
    except BaseException:
        env.close()
        raise


def _actor(agent: Any, env: gym.Env, seed: int, agent_kwargs: dict[str, Any] | None) -> Any:
    """What acts for ``evaluate_agent``'s ``agent``: a spec made, an object as it is, a factory
    called with the env.

    Raises:
        ValueError: none of those, ``agent_kwargs`` for an object, a factory without ``act``.
    """
    from mjnav.episodes.registry import check_factory, make_agent

    if isinstance(agent, str):
        return make_agent(agent, env, seed=seed, kwargs=agent_kwargs)
    if callable(getattr(agent, "act", None)) and not isinstance(agent, type):
        if agent_kwargs:
            raise ValueError("agent_kwargs is for a factory or a spec, not an agent object")
        return agent
    if callable(agent):  # a factory, or a class taking the env
        check_factory(agent, getattr(agent, "__name__", repr(agent)), env, agent_kwargs)
        actor = agent(env, **(agent_kwargs or {}))
        if not callable(getattr(actor, "act", None)):
            raise ValueError(f"the agent factory returned a {type(actor).__name__} without act")
        return actor
    raise ValueError(
        f"agent must have act(obs, info), be a factory or a spec, got {type(agent).__name__}"
    )


def evaluate_reference(
    kind: str,
    *,
    split: str,
    episodes: int | None = None,
    scenes: Sequence[str] | str | None = None,
    max_steps: int | None = None,
    size: int | None = None,
    seed: int = 0,
    name: str | None = None,
    progress_bar: bool = False,
    workers: int = 1,
) -> dict[str, Any]:
    """The random or oracle agent's row, in the layout of a checkpoint's (``mjnav eval``).

    They need no image: the env renders only ``target`` (``size`` only sizes the camera).
    ``workers`` as in ``evaluate_agent`` (the oracle's row is the same for any number; the
    random agent's draws are per process).

    Raises:
        ValueError: ``kind`` is not ``random`` or ``oracle``, or a bad split or scenes.
    """
    if kind not in ("random", "oracle"):
        raise ValueError(f"a reference agent is random or oracle, not {kind!r}")
    result = evaluate_agent(
        kind,
        split=split,
        episodes=episodes,
        scenes=scenes,
        observations=("target",),
        render_size=size or 64,
        max_steps=max_steps,
        name=name,
        seed=seed,
        progress_bar=progress_bar,
        workers=workers,
    )
    return {
        **result,
        "agent": kind,
        "greedy": True,
        "checkpoint": None,
        "checkpoint_sha256": None,
        "step": None,
    }


class ProgressBar:
    """tqdm over episodes with the running success count (a no-op without tqdm)."""

    def __init__(self, total: int, desc: str):
        try:
            from tqdm import tqdm
        except ImportError:
            self._bar = None
        else:
            self._bar = tqdm(total=total, unit="ep", desc=desc, file=sys.stderr)
        self._successes = 0

    def __call__(self, record: dict[str, Any]) -> None:
        self._successes += bool(record["success"])
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix(success=f"{self._successes}/{self._bar.n}", refresh=False)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def format_result(result: dict[str, Any]) -> str:
    """The result as the paper's Table 1 layout, overall and per scene kind."""
    from mjnav.metrics import format_table

    rows = {result["name"]: result}
    rows.update({f"  {k}": v for k, v in result["per_kind"].items()})
    return format_table(rows, title=f"split {result['split']}, {len(result['records'])} episodes")


def write_json(result: dict[str, Any], path: str | Path, *, compact: bool = False) -> None:
    """Write ``result`` atomically as strict JSON (NaN, e.g. an empty L>=5 SPL, as null).

    ``compact`` writes one line without spaces (a 1000-episode result: 186 kB instead of 232 kB):
    the form in which the rows under docs/results/ are committed, so that they diff as one line.
    """
    layout: dict[str, Any] = {"separators": (",", ":")} if compact else {"indent": 1}
    with atomic_write(path) as f:
        f.write(json.dumps(finite(result), default=str, **layout) + "\n")


def finite(v: Any) -> Any:
    """NaN (e.g. SPL of an empty L>=5 subset) as None: strict JSON has no NaN."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [finite(x) for x in v]
    return v
