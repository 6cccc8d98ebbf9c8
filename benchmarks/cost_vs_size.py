"""Cost against size (issue 7): one hopper scene family from 5 000 to 100 000 particles.

    make bench-size    (python -m benchmarks.cost_vs_size)   about 10 min on 2 cores

The scene is benchmarks/scenes/size_100k.yaml (2 mm beads of the default hopper
material, a flat silo with a 12 mm orifice) with the particle count N and the
silo diameter scaled together, D = 0.1 m (N / 100 000)^(1/3), so that the bed's
aspect ratio, its packing and the contacts per particle stay the same: only N
changes. Each run fills, settles briefly and discharges for 0.08 s; the engine's
"Loop time" lines of the discharge (a dense, flowing bed) give particle-steps per
second. The discharge is too short for a flow rate, so granflow marks each run's
analysis failed ("no steady discharge window"); the engine's output is complete,
and a re-run analyses it again without running the engine (engine.json).

Writes benchmarks/results/cost_vs_size.{csv,md,png}. Figures, not test assertions.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
PROBE = ROOT / "benchmarks" / "scenes" / "size_100k.yaml"
SIZES = (5_000, 10_000, 20_000, 50_000, 100_000)
N_REF, D_REF = 100_000, 0.1  # particles, m: the probe file's own count and silo diameter

from benchmarks.common import MEASURING, loop_lines, write_csv, write_file


def silo_diameter(n: int) -> float:
    """Pure: silo diameter [m] that keeps the probe's fill aspect ratio for ``n`` particles (to 0.1 mm)."""
    return round(D_REF * (n / N_REF) ** (1 / 3), 4)


def scene_data(n: int) -> dict[str, Any]:
    from granflow.scene.loading import load_yaml

    d = load_yaml(PROBE)
    if n != N_REF:  # the 100 k point is the probe file itself (its run is reused)
        d["name"] = f"size-probe-{n // 1000}k"
        d["particles"]["count"] = n
        d["geometry"]["silo_diameter"] = silo_diameter(n)
    return d


def run_one(n: int, out: Path) -> dict[str, Any]:
    """Run (or reuse) the probe at ``n`` particles; its discharge throughput."""
    from granflow.core.errors import AnalysisError, GranflowError
    from granflow.run.pipeline import run_dir_for, run_scene
    from granflow.scene.loading import scene_from_dict

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = scene_from_dict(scene_data(n), source=f"size probe {n}")
        note = ""
        try:
            run_scene(scene, out, progress=False)
        except AnalysisError as e:  # expected: the discharge is too short for a rate
            note = str(e).splitlines()[0][:120]
        except GranflowError as e:
            return {"n_particles": n, "failed": str(e).splitlines()[0][:200]}
    run_dir = run_dir_for(scene, out)
    loops = [(sec, steps, atoms) for sec, procs, steps, atoms, phase in loop_lines(run_dir)
             if phase in MEASURING and procs == 1 and steps > 0 and sec > 0]
    if not loops:
        return {"n_particles": n, "failed": "no discharge Loop lines", "run_dir": str(run_dir)}
    rates = [steps * atoms / sec for sec, steps, atoms in loops]
    skin = json.loads((run_dir / "plan.json").read_text())["skin"]  # what the run used
    return {"n_particles": n, "silo_diameter_m": scene.geometry.silo_diameter,
            "atoms_in_discharge": int(statistics.median(a for _, _, a in loops)),
            "psteps_per_s": statistics.median(rates), "min": min(rates), "max": max(rates),
            "samples": len(rates), "skin_mm": skin * 1e3, "s_per_step": statistics.median(sec / steps for sec, steps, _ in loops),
            "run_dir": str(run_dir), "analysis": note, "failed": ""}


def report(rows: list[dict[str, Any]], jobs: int, version: str) -> str:
    ok = [r for r in rows if not r.get("failed")]
    base = ok[0]["psteps_per_s"] if ok else float("nan")
    lines = ["# Cost against size\n",
             f"`python -m benchmarks.cost_vs_size`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
             f"{jobs} run(s) side by side, one core each; {version}.\n",
             "One scene family (benchmarks/scenes/size_100k.yaml: 2 mm beads, E = 5 MPa, 15 % of the Rayleigh "
             "time) with the silo diameter scaled as N^(1/3), so that only the particle count changes. Figures "
             "from the engine's Loop lines of the discharge (dense, flowing bed); cost per particle-step relative "
             "to the smallest bed: 1.0 everywhere would be exactly linear cost. granflow sets the neighbour skin from "
             "the expected speed, which grows with the bed's height, so the skin grows with N too (as it would for "
             "a user).\n",
             "| particles | silo diameter [m] | skin [mm] | particle-steps/s | range | samples | s per step | cost per particle-step (relative) |",
             "|---:|---:|---:|---:|---|---:|---:|---:|"]
    for r in rows:
        if r.get("failed"):
            lines.append(f"| {r['n_particles']} | | | failed: {r['failed']} | | | | |")
            continue
        lines.append(f"| {r['atoms_in_discharge']} | {r['silo_diameter_m']:.4f} | {r['skin_mm']:.2f} | {r['psteps_per_s']:.3g} | "
                     f"{r['min']:.3g} - {r['max']:.3g} | {r['samples']} | {r['s_per_step']:.4f} | "
                     f"{base / r['psteps_per_s']:.2f} |")
    if len(ok) > 1:
        lo, hi = ok[0], ok[-1]
        lines.append(f"\nFrom {lo['atoms_in_discharge']} to {hi['atoms_in_discharge']} particles "
                     f"({hi['atoms_in_discharge'] / lo['atoms_in_discharge']:.0f}x), the time per step grows "
                     f"{hi['s_per_step'] / lo['s_per_step']:.1f}x: the cost per particle-step changes by "
                     f"{base / hi['psteps_per_s'] - 1:+.0%}.")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r.get("failed")]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    n = [r["atoms_in_discharge"] for r in ok]
    y = [r["psteps_per_s"] for r in ok]
    ax.errorbar(n, y, yerr=[[v - r["min"] for v, r in zip(y, ok)], [r["max"] - v for v, r in zip(y, ok)]],
                fmt="o-", capsize=2, label="discharge (median, range)")
    ax.set_xscale("log")
    ax.set_ylim(bottom=0)
    ax.set_xlabel("particles")
    ax.set_ylabel("particle-steps per second (1 core)")
    ax.set_title("LIGGGHTS cost against size (flat = linear)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="particle counts")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench" / "size", help="run directories (reused)")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side, one core each (default 2)")
    args = ap.parse_args(argv)
    sizes = sorted(args.sizes)
    # longest first, so that the pool ends together
    order = sorted(sizes, reverse=True)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        done = dict(zip(order, pool.map(run_one, order, [args.out] * len(order))))
    rows = [done[n] for n in sizes]
    version = ""
    first = next((r for r in rows if r.get("run_dir")), None)
    if first is not None:
        eng = Path(first["run_dir"]) / "engine.txt"
        version = eng.read_text().strip() if eng.exists() else ""
    RESULTS.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    write_csv(RESULTS / "cost_vs_size.csv", keys, rows)
    text = report(rows, args.jobs, version)
    write_file(RESULTS / "cost_vs_size.md", text)
    if any(not r.get("failed") for r in rows):
        plot(rows, RESULTS / "cost_vs_size.png")
    print(text)
    return 0 if all(not r.get("failed") for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
