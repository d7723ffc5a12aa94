"""mjnav's own Gymnasium vector env: several envs per worker process, observations in shared
memory, one GL context per env in its worker.

``gym.make_vec("mjnav/ObjectNav-v0", num_envs=N)`` builds it (it is the env's
``vector_entry_point``; ``vectorization_mode="sync"`` or ``"async"`` still give Gymnasium's own).
Gymnasium's ``AsyncVectorEnv`` runs one process per env and a pipe round trip per env and step,
while the parent only waits; on a machine with a few cores that is more processes than cores.
Here the envs are split into one group per process: ``num_workers`` worker processes step their
groups in turn and write observations straight into shared arrays, and this process steps the
first group itself meanwhile (``share_main``; by default the processes match the cores). The
pipes carry only actions, rewards, flags and infos (``info_keys`` can cut those down).

The semantics are ``SyncVectorEnv``'s, exactly: the same seeds (``reset(seed=s)`` seeds env ``i``
with ``s + i``), the three autoreset modes, infos batched with ``_key`` masks (``final_obs`` and
``final_info`` in ``SAME_STEP``), ``render``, ``call``, ``get_attr``, ``set_attr``. Tested against
``SyncVectorEnv`` for identical observations, rewards and infos (tests/mjnav/test_vector.py).

A worker that dies (killed, a crash in the renderer, an exception) raises ``WorkerDiedError``
naming the worker, its envs and why; with ``max_restarts`` > 0 it is replaced instead, its envs
start fresh episodes (seeded from each env's last reset seed plus 1 000 003 x the restart
count), and that step reports them truncated with ``infos["restarted"]`` set.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import multiprocessing as mp
import os
import signal
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from copy import deepcopy
from multiprocessing.connection import wait
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

#: What the pipes carry back for a step: rewards, terminated, truncated, and per env the info
#: dicts to add in order (``_add_info``), as ``SyncVectorEnv`` adds them.
_StepReply = tuple[np.ndarray, np.ndarray, np.ndarray, list[list[dict[str, Any]]]]


#: How often a wait for the workers wakes to count its own time (seconds).
_WAKE_S = 1.0


def _wait_awake(objects: list[Any], timeout_s: float) -> list[Any]:
    """Like ``multiprocessing.connection.wait(objects, timeout_s)``, counting only awake time.

    The monotonic clock runs on while this process is stopped (Ctrl-Z, ``kill -STOP`` of the
    process group, a job scheduler's suspend), so one long wait would take a pause longer than
    ``timeout_s`` for hung workers that were stopped with it, and kill them on resume. Waiting
    in slices of ``_WAKE_S`` and counting at most a slice each time leaves out the time spent
    stopped: a worker is called hung only after ``timeout_s`` in which this process was awake.
    """
    waited = 0.0
    while waited < timeout_s:
        step = min(_WAKE_S, timeout_s - waited)
        start = time.monotonic()
        ready = wait(objects, timeout=step)
        if ready:
            return ready
        waited += min(time.monotonic() - start, step)
    return []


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


def make_objectnav(index: int = 0, **env_kwargs: Any) -> gym.Env:
    """The default env factory: ``gym.make("mjnav/ObjectNav-v0", **env_kwargs)`` (``index`` is
    the env's place in the vector env, unused here; a custom ``env_fn`` may use it)."""
    from mjnav import ENV_ID

    return gym.make(ENV_ID, **env_kwargs)


class EnvGroup:
    """Several envs stepped in turn with ``SyncVectorEnv``'s semantics; observations are
    written into preallocated arrays ``obs[key][i]`` (shared memory in a worker, plain arrays
    in-process). ``info_keys`` keeps only those keys of each info (None: all)."""

    def __init__(
        self,
        envs: list[gym.Env],
        obs: dict[str, np.ndarray],
        autoreset_mode: AutoresetMode,
        info_keys: frozenset[str] | None = None,
    ) -> None:
        self.envs, self.obs, self.mode, self.info_keys = envs, obs, autoreset_mode, info_keys
        n = len(envs)
        self.reward = np.zeros(n, np.float64)
        self.terminated = np.zeros(n, bool)
        self.truncated = np.zeros(n, bool)
        self.autoreset = np.zeros(n, bool)

    def _write(self, i: int, ob: dict[str, Any]) -> None:
        for k, buf in self.obs.items():
            buf[i] = ob[k]

    def _info(self, info: dict[str, Any]) -> dict[str, Any]:
        if self.info_keys is None:
            return info
        return {k: v for k, v in info.items() if k in self.info_keys}

    def reset(
        self,
        seeds: Sequence[int | None],
        options: dict[str, Any] | None,
        mask: np.ndarray | None,
    ) -> list[dict[str, Any] | None]:
        """Reset the envs (those in ``mask`` only, when given); returns each env's info (None
        for an env left alone)."""
        infos: list[dict[str, Any] | None] = []
        for i, (env, seed) in enumerate(zip(self.envs, seeds, strict=True)):
            if mask is not None and not mask[i]:
                infos.append(None)
                continue
            self.terminated[i] = self.truncated[i] = self.autoreset[i] = False
            ob, info = env.reset(seed=seed, options=deepcopy(options))
            self._write(i, ob)
            infos.append(self._info(info))
        return infos

    def step(self, actions: Sequence[Any]) -> _StepReply:
        """Step every env (or reset it, in ``NEXT_STEP`` after its episode ended)."""
        adds: list[list[dict[str, Any]]] = []
        for i, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            add: list[dict[str, Any]] = []
            if self.mode == AutoresetMode.NEXT_STEP and self.autoreset[i]:
                ob, info = env.reset()
                self.reward[i], self.terminated[i], self.truncated[i] = 0.0, False, False
            else:
                if self.mode == AutoresetMode.DISABLED and self.autoreset[i]:
                    raise RuntimeError(
                        f"env {i} of this worker was stepped after its episode ended; with "
                        "autoreset_mode=DISABLED call reset(options={'reset_mask': ...}) first"
                    )
                ob, reward, term, trunc, info = env.step(action)
                self.reward[i], self.terminated[i], self.truncated[i] = reward, term, trunc
                if self.mode == AutoresetMode.SAME_STEP and (term or trunc):
                    final = {k: np.array(v, copy=True) for k, v in ob.items()}
                    add.append({"final_obs": final, "final_info": self._info(info)})
                    ob, info = env.reset()
            self._write(i, ob)
            add.append(self._info(info))
            adds.append(add)
        self.autoreset = self.terminated | self.truncated
        return self.reward.copy(), self.terminated.copy(), self.truncated.copy(), adds

    def call(self, name: str, args: tuple, kwargs: dict[str, Any]) -> list[Any]:
        out = []
        for env in self.envs:
            attr = env.get_wrapper_attr(name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return out

    def set_attr(self, name: str, values: Sequence[Any]) -> None:
        for env, value in zip(self.envs, values, strict=True):
            env.set_wrapper_attr(name, value)

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _dispatch(group: EnvGroup, cmd: str, arg: Any) -> Any:
    """Run one command of the vector env on a group of envs (in a worker or in-process)."""
    if cmd == "step":
        return group.step(arg)
    if cmd == "reset":
        return group.reset(*arg)
    if cmd == "call":
        return group.call(*arg)
    if cmd == "set_attr":
        return group.set_attr(*arg)
    if cmd == "run":
        return arg(group.envs)
    raise ValueError(f"unknown worker command {cmd!r}")


def _worker(
    conn: Any,
    env_fn: Callable[..., gym.Env],
    first: int,
    n: int,
    buffers: dict[str, Any],
    layout: dict[str, tuple[tuple[int, ...], np.dtype]],
    mode: AutoresetMode,
    info_keys: frozenset[str] | None,
) -> None:
    """A worker process: envs ``first .. first + n - 1``, observations into its rows of the
    shared arrays (whole buffers and an offset: a memoryview slice does not pickle)."""
    # The parent owns Ctrl-C (a trainer saves a checkpoint, then closes the workers); a worker
    # that died on the same SIGINT first would make that shutdown fail.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    obs = {}
    for k, (shape, dt) in layout.items():
        row = int(np.prod(shape[1:], dtype=np.int64)) * dt.itemsize
        view = memoryview(buffers[k]).cast("B")[first * row : (first + n) * row]
        obs[k] = np.frombuffer(view, dtype=dt).reshape((n, *shape[1:]))
    group = None
    try:
        group = EnvGroup([env_fn(index=first + j) for j in range(n)], obs, mode, info_keys)
        conn.send(("ok", None))
        while True:
            cmd, arg = conn.recv()
            if cmd == "close":
                break
            conn.send(("ok", _dispatch(group, cmd, arg)))
    except (KeyboardInterrupt, EOFError, BrokenPipeError):
        pass
    except BaseException:
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(("error", traceback.format_exc()))
    finally:
        if group is not None:
            group.close()


class ObjectNavVectorEnv(VectorEnv):
    """``num_envs`` ObjectNav envs in ``num_workers`` processes, each stepping several in turn.

    Args:
        num_envs: Number of envs.
        num_workers: Worker processes (default: one per CPU core, less this one with
            ``share_main``, at most ``num_envs``); 0 steps every env in this process.
        share_main: This process steps a share of the envs too, while the workers step theirs
            (True: the process would otherwise only wait; on 2 cores one worker and this one
            beat two workers and a waiting parent, docs/performance.md).
        autoreset_mode: ``NEXT_STEP`` (Gymnasium's default), ``SAME_STEP`` or ``DISABLED``, as
            an ``AutoresetMode`` or its string value.
        info_keys: Keep only these keys of each env's info (None: all). Infos travel through
            pipes; a training loop that reads one key gains by naming it.
        copy: Return copies of the observations (True, as Gymnasium's) or views of the shared
            arrays (False: valid until the next ``step`` or ``reset``).
        max_restarts: Dead workers replaced in all before ``WorkerDiedError`` is raised.
        timeout_s: A worker silent this long is taken as hung (killed, then as a dead one).
            Only time in which this process was awake counts: a stopped job (Ctrl-Z, then
            ``fg``) resumes with its workers.
        context: The multiprocessing start method (``spawn``: GL contexts do not survive a fork).
        env_fn: A picklable factory ``env_fn(index=i) -> gym.Env`` for env ``i`` (default: the
            ObjectNav env made with ``env_kwargs``); give ``observation_space`` and
            ``action_space`` with it.
        observation_space, action_space: One env's spaces (default: the ObjectNav env's for
            ``env_kwargs``, computed without building a scene).
        **env_kwargs: The env's settings, as for ``gym.make`` (``scenes``, ``render_size``,
            ``observations``, ``render_mode``, ...).
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        *,
        num_workers: int | None = None,
        share_main: bool = True,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        info_keys: Sequence[str] | None = None,
        copy: bool = True,
        max_restarts: int = 0,
        timeout_s: float = 600.0,
        context: str = "spawn",
        env_fn: Callable[..., gym.Env] | None = None,
        observation_space: gym.spaces.Dict | None = None,
        action_space: gym.spaces.Space | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.workers: list[dict[str, Any]] = []
        self._group: EnvGroup | None = None
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if not isinstance(share_main, bool):
            raise TypeError(f"share_main must be True or False, got {share_main!r}")
        if num_workers is None:
            num_workers = min(num_envs, os.cpu_count() or 1) - int(share_main)
        if isinstance(num_workers, bool) or not isinstance(num_workers, int) or num_workers < 0:
            raise ValueError(
                f"num_workers must be an int >= 0 (0: in-process), got {num_workers!r}"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            allowed = [m.value for m in AutoresetMode]
            raise ValueError(
                f"autoreset_mode must be one of {allowed}, got {autoreset_mode!r}"
            ) from None
        if isinstance(max_restarts, bool) or not isinstance(max_restarts, int) or max_restarts < 0:
            raise ValueError(f"max_restarts must be an int >= 0, got {max_restarts!r}")
        if isinstance(timeout_s, bool) or not isinstance(timeout_s, int | float) or timeout_s <= 0:
            raise ValueError(f"timeout_s must be a number of seconds > 0, got {timeout_s!r}")
        if env_kwargs.get("max_episode_steps", 0) is None:  # make_vec's "no limit"
            del env_kwargs["max_episode_steps"]
        if env_fn is None:
            from mjnav.config import ObjectNavConfig
            from mjnav.observations import observation_space as obs_space
            from mjnav.rules import Action

            make_only = ("render_mode", "max_episode_steps", "disable_env_checker")
            settings = {k: v for k, v in env_kwargs.items() if k not in make_only}
            config = ObjectNavConfig(**settings)  # bad settings fail here, not in a worker
            observation_space = obs_space(config.observations, config.render_size)
            action_space = gym.spaces.Discrete(len(Action))
            env_fn = functools.partial(make_objectnav, **env_kwargs)
            self.render_mode = env_kwargs.get("render_mode")
        elif observation_space is None or action_space is None:
            raise TypeError("a custom env_fn needs observation_space and action_space")
        else:
            self.render_mode = None
        if not isinstance(observation_space, gym.spaces.Dict):
            raise TypeError(f"observation_space must be a gym.spaces.Dict, got {observation_space}")
        self.num_envs = num_envs
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.single_observation_space = observation_space
        self.single_action_space = action_space
        self.observation_space = batch_space(observation_space, num_envs)
        self.action_space = batch_space(action_space, num_envs)
        self.copy = copy
        self.max_restarts, self.restarts, self.timeout_s = max_restarts, 0, timeout_s
        self._env_fn = env_fn
        self._info_keys = None if info_keys is None else frozenset(info_keys)
        self._layout = {
            k: ((num_envs, *sp.shape), np.dtype(sp.dtype))
            for k, sp in observation_space.spaces.items()
        }
        self._autoreset = np.zeros(num_envs, bool)
        #: Each env's seed at its last seeded reset (None: never seeded), for replaced workers.
        self._seeds: list[int | None] = [None] * num_envs
        # One group of envs per process; with share_main (or no workers) this process steps
        # the first group itself while the workers step theirs.
        groups = min(num_envs, num_workers + int(share_main or num_workers == 0))
        bounds = np.linspace(0, num_envs, groups + 1).round().astype(int)
        self.slices = [range(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        in_main = share_main or num_workers == 0
        self.worker_slices = self.slices[1:] if in_main else self.slices
        if not self.worker_slices:
            self.obs = {k: np.zeros(shape, dt) for k, (shape, dt) in self._layout.items()}
        else:
            self._ctx = mp.get_context(context)
            self._buffers = {
                k: self._ctx.RawArray("B", int(np.prod(shape, dtype=np.int64)) * dt.itemsize)
                for k, (shape, dt) in self._layout.items()
            }
            self.obs = {
                k: np.frombuffer(self._buffers[k], dtype=dt).reshape(shape)
                for k, (shape, dt) in self._layout.items()
            }
        try:
            for w in range(len(self.worker_slices)):
                self.workers.append(self._start(w))
            if in_main:  # built while the workers build theirs
                sl = self.slices[0]
                views = {k: v[sl.start : sl.stop] for k, v in self.obs.items()}
                envs = [env_fn(index=i) for i in sl]
                self._group = EnvGroup(envs, views, mode, self._info_keys)
            self._gather(list(range(len(self.workers))), restart=False)
        except WorkerDiedError as err:
            self.close()
            if not err.reason.startswith("exit code"):
                raise
            hint = (
                f"{err.reason} while starting (its traceback is on stderr above; with the "
                f"{context!r} start method a script must make the vector env under "
                "`if __name__ == '__main__':`)"
            )
            raise WorkerDiedError(err.worker, err.envs, hint) from None
        except BaseException:
            self.close()
            raise

    # -------------------------------------------------------------- processes
    @property
    def num_workers(self) -> int:
        """Worker processes (0: every env steps in this process)."""
        return len(self.workers)

    def _start(self, w: int) -> dict[str, Any]:
        sl = self.worker_slices[w]
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(
            target=_worker,
            args=(
                child,
                self._env_fn,
                sl.start,
                len(sl),
                self._buffers,
                self._layout,
                self.autoreset_mode,
                self._info_keys,
            ),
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
        replies: dict[int, Any] = {}
        dead: list[tuple[int, str]] = []
        pending = set(ws)
        while pending:
            objs = {self.workers[w]["conn"]: w for w in pending}
            objs.update({self.workers[w]["proc"].sentinel: w for w in pending})
            ready = _wait_awake(list(objs), self.timeout_s)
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
                raise WorkerDiedError(w, self.worker_slices[w], reason)
            self.restarts += 1
            self._replace(w, reason)
            failed.append(w)
        return replies, failed

    def _replace(self, w: int, reason: str) -> None:
        old = self.workers[w]
        old["proc"].kill()
        old["proc"].join(timeout=5.0)
        old["conn"].close()
        sl = self.worker_slices[w]
        warnings.warn(
            f"env worker {w} (envs {sl.start}-{sl.stop - 1}) died ({reason.splitlines()[0]}); "
            f"replaced it (restart {self.restarts} of {self.max_restarts})",
            RuntimeWarning,
            stacklevel=4,
        )
        self.workers[w] = self._start(w)
        self._gather([w], restart=False)
        # Fresh episodes, seeded from each env's last reset seed (its index where it had none)
        # and the restart count: reproducible given the same deaths, and still the run's own
        # stream (a trainer's seed and rank are in those seeds; a stream's rooms follow them).
        seeds = [
            (i if self._seeds[i] is None else self._seeds[i]) + 1_000_003 * self.restarts
            for i in sl
        ]
        self.workers[w]["conn"].send(("reset", (seeds, None, None)))
        self._gather([w], restart=False)

    def _each(self, cmd: str, args: Sequence[Any], restart: bool = False) -> tuple[list, list]:
        """Run ``(cmd, args[g])`` on every group ``g`` of envs: sent to the workers first, then
        this process's own group while they work. Returns the replies in group order and the
        groups whose worker was replaced (their replies are None)."""
        if self.closed or (not self.workers and self._group is None):
            raise RuntimeError("this vector env is closed")
        own = int(self._group is not None)
        for w, arg in enumerate(args[own:]):
            self.workers[w]["conn"].send((cmd, arg))
        mine: list[Any] = []
        if self._group is not None:
            try:
                mine = [_dispatch(self._group, cmd, args[0])]
            except BaseException:
                with contextlib.suppress(WorkerDiedError):  # keep the pipes in step
                    self._gather(list(range(len(self.workers))), restart=False)
                raise
        replies, failed = self._gather(list(range(len(self.workers))), restart=restart)
        out = mine + [replies.get(w) for w in range(len(self.workers))]
        return out, [w + own for w in failed]

    def _batch_infos(self, items: list[tuple[int, dict[str, Any]]]) -> dict[str, Any]:
        """The infos of envs ``items`` (index, info), batched exactly as ``SyncVectorEnv``
        batches them with one ``_add_info`` call per env, but key by key: one array per key
        instead of a dict walk per env (the walk cost 60 us per env and step)."""
        per_key: dict[str, list[tuple[int, Any]]] = {}
        for i, info in items:
            for k, v in info.items():
                per_key.setdefault(k, []).append((i, v))
        out: dict[str, Any] = {}
        n = self.num_envs
        for k, vals in per_key.items():
            kind = type(vals[0][1])
            if k == "final_obs" or len({type(v) for _, v in vals}) > 1:
                for i, v in vals:  # the rare cases: Gymnasium's own code, env by env
                    out = self._add_info(out, {k: v}, i)
                continue
            idx = [i for i, _ in vals]
            whole = idx == list(range(n))  # every env has the key once, in env order
            if kind is dict:
                array: Any = self._batch_infos(vals)
            elif kind in (int, float, bool) or issubclass(kind, np.number):
                if whole:
                    array = np.array([v for _, v in vals], dtype=kind)
                else:
                    array = np.zeros(n, dtype=kind)
                    array[idx] = [v for _, v in vals]
            elif kind is np.ndarray:
                array = np.zeros((n, *vals[0][1].shape), dtype=vals[0][1].dtype)
                for i, v in vals:
                    array[i] = v
            else:
                array = np.full(n, fill_value=None, dtype=object)
                for i, v in vals:
                    array[i] = v
            if whole:
                mask = np.ones(n, dtype=np.bool_)
            else:
                mask = np.zeros(n, dtype=np.bool_)
                mask[idx] = True
            out[k], out[f"_{k}"] = array, mask
        return out

    def _split(self, values: Sequence[Any]) -> list[Any]:
        return [list(values[sl.start : sl.stop]) for sl in self.slices]

    def _out(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.obs.items()} if self.copy else self.obs

    # -------------------------------------------------------------- the VectorEnv API
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Reset the envs: ``seed`` None, an int (env ``i`` gets ``seed + i``) or one per env;
        ``options["reset_mask"]`` (bool array) resets only those envs (``DISABLED`` mode)."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"seed must be None, an int or a list of num_envs={self.num_envs} seeds, "
                    f"got a list of {len(seeds)}"
                )
        options = dict(options) if options else None
        mask = None
        if options is not None and "reset_mask" in options:
            mask = options.pop("reset_mask")
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
                raise TypeError(f"options['reset_mask'] must be a bool numpy array, got {mask!r}")
            if mask.shape != (self.num_envs,) or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] must have shape ({self.num_envs},) and at least "
                    f"one True, got {mask!r}"
                )
        masks = self._split(mask) if mask is not None else [None] * len(self.slices)
        args = [
            (seeds[sl.start : sl.stop], options, m)
            for sl, m in zip(self.slices, masks, strict=True)
        ]
        for i, s in enumerate(seeds):
            if s is not None and (mask is None or mask[i]):
                self._seeds[i] = int(s)
        replies, _ = self._each("reset", args)
        infos = self._batch_infos(
            [
                (sl.start + j, info)
                for sl, part in zip(self.slices, replies, strict=True)
                for j, info in enumerate(part)
                if info is not None
            ]
        )
        if mask is None:
            self._autoreset[:] = False
        else:
            self._autoreset[mask] = False
        return self._out(), infos

    def step(
        self, actions: Any
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every env; see the class docstring for autoreset and dead workers."""
        actions = np.asarray(actions)
        if actions.shape[:1] != (self.num_envs,):
            raise ValueError(
                f"actions must have one entry per env (num_envs={self.num_envs}), "
                f"got shape {actions.shape}"
            )
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            ended = np.flatnonzero(self._autoreset).tolist()
            raise RuntimeError(
                f"envs {ended} ended their episodes; with autoreset_mode=DISABLED reset them "
                "with reset(options={'reset_mask': mask}) before the next step"
            )
        replies, failed = self._each("step", self._split(actions), restart=True)
        reward = np.zeros(self.num_envs, np.float64)
        term = np.zeros(self.num_envs, bool)
        trunc = np.zeros(self.num_envs, bool)
        restarted = np.zeros(self.num_envs, bool)
        items: list[tuple[int, dict[str, Any]]] = []
        for w, (sl, reply) in enumerate(zip(self.slices, replies, strict=True)):
            if w in failed:
                trunc[sl.start : sl.stop] = restarted[sl.start : sl.stop] = True
                continue
            r, te, tr, adds = reply
            reward[sl.start : sl.stop], term[sl.start : sl.stop] = r, te
            trunc[sl.start : sl.stop] = tr
            # final_obs/final_info first: SyncVectorEnv adds them before the reset's info.
            items += [(sl.start + j, add[0]) for j, add in enumerate(adds) if len(add) == 2]
            items += [(sl.start + j, add[-1]) for j, add in enumerate(adds)]
        infos = self._batch_infos(items)
        if failed:
            infos["restarted"], infos["_restarted"] = restarted, restarted.copy()
        self._autoreset = (term | trunc) & ~restarted
        return self._out(), reward, term, trunc, infos

    def render(self) -> tuple[Any, ...]:
        """Each env's ``render()`` (make the envs with ``render_mode="rgb_array"``)."""
        return self.call("render")

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every env (or read attribute ``name``); results in env order."""
        replies, _ = self._each("call", [(name, args, kwargs)] * len(self.slices))
        return tuple(itertools.chain.from_iterable(replies))

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every env, in env order."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every env: one value for all, or a list of one per env."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(
                f"values must be one value or a list of num_envs={self.num_envs}, got {len(values)}"
            )
        self._each("set_attr", [(name, v) for v in self._split(values)])

    def run_in_workers(self, fn: Callable[[list[gym.Env]], Any]) -> list[Any]:
        """``fn(envs)`` in each worker on its list of envs (picklable ``fn``); one result per
        worker (one in-process). For what ``call`` cannot do: state a worker's envs share."""
        replies, _ = self._each("run", [fn] * len(self.slices))
        return replies

    def close_extras(self, **kwargs: Any) -> None:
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

    def __del__(self) -> None:
        # Daemon workers die with this process anyway; this frees them when a long-lived
        # process drops an open vector env (at interpreter exit, modules may be gone: ignore).
        if not getattr(self, "closed", True) and (
            getattr(self, "workers", None) or getattr(self, "_group", None)
        ):
            try:  # noqa: SIM105 (contextlib itself may be gone at exit)
                self.close()
            except Exception:
                pass
