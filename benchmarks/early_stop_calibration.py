"""How honest is an early-stopped hopper's error bar? Known-answer tables and recorded ones.

    python -m benchmarks.early_stop_calibration [--runs runs] [--tables 1000]

A hopper stops early once its rate's relative standard error is below the target on three
checks in a row (granflow.analysis.stopping). Deciding on each check's own batch-means estimate (the
rule before pooling, ``pool=False``) stops a run when that noisy estimate dips, so its error
bar comes out too small; the shipped rule decides on, and reports, the variance per unit time
pooled over the checks made so far (granflow.analysis.flowrate.pooled_running_rate).

1. Synthetic massflow tables with a known rate (tests/dumpgen.hopper_table), drawn like the
   recorded default-hopper tables under --runs: their mean rate, particle mass and per-row
   scatter are measured from them. Once as recorded (no correlation between rows), once with
   a slow 4 % modulation of the rate (correlation time 0.1 s), which the recorded tables'
   variance-time curve allows but does not prove. For each target and rule: how many runs
   stop, when, and (answer - true rate) / reported error; for comparison the same runs
   analysed at a fixed time, with no stop to select on.
2. The recorded full-length default-hopper tables, replayed: (answer - the same table's
   HOPPER_WINDOW rate) / reported error. The two rates share data, so the ideal spread is
   below 1 (0.88 at a fixed 0.6 s).

Writes benchmarks/results/early_stop_calibration.{md,csv,png}. Analysis only, no engine:
about two minutes on one core.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import statistics
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

from granflow.analysis.synthetic import hopper_table
from benchmarks.common import HOPPER_WINDOW, full_length_runs, write_csv, write_file

TARGETS = (0.02, 0.03)
RULES = {"pooled (shipped)": True, "own estimate per check": False}
#: Synthetic flows: name -> (relative sd of the slow modulation, its correlation time [s]).
MODELS = {"as recorded": (0.0, 0.1), "with a slow 4 % modulation": (0.04, 0.1)}
#: Used where no recorded table is found: the default hopper's figures.
DEFAULT_FLOW = {"rate_kg_s": 0.0175, "particle_mass_kg": 1.05e-5, "cv": 0.27, "t_total_s": 1.15}


def recorded_tables(runs: Path) -> list[Any]:
    """Distinct full-length default-hopper massflow tables under ``runs`` reaching HOPPER_WINDOW's end."""
    from granflow.analysis.massflow import read_massflow

    out, seen = [], set()
    for run_dir in full_length_runs(runs, "hopper-default"):
        path = run_dir / "massflow.txt"
        if not path.exists():
            continue
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        tab = read_massflow(path)
        if digest not in seen and tab.time[-1] >= HOPPER_WINDOW[1] and tab.count is not None:
            seen.add(digest)
            out.append(tab)
    return out


def flow_of(tables: list[Any]) -> dict[str, float]:
    """Pure: mean rate [kg/s], particle mass [kg] and per-row relative scatter of the particle
    count over HOPPER_WINDOW, averaged over ``tables`` (DEFAULT_FLOW when there are none)."""
    if not tables:
        return dict(DEFAULT_FLOW)
    rates, masses, cvs = [], [], []
    for tab in tables:
        sel = (tab.time >= HOPPER_WINDOW[0]) & (tab.time <= HOPPER_WINDOW[1])
        dn, dm = np.diff(tab.count[sel]), np.diff(tab.mass[sel])
        rates.append(dm.sum() / (tab.time[sel][-1] - tab.time[sel][0]))
        masses.append(dm.sum() / dn.sum())
        cvs.append(dn.std(ddof=1) / dn.mean())
    return {"rate_kg_s": statistics.fmean(rates), "particle_mass_kg": statistics.fmean(masses),
            "cv": statistics.fmean(cvs), "t_total_s": DEFAULT_FLOW["t_total_s"]}


def summary(z: list[float], rel: list[float], stops: list[float], n: int) -> dict[str, Any]:
    return {"stopped": len(z), "of": n, "median_stop_s": statistics.median(stops) if stops else math.nan,
            "z_mean": statistics.fmean(z) if z else math.nan,
            "z_sd": statistics.stdev(z) if len(z) > 1 else math.nan,
            "rms_rel_error": math.sqrt(statistics.fmean([r * r for r in rel])) if rel else math.nan}


def synthetic(flow: dict[str, float], n_tables: int, run_for) -> tuple[list[dict[str, Any]], dict]:
    """Rows for every model, target and rule on ``n_tables`` known-answer tables; and the
    pooled rule's z values on the as-recorded tables, by target (for the plot)."""
    from granflow.analysis.stopping import first_hopper_stop, hopper_answer
    from granflow.analysis.flowrate import running_rate

    rows, zs = [], {}
    W, ri = flow["rate_kg_s"], 0.005
    for model, (slow, tau) in MODELS.items():
        tabs = [hopper_table(W, flow["t_total_s"], ri, flow["particle_mass_kg"], cv=flow["cv"], slow=slow,
                             slow_tau=tau, rng=np.random.default_rng(seed)) for seed in range(n_tables)]
        for target in TARGETS:
            run = run_for(target)
            for rule, pool in RULES.items():
                z, rel, stops = [], [], []
                for t, m, c in tabs:
                    st = first_hopper_stop(t, m, c, run, pool=pool)
                    if st is None:
                        continue
                    r = hopper_answer(t, m, c, st["until_s"], run, pool)
                    z.append((r.mass_rate_kg_s - W) / r.mass_rate_stderr_kg_s)
                    rel.append(r.mass_rate_kg_s / W - 1)
                    stops.append(st["until_s"])
                rows.append({"data": f"synthetic, {model}", "target": target, "rule": rule}
                            | summary(z, rel, stops, len(tabs)))
                if pool and slow == 0:
                    zs[target] = z
                if pool:  # the same runs at a fixed time near the pooled rule's median stop: no selection
                    fixed = round(statistics.median(stops) / 0.05) * 0.05 if stops else 0.6
                    zf, relf = [], []
                    for t, m, c in tabs:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            try:
                                r = running_rate(t, m, c, fixed, ri)
                            except Exception:  # noqa: BLE001 - a table with no steady rate by then
                                continue
                        zf.append((r.mass_rate_kg_s - W) / r.mass_rate_stderr_kg_s)
                        relf.append(r.mass_rate_kg_s / W - 1)
                    rows.append({"data": f"synthetic, {model}", "target": target,
                                 "rule": f"no stop: analysed at {fixed:.2f} s"}
                                | summary(zf, relf, [fixed] * len(zf), len(tabs)))
    return rows, zs


def recorded(tables: list[Any], run_for) -> list[dict[str, Any]]:
    from granflow.analysis.stopping import first_hopper_stop, hopper_answer
    from granflow.analysis.steady import batch_rate

    rows = []
    for target in TARGETS:
        run = run_for(target)
        for rule, pool in RULES.items():
            z, rel, stops = [], [], []
            for tab in tables:
                st = first_hopper_stop(tab.time, tab.mass, tab.count, run, pool=pool)
                if st is None:
                    continue
                r = hopper_answer(tab.time, tab.mass, tab.count, st["until_s"], run, pool)
                full = batch_rate(tab.time, tab.mass, HOPPER_WINDOW)[0]
                z.append((r.mass_rate_kg_s - full) / r.mass_rate_stderr_kg_s)
                rel.append(r.mass_rate_kg_s / full - 1)
                stops.append(st["until_s"])
            rows.append({"data": f"recorded, vs own {HOPPER_WINDOW[0]}-{HOPPER_WINDOW[1]} s rate", "target": target,
                         "rule": rule} | summary(z, rel, stops, len(tables)))
    return rows


def plot(zs: dict[float, list[float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(zs), figsize=(4.2 * len(zs), 3.4), sharey=True)
    x = np.linspace(-4, 4, 200)
    for ax, (target, z) in zip(np.atleast_1d(axes), sorted(zs.items())):
        ax.hist(z, bins=np.linspace(-4, 4, 33), density=True, color="#6a9fd4", label="pooled (shipped)")
        ax.plot(x, np.exp(-x * x / 2) / math.sqrt(2 * math.pi), "k-", lw=1, label="honest: N(0, 1)")
        ax.set_title(f"target {target:.0%}: sd {statistics.stdev(z):.2f}")
        ax.set_xlabel("(answer - true rate) / reported error")
    np.atleast_1d(axes)[0].set_ylabel("density")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.suptitle("Early-stopped hopper, synthetic tables with a known rate")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from granflow.scene.loading import load_yaml, scene_from_dict

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=Path, default=ROOT / "runs", help="run directories to read (default: runs)")
    ap.add_argument("--tables", type=int, default=1000, help="synthetic tables per model (default 1000)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results", help="where to write the results")
    args = ap.parse_args(argv)

    def run_for(target: float):
        d = load_yaml(ROOT / "inputs" / "hopper.yaml")
        d["run"]["discharge"]["target_rel_error"] = target
        return scene_from_dict(d).run.discharge

    tables = recorded_tables(args.runs)
    flow = flow_of(tables)
    syn, zs = synthetic(flow, args.tables, run_for)
    rows = syn + (recorded(tables, run_for) if tables else [])  # no recorded table: synthetic only
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "early_stop_calibration.csv", list(rows[0]), rows)
    plot(zs, args.out / "early_stop_calibration.png")
    src = f"{len(tables)} recorded tables under `{args.runs.name}/`" if tables else "no recorded table: default figures"
    lines = ["# Early-stopped hopper: how honest is the error bar?\n",
             f"`python -m benchmarks.early_stop_calibration`; synthetic flow from {src}: "
             f"{flow['rate_kg_s'] * 1e3:.2f} g/s, particle {flow['particle_mass_kg'] * 1e6:.2f} mg, "
             f"{flow['rate_kg_s'] * 0.005 / flow['particle_mass_kg']:.1f} particles a row with sd {flow['cv']:.2f} of it, "
             f"{args.tables} tables per model, {flow['t_total_s']} s of discharge; the default hopper's checks "
             "(from 0.3 s, every 0.05 s, three in a row). z = (answer - yardstick) / reported error: an honest "
             "error bar gives sd 1 against a known rate. Batch means over 10 batches alone give about 1.13 "
             "(Student t, 9 degrees of freedom); the flow's onset, found on the same data, adds a little.\n",
             "| data | target | rule | runs stopped | median stop [s] | z: mean | z: sd | rms relative error |",
             "|---|---:|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['data']} | {r['target']:.0%} | {r['rule']} | {r['stopped']} of {r['of']} | "
                     f"{r['median_stop_s']:.2f} | {r['z_mean']:+.2f} | {r['z_sd']:.2f} | {r['rms_rel_error']:.1%} |")
    lines.append("\nPlot: `early_stop_calibration.png` (the pooled rule's z on the as-recorded synthetic tables).")
    text = "\n".join(lines) + "\n"
    write_file(args.out / "early_stop_calibration.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
