"""The trade-off benchmark's report: the Pareto front, the choice of the fast profile, the
Markdown tables, the plot of cost against error and the early-stop replays as CSV rows
(what benchmarks/figures.py writes into the docs)."""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from benchmarks.common import HOPPER_WINDOW, NOT_FINISHED, fmt, write_csv

GOAL = {"hopper": 0.03, "tumbler": 1.0}  # fast profile: within 3 % of the rate, 1 deg of the angle
GOAL_SPEEDUP = 10.0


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


def report(rows_by_kind: dict[str, list[dict[str, Any]]], args: argparse.Namespace, version: str,
           scatter: dict[str, float] | None = None) -> str:
    lines = ["# Run time against error\n",
             f"`python -m benchmarks.tradeoff --grid {args.grid}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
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


REPLAY_FIELDS = ["kind", "target", "unit", "runs", "stopped", "median_stop_s", "median_share", "z_mean", "z_sd",
                 "profile_deg", "source"]


def replay_rows(replay: list[dict[str, Any]], drum_replay: list[dict[str, Any]], source: str) -> list[dict[str, Any]]:
    """Pure: the early-stop replays (replay_early_stops, replay_drum_early_stops) as the rows of
    {stem}_replay.csv, the same numbers as extra_sections' replay tables: hopper target as a
    fraction of the rate, median stop in s of discharge; drum target in deg, median share of the
    frames as a fraction, the frame profile in deg (';'-separated); z = (early - full) / sigma."""
    rows = [{"kind": "hopper", "target": r["target"], "unit": "relative", "runs": r["runs"], "stopped": r["stopped"],
             "median_stop_s": r["median_stop_s"], "median_share": "", "z_mean": r["z_mean"], "z_sd": r["z_sd"],
             "profile_deg": "", "source": source} for r in replay]
    rows += [{"kind": "tumbler", "target": r["target"], "unit": "deg", "runs": r["runs"], "stopped": r["stopped"],
              "median_stop_s": "", "median_share": r["median_share"], "z_mean": r["z_mean"], "z_sd": r["z_sd"],
              "profile_deg": ";".join(f"{x:.4g}" for x in r.get("profile") or []), "source": source}
             for r in drum_replay]
    return rows


def write_replay_csv(path: Path, replay: list[dict[str, Any]], drum_replay: list[dict[str, Any]], source: str) -> None:
    """Write the early-stop replays to ``path`` (benchmarks/results/{stem}_replay.csv); ``source``
    names the command that produced them."""
    write_csv(path, REPLAY_FIELDS, replay_rows(replay, drum_replay, source))


def frame_profile(series: list[list[float]]) -> list[float]:
    """Pure: frame by frame, the mean over runs of the angle minus its run's mean [deg], over
    the runs with the most common number of frames ([] with fewer than two such runs): what
    the runs share at the same moment after they start turning."""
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


