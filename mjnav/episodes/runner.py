"""The one loop that runs an agent through an episode, and its batch forms over an episode list:
in this process (``run_episodes``), or split by scene across processes
(``run_episodes_parallel``)."""

from __future__ import annotations

import multiprocessing
import pickle
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait
from typing import Any, Protocol, TypedDict

import gymnasium as gym

from mjnav.catalog import kind_of
from mjnav.rules import DEFAULT_MAX_STEPS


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
        rec = replay(env, agent, episodes[i])
        records[i] = rec
        if progress is not None:
            progress(rec)
    return [r for r in records if r is not None]


def replay(env: gym.Env, agent: Agent, episode: Any) -> dict[str, Any]:
    """One episode of a list replayed: its record, with the list's ``episode_id`` first and the
    list's ``optimal_length`` (the env does not compute it when scoring)."""
    rec = run_episode(env, agent, options=episode.reset_options())
    return {"episode_id": episode.episode_id, **rec, "optimal_length": int(episode.optimal_length)}


#: ``build()``: a fresh env and the agent that acts in it, made in the process that replays.
Builder = Callable[[], tuple[gym.Env, Agent]]


class EvalWorkerError(RuntimeError):
    """A process of ``run_episodes_parallel`` died without an exception to pass on (killed, out
    of memory, a crash in native code)."""


def scene_shares(episodes: Sequence[Any], workers: int) -> list[list[int]]:
    """Indices of ``episodes`` for each of ``workers`` processes, whole scenes to a share (a scene
    compiles once in the process that plays it), balanced by what an episode can cost: its
    kind's step limit (a living room's 200 steps weigh twice a kitchen's 100). The heaviest
    scenes go first, each to the lightest share so far (ties: the lower share; scenes in name
    order), so the split depends on the list and ``workers`` only. Empty shares are dropped."""
    by_scene: dict[str, list[int]] = {}
    for i, ep in enumerate(episodes):
        by_scene.setdefault(ep.scene, []).append(i)
    weight = {
        scene: len(ids) * DEFAULT_MAX_STEPS.get(kind_of(scene), 100)
        for scene, ids in by_scene.items()
    }
    shares: list[list[int]] = [[] for _ in range(workers)]
    load = [0] * workers
    for scene in sorted(by_scene, key=lambda s: (-weight[s], s)):
        lightest = min(range(workers), key=lambda w: (load[w], w))
        shares[lightest].extend(by_scene[scene])
        load[lightest] += weight[scene]
    return [sorted(share) for share in shares if share]


def run_episodes_parallel(
    build: Builder,
    episodes: Sequence[Any],
    workers: int,
    *,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """``run_episodes`` over ``workers`` processes, each with its own env and agent from
    ``build`` (``scene_shares`` splits the list by scene). The records are the ones
    ``run_episodes`` gives, in the list's order: identical for an agent whose actions depend on
    its episode alone (a greedy checkpoint, the oracle); an agent that draws from one random
    stream across episodes (the random agent, a sampled checkpoint) draws per process, so its
    records depend on ``workers``.

    Processes start with ``spawn`` (no GL context or torch thread pool is inherited), so
    ``build`` must pickle (a module-level function or a ``functools.partial`` of one), and a
    script that calls this needs Python's usual ``if __name__ == "__main__":`` guard. They are
    not daemons, so an agent may start processes of its own. ``workers=1`` runs in this
    process.

    Raises:
        ValueError: ``workers < 1``.
        EvalWorkerError: a process died without an exception (its exit code named). An
            exception in a process is raised here again (its traceback in the message when it
            does not pickle); the other processes are stopped either way, and on Ctrl-C.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    shares = scene_shares(episodes, workers)
    if len(shares) <= 1:
        env, agent = build()
        try:
            return run_episodes(env, agent, episodes, progress=progress)
        finally:
            env.close()
    ctx = multiprocessing.get_context("spawn")
    # One pipe per process, not one shared queue: a process killed in the middle of a message
    # (out of memory) leaves a torn message in its own pipe only, read here as its end of file,
    # where a shared queue's reader would wait for the rest of it for ever.
    pipes = [ctx.Pipe(duplex=False) for _ in shares]
    procs = [
        ctx.Process(
            target=_replay_share,
            args=(build, w, [(i, episodes[i]) for i in share], pipes[w][1]),
            name=f"mjnav-eval-{w}",
        )
        for w, share in enumerate(shares)
    ]
    records: list[dict[str, Any] | None] = [None] * len(episodes)
    done_by = [0] * len(procs)
    running = set(range(len(procs)))

    def died(w: int) -> EvalWorkerError:
        procs[w].join(timeout=5.0)
        code = procs[w].exitcode
        return EvalWorkerError(
            f"eval worker {w} (pid {procs[w].pid}) died with exit code {code} after "
            f"{done_by[w]} of its {len(shares[w])} episodes"
            + (" (killed by a signal: out of memory?)" if (code or 0) < 0 else "")
        )

    try:
        for w, p in enumerate(procs):
            p.start()
            pipes[w][1].close()  # the child's end: its exit is then this end's end of file
        while running:
            readers = {pipes[w][0]: w for w in running}
            for conn in wait(list(readers), timeout=0.5):
                w = readers[conn]
                try:
                    kind, payload = conn.recv()
                except (EOFError, OSError):  # exited (or killed) without saying "done"
                    raise died(w) from None
                if kind == "record":
                    i, rec = payload
                    records[i] = rec
                    done_by[w] += 1
                    if progress is not None:
                        progress(rec)
                elif kind == "done":
                    running.discard(w)
                else:  # "error": the exception, or its traceback when it does not pickle
                    if isinstance(payload, BaseException):
                        raise payload
                    raise EvalWorkerError(f"eval worker {w} failed:\n{payload}")
    finally:
        started = [p for p in procs if p.pid is not None]
        for p in started:
            if p.is_alive():
                p.terminate()
        for p in started:
            p.join(timeout=10)
            if p.is_alive():  # deaf to SIGTERM (stuck in native code)
                p.kill()
                p.join()
        for reader, writer in pipes:
            reader.close()
            writer.close()
    return [r for r in records if r is not None]


def _replay_share(build: Builder, w: int, share: list[tuple[int, Any]], outbox: Any) -> None:
    """A process of ``run_episodes_parallel``: replay ``share`` (grouped by scene), one message
    per record, then "done"; an exception is sent instead (pickled when it pickles)."""
    try:
        env, agent = build()
        try:
            for i, ep in sorted(share, key=lambda item: item[1].scene):
                outbox.send(("record", (i, replay(env, agent, ep))))
        finally:
            env.close()
        outbox.send(("done", None))
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group; the parent reports it
        pass
    except BaseException as err:  # everything goes to the parent
        where = traceback.format_exc()
        err.add_note(f"(in eval worker {w}; its traceback:)\n{where}")
        try:
            pickle.dumps(err)
            payload: Any = err
        except Exception:  # an exception that does not pickle: its text
            payload = where
        outbox.send(("error", payload))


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
