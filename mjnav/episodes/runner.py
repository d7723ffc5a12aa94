"""The one loop that runs an agent through an episode, and its batch form over an episode list."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypedDict

import gymnasium as gym

from mjnav.catalog import kind_of


class Agent(Protocol):
    """What the runner needs of an agent (``reset`` is optional)."""

    def act(self, obs: Any, info: dict[str, Any]) -> Any:
        """The next action."""
        ...


#: The outcome of one episode: what ``mjnav.metrics.summarize`` reads, plus ``return`` (the sum of
#: the rewards). ``run_episodes`` puts ``episode_id`` first and takes ``optimal_length`` from the
#: episode list. (Functional form: ``return`` is a keyword.)
EpisodeRecord = TypedDict(
    "EpisodeRecord",
    {
        "scene": str,
        "target": str,
        "success": bool,
        "episode_length": int,
        "optimal_length": int,
        "distance_to_success": float,
        "return": float,
    },
)

#: ``on_reset(obs, info)``: called once after ``env.reset``.
ResetCallback = Callable[[Any, dict[str, Any]], None]
#: ``on_step(obs, action, reward, terminated, truncated, info)``: after every ``env.step``, with
#: the action taken and what the step returned.
StepCallback = Callable[[Any, Any, float, bool, bool, dict[str, Any]], None]


def run_episode(
    env: gym.Env,
    agent: Agent,
    *,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    max_steps: int | None = None,
    on_reset: ResetCallback | None = None,
    on_step: StepCallback | None = None,
) -> EpisodeRecord:
    """Run `agent` (``reset()`` if it has one, then ``act(obs, info)``) through one episode.

    Args:
        env: An ``mjnav.ENV_ID`` env (wrappers are fine).
        agent: The agent.
        seed: Passed to ``env.reset``.
        options: Passed to ``env.reset`` (e.g. ``Episode.reset_options()``).
        max_steps: Stop after this many steps even if the episode has not ended.
        on_reset: Called with the first observation and info.
        on_step: Called after every step (see ``StepCallback``).

    Returns:
        An ``EpisodeRecord``; success is ``info["success"]`` of the last step.
    """
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(agent, "reset"):
        agent.reset()
    if on_reset is not None:
        on_reset(obs, info)
    optimal = int(info["optimal_length"])
    total = 0.0
    steps = 0
    while max_steps is None or steps < max_steps:
        action = agent.act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        if on_step is not None:
            on_step(obs, action, reward, terminated, truncated, info)
        if terminated or truncated:
            break
    return {
        "scene": info["scene"],
        "target": info["target_name"],
        "success": bool(info["success"]),
        "episode_length": int(info["episode_length"]),
        "optimal_length": optimal,
        "distance_to_success": float(info["distance_to_success"]),
        "return": total,
    }


def run_episodes(
    env: gym.Env,
    agent: Agent,
    episodes: Sequence[Any],
    *,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Replay ``episodes`` (``mjnav.episodes.Episode``) with ``agent``; one record each.

    Episodes run grouped by scene (each scene compiles once); records keep the list's order and
    carry the list's ``episode_id`` and ``optimal_length``.
    """
    order = sorted(range(len(episodes)), key=lambda i: episodes[i].scene)
    records: list[dict[str, Any] | None] = [None] * len(episodes)
    for i in order:
        ep = episodes[i]
        rec = run_episode(env, agent, options=ep.reset_options())
        rec = {"episode_id": ep.episode_id, **rec, "optimal_length": int(ep.optimal_length)}
        records[i] = rec
        if progress is not None:
            progress(rec)
    return [r for r in records if r is not None]


def spread(episodes: Sequence[Any], n: int | None) -> list[Any]:
    """The first ``n`` episodes, interleaving the kinds' sub-lists round-robin (all if None)."""
    if n is None or n >= len(episodes):
        return list(episodes)
    groups: dict[str, list[Any]] = {}
    for e in episodes:
        groups.setdefault(kind_of(e.scene), []).append(e)
    out: list[Any] = []
    i = 0
    while len(out) < n:
        for g in groups.values():
            if i < len(g) and len(out) < n:
                out.append(g[i])
        i += 1
    return out
