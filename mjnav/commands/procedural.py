"""``mjnav scenes procedural``: how valid procedural rooms are, and what a new one costs.

For seeds 0..N-1 (the kinds in turn) it plans each room as the env does (``plan``: candidate
layouts until one passes the catalogue's layout checks) and counts the candidates it refused;
for the first M of them it also composes the MJCF, compiles it, builds the navmesh and runs the
world checks (``World.problems``: 20 reachable points, every target instance visible from one),
which is everything a reset into a new room pays for (the first frame's render aside). Times
are per room, median and 95th percentile; docs/performance.md ("Procedural rooms") has the
figures of this machine.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from mjnav.catalog import KINDS, procedural_name


def _stats(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e3
    return {"median_ms": float(np.median(a)), "p95_ms": float(np.percentile(a, 95))}


def survey(seeds: int, worlds: int, kinds: tuple[str, ...] = KINDS, size: int = 64) -> dict:
    """Plan ``seeds`` procedural rooms and build the first ``worlds`` of them in full.

    Returns:
        The counts and times (``mjnav scenes procedural --json``'s document).
    """
    from mjnav.env import World
    from mjnav.layout.rooms import MAX_CANDIDATES, candidates

    if seeds < 1 or not 0 <= worlds <= seeds:
        raise ValueError(f"need seeds >= 1 and 0 <= worlds <= seeds, got {seeds}, {worlds}")
    refused: Counter[str] = Counter()
    attempts: Counter[int] = Counter()
    plan_s: list[float] = []
    for seed in range(seeds):
        name = procedural_name(kinds[seed % len(kinds)], seed)
        t0 = time.perf_counter()
        for n, (_, found) in enumerate(candidates(name), start=1):
            if not found:
                attempts[n] += 1
                break
            for p in found:
                refused["unfindable" if p.endswith("unfindable") else "too few targets"] += 1
        else:  # pragma: no cover
            raise RuntimeError(f"{name}: {MAX_CANDIDATES} candidate layouts refused")
        plan_s.append(time.perf_counter() - t0)
    build_s: list[float] = []
    check_s: list[float] = []
    invalid: list[dict[str, Any]] = []
    for seed in range(worlds):
        name = procedural_name(kinds[seed % len(kinds)], seed)
        t0 = time.perf_counter()
        world = World(name, size)  # plan, compose, compile, GL upload, navmesh
        t1 = time.perf_counter()
        found = world.problems()
        t2 = time.perf_counter()
        world.close()
        build_s.append(t1 - t0)
        check_s.append(t2 - t1)
        if found:
            invalid.append({"room": name, "problems": found})
    return {
        "seeds": seeds,
        "kinds": list(kinds),
        "first_candidate_valid": attempts[1] / seeds,
        "candidates_per_room": {str(k): v for k, v in sorted(attempts.items())},
        "refused_candidates": dict(refused),
        "plan": _stats(plan_s),
        "plan_total_s": float(sum(plan_s)),
        "worlds": worlds,
        "render_size": size,
        "build": _stats(build_s) if worlds else None,
        "checks": _stats(check_s) if worlds else None,
        "new_room": _stats([a + b for a, b in zip(build_s, check_s, strict=True)])
        if worlds
        else None,
        "invalid_worlds": invalid,
    }


def main(seeds: int, worlds: int, kind: str | None, json_out: str | None) -> int:
    """``mjnav scenes procedural``: print the survey (and write it as JSON)."""
    kinds = (kind,) if kind else KINDS
    t0 = time.perf_counter()
    doc = survey(seeds, worlds, kinds)
    wall = time.perf_counter() - t0
    print(
        f"{seeds} procedural rooms ({', '.join(kinds)}): {doc['first_candidate_valid']:.3f} "
        f"valid at the first candidate layout, candidates per room {doc['candidates_per_room']}, "
        f"refused {doc['refused_candidates'] or 'none'}; plan median "
        f"{doc['plan']['median_ms']:.1f} ms, p95 {doc['plan']['p95_ms']:.1f} ms, "
        f"{doc['plan_total_s']:.0f} s in all"
    )
    if worlds:
        new = doc["new_room"]
        print(
            f"{worlds} of them built in full at {doc['render_size']} px (plan, compose, compile, "
            f"GL upload, navmesh: median {doc['build']['median_ms']:.0f} ms; checks: median "
            f"{doc['checks']['median_ms']:.0f} ms); a new room in all: median "
            f"{new['median_ms']:.0f} ms, p95 {new['p95_ms']:.0f} ms; "
            f"{len(doc['invalid_worlds'])} refused by the world checks"
            + "".join(f"\n  {w['room']}: {'; '.join(w['problems'])}" for w in doc["invalid_worlds"])
        )
    print(f"({wall:.0f} s)")
    if json_out:
        from mjnav.fileio import atomic_write

        with atomic_write(Path(json_out)) as f:
            json.dump(doc, f, indent=1)
    return 0
