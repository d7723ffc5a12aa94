"""``python -m agents.crest.tools.table NAME=RESULT.json ...``: eval results as a Markdown table.

Each argument is a row: a name and a ``--json`` file written by ``mjnav eval`` (or
``python -m agents.crest.evaluate``). The table has the paper's Table 1 columns (Success and
SPL over all episodes and over those with an optimal length of at least 5) plus the mean
distance to success (DTS), with one indented row per scene kind under each method
(``--overall``: none; ``--kinds NAME``: under that row only). ``--targets`` prints a second
table instead: the SR of every row per target category, from the files' episode records (a
policy can lose one target while its overall SR hides it). ``--paired BASE`` prints a third:
each row's SR against the row named BASE, paired episode by episode (the difference, its
standard error, the episodes gained and lost), the figure to quote when two checkpoints are
compared on one list. All files must come from one
split and step limit, so that the rows compare; the tool refuses a mix. Writing the tables of
``docs/results.md`` by hand from JSON invites typos: this prints them from the files instead
(``docs/results/`` holds the files of its tables).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from mjnav.fileio import BadFileError, read_json

KINDS = ("kitchen", "living_room", "bedroom", "bathroom")
COLUMNS = (("success", "SR"), ("spl", "SPL"), ("success_l5", "L>=5 SR"), ("spl_l5", "L>=5 SPL"))


class TableError(ValueError):
    """An argument or a result file that cannot make a row."""


def load_row(arg: str) -> tuple[str, dict[str, Any]]:
    """Parse ``NAME=PATH`` (or a bare PATH, named by its ``name`` field) and read the result."""
    name, sep, path = arg.partition("=")
    if not sep:
        name, path = "", arg
    p = Path(path)
    if not p.is_file():
        raise TableError(
            f"{path}: no such result file (give NAME=RESULT.json from mjnav eval --json)"
        )
    try:
        result = read_json(p, "an eval result (mjnav eval --json)")
    except BadFileError as err:
        raise TableError(str(err)) from None
    if not isinstance(result, dict):
        raise TableError(f"{path}: not an eval result (a JSON {type(result).__name__})")
    missing = [k for k, _ in COLUMNS if k not in result] + [
        k for k in ("dts", "episodes", "split") if k not in result
    ]
    if missing:
        raise TableError(f"{path}: not an eval result (missing {', '.join(missing)})")
    return name or str(result.get("name", p.stem)), result


def format_markdown(
    rows: Sequence[tuple[str, Mapping[str, Any]]],
    *,
    per_kind: bool | Collection[str] = True,
    bold: str = "",
) -> str:
    """The rows as a Markdown table: SR, SPL, L>=5 SR, L>=5 SPL, DTS and the episode count.

    Args:
        rows: (name, result) pairs in display order.
        per_kind: add one indented row per scene kind under each method (True), under none
            (False), or under the methods of these names only.
        bold: the name of a row to print in bold (e.g. the shipped agent).
    """
    split, limit = _common(rows)
    head = f"{split} list, {limit}, greedy"
    lines = [
        f"| {head} | " + " | ".join(c for _, c in COLUMNS) + " | DTS | episodes |",
        "| --- |" + " ---: |" * (len(COLUMNS) + 2),
    ]
    for name, r in rows:
        label = f"**{name}**" if name == bold else name
        lines.append(_line(label, r))
        if per_kind is True or (per_kind is not False and name in per_kind):
            for kind in KINDS:
                if kind in r.get("per_kind", {}):
                    lines.append(_line(f"&nbsp;&nbsp;{kind}", r["per_kind"][kind]))
    return "\n".join(lines)


def format_targets(rows: Sequence[tuple[str, Mapping[str, Any]]]) -> str:
    """SR per target category (one line each, by name), one column per row, from the records.

    Each cell is ``SR (successes/episodes)``, ``-`` where a row has no episode of that category.
    Rows must share one split, step limit and episode count (``_common``).
    """
    split, limit = _common(rows)
    per_row: list[dict[str, list[int]]] = []
    for name, r in rows:
        if not r.get("records"):
            raise TableError(f"{name}: the result has no episode records (write it with --json)")
        counts: dict[str, list[int]] = {}
        for rec in r["records"]:
            c = counts.setdefault(rec["target"], [0, 0])
            c[0] += bool(rec["success"])
            c[1] += 1
        per_row.append(counts)
    lines = [
        f"| target ({split} list, {limit}) | " + " | ".join(n for n, _ in rows) + " |",
        "| --- |" + " ---: |" * len(rows),
    ]
    for target in sorted({t for counts in per_row for t in counts}):
        cells = []
        for counts in per_row:
            s, n = counts.get(target, (0, 0))
            cells.append(f"{s / n:.2f} ({s}/{n})" if n else "-")
        lines.append(f"| {target} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def format_paired(rows: Sequence[tuple[str, Mapping[str, Any]]], base: str) -> str:
    """Each row's SR minus that of row ``base``, paired over the same episodes.

    Both rows ran the same episode list, so the per-episode differences ``d`` (each -1, 0 or
    +1) carry the comparison: the table gives their mean, its standard error
    ``std(d, ddof=1) / sqrt(n)`` (far smaller than an unpaired one, as most episodes agree),
    and the episodes gained (row succeeds, base fails) and lost. Rows must share one split,
    step limit and episode count (``_common``) and the same episode ids.
    """
    split, limit = _common(rows)
    ids = {}
    for name, r in rows:
        recs = r.get("records") or []
        if not recs or any("episode_id" not in rec for rec in recs):
            raise TableError(f"{name}: the result has no episode records with ids (--json)")
        ids[name] = {rec["episode_id"]: bool(rec["success"]) for rec in recs}
    if base not in ids:
        raise TableError(f"--paired names no row: {base!r}; the rows are {sorted(ids)}")
    ref = ids[base]
    lines = [
        f"| against {base} ({split} list, {limit}) | SR | SR difference | standard error "
        "| gained | lost |",
        "| --- |" + " ---: |" * 5,
    ]
    for name, r in rows:
        if name == base:
            continue
        mine = ids[name]
        if mine.keys() != ref.keys():
            raise TableError(f"{name} and {base} ran different episodes: no pairing")
        d = [int(mine[k]) - int(ref[k]) for k in ref]
        n = len(d)
        mean = sum(d) / n
        se = math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1) / n) if n > 1 else math.nan
        gained, lost = d.count(1), d.count(-1)
        lines.append(
            f"| {name} | {_num(r['success'])} | {mean:+.3f} | {_num(se)} | {gained} | {lost} |"
        )
    return "\n".join(lines)


def _line(label: str, r: Mapping[str, Any]) -> str:
    cells = [_num(r.get(k)) for k, _ in COLUMNS] + [
        _num(r.get("dts"), 2),
        str(r.get("episodes", "-")),
    ]
    return f"| {label} | " + " | ".join(cells) + " |"


def _common(rows: Sequence[tuple[str, Mapping[str, Any]]]) -> tuple[str, str]:
    """The one split and step limit of all rows; a mix is an error (the rows would not compare)."""
    if not rows:
        raise TableError("no rows: give at least one NAME=RESULT.json")
    splits = {r["split"] for _, r in rows}
    limits = {r.get("max_steps") for _, r in rows}
    counts = {r["episodes"] for _, r in rows}
    if len(splits) > 1 or len(limits) > 1 or len(counts) > 1:
        detail = ", ".join(
            f"{n}: {r['split']}/{r['episodes']} eps/max_steps {r.get('max_steps')}" for n, r in rows
        )
        raise TableError(f"the rows come from different episode lists or limits ({detail})")
    (limit,) = limits
    return splits.pop(), f"{counts.pop()} episodes, " + (
        "env step limits (100; 200 in living rooms)" if limit is None else f"{limit}-step limit"
    )


def _num(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    """CLI (see the module docstring)."""
    p = argparse.ArgumentParser(prog="python -m agents.crest.tools.table", description=__doc__)
    p.add_argument("rows", nargs="+", metavar="NAME=RESULT.json", help="one row per eval result")
    p.add_argument("--overall", action="store_true", help="no per-kind rows")
    p.add_argument(
        "--kinds",
        action="append",
        metavar="NAME",
        help="per-kind rows only under the row of this name (repeatable; default: every row)",
    )
    p.add_argument("--bold", default="", help="the name of a row to print in bold")
    p.add_argument(
        "--targets",
        action="store_true",
        help="instead: SR per target category, one column per row (from the episode records)",
    )
    p.add_argument(
        "--paired",
        metavar="BASE",
        default="",
        help="instead: each row's SR against row BASE, paired episode by episode (difference, "
        "standard error, episodes gained and lost)",
    )
    args = p.parse_args(argv)
    try:
        rows = [load_row(a) for a in args.rows]
        names = {n for n, _ in rows}
        unknown = sorted(set(args.kinds or ()) - names)
        if unknown:
            raise TableError(f"--kinds names no row: {unknown}; the rows are {sorted(names)}")
        if args.bold and args.bold not in names:
            raise TableError(f"--bold names no row: {args.bold!r}; the rows are {sorted(names)}")
        per_kind: bool | set[str] = not args.overall if args.kinds is None else set(args.kinds)
        if args.targets and args.paired:
            raise TableError("--targets and --paired are two tables: give one")
        if args.paired:
            print(format_paired(rows, args.paired))
        elif args.targets:
            print(format_targets(rows))
        else:
            print(format_markdown(rows, per_kind=per_kind, bold=args.bold))
    except TableError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
