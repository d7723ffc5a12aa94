"""A vector env of worker processes, each stepping several envs in turn, with observations in
shared memory: the trainer's fast path on a few cores (``make_vec_env`` builds it for a run)."""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing as mp
import signal
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np


class WorkerDiedError(RuntimeError):
    """An env worker process died (killed, crashed in the renderer) or raised.

    Attributes:
        worker: Index of the worker.
        envs: The env indices it stepped.
        reason: Exit code, signal or the worker's traceback.
    """

    def __init__(self, worker: int, envs: range, reason: str) -> None:
        self.worker, self.envs, self.reason = worker, envs, reason
        super().__init__(f"env worker {worker} (envs {envs.start}-{envs.stop - 1}) died: {reason}")


class EnvGroup:
    """Several envs stepped in turn, with same-step autoreset; observations are written into
    preallocated arrays ``obs[key][i]`` (shared memory in a worker, plain arrays in-process)."""

    def __init__(self, envs: list[gym.Env], obs: dict[str, np.ndarray]) -> None:
        self.envs, self.obs = envs, obs
        n = len(envs)
        self.reward = np.zeros(n, np.float64)
        self.terminated = np.zeros(n, bool)
        self.truncated = np.zeros(n, bool)
        self.success = np.zeros(n, bool)

    def _write(self, i: int, ob: dict[str, Any]) -> None:
        for k, buf in self.obs.items():
            buf[i] = ob[k]

    def reset(self, seeds: Sequence[int | None]) -> None:
        for i, (env, seed) in enumerate(zip(self.envs, seeds, strict=True)):
            self._write(i, env.reset(seed=seed)[0])

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, ...]:
        """Step every env; an env whose episode ended is reset in the same step (its reset
        observation is written; ``success`` is the ended episode's)."""
        for i, env in enumerate(self.envs):
            ob, reward, term, trunc, info = env.step(int(actions[i]))
            self.reward[i], self.terminated[i], self.truncated[i] = reward, term, trunc
            self.success[i] = bool(info.get("success", False))
            if term or trunc:
                ob = env.reset()[0]
            self._write(i, ob)
        return self.reward, self.terminated, self.truncated, self.success

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def cache_stats(self) -> dict[str, float]:
        """Hits, misses and MB of the pose caches of these envs' detectors (each counted once)."""
        caches = {id(c): c for e in self.envs if (c := getattr(e, "cache", None)) is not None}
        return {
            "hits": float(sum(c.hits for c in caches.values())),
            "misses": float(sum(c.misses for c in caches.values())),
            "mb": sum(c.nbytes for c in caches.values()) / 2**20,
        }


def _worker(
    conn: Any,
    env_fn: Any,
    n: int,
    buffers: dict[str, Any],
    layout: dict[str, Any],
    first: int = 0,
) -> None:
    """A worker process: envs ``first .. first + n - 1``, observations into ``buffers``."""
    obs = {
        k: np.frombuffer(buffers[k], dtype=dt).reshape(shape) for k, (shape, dt) in layout.items()
    }
    group = None
    try:
        group = EnvGroup([env_fn(index=first + j) for j in range(n)], obs)
        conn.send(("ok", None))
        while True:
            cmd, arg = conn.recv()
            if cmd == "step":
                conn.send(("ok", tuple(a.copy() for a in group.step(arg))))
            elif cmd == "reset":
                group.reset(arg)
                conn.send(("ok", None))
            elif cmd == "stats":
                conn.send(("ok", group.cache_stats()))
            elif cmd == "close":
                break
    except (KeyboardInterrupt, EOFError, BrokenPipeError):
        pass
    except BaseException:
        import traceback

        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(("error", traceback.format_exc()))
    finally:
        if group is not None:
            group.close()


class WorkerVecEnv:
    """``num_envs`` envs in ``num_workers`` processes, each stepping several envs in turn.

    Fewer processes than envs: on a 2-core machine 8 processes spend their time switching, and
    a batch of 8 observations for one policy call needs only 2 processes of 4 envs. Observations
    come back through shared memory (``step`` returns views of it: copy what you keep beyond the
    next ``step``). ``num_workers=0`` steps the envs in this process (tests, debugging).

    A worker that dies (killed, a crash in the renderer, an exception) is replaced up to
    ``max_restarts`` times in all: its envs restart with fresh episodes, and ``step`` reports
    them as truncated with ``infos["restarted"]`` set (their ended episodes are not real).
    After that, ``step`` raises ``WorkerDiedError``.
    """

    def __init__(
        self,
        env_fn: Any,
        num_envs: int,
        observation_space: gym.spaces.Dict,
        action_space: gym.spaces.Space,
        num_workers: int,
        *,
        max_restarts: int = 0,
        timeout_s: float = 600.0,
        context: str = "spawn",
    ) -> None:
        self.num_envs = num_envs
        self.single_observation_space = observation_space
        self.single_action_space = action_space
        self.max_restarts, self.restarts, self.timeout_s = max_restarts, 0, timeout_s
        self._env_fn = env_fn
        self._layout = {
            k: ((num_envs, *sp.shape), np.dtype(sp.dtype))
            for k, sp in observation_space.spaces.items()
        }
        self._seed_counter = 0
        self.workers: list[dict[str, Any]] = []
        if num_workers <= 0:
            self._group: EnvGroup | None = EnvGroup(
                [env_fn(worker=False, index=i) for i in range(num_envs)],
                {k: np.zeros(shape, dt) for k, (shape, dt) in self._layout.items()},
            )
            self.obs = self._group.obs
            return
        self._group = None
        self._ctx = mp.get_context(context)
        self._buffers = {
            k: self._ctx.RawArray("B", int(np.prod(shape)) * dt.itemsize)
            for k, (shape, dt) in self._layout.items()
        }
        self.obs = {
            k: np.frombuffer(self._buffers[k], dtype=dt).reshape(shape)
            for k, (shape, dt) in self._layout.items()
        }
        bounds = np.linspace(0, num_envs, min(num_workers, num_envs) + 1).round().astype(int)
        self.slices = [range(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        try:
            for w in range(len(self.slices)):
                self.workers.append(self._start(w))
            self._gather(list(range(len(self.workers))), restart=False)
        except BaseException:
            self.close()
            raise

    # -------------------------------------------------------------- processes
    def _start(self, w: int) -> dict[str, Any]:
        sl = self.slices[w]
        layout = {k: ((len(sl), *shape[1:]), dt) for k, (shape, dt) in self._layout.items()}
        parent, child = self._ctx.Pipe()
        # Each worker writes its envs' rows of the shared arrays (whole arrays + an offset: a
        # memoryview slice does not pickle).
        proc = self._ctx.Process(
            target=_worker_entry,
            args=(child, self._env_fn, len(sl), self._buffers, layout, sl.start),
            name=f"mjnav-env-worker-{w}",
            daemon=True,
        )
        proc.start()
        child.close()
        return {"proc": proc, "conn": parent}

    def worker_pids(self) -> list[int]:
        """Process ids of the workers (empty in-process)."""
        return [int(w["proc"].pid) for w in self.workers]

    def _dead_reason(self, w: int, why: str | None = None) -> str:
        proc = self.workers[w]["proc"]
        proc.join(timeout=1.0)
        if why:
            return why
        code = proc.exitcode
        if code is None:
            return "no reply (hung)"
        if code < 0:
            return f"killed by signal {signal.Signals(-code).name}"
        return f"exit code {code}"

    def _gather(self, ws: list[int], restart: bool = True) -> tuple[dict[int, Any], list[int]]:
        """Replies of workers ``ws``; returns them and the workers that died (replaced)."""
        from multiprocessing.connection import wait

        replies: dict[int, Any] = {}
        dead: list[tuple[int, str]] = []
        pending = set(ws)
        while pending:
            objs = {self.workers[w]["conn"]: w for w in pending}
            objs.update({self.workers[w]["proc"].sentinel: w for w in pending})
            ready = wait(list(objs), timeout=self.timeout_s)
            if not ready:  # hung: treat every pending worker as dead
                for w in pending:
                    self.workers[w]["proc"].kill()
                    dead.append((w, self._dead_reason(w, "no reply (hung)")))
                break
            for obj in ready:
                w = objs[obj]
                if w not in pending:
                    continue
                conn = self.workers[w]["conn"]
                try:
                    if obj is conn or conn.poll():
                        status, payload = conn.recv()
                        if status == "ok":
                            replies[w] = payload
                        else:
                            dead.append((w, self._dead_reason(w, f"raised\n{payload}")))
                    else:
                        dead.append((w, self._dead_reason(w)))
                except (EOFError, OSError):
                    dead.append((w, self._dead_reason(w)))
                pending.discard(w)
        failed: list[int] = []
        for w, reason in dead:
            if not restart or self.restarts >= self.max_restarts:
                raise WorkerDiedError(w, self.slices[w], reason)
            self.restarts += 1
            self._replace(w, reason)
            failed.append(w)
        return replies, failed

    def _replace(self, w: int, reason: str) -> None:
        import warnings

        old = self.workers[w]
        old["proc"].kill()
        old["proc"].join(timeout=5.0)
        old["conn"].close()
        sl = self.slices[w]
        warnings.warn(
            f"env worker {w} (envs {sl.start}-{sl.stop - 1}) died ({reason.splitlines()[0]}); "
            f"replaced it (restart {self.restarts} of {self.max_restarts})",
            RuntimeWarning,
            stacklevel=3,
        )
        self.workers[w] = self._start(w)
        self._gather([w], restart=False)
        # Fresh episodes, seeded from the restart count (reproducible given the same deaths).
        self.workers[w]["conn"].send(
            ("reset", [1_000_003 * self.restarts + i for i in range(len(sl))])
        )
        self._gather([w], restart=False)

    # -------------------------------------------------------------- the vector env API
    def reset(self, seed: Sequence[int] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        seeds = list(seed) if seed is not None else [None] * self.num_envs
        if self._group is not None:
            self._group.reset(seeds)
        else:
            for w, sl in enumerate(self.slices):
                self.workers[w]["conn"].send(("reset", seeds[sl.start : sl.stop]))
            self._gather(list(range(len(self.workers))), restart=False)
        return self.obs, {}

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        """Step all envs; returns ``obs`` (shared views), reward, terminated, truncated and
        ``infos`` with ``success`` (of the episode that ended, where it ended) and
        ``restarted`` (the env's worker was replaced: the episode was cut, not ended)."""
        actions = np.asarray(actions)
        restarted = np.zeros(self.num_envs, bool)
        if self._group is not None:
            reward, term, trunc, success = (a.copy() for a in self._group.step(actions))
        else:
            for w, sl in enumerate(self.slices):
                self.workers[w]["conn"].send(("step", actions[sl.start : sl.stop]))
            replies, failed = self._gather(list(range(len(self.workers))))
            reward = np.zeros(self.num_envs)
            term = np.zeros(self.num_envs, bool)
            trunc = np.zeros(self.num_envs, bool)
            success = np.zeros(self.num_envs, bool)
            for w, (r, te, tr, su) in replies.items():
                sl = self.slices[w]
                reward[sl.start : sl.stop], term[sl.start : sl.stop] = r, te
                trunc[sl.start : sl.stop], success[sl.start : sl.stop] = tr, su
            for w in failed:
                sl = self.slices[w]
                trunc[sl.start : sl.stop] = True
                restarted[sl.start : sl.stop] = True
        return self.obs, reward, term, trunc, {"success": success, "restarted": restarted}

    def perception_cache_stats(self) -> dict[str, float]:
        """The workers' pose caches summed: ``hits``, ``misses``, ``hit_rate`` and ``mb``."""
        if self._group is not None:
            parts = [self._group.cache_stats()]
        else:
            for w in self.workers:
                w["conn"].send(("stats", None))
            replies, _ = self._gather(list(range(len(self.workers))), restart=False)
            parts = list(replies.values())
        total = {k: sum(p[k] for p in parts) for k in ("hits", "misses", "mb")}
        looks = total["hits"] + total["misses"]
        total["hit_rate"] = total["hits"] / looks if looks else 0.0
        return total

    def close(self) -> None:
        if self._group is not None:
            self._group.close()
            self._group = None
        for w in self.workers:
            with contextlib.suppress(BrokenPipeError, OSError):
                w["conn"].send(("close", None))
        for w in self.workers:
            w["proc"].join(timeout=10.0)
            if w["proc"].is_alive():
                w["proc"].kill()
                w["proc"].join(timeout=5.0)
            w["conn"].close()
        self.workers = []


def _worker_entry(
    conn: Any, env_fn: Any, n: int, buffers: dict[str, Any], layout: dict[str, Any], first: int
) -> None:
    """Spawn target: view this worker's rows of the shared arrays, then run ``_worker``."""
    rows = {}
    for k, (shape, dt) in layout.items():
        row = int(np.prod(shape[1:])) * dt.itemsize
        rows[k] = memoryview(buffers[k]).cast("B")[first * row : (first + n) * row]
    _worker(conn, env_fn, n, rows, layout, first)
