"""Run time against error (issue 7) on the default hopper and tumbler scenes.

    make bench         (python benchmarks/tradeoff.py --grid full)   hours to days: real-glass stiffness
    make bench-quick   (python benchmarks/tradeoff.py --grid quick)  about 30 min on 2 cores

Each knob is varied on its own: Young's modulus at the reference timestep
fraction; then, at the production (softest) modulus, the timestep fraction (of
the Rayleigh time), the engine, the MPI ranks and the output interval (hopper:
massflow rows; drum: dump frames), at the scene's own timestep fraction. The reference point is the
stiffest modulus at the smallest timestep of the grid. Every point is a real
granflow run (content-addressed under --out, so re-running the benchmark reuses
finished points and continues an interrupted one).

Per point: wall time of the engine, granflow's own time around it, particle-steps
per second (from the engine's "Loop time" lines), the answer with its standard
error and its error against the reference with the combined uncertainty. The
hopper runs a fixed discharge with one common window (no early stop), so that
every point measures the same thing. Writes benchmarks/results/tradeoff.{csv,md}
and tradeoff.png (wall time against error, Pareto front marked); the early-stop
saving and granflow's overhead go in the same report. Timings are figures, not
test assertions.
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
E_GLASS = 7.0e10  # Pa, soda-lime glass
HOPPER_WINDOW = (0.25, 1.1)  # s of discharge common to every hopper point
HOPPER_DISCHARGE = 1.15  # s simulated, fixed
GOAL = {"hopper": 0.03, "tumbler": 1.0}  # fast profile: within 3 % of the rate, 1 deg of the angle
GOAL_SPEEDUP = 10.0

# Knobs varied one at a time around the scene's own settings. E in Pa, dt as a
# fraction of the Rayleigh time, interval in s (hopper: record_interval; drum: dump interval).
GRIDS: dict[str, dict[str, dict[str, list[Any]]]] = {
    "full": {
        "hopper": {"E": [E_GLASS, E_GLASS / 10, E_GLASS / 100, E_GLASS / 1000, 5.0e6],
                   "dt": [0.05, 0.10, 0.20, 0.40], "engine": ["liggghts", "lammps"], "np": [1, 2],
                   "interval": [0.0025, 0.005, 0.02]},
        "tumbler": {"E": [E_GLASS, E_GLASS / 10, E_GLASS / 100, E_GLASS / 1000, 5.0e6],
                    "dt": [0.05, 0.10, 0.20, 0.40], "engine": ["liggghts", "lammps"], "np": [1, 2],
                    "interval": [0.025, 0.05, 0.1]},
    },
    # What fits about 30 min on 2 cores: the reference is 10x stiffer than the
    # default scene (not real glass) at 10 % of the Rayleigh time.
    "quick": {
        "hopper": {"E": [5.0e7, 5.0e6], "dt": [0.10, 0.20, 0.40], "engine": ["liggghts", "lammps"],
                   "np": [1, 2], "interval": []},
        "tumbler": {"E": [5.0e7, 5.0e6], "dt": [0.10, 0.40], "engine": ["liggghts"],
                    "np": [1], "interval": [0.1]},
    },
    # About 10 h on 2 cores: the reference is 100x the default scene (E = 500 MPa, 140x softer
    # than glass) at 10 % of the Rayleigh time; stiffness convergence up to real glass (5 GPa:
    # one fill, about 1.5 h per scene; 70 GPa: one fill, about 5.6 h per scene), the timestep down to 5 % at the default modulus, and fast
    # candidates that combine a stiffer grain with a long step (up to 80 %). The reference and
    # the cheapest candidates are replicated over fills ("replicate": (E, dt) -> number of
    # seeds) so that fill-to-fill scatter is in their error bars.
    "stiff": {
        kind: {"reference": (5.0e8, 0.10), "E": [E_GLASS, 5.0e9, 5.0e8, 5.0e7, 5.0e6],
               "dt": [0.05, 0.10, 0.20, 0.40], "engine": [], "np": [], "interval": [],
               "extra": [(5.0e7, 0.80), (5.0e7, 0.60), (5.0e7, 0.40), (5.0e7, 0.20)],
               "replicate": {(5.0e8, 0.10): 3, (5.0e7, 0.80): 4, (5.0e7, 0.60): 4, (5.0e7, 0.40): 4,
                             (5.0e6, 0.40): 4}
               # the hopper's single stiff fills all read 1.7-2.8 % below a three-fill reference:
               # two more reference fills and two more at 50 MPa say whether that is chance
               | ({(5.0e8, 0.10): 5, (5.0e7, 0.10): 3} if kind == "hopper" else {})}
        for kind in ("hopper", "tumbler")
    },
}
# Replicas after the scene's own seed (run.seed); LIGGGHTS derives its three prime seeds from each.
REPLICA_SEEDS = (2, 3, 4, 5, 6, 7, 8)


@dataclass(frozen=True)
class Point:
    kind: str
    E: float
    dt: float
    engine: str = "liggghts"
    np: int = 1
    interval: float | None = None
    tags: tuple[str, ...] = field(default=(), compare=False)
    #: run.seed for this fill; None: the scene's own (or --seed)
    seed: int | None = None

    def label(self) -> str:
        s = f"E={self.E:.3g} dt={self.dt:.0%} {self.engine}"
        s += f" np={self.np}" if self.np > 1 else ""
        s += f" interval={self.interval:g}s" if self.interval else ""
        return s

    def replica(self, seed: int | None) -> "Point":
        return Point(self.kind, self.E, self.dt, self.engine, self.np, self.interval, self.tags, seed)


def points_for(kind: str, grid: dict[str, list[Any]], base_dt: float) -> list[Point]:
    """Pure: the reference, then each knob varied on its own, then the grid's combined candidates
    ("extra": (E, dt) pairs); duplicates dropped, order kept. The reference is the grid's
    "reference" (E, dt), by default the stiffest modulus at the smallest timestep."""
    E_ref, dt_ref = grid.get("reference", (max(grid["E"]), min(grid["dt"])))
    E0 = min(grid["E"])  # the production stiffness: the softest one in the grid
    pts = [Point(kind, E_ref, dt_ref, tags=("reference",))]
    pts += [Point(kind, E, dt_ref, tags=("E",)) for E in grid["E"]]  # stiffness alone, at the reference dt
    pts += [Point(kind, E0, dt, tags=("dt",)) for dt in grid["dt"]]
    pts += [Point(kind, E0, base_dt, engine=e, tags=("engine",)) for e in grid["engine"]]
    pts += [Point(kind, E0, base_dt, np=n, tags=("np",)) for n in grid["np"]]
    pts += [Point(kind, E0, base_dt, interval=i, tags=("interval",)) for i in grid["interval"]]
    pts += [Point(kind, E, dt, tags=("E+dt",)) for E, dt in grid.get("extra", [])]
    seen: dict[Point, Point] = {}
    for p in pts:
        if p in seen:
            q = seen[p]
            seen[p] = Point(q.kind, q.E, q.dt, q.engine, q.np, q.interval, q.tags + p.tags)
        else:
            seen[p] = p
    return list(seen.values())


def pareto(costs: list[float], errors: list[float]) -> list[bool]:
    """Pure: True where no other point is at least as cheap and as accurate and better in one."""
    out = []
    for i, (c, e) in enumerate(zip(costs, errors)):
        dominated = any((c2 <= c and e2 <= e) and (c2 < c or e2 < e)
                        for j, (c2, e2) in enumerate(zip(costs, errors)) if j != i)
        out.append(not dominated)
    return out


def choose_fast(rows: list[dict[str, Any]], bound: float, speedup: float) -> dict[str, Any] | None:
    """Pure: the cheapest point within ``bound`` of the reference (|error| + 1 sigma) that is at
    least ``speedup`` times cheaper; else the cheapest within the bound (caller reports the miss)."""
    ref = next(r for r in rows if "reference" in r["tags"])
    ok = [r for r in rows if r is not ref and r["abs_err"] + r["err_sigma"] <= bound]
    if not ok:
        return None
    fast = [r for r in ok if r["cost_s"] * speedup <= ref["cost_s"]]
    return min(fast or ok, key=lambda r: r["cost_s"])


MEASURING = ("discharge", "rotate", "measure")  # deck phases whose bed is dense and flowing


def loop_lines(run_dir: Path) -> Iterator[tuple[float, int, int, int, str]]:
    """(seconds, procs, steps, atoms, phase) of every engine "Loop time" line in a run's logs
    (a resumed run's earlier attempts' too)."""
    for log in sorted(run_dir.glob("log.*")):
        yield from loop_lines_of(log)


def loop_lines_of(log: Path) -> Iterator[tuple[float, int, int, int, str]]:
    """(seconds, procs, steps, atoms, phase) of every "Loop time" line of one engine log."""
    from granflow.engines.logwatch import LogFollower

    yield from LogFollower(log).poll().loops


def loop_stats(run_dir: Path) -> tuple[float, float, int]:
    """(engine loop seconds, particle-steps, procs) summed over every run command's Loop line."""
    secs = psteps = 0.0
    procs = 1
    for sec, procs, steps, atoms, _ in loop_lines(run_dir):
        secs += sec
        psteps += steps * atoms
    return secs, psteps, procs


def earlier_attempts_s(run_dir: Path) -> float:
    """Engine loop seconds of a resumed run's earlier attempts (their kept logs, log.partNNN.*).
    Each of their finished run commands ended in a checkpoint the run resumed from; what an
    attempt ran after its last one was lost and is not counted (it was run again)."""
    return sum(sec for log in sorted(run_dir.glob("log.part*")) for sec, *_ in loop_lines_of(log))


def engine_span_by_files(run_dir: Path, engine: str) -> float | None:
    """Wall-clock seconds from the last attempt's deck being written to its log's last write,
    from the files' times: the engine's span on the same clock as a manifest's started/ended
    (its exit after the last log line, some 0.1 s, then counts as granflow's)."""
    from granflow.pipeline import DECK_NAME, LOG_NAME

    decks = sorted(run_dir.glob(f"in.resume*.{engine}")) or [run_dir / DECK_NAME[engine]]
    log = run_dir / LOG_NAME[engine]
    try:
        return log.stat().st_mtime - decks[-1].stat().st_mtime
    except OSError:
        return None


def overhead(scene: Any, manifest: dict[str, Any], loop_s: float, earlier_s: float = 0.0,
             run_dir: Path | None = None) -> dict[str, float]:
    """granflow's own seconds around the engine's loop, in parts.

    render: deck, meshes and plan, timed again here into a scratch folder; around: following
    the log, the stability and early-stop checks, the analysis and the manifest (the
    manifest's span minus the engine's, both on one clock); engine_setup: the engine's time outside
    its loops (start-up, mesh reading, the set-up of each chunked run command), from the
    engine time of every attempt (``earlier_s`` [s]: the loops of those before the last).
    """
    import tempfile

    from granflow.pipeline import render

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.monotonic()
        render(scene, Path(tmp) / "r")
        render_s = time.monotonic() - t0
    re = manifest.get("reanalysed")
    if re:  # engine and analysis ran at different times: count the two spans around them
        around = (re["engine_ended"] - manifest["started"] - manifest["wall_time_s"]
                  + manifest["ended"] - re["at"])
    elif manifest.get("elapsed_s") is not None:  # one clock for both spans
        around = manifest["elapsed_s"] - manifest["wall_time_s"]
    else:  # older manifests: both spans on the wall clock, the engine's from its files' times
        span = engine_span_by_files(run_dir, scene.engine) if run_dir is not None else None
        around = manifest["ended"] - manifest["started"] - (manifest["wall_time_s"] if span is None else span)
    around = max(0.0, around)
    own = render_s + around
    return {"render_s": render_s, "around_s": around, "granflow_s": own,
            "granflow_fraction": own / loop_s if loop_s else float("nan"),
            "engine_setup_s": max(0.0, manifest["wall_time_s"] + earlier_s - loop_s)}


def engine_finished(run_dir: Path) -> bool:
    """Whether a failed single-rank LIGGGHTS run's engine finished its deck: its engine.json
    says so (exit status 0); runs older than engine.json by the log's closing GRANFLOW DONE."""
    import json

    try:
        rec = json.loads((run_dir / "engine.json").read_text())
    except (OSError, ValueError):
        log = run_dir / "log.liggghts"
        return log.exists() and "GRANFLOW DONE" in log.read_text(errors="replace")
    return rec.get("exit_status") == 0 and "liggghts" in str(rec.get("version", "")).lower()


def throughput_by_size(roots: list[Path]) -> list[dict[str, Any]]:
    """Particle-steps per second against particle count, from every single-rank LIGGGHTS run
    under ``roots`` whose engine finished: each run command's Loop line in a measuring phase
    (discharge, rotation) is one sample (hopper discharges sweep the count down as particles leave). Median per
    logarithmic bin of the count."""
    import json
    import statistics

    samples: list[tuple[int, float, str]] = []
    runs: list[tuple[Path, str]] = []
    for root in roots:
        for man in Path(root).rglob("manifest.json"):
            try:
                m = json.loads(man.read_text())
            except (OSError, ValueError):
                continue
            if m.get("status") == "complete" and m.get("np") == 1 and m.get("engine") == "liggghts":
                runs.append((man.parent, m.get("kind", "")))
        # the engine's speed does not depend on the analysis: a run whose engine finished
        # its deck counts even if its numbers could not be measured (a short probe)
        for failed in Path(root).rglob("failed.json"):
            if engine_finished(failed.parent):
                runs.append((failed.parent, failed.parent.name.split("-")[0]))
    for run_dir, kind in runs:
        for sec, procs, steps, atoms, phase in loop_lines(run_dir):
            # only the measuring phases: a dense, flowing bed (insertion and settling, with
            # few contacts while the bed falls, run up to twice as fast per particle)
            if phase in MEASURING and procs == 1 and steps >= 200 and sec > 0.2:
                samples.append((atoms, steps * atoms / sec, kind))
    bins: dict[int, list[tuple[int, float, str]]] = {}
    for s_ in samples:
        bins.setdefault(round(4 * math.log10(s_[0])), []).append(s_)
    out = []
    for b in sorted(bins):
        v = bins[b]
        out.append({"n_particles": int(statistics.median(x[0] for x in v)),
                    "psteps_per_s": statistics.median(x[1] for x in v),
                    "q25": statistics.quantiles([x[1] for x in v], n=4)[0] if len(v) > 1 else v[0][1],
                    "q75": statistics.quantiles([x[1] for x in v], n=4)[2] if len(v) > 1 else v[0][1],
                    "samples": len(v), "kinds": " ".join(sorted({x[2] for x in v}))})
    return out


def scene_data(p: Point, seed: int | None) -> dict[str, Any]:
    from granflow.scene import load_yaml

    d = load_yaml(ROOT / "inputs" / f"{p.kind}.yaml")
    d["engine"] = p.engine
    d["material"]["youngs_modulus"] = p.E
    d["run"]["timestep_fraction"] = p.dt
    seed = p.seed if p.seed is not None else seed
    if seed is not None:
        d["run"]["seed"] = seed
    if p.kind == "hopper":
        d["run"]["discharge"] = {"duration": HOPPER_DISCHARGE, "end_fraction": 0.0,
                                 "record_interval": p.interval or 0.005, "target_rel_error": None}
    elif p.interval:
        d["run"]["dump"]["interval"] = p.interval
    return d


def measure(p: Point, seed: int | None, out: Path, report_only: bool = False) -> dict[str, Any]:
    """Run (or reuse) one grid point; its answer, timings and throughput."""
    seed = p.seed if p.seed is not None else seed
    row: dict[str, Any] = {"kind": p.kind, "label": p.label(), "E_Pa": p.E, "dt_fraction": p.dt,
                           "engine": p.engine, "np": p.np, "interval_s": p.interval or "",
                           "tags": " ".join(p.tags), "seed": seed if seed is not None else ""}
    return row | run_data(p.kind, scene_data(p, seed), p.np, out, p.label(), window=p.kind == "hopper",
                          report_only=report_only)


def run_data(kind: str, data: dict[str, Any], np: int, out: Path, label: str, *, window: bool,
             report_only: bool = False) -> dict[str, Any]:
    """Run (or reuse) one scene mapping; a failed run gives a row without an answer. With
    ``report_only`` a run that is not complete is not started: its row says so."""
    import warnings

    from granflow import rundir
    from granflow.errors import GranflowError
    from granflow.flowrate import flowrate_from_massflow
    from granflow.pipeline import run_dir_for, run_scene
    from granflow.scene import scene_from_dict

    unit = "g/s" if kind == "hopper" else "deg"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # timestep warnings above 20 %: the point of the benchmark
        scene = scene_from_dict(data, source=label)
        try:
            if report_only and not rundir.is_complete(run_dir_for(scene, out / f"np{np}")):
                raise GranflowError(NOT_FINISHED)
            r = run_scene(scene, out / f"np{np}", np=np, progress=False)
        except GranflowError as e:
            return {"value": None, "stderr": None, "unit": unit, "failed": str(e).splitlines()[0][:200],
                    "cost_s": float("nan"), "psteps_per_s": float("nan"), "engine_wall_s": float("nan")}
    m = r.manifest
    loop_s, psteps, _ = loop_stats(r.run_dir)
    earlier = earlier_attempts_s(r.run_dir)  # a resumed run: its cost is every attempt's
    row: dict[str, Any] = {"n_particles": m["results"].get("n_particles", ""),
                           "engine_wall_s": m["wall_time_s"] + earlier, "loop_s": loop_s,
                           "psteps_per_s": psteps / loop_s if loop_s else float("nan"), "psteps": psteps,
                           "attempts": 1 + len(m.get("resumed_from") or []),
                           "reused": r.reused, "run_dir": str(r.run_dir), "unit": unit, "failed": ""}
    row.update(overhead(scene, m, loop_s, earlier, r.run_dir))
    row["cost_s"] = row["engine_wall_s"] * np  # core-seconds
    if kind == "hopper" and window:
        w = flowrate_from_massflow(r.run_dir / "massflow.txt", window=HOPPER_WINDOW)
        row.update(value=w.mass_rate_kg_s * 1e3, stderr=w.mass_rate_stderr_kg_s * 1e3)
    elif kind == "hopper":
        row.update(value=r.results["mass_rate_kg_s"] * 1e3, stderr=r.results["mass_rate_stderr_kg_s"] * 1e3)
    else:
        row.update(value=r.results.get("angle_deg"), stderr=r.results.get("angle_stderr_deg"),
                   regime=r.results.get("regime"))
    row["early_stop"] = (m.get("early_stop") or {}).get("reason", "")
    return row


#: The reason in the row of a point that --report-only found unfinished.
NOT_FINISHED = "not finished yet (--report-only starts nothing)"
#: Early-stopping targets compared with a full-length run: the shipped one first.
EARLY_TARGETS = {"hopper": [0.02, 0.03], "tumbler": [0.5]}


def early_stop_runs(kind: str, out: Path, report_only: bool = False) -> list[dict[str, Any]]:
    """The default scene stopped early at each of EARLY_TARGETS[kind] (hopper: the rate's
    relative stderr, as shipped 2 %; drum: the angle's stderr in deg), then run to its full length."""
    from granflow.scene import load_yaml

    rows = []
    for target in EARLY_TARGETS[kind] + [None]:
        d = load_yaml(ROOT / "inputs" / f"{kind}.yaml")
        if kind == "hopper":
            d["run"]["discharge"]["target_rel_error"] = target
            mode = "full length" if target is None else f"early stop at {target:.0%}"
        else:
            d["run"].setdefault("rotate", {})["target_stderr_deg"] = target
            mode = "full length" if target is None else f"early stop at {target:g} deg"
        rows.append({"kind": kind, "label": f"default {kind}, {mode}", "target": target} |
                    run_data(kind, d, 1, out, f"{kind} {mode}", window=False, report_only=report_only))
    return rows


def combine_fills(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Pure: one row for a point run on several fills (seeds).

    The answer is the mean over the fills that gave one; its standard error is the larger of
    the fills' spread over sqrt(n) (which holds fill-to-fill scatter) and the combined
    within-run errors over n. Costs and speeds are per run (the mean of the fills)."""
    import statistics

    good = [r for r in rows if r.get("value") is not None]
    out = dict(rows[0])
    out["fills"] = len(good)
    out["fill_values"] = ";".join(f"{r['value']:.4g}" for r in good)
    out["failed_fills"] = len(rows) - len(good)
    if not good:
        return out
    n = len(good)
    vals = [r["value"] for r in good]
    within = math.sqrt(sum(r["stderr"] ** 2 for r in good)) / n
    sd = statistics.stdev(vals) if n > 1 else float("nan")
    out.update(value=statistics.fmean(vals), stderr=max(within, sd / math.sqrt(n)) if n > 1 else within,
               fill_sd=sd, within_stderr=statistics.fmean(r["stderr"] for r in good), failed="")
    for k in ("cost_s", "engine_wall_s", "loop_s", "psteps_per_s", "granflow_s", "granflow_fraction",
              "render_s", "around_s", "engine_setup_s"):
        if all(isinstance(r.get(k), (int, float)) for r in good):
            out[k] = statistics.fmean(r[k] for r in good)
    return out


def fill_scatter(rows: list[dict[str, Any]]) -> float:
    """Pure: fill-to-fill standard deviation beyond the within-run error, pooled over the
    replicated rows (0 when none): sqrt(mean(max(0, sd^2 - within^2)))."""
    ex = [max(0.0, r["fill_sd"] ** 2 - r["within_stderr"] ** 2) for r in rows
          if r.get("fills", 1) > 1 and math.isfinite(r.get("fill_sd", float("nan")))]
    return math.sqrt(sum(ex) / len(ex)) if ex else 0.0


def add_fill_scatter(rows: list[dict[str, Any]], sigma_fill: float) -> None:
    """Single-fill rows get the pooled fill-to-fill scatter added to their standard error;
    replicated rows get at least hypot(within, sigma_fill) / sqrt(n), since the spread of
    three or four fills alone can come out small by chance."""
    for r in rows:
        if r.get("value") is None or sigma_fill <= 0:
            continue
        n = r.get("fills", 1)
        if n == 1:
            r["within_stderr"] = r["stderr"]
            r["stderr"] = math.hypot(r["stderr"], sigma_fill)
        else:
            r["stderr"] = max(r["stderr"], math.hypot(r["within_stderr"], sigma_fill) / math.sqrt(n))


def with_errors(rows: list[dict[str, Any]]) -> None:
    """Add the error against the reference and its 1-sigma uncertainty (relative for the hopper)."""
    ref = next(r for r in rows if "reference" in r["tags"])
    for r in rows:
        if r["value"] is None:
            r.update(err=float("nan"), abs_err=float("inf"), err_sigma=float("nan"))
            continue
        if r["kind"] == "hopper":
            err = r["value"] / ref["value"] - 1
            sig = math.hypot(r["stderr"] / ref["value"], ref["stderr"] * r["value"] / ref["value"] ** 2)
        else:
            err = r["value"] - ref["value"]
            sig = math.hypot(r["stderr"], ref["stderr"])
        if r is ref:
            err, sig = 0.0, 0.0
        r.update(err=err, abs_err=abs(err), err_sigma=sig)


def plot(rows_by_kind: dict[str, list[dict[str, Any]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows_by_kind), figsize=(6 * len(rows_by_kind), 4.5), squeeze=False)
    for ax, (kind, rows) in zip(axes[0], rows_by_kind.items()):
        unit = "%" if kind == "hopper" else "deg"
        scale = 100 if kind == "hopper" else 1
        ok = [r for r in rows if math.isfinite(r["abs_err"])]
        front = pareto([r["cost_s"] for r in ok], [r["abs_err"] for r in ok])
        for r, f in zip(ok, front):
            ax.errorbar(r["cost_s"], r["abs_err"] * scale, yerr=r["err_sigma"] * scale, fmt="o",
                        color="C3" if f else "C0", ms=6 if f else 4, capsize=2)
            ax.annotate(r["label"].replace(" liggghts", ""), (r["cost_s"], r["abs_err"] * scale),
                        fontsize=6, xytext=(3, 3), textcoords="offset points")
        fr = sorted((r for r, f in zip(ok, front) if f), key=lambda r: r["cost_s"])
        ax.plot([r["cost_s"] for r in fr], [r["abs_err"] * scale for r in fr], "C3--", lw=1, label="Pareto front")
        ax.axhline(GOAL[kind] * scale, color="grey", lw=0.8, ls=":", label=f"goal {GOAL[kind] * scale:g} {unit}")
        ax.set_xscale("log")
        ax.set_xlabel("cost [core-seconds of engine wall time]")
        ax.set_ylabel(f"|error| against the reference [{unit}]")
        ax.set_title(f"default {kind}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def err_text(r: dict[str, Any], kind: str, unit: bool = False) -> str:
    """A row's error against the reference with its 1-sigma uncertainty: % for the rate, deg for the angle."""
    if kind == "hopper":
        return f"{r['err']:+.1%} +/- {r['err_sigma']:.1%}"
    return f"{r['err']:+.2f} +/- {r['err_sigma']:.2f}" + (" deg" if unit else "")


def fmt(x: Any, spec: str) -> str:
    return "" if x in ("", None) or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def report(rows_by_kind: dict[str, list[dict[str, Any]]], args: argparse.Namespace, version: str,
           scatter: dict[str, float] | None = None) -> str:
    lines = ["# Run time against error\n",
             f"`python benchmarks/tradeoff.py --grid {args.grid}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
             f"{platform.machine()} with {args.jobs} run(s) side by side; {version}.\n",
             *(["Regenerated with `--report-only`: finished points read back from their run directories, "
                "nothing run; the rendering part of granflow's own time is timed again now, on a machine that may "
                "be busy (here with the unfinished points' runs).\n"] if getattr(args, "report_only", False) else []),
             "Cost = engine wall time x ranks (core-seconds) of one run. The reference is the grid's reference point "
             "(its stiffest modulus, at its smallest timestep unless stated). Errors are against that reference, "
             "+/- 1 sigma.\n"]
    scatter = scatter or {}
    if any(scatter.values()):
        lines.append("Points marked with several fills were run from that many random fills (seeds); their answer "
                     "is the mean and its error bar the larger of the fills' spread / sqrt(n) and the within-run "
                     "errors. The fill-to-fill scatter beyond the within-run error, pooled over those points ("
                     + ", ".join(f"{k}: {v:.3g} {'g/s' if k == 'hopper' else 'deg'}" for k, v in scatter.items())
                     + "), is added to the error bar of every single-fill point, the reference included.\n")
    else:
        lines.append("One fill per point: the error bar is the combined within-run standard errors, so fill-to-fill "
                     "scatter (about 2 % for the hopper rate, see crosscheck.md) is not in it.\n")
    for kind, rows in rows_by_kind.items():
        ok = [r for r in rows if math.isfinite(r["abs_err"])]
        front = dict(zip(map(id, ok), pareto([r["cost_s"] for r in ok], [r["abs_err"] for r in ok])))
        ref = next(r for r in rows if "reference" in r["tags"])
        unit = rows[0]["unit"]
        lines += [f"\n## Default {kind}\n",
                  f"| point | varied | fills | {kind} answer [{unit}] | error | cost [core-s] | speed-up | particle-steps/s | granflow s | Pareto |",
                  "|---|---|---:|---|---|---:|---:|---:|---:|---|"]
        for r in rows:
            e = (err_text(r, kind) if math.isfinite(r["abs_err"])
                 else "not finished yet" if r.get("failed") == NOT_FINISHED else "no answer")
            lines.append(f"| {r['label']} | {r['tags']} | {r.get('fills', 1)} | {fmt(r['value'], '.2f')} +/- {fmt(r['stderr'], '.2f')} | {e} | "
                         f"{r['cost_s']:.0f} | {ref['cost_s'] / r['cost_s']:.1f} | {r['psteps_per_s']:.3g} | "
                         f"{fmt(r.get('granflow_s'), '.1f')} | {'yes' if front.get(id(r)) else ''} |")
        fast = choose_fast(rows, GOAL[kind], GOAL_SPEEDUP)
        bound = f"{GOAL[kind]:.0%}" if kind == "hopper" else f"{GOAL[kind]:g} deg"
        if fast is None:
            cheap = min((r for r in ok if front.get(id(r))), key=lambda r: r["cost_s"])
            lines.append(f"\nNo point is shown to be within {bound} of the reference (|error| + 1 sigma). "
                         f"Cheapest point on the Pareto front: {cheap['label']}, "
                         f"{ref['cost_s'] / cheap['cost_s']:.1f}x cheaper, error {err_text(cheap, kind, unit=True)}.")
        else:
            sp = ref["cost_s"] / fast["cost_s"]
            verdict = "meets" if sp >= GOAL_SPEEDUP else "misses"
            lines.append(f"\n**fast {kind}**: {fast['label']}: {sp:.1f}x cheaper than the reference, error "
                         f"{err_text(fast, kind, unit=True)}; {verdict} the goal of {GOAL_SPEEDUP:g}x "
                         f"within {bound}.")
    return "\n".join(lines) + "\n"


def full_length_runs(out: Path, name: str) -> Iterator[Path]:
    """Run directories under ``out`` of the scene ``name`` that ran to their full length
    (complete, not stopped early)."""
    import json

    for man in sorted(Path(out).rglob("manifest.json")):
        try:
            m = json.loads(man.read_text())
        except (OSError, ValueError):
            continue
        if m.get("name") == name and not m.get("early_stop"):
            yield man.parent


def replay_early_stops(out: Path) -> list[dict[str, Any]]:
    """Early stopping replayed on every full-length default-hopper table under ``out``: for each
    target of EARLY_TARGETS, how many runs it stops, when, and how far the stopped answer sits
    from the same run's HOPPER_WINDOW rate in units of its own error (the decision depends
    only on the table, so this is what those runs would have done)."""
    import statistics
    import warnings

    from granflow.earlystop import first_hopper_stop, hopper_answer
    from granflow.flowrate import batch_rate, read_massflow
    from granflow.scene import load_yaml, scene_from_dict

    import hashlib

    tables, seen = [], set()
    for run_dir in full_length_runs(out, "hopper-default"):
        path = run_dir / "massflow.txt"
        digest = hashlib.sha256(path.read_bytes()).hexdigest()  # scenes that differ only in the target
        tab = read_massflow(path)
        if tab.time[-1] >= HOPPER_WINDOW[1] and digest not in seen:
            seen.add(digest)
            tables.append(tab)
    rows = []
    for target in EARLY_TARGETS["hopper"]:
        d = load_yaml(ROOT / "inputs" / "hopper.yaml")
        d["run"]["discharge"]["target_rel_error"] = target
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = scene_from_dict(d).run.discharge
            stops, z = [], []
            for tab in tables:
                st = first_hopper_stop(tab.time, tab.mass, tab.count, run)
                if st is None:
                    continue
                r = hopper_answer(tab.time, tab.mass, tab.count, st["until_s"], run)
                full = batch_rate(tab.time, tab.mass, HOPPER_WINDOW)[0]
                stops.append(st["until_s"])
                z.append((r.mass_rate_kg_s - full) / r.mass_rate_stderr_kg_s)
        rows.append({"target": target, "runs": len(tables), "stopped": len(stops),
                     "median_stop_s": statistics.median(stops) if stops else float("nan"),
                     "z_mean": statistics.fmean(z) if z else float("nan"),
                     "z_sd": statistics.stdev(z) if len(z) > 1 else float("nan")})
    return rows


def replay_drum_early_stops(out: Path) -> list[dict[str, Any]]:
    """The drum's early stop replayed on the per-frame angles of every full-length default-drum
    run under ``out`` (results.json's per_frame_deg): for each target of EARLY_TARGETS, how many
    runs it stops, after what share of their frames, and how far the stopped angle sits from the
    same run's whole-run angle in units of its own error."""
    import json
    import statistics
    import warnings

    from granflow.earlystop import first_drum_stop
    from granflow.repose import correlated_mean
    from granflow.scene import load_yaml, scene_from_dict

    runs, seen = [], set()
    for run_dir in full_length_runs(out, "tumbler-default"):
        try:
            res = json.loads((run_dir / "results.json").read_text())
        except (OSError, ValueError):
            continue
        key = tuple(res.get("per_frame_deg") or ())
        if key and key not in seen:  # scenes that differ only in the target ran the same frames
            seen.add(key)
            runs.append(res)
    rows = []
    for target in EARLY_TARGETS["tumbler"]:
        d = load_yaml(ROOT / "inputs" / "tumbler.yaml")
        d["run"].setdefault("rotate", {})["target_stderr_deg"] = target
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rot = scene_from_dict(d).run.rotate
        shares, z = [], []
        for res in runs:
            angles = res["per_frame_deg"]
            st = first_drum_stop(angles, rot)
            if st is None:
                continue
            mean, se = correlated_mean(angles[:st["frames_used"]])
            shares.append(st["frames_used"] / len(angles))
            z.append((mean - res["angle_deg"]) / se)
        rows.append({"target": target, "runs": len(runs), "stopped": len(shares),
                     "median_share": statistics.median(shares) if shares else float("nan"),
                     "z_mean": statistics.fmean(z) if z else float("nan"),
                     "z_sd": statistics.stdev(z) if len(z) > 1 else float("nan"),
                     "profile": frame_profile([r["per_frame_deg"] for r in runs])})
    return rows


def frame_profile(series: list[list[float]]) -> list[float]:
    """Pure: frame by frame, the mean over runs of the angle minus its run's mean [deg], over
    the runs with the most common number of frames ([] with fewer than two such runs): what
    the runs share at the same moment after they start turning."""
    import statistics

    if not series:
        return []
    n = statistics.mode(len(s) for s in series)
    same = [s for s in series if len(s) == n]
    if len(same) < 2:
        return []
    dev = [[a - statistics.fmean(s) for a in s] for s in same]
    return [statistics.fmean(col) for col in zip(*dev)]


def extra_sections(early: list[dict[str, Any]], rows_by_kind: dict[str, list[dict[str, Any]]],
                   sizes: list[dict[str, Any]], startup_s: float, replay: list[dict[str, Any]] | None = None,
                   drum_replay: list[dict[str, Any]] | None = None) -> str:
    lines = ["\n## Early stopping against a full-length run\n",
             "The default scenes stopped early (hopper: once the rate's relative standard error, pooled over the "
             "checks so far, is below the target on three checks 0.05 s of discharge apart, as shipped 2 %; drum: the angle's standard error, "
             "here run.rotate.target_stderr_deg = 0.5, checked at every frame) and the same scenes run to their "
             "full length. Checks sit at fixed points of simulated time and the answer uses the data up to the "
             "stopping check, so these figures do not depend on the machine's speed.\n",
             "| run | answer | engine wall s | stopped because |", "|---|---|---:|---|"]
    for r in early:
        ans = "failed: " + r["failed"] if r.get("failed") else f"{r['value']:.2f} +/- {r['stderr']:.2f} {r['unit']}"
        lines.append(f"| {r['label']} | {ans} | {r['engine_wall_s']:.0f} | {r.get('early_stop', '') or 'full length'} |")
    for kind in sorted({r["kind"] for r in early}):
        ok = [r for r in early if r["kind"] == kind and not r.get("failed")]
        full = next((r for r in ok if r.get("target") is None), None)
        for a in (r for r in ok if r.get("target") is not None and full is not None):
            if not a.get("early_stop"):
                lines.append(f"\n{a['label']}: the target was not reached before the end of the run; no saving.")
                continue
            z = (a["value"] - full["value"]) / math.hypot(a["stderr"], full["stderr"])
            lines.append(f"\n{a['label']}: saves {1 - a['psteps'] / full['psteps']:.0%} of the engine's "
                         f"particle-steps ({1 - a['engine_wall_s'] / full['engine_wall_s']:.0%} of the wall time, "
                         f"which depends on what else the machine ran); the answers differ by {z:+.1f} sigma.")
    if replay:
        lines += ["\nReplayed on the discharge tables of every full-length default-hopper run of the benchmark "
                  f"(any modulus and step, {replay[0]['runs']} tables; the decision depends only on the table): "
                  f"how often each target stops a run, when, and how far the stopped answer sits from the same "
                  f"run's {HOPPER_WINDOW[0]}-{HOPPER_WINDOW[1]} s rate, in units of its own error.\n",
                  "| target | runs stopped | median stop [s of discharge] | (early - full) / sigma: mean | sd |",
                  "|---|---:|---:|---:|---:|"]
        lines += [f"| {r['target']:.0%} | {r['stopped']} of {r['runs']} | {r['median_stop_s']:.2f} | "
                  f"{r['z_mean']:+.2f} | {r['z_sd']:.2f} |" for r in replay]
    if drum_replay:
        lines += ["\nThe drum's rule replayed on the per-frame angles of every full-length default-drum run of the "
                  f"benchmark ({drum_replay[0]['runs']} runs): how often it stops a run, after what share of its "
                  "frames, and how far the stopped angle sits from the same run's whole-run angle, in units of its "
                  "own error.\n",
                  "| target | runs stopped | median share of the frames | (early - full) / sigma: mean | sd |",
                  "|---|---:|---:|---:|---:|"]
        lines += [f"| {r['target']:g} deg | {r['stopped']} of {r['runs']} | {r['median_share']:.0%} | "
                  f"{r['z_mean']:+.2f} | {r['z_sd']:.2f} |" for r in drum_replay]
        prof = drum_replay[0].get("profile") or []
        if prof:
            lines.append("\nWhat the runs share frame by frame (mean over the runs of the angle minus its run's mean, "
                         f"deg, frames 1-{len(prof)} of the measurement): " + " ".join(f"{x:+.2f}" for x in prof)
                         + ". The runs all start turning from rest at the same moment, so their slumps keep in step "
                         "and a stop right after a shared dip does not average it out.")
    lines += ["\n## granflow's own overhead\n",
              "Seconds granflow spends around the engine's loop, per run: rendering (deck, plan, meshes from the "
              "cache), following the log with the stability and early-stop checks, the analysis and the manifest; "
              f"plus the CLI's Python start-up ({startup_s:.2f} s, `python -m granflow --version`). The engine's own "
              "time outside its loop (start-up, mesh reading, the set-up of each chunked `run`) is listed apart.\n",
              "| run | engine loop s | granflow s | granflow / loop | with start-up | engine outside its loop s |",
              "|---|---:|---:|---:|---:|---:|"]
    for kind, rows in rows_by_kind.items():
        for r in rows:
            if r.get("failed") or not r.get("loop_s"):
                continue
            lines.append(f"| {kind}: {r['label']} | {r['loop_s']:.1f} | {r['granflow_s']:.2f} | "
                         f"{r['granflow_fraction']:.2%} | {(r['granflow_s'] + startup_s) / r['loop_s']:.2%} | "
                         f"{r['engine_setup_s']:.1f} |")
    lines += ["\n## Cost against size\n",
              "Particle-steps per second (one core, LIGGGHTS) against the particle count, from every run command "
              "in a measuring phase (hopper discharge, drum rotation: a dense, flowing bed) of the single-rank runs "
              "found under runs/ whose engine finished (median and quartiles per bin; a hopper's discharge samples "
              "each count from full to half; the 100 000-particle point is the short probe "
              "benchmarks/scenes/size_100k.yaml, two samples). Linear cost means a flat line. These runs mix scenes "
              "(sizes, moduli, geometries); `make bench-size` (cost_vs_size.md) scales one scene family instead.\n",
              "| particles | particle-steps/s | quartiles | samples | scenes |", "|---:|---:|---|---:|---|"]
    for z in sizes:
        lines.append(f"| {z['n_particles']} | {z['psteps_per_s']:.3g} | {z['q25']:.3g} - {z['q75']:.3g} | "
                     f"{z['samples']} | {z['kinds']} |")
    return "\n".join(lines) + "\n"


def estimate_s(kind: str, data: dict[str, Any]) -> float:
    """Rough core-seconds of a run, for ordering the work (longest first): 2e6 particle-steps/s."""
    import warnings

    from granflow.plan import make_plan
    from granflow.scene import scene_from_dict

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = scene_from_dict(data)
    plan = make_plan(sc)
    run = sc.run
    t = 0.6 + (run.discharge.duration if kind == "hopper" else run.rotate.spinup + run.rotate.duration)
    return plan.n_particles * t / plan.dt / 2e6 * (1.6 if sc.engine == "lammps" else 1.0)


def _job(job: tuple[str, Any, Any], report_only: bool = False) -> Any:
    what, a, b = job
    return measure(a, b[0], b[1], report_only) if what == "point" else early_stop_runs(a, b, report_only)


def jobs_for(kinds: list[str], grid: str, seed: int | None, out: Path) -> tuple[list[tuple], list[tuple]]:
    """(single-rank jobs longest first, multi-rank jobs) for a process pool; each job is picklable."""
    from granflow.scene import load_yaml

    single: list[tuple[float, tuple]] = []
    multi: list[tuple] = []
    for kind in kinds:
        base_dt = load_yaml(ROOT / "inputs" / f"{kind}.yaml")["run"]["timestep_fraction"]
        g = GRIDS[grid][kind]
        for p in points_for(kind, g, base_dt):
            fills = [p]
            n_fills = g.get("replicate", {}).get((p.E, p.dt), 1)
            if n_fills > 1 and p.engine == "liggghts" and p.np == 1 and p.interval is None:
                fills += [p.replica(s) for s in REPLICA_SEEDS[: n_fills - 1]]
            for q in fills:
                job = ("point", q, (seed, out))
                if q.np > 1:
                    multi.append(job)
                else:
                    single.append((estimate_s(kind, scene_data(q, seed)), job))
        single.append((2 * estimate_s(kind, load_yaml(ROOT / "inputs" / f"{kind}.yaml")), ("early", kind, out)))
    return [j for _, j in sorted(single, key=lambda x: -x[0])], multi


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", choices=sorted(GRIDS), default="quick")
    ap.add_argument("--kinds", nargs="+", choices=("hopper", "tumbler"), default=["hopper", "tumbler"])
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench", help="run directories (reused)")
    ap.add_argument("--jobs", type=int, default=2, help="single-rank runs side by side (default 2)")
    ap.add_argument("--seed", type=int, default=None, help="run.seed for every point (default: the scene's)")
    ap.add_argument("--sizes-from", nargs="*", default=[],
                    help="more run-directory roots to harvest for cost against size (runs/ is always read)")
    ap.add_argument("--report-only", action="store_true",
                    help="start nothing: report the finished points, list the others as not finished")
    ap.add_argument("--job", type=int, default=None, metavar="N",
                    help="run only job N of the list (for an external scheduler) and exit")
    args = ap.parse_args(argv)
    if args.job is not None:
        single, multi = jobs_for(args.kinds, args.grid, args.seed, args.out)
        _job((single + multi)[args.job])
        return 0
    import json
    import subprocess
    from concurrent.futures import ProcessPoolExecutor

    single, multi = jobs_for(args.kinds, args.grid, args.seed, args.out)
    est = sum(estimate_s(j[1].kind, scene_data(j[1], args.seed)) for j in single + multi if j[0] == "point")
    print(f"{len(single) + len(multi)} jobs, roughly {est / 60 / args.jobs:.0f} min on {args.jobs} cores "
          "(finished points are reused)", flush=True)
    done: dict[Any, Any] = {}
    if args.report_only:
        done = {job[1]: _job(job, report_only=True) for job in single + multi}
    else:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            for job, res in zip(single, pool.map(_job, single)):
                done[job[1]] = res
                print(f"  done: {job[1].label() if job[0] == 'point' else job[1] + ' early stop'}", flush=True)
        for job in multi:  # multi-rank runs alone, so that they have the cores to themselves
            done[job[1]] = _job(job)
            print(f"  done: {job[1].label()}", flush=True)
    rows_by_kind: dict[str, list[dict[str, Any]]] = {}
    scatter: dict[str, float] = {}
    for kind in args.kinds:
        fills: dict[Point, list[dict[str, Any]]] = {}
        for j in single + multi:
            if j[0] == "point" and j[1].kind == kind:
                fills.setdefault(j[1].replica(None), []).append(done[j[1]])  # type: ignore[arg-type]
        ordered = [combine_fills(v) for v in fills.values()]
        ordered.sort(key=lambda r: "reference" not in r["tags"])
        scatter[kind] = fill_scatter(ordered)
        add_fill_scatter(ordered, scatter[kind])
        with_errors(ordered)
        rows_by_kind[kind] = ordered
    early = [r for kind in args.kinds for r in done[kind]]
    first = next(r for rows in rows_by_kind.values() for r in rows if r.get("run_dir"))
    version = json.loads((Path(first["run_dir"]) / "manifest.json").read_text())["engine_version"]
    RESULTS.mkdir(parents=True, exist_ok=True)
    allrows = [r for rows in rows_by_kind.values() for r in rows] + early
    keys = list(dict.fromkeys(k for r in allrows for k in r))
    stem = "tradeoff" if args.grid == "quick" else f"tradeoff_{args.grid}"
    with open(RESULTS / f"{stem}.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=keys)
        wr.writeheader()
        wr.writerows(allrows)
    sizes = throughput_by_size([ROOT / "runs"] + [Path(x) for x in args.sizes_from])
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-m", "granflow", "--version"], capture_output=True, check=False)
    startup_s = time.monotonic() - t0
    replay = replay_early_stops(args.out) if "hopper" in args.kinds else []
    drum_replay = replay_drum_early_stops(args.out) if "tumbler" in args.kinds else []
    text = (report(rows_by_kind, args, version, scatter)
            + extra_sections(early, rows_by_kind, sizes, startup_s, replay, drum_replay))
    (RESULTS / f"{stem}.md").write_text(text)
    plot(rows_by_kind, RESULTS / f"{stem}.png")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
