"""Navigation metrics as pure functions: SR, SPL, DTS, the L>=5 subset and the paper's Table 1.

An episode record is any mapping with ``success`` (bool), ``episode_length`` (actions taken,
including the final DONE), ``optimal_length`` (shortest-path actions plus 1 for DONE,
docs/spec.md §6), ``distance_to_success`` (metres at the end) and, for per-kind summaries,
``scene``. DTS averages the finite distances only (``mean``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from mjnav.catalog import kind_of

#: Episodes whose optimal length is at least this form the "L>=5" subset (paper Sec. 4.2).
LONG_EPISODE = 5


def success_rate(successes: Sequence[bool]) -> float:
    """Mean success; NaN for no episodes."""
    return sum(map(bool, successes)) / len(successes) if successes else math.nan


def spl(successes: Sequence[bool], optimal: Sequence[float], taken: Sequence[float]) -> float:
    """Success weighted by path length: mean of S_i * l_i / max(p_i, l_i) (Anderson et al. 2018).

    Raises:
        ValueError: if the sequences differ in length or an optimal length is not positive.
    """
    if not (len(successes) == len(optimal) == len(taken)):
        raise ValueError("successes, optimal and taken must have the same length")
    if not successes:
        return math.nan
    total = 0.0
    for s, lo, p in zip(successes, optimal, taken, strict=True):
        if lo <= 0:
            raise ValueError(f"optimal lengths must be positive (they include DONE), got {lo}")
        total += float(bool(s)) * lo / max(p, lo)
    return total / len(successes)


def mean(values: Iterable[float]) -> float:
    """Mean of the finite values (NaN when there are none).

    DTS uses it: an episode that ends where no success position is reachable has an infinite
    distance, which would otherwise turn the whole table's DTS into inf.
    """
    vals = [v for v in map(float, values) if math.isfinite(v)]
    return sum(vals) / len(vals) if vals else math.nan


def summarize(episodes: Sequence[Mapping[str, Any]]) -> dict[str, float | int]:
    """SR, SPL, the L>=5 subset's SR and SPL, and DTS over episode records."""
    s = [bool(e["success"]) for e in episodes]
    lo = [float(e["optimal_length"]) for e in episodes]
    p = [float(e["episode_length"]) for e in episodes]
    long = [i for i, v in enumerate(lo) if v >= LONG_EPISODE]
    return {
        "success": success_rate(s),
        "spl": spl(s, lo, p),
        "success_l5": success_rate([s[i] for i in long]),
        "spl_l5": spl([s[i] for i in long], [lo[i] for i in long], [p[i] for i in long]),
        "dts": mean(e["distance_to_success"] for e in episodes),
        "episodes": len(episodes),
        "episodes_l5": len(long),
    }


def summarize_by_kind(episodes: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``summarize`` overall plus a ``per_kind`` dict (scene kind -> summary)."""
    out: dict[str, Any] = summarize(episodes)
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for e in episodes:
        groups.setdefault(kind_of(e["scene"]), []).append(e)
    out["per_kind"] = {k: summarize(v) for k, v in groups.items()}
    return out


def format_table(rows: Mapping[str, Mapping[str, Any]], *, title: str | None = None) -> str:
    """The paper's Table 1 layout, one row per method.

    Columns: ``Success SPL | Success(L>=5) SPL(L>=5) | DTS N``.

    Args:
        rows: method name -> a summary from ``summarize``.
        title: Optional first line.
    """
    head = (
        f"{'Method':<22} {'Success':>8} {'SPL':>8} | {'Success(L>=5)':>14} {'SPL(L>=5)':>10} | "
        f"{'DTS':>6} {'N':>6}"
    )
    lines = [title] if title else []
    lines += [head, "-" * len(head)]
    for name, r in rows.items():
        lines.append(
            f"{name:<22} {_num(r['success']):>8} {_num(r['spl']):>8} | {_num(r['success_l5']):>14} "
            f"{_num(r['spl_l5']):>10} | {_num(r['dts'], 3):>6} {r['episodes']:>6}"
        )
    return "\n".join(lines)


def _num(v: float, digits: int = 4) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"
