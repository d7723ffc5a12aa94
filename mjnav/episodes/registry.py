"""Agents by name: the one place that turns ``--agent SPEC`` into an agent, for ``mjnav eval`` and
``mjnav record`` alike.

A spec is one of

- ``random``: the uniformly random agent (the paper's Random row);
- ``oracle``: the shortest-path agent (an upper bound on SPL);
- ``checkpoint:PATH``: a CResT checkpoint (needs the ``agent`` extra and this repository's
  ``agents`` package);
- ``PKG.MODULE:NAME``: any importable callable, Gymnasium-entry-point style. It is called as
  ``NAME(env, **kwargs)`` and must return an object with ``act(obs, info)`` (and, optionally,
  ``reset()``, called at the start of every episode). ``NAME`` may be dotted
  (``module:Class.from_file``). The module is imported from ``sys.path`` with the working
  directory first, so ``examples.sb3_ppo:load`` works from a checkout.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import os
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import gymnasium as gym

#: The specs ``make_agent`` takes, for help texts and errors.
AGENT_SPECS = "random | oracle | checkpoint:PATH | PKG.MODULE:NAME"


def parse_agent_kwargs(items: Iterable[str] | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings as keyword arguments; a value is a Python literal or else a string.

    Raises:
        ValueError: an item without ``=`` or with an empty or non-identifier key.
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ValueError(f"--agent-kwargs takes KEY=VALUE with KEY an identifier, got {item!r}")
        try:
            out[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            out[key] = text
    return out


def is_entry_point(spec: str) -> bool:
    """Whether ``spec`` names a user's callable (``PKG.MODULE:NAME``), not a built-in agent."""
    return ":" in spec and not spec.startswith("checkpoint:")


def load_entry_point(spec: str) -> Any:
    """The object ``PKG.MODULE:NAME`` names (imported, not called).

    Raises:
        ValueError: a malformed spec, a module that cannot be imported, or a missing name.
    """
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr:
        raise ValueError(f"agent {spec!r}: expected PKG.MODULE:NAME ({AGENT_SPECS})")
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)  # as `python -m` would: a checkout's examples/ import
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"agent {spec!r}: cannot import module {module_name!r}: {err}") from err
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ValueError(f"agent {spec!r}: {module_name} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj


def check_factory(factory: Any, name: str, env: Any, kwargs: dict[str, Any] | None) -> None:
    """Refuse a factory that cannot be called as ``factory(env, **kwargs)`` (before calling it,
    so that a ``TypeError`` raised inside a user's factory reaches the user as it is).

    Raises:
        ValueError: the call does not fit the factory's signature.
    """
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin without a signature: let the call decide
        return
    try:
        signature.bind(env, **(kwargs or {}))
    except TypeError as err:
        raise ValueError(
            f"agent {name!r} must be callable as NAME(env, **kwargs) "
            f"(kwargs: {sorted(kwargs or {})}): {err}"
        ) from err


def make_agent(
    spec: str,
    env: gym.Env,
    *,
    seed: int | None = 0,
    kwargs: dict[str, Any] | None = None,
    deterministic: bool = True,
) -> Any:
    """The agent a spec names, acting in ``env`` (see the module docstring for the specs).

    Args:
        spec: ``random``, ``oracle``, ``checkpoint:PATH`` or ``PKG.MODULE:NAME``.
        env: The env it will act in.
        seed: Seed of the random agent.
        kwargs: Keyword arguments for a ``PKG.MODULE:NAME`` callable (refused for the others).
        deterministic: Greedy actions for a checkpoint (False samples: a diagnostic).

    Raises:
        ValueError: an unknown spec, a missing checkpoint, an entry point that cannot be
            imported or called, or whose result has no ``act(obs, info)``.
        ImportError: ``checkpoint:`` without the CResT agent code or the ``agent`` extra.
    """
    from mjnav.episodes.oracle import RandomAgent, ShortestPathAgent

    if kwargs and not is_entry_point(spec):
        raise ValueError(f"--agent-kwargs is for PKG.MODULE:NAME agents, not {spec!r}")
    if spec == "random":
        return RandomAgent(seed=seed)
    if spec == "oracle":
        return ShortestPathAgent(env)
    if spec.startswith("checkpoint:"):
        path = spec.split(":", 1)[1]
        if not path or not Path(path).is_file():
            raise ValueError(f"checkpoint file not found: {path!r} (give --agent checkpoint:PATH)")
        # The CResT agent is reached by name, as any user's entry point is: mjnav itself never
        # imports agents (it may not be installed).
        try:
            load_agent = importlib.import_module("agents.crest.agent").load_agent
        except ImportError as err:
            raise ImportError(
                "--agent checkpoint:PATH needs the CResT agent (agents.crest.agent.load_agent) "
                "and torch: install the agent extra (`pip install 'mjnav[agent]'`) in a full "
                f"checkout ({err})"
            ) from err
        return load_agent(path, env, deterministic=deterministic)
    if not is_entry_point(spec):
        raise ValueError(f"unknown agent {spec!r}; valid: {AGENT_SPECS}")
    factory = load_entry_point(spec)
    if not callable(factory):
        raise ValueError(f"agent {spec!r} is a {type(factory).__name__}, not a callable")
    check_factory(factory, spec, env, kwargs)
    agent = factory(env, **(kwargs or {}))  # errors inside the factory are the factory's own
    if not callable(getattr(agent, "act", None)):
        raise ValueError(
            f"agent {spec!r} returned a {type(agent).__name__} without act(obs, info); an agent "
            "needs act(obs, info) -> action and may have reset()"
        )
    return agent
