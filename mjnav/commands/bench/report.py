"""The report of ``mjnav bench``: run the workers, derive the ratios, check the targets, print."""

from __future__ import annotations

import importlib.util
import os
import platform
import resource
import subprocess
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from mjnav.commands.bench.spec import MINIWORLD_ENVS, TARGETS, BenchSpec, ratio
from mjnav.commands.bench.workers import run_worker


class _LoadMeter:
    """Busy CPU cores (from /proc/stat) and this process tree's own CPU time over a phase."""

    def __init__(self) -> None:
        self._t0 = time.perf_counter()
        self._busy0 = self._busy_seconds()
        self._own0 = self._own_seconds()

    @staticmethod
    def _busy_seconds() -> float | None:
        try:
            fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
        except OSError:
            return None
        ticks = [int(v) for v in fields[:8]]
        idle = ticks[3] + ticks[4]  # idle + iowait
        return (sum(ticks) - idle) / os.sysconf("SC_CLK_TCK")

    @staticmethod
    def _own_seconds() -> float:
        me = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime

    def result(self, extra_cpu_s: float = 0.0) -> dict[str, float | None]:
        """Averages over the phase, in cores; `extra_cpu_s` is CPU of ours not in our rusage."""
        wall = time.perf_counter() - self._t0
        own = (self._own_seconds() - self._own0 + extra_cpu_s) / wall
        busy1 = self._busy_seconds()
        busy = None if busy1 is None or self._busy0 is None else (busy1 - self._busy0) / wall
        return {
            "wall_s": round(wall, 2),
            "busy_cores": None if busy is None else round(busy, 2),
            "bench_cores": round(own, 2),
            "other_cores": None if busy is None else round(max(busy - own, 0.0), 2),
        }


def run_bench(spec: BenchSpec, *, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every measurement (each group in its own process) and return the JSON report."""
    import mujoco

    import mjnav

    timeout = 300 + 0.5 * spec.steps * spec.repeats + 0.2 * spec.loop_steps
    report: dict[str, Any] = {
        **asdict(spec),
        "cpu_count": os.cpu_count(),
        "load_avg_start": [round(x, 2) for x in os.getloadavg()],
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "versions": {"mjnav": mjnav.__version__, "mujoco": mujoco.__version__},
        "phases": {},
        "samples": {},
    }
    # The loop right before Miniworld: their ratio is a target, so they share the load best.
    groups = ["main", "loop"]
    mw_installed = importlib.util.find_spec("miniworld") is not None
    if spec.miniworld and mw_installed:
        groups.append("miniworld")
    groups += ["vec", "nativevec", "rss"]
    if spec.house:
        groups.append("house")
    for name in groups:
        log(f"  measuring: {name} ...")
        meter = _LoadMeter()
        try:
            part = run_worker(name, spec, timeout)
        except (RuntimeError, subprocess.TimeoutExpired) as err:
            if name != "miniworld":
                raise
            part = {"miniworld_error": str(err)[-1000:]}
        report["phases"][name] = meter.result(extra_cpu_s=part.pop("worker_cpu_s", 0.0))
        samples = part.pop("samples", {})
        report["samples"].update({k: [round(x, 2) for x in v] for k, v in samples.items()})
        report.update(part)
    for key in MINIWORLD_ENVS:
        report.setdefault(key, None)
    if not mw_installed:
        report["miniworld_error"] = "not installed (pip install 'mjnav[bench]')"
    elif not spec.miniworld:
        report["miniworld_error"] = "skipped (--no-miniworld)"
    report["load_avg_end"] = [round(x, 2) for x in os.getloadavg()]
    env_sps = report["env_rgb_sps"]
    report["env_over_raw"] = ratio(env_sps, report["raw_fps"])
    report["step_time_over_raw"] = ratio(report["raw_fps"], env_sps)
    report["detections_over_rgb"] = ratio(report["env_detections_sps"], env_sps)
    report["vec2_over_env"] = ratio(report["vec2_sps"], env_sps)
    report["vec2_over_vec1"] = ratio(report["vec2_sps"], report["vec1_sps"])
    for tag in ("", "_64"):  # mjnav's vector env against one env (_64: at --train-size)
        one = report.get(f"nvec_one{tag}_sps")
        for key in ("nvec2", "nvec8"):
            report[f"{key}{tag}_over_one"] = ratio(report.get(f"{key}{tag}_sps"), one)
    report["env_over_miniworld_oneroom"] = ratio(env_sps, report["miniworld_oneroom_sps"])
    report["env_over_miniworld_maze"] = ratio(env_sps, report["miniworld_maze_sps"])
    report["detections_time_over_rgb"] = ratio(env_sps, report["env_detections_sps"])
    report["loop_over_miniworld_oneroom"] = ratio(
        report["loop_sps"], report["miniworld_oneroom_sps"]
    )
    report["loop_over_miniworld_maze"] = ratio(report["loop_sps"], report["miniworld_maze_sps"])
    # What the CPU left free allows a vector env, ignoring its IPC: one env keeps `busy` cores
    # busy (llvmpipe threads included); n workers cannot use more than the free cores.
    cpu_ms, vec_phase = report.get("env_rgb_cpu_ms"), report["phases"].get("vec", {})
    if cpu_ms and env_sps and vec_phase.get("other_cores") is not None:
        busy = cpu_ms * env_sps / 1e3
        free = max((report["cpu_count"] or 1) - vec_phase["other_cores"], 0.0)
        report["env_rgb_cores_busy"] = busy
        report["free_cores_during_vec"] = free
        report["vec2_ceiling_over_env"] = min(2 * busy, free) / busy
    for tag in ("", "64"):  # a house step's time against the room's (``_worker_house``)
        report[f"house{tag}_step_over_room"] = ratio(
            report.get(f"room_rgb{tag}_sps"), report.get(f"house_rgb{tag}_sps")
        )
    report["targets"] = check_targets(report)
    return report


def check_targets(report: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each of ``TARGETS`` against the report's figure: met is None where the figure is missing."""
    out = {}
    for key, what, op, threshold in TARGETS:
        value = report.get(key)
        met = None
        if value is not None:
            met = {">=": value >= threshold, "<=": value <= threshold, "<": value < threshold}[op]
        out[key] = {"what": what, "value": value, "target": f"{op} {threshold:g}", "met": met}
    return out


def _fmt(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:,.{digits}f}"


class _Rows:
    """The table's rows: a measurement per second and in ms, a ratio, its target and mark."""

    def __init__(self, targets: dict[str, Any]) -> None:
        self.t = targets

    def target(self, key: str, unit: str = "") -> tuple[str, str]:
        """The target's text and its ok/MISS mark ('' where the key has no target)."""
        if key not in self.t:
            return "", ""
        op, threshold = self.t[key]["target"].split()
        met = self.t[key]["met"]
        return f"{op} {float(threshold):,g}{unit}", "" if met is None else ("ok" if met else "MISS")

    def row(
        self,
        name: str,
        sps: float | None,
        ratio: str = "",
        key: str = "",
        unit: str = "",
        note: str = "",
    ) -> str:
        ms = None if not sps else 1e3 / sps
        goal, flag = self.target(key, unit) if key else (note, "")
        return (
            f"{name:<42} {_fmt(sps):>10} {_fmt(ms, 3):>9}  {ratio:<22} {goal:<16} {flag}".rstrip()
        )

    def ms_row(self, name: str, ms: float | None, key: str = "", note: str = "") -> str:
        return self.row(name, None if not ms else 1e3 / ms, note, key, " ms")


def _x(a: float | None, what: str) -> str:
    return "" if a is None else f"{a:.2f} x {what}"


def format_table(report: dict[str, Any]) -> str:
    """The report as a plain-text table (what ``mjnav bench`` prints)."""
    lines = _header(report) + _measurements(report) + _details(report) + _profile(report)
    return "\n".join(lines)


def _header(report: dict[str, Any]) -> list[str]:
    size = report["size"]
    phases = report["phases"]
    other = [p["other_cores"] for p in phases.values() if p.get("other_cores") is not None]
    return [
        f"mjnav bench: {report['scene']}, {size}x{size}, "
        f"{report['steps']} steps x {report['repeats']} repeats (median), "
        f"{report['cpu_count']} CPUs, GL: {report.get('gl_renderer') or '?'}",
        f"load average {report['load_avg_start']} -> {report['load_avg_end']}; other processes "
        f"busy on {_fmt(min(other), 2) if other else '?'}-{_fmt(max(other), 2) if other else '?'}"
        " cores while measuring",
        "",
        f"{'measurement':<42} {'per s':>10} {'ms':>9}  {'ratio':<22} {'target':<16}",
    ]


def _measurements(report: dict[str, Any]) -> list[str]:
    r = _Rows(report["targets"])
    env = report["env_rgb_sps"]
    size, small = report["size"], report.get("train_size", 64)
    split = report.get("loop_scenes") or "?"
    if "," in split:
        split = f"{len(split.split(','))} scenes"
    return [
        r.row("raw mujoco.Renderer, rgb", report["raw_fps"]),
        r.row("raw mujoco.Renderer, segmentation", report["raw_seg_fps"]),
        r.row(
            "env rgb",
            env,
            _x(report["step_time_over_raw"], "raw time"),
            "step_time_over_raw",
            " x raw",
        ),
        r.row(
            "env rgb + detections",
            report["env_detections_sps"],
            _x(report["detections_time_over_rgb"], "rgb time"),
            "detections_time_over_rgb",
            " x rgb",
        ),
        r.row("env rgb, obs cache warm (hits)", report["cached_sps"], "", "cached_sps", "/s"),
        r.row("env rgb, obs cache first pass", report["cached_cold_sps"]),
        r.row(f"env rgb, {small} px", report.get("env_rgb64_sps")),
        r.row(
            f"env rgb + target + detections, {small} px",
            report.get("train_obs64_sps"),
            _x(ratio(report.get("env_rgb64_sps"), report.get("train_obs64_sps")), "rgb time"),
            "train_obs64_sps",
            "/s",
        ),
        r.row(
            f"user loop, {split}, {size} px (resets in)",
            report.get("loop_sps"),
            _x(report.get("loop_over_miniworld_oneroom"), "OneRoom"),
            "loop_over_miniworld_oneroom",
            " x OneRoom",
        ),
        r.row(
            "  the same loop against Miniworld Maze",
            None,
            _x(report.get("loop_over_miniworld_maze"), "Maze"),
            "loop_over_miniworld_maze",
            " x Maze",
        ),
        r.row(f"user loop, {split}, {small} px (resets in)", report.get("loop64_sps")),
        r.row(f"user loop, train, {size} px (resets in)", report.get("loop_train_sps")),
        r.ms_row("reset in a compiled scene (median)", report["reset_ms"], "reset_ms"),
        r.ms_row(
            "reset building a scene not cached (median)",
            report.get("switch_ms"),
            "switch_ms",
            f"first build {_fmt(report.get('switch_cold_ms'))} ms",
        ),
        r.ms_row(
            "reset into another kept scene (median)", report.get("switch_kept_ms"), "switch_kept_ms"
        ),
        r.ms_row(
            "reset into a first-built scene",
            report.get("switch_cold_ms"),
            "switch_cold_ms",
        ),
        *(
            r.row(
                f"mjnav vector env, {n} envs, {px} px (total)",
                report.get(f"nvec{n}{tag}_sps"),
                _x(report.get(f"nvec{n}{tag}_over_one"), "one env"),
                f"nvec{n}{tag}_over_one",
                " x one env",
            )
            for tag, px in (("", size), ("_64", small))
            for n in (2, 8)
        ),
        r.row("make_vec async x2 (total)", report["vec2_sps"], _x(report["vec2_over_env"], "env")),
        r.row("make_vec async x1", report["vec1_sps"], _x(ratio(report["vec1_sps"], env), "env")),
        r.row(
            "  (x2 ceiling from free CPU)",
            None,
            _x(report.get("vec2_ceiling_over_env"), "env"),
            note=f"{_fmt(report.get('free_cores_during_vec'), 2)} cores free",
        ),
        *(
            r.row(
                f"house {report.get('house')}, rgb, {px} px",
                report.get(f"house_rgb{tag}_sps"),
                _x(report.get(f"house{tag}_step_over_room"), "room time"),
                f"house{tag}_step_over_room",
                " x room",
            )
            for tag, px in (("", size), ("64", small))
            if report.get("house")
        ),
        r.row(
            "Miniworld OneRoom",
            report["miniworld_oneroom_sps"],
            _x(report["env_over_miniworld_oneroom"], "(env/mw)"),
        ),
        r.row(
            "Miniworld Maze",
            report["miniworld_maze_sps"],
            _x(report["env_over_miniworld_maze"], "(env/mw)"),
        ),
    ]


def _details(report: dict[str, Any]) -> list[str]:
    lines = [
        "",
        f"env rgb step: {_fmt(report.get('env_rgb_cpu_ms'), 3)} ms of CPU (all threads) per "
        f"step, i.e. {_fmt(report.get('env_rgb_cores_busy'), 2)} cores busy while stepping",
    ]
    for key in ("loop", "loop64", "loop_train"):
        loop = report.get(key)
        if loop:
            lines.append(
                f"user loop at {loop['size']} px: {loop['steps']} steps, {loop['episodes']} "
                f"episodes (mean {loop['mean_episode_steps']:.1f} steps), "
                f"{loop['resets_to_another_scene']} into another scene; per step "
                f"{loop['step_ms']:.3f} ms stepping + "
                f"{loop['reset_ms_per_step']:.3f} ms resetting (resets: same scene "
                f"{_fmt(loop['reset_same_scene_ms'])} ms, another "
                f"{_fmt(loop['reset_another_scene_ms'])} ms, medians)"
            )
    if report.get("house"):
        lines.append(
            f"house {report['house']}: first reset {_fmt(report.get('house_first_reset_ms'))} ms "
            "(plan, compose, compile or load from the disk cache, navmesh, fields, optimal "
            f"length), then median {_fmt(report.get('house_reset_optimal_ms'))} ms (max "
            f"{_fmt(report.get('house_reset_optimal_max_ms'))}) with the optimal length; "
            f"into another kept house {_fmt(report.get('house_switch_kept_ms'))} ms; "
            f"{_fmt(report.get('house_kept_mb'))} MB per kept house"
        )
    return [
        *lines,
        f"peak RSS per env: {_fmt(report['rss_mb'])} MB (imports alone "
        f"{_fmt(report['rss_import_mb'])} MB, env {_fmt(report['rss_env_mb'])} MB)",
        f"reset: first {_fmt(report['first_reset_ms'])} ms (scene compile + GL), then median "
        f"{_fmt(report['reset_ms'])} ms (max {_fmt(report['reset_max_ms'])}); with "
        f"compute_optimal_length (the default) median {_fmt(report['reset_optimal_ms'])} ms "
        f"(max {_fmt(report['reset_optimal_max_ms'])})",
    ]


def _profile(report: dict[str, Any]) -> list[str]:
    prof = report.get("profile")
    if not prof:
        return []
    names = list(prof)
    lines = [
        "",
        f"profile of the env step (cProfile, {prof[names[0]]['steps']} steps; its overhead "
        "inflates the Python parts), ms per step:",
        f"  {'part':<66}" + "".join(f"{n:>12}" for n in names),
    ]
    for i, r in enumerate(prof[names[0]]["rows"]):
        cells = "".join(f"{prof[n]['rows'][i]['ms_per_step']:>12.3f}" for n in names)
        lines.append(f"  {r['part']:<66}{cells}")
    return lines
