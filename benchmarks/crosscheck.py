"""Cross-engine check: the default hopper and tumbler scenes on LIGGGHTS and on LAMMPS.

    make crosscheck        (python -m benchmarks.crosscheck [--out runs] [--seeds 4])

A single discharge's rate varies by several percent from one random fill to the
next, more than its own (within-run) standard error, so the hopper is compared
as a replicated measurement: K seeds per engine, a fixed discharge (no early
stop) and one common window, mean and standard error over the seeds. The drum
is compared on one run each. Targets: rates within 5 %, angles within 1.5 deg.
Writes benchmarks/results/crosscheck.{csv,md}; timings are figures, not assertions.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from benchmarks.common import write_csv, write_file

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
RATE_BOUND = 0.05  # relative
ANGLE_BOUND = 1.5  # deg
WINDOW = (0.25, 1.1)  # s of discharge, common to every hopper run (start-up and emptying left out)


def _run(job: tuple[str, str, int | None, str]) -> dict:
    scene_file, engine, seed, out = job
    from granflow.analysis.flowrate import flowrate_from_massflow
    from granflow.run.pipeline import run_scene
    from granflow.scene.loading import load_yaml, scene_from_dict

    data = load_yaml(Path(scene_file))
    data["engine"] = engine
    if seed is not None:
        data["run"]["seed"] = seed
        data["run"]["discharge"] = {"duration": 1.15, "end_fraction": 0.0, "record_interval": 0.005,
                                    "target_rel_error": None}
    r = run_scene(scene_from_dict(data, source=scene_file), Path(out), progress=False)
    row = {"engine": engine, "seed": seed, "wall_s": r.manifest["wall_time_s"],
           "version": r.manifest["engine_version"], "run_dir": str(r.run_dir)}
    if seed is not None:
        w = flowrate_from_massflow(r.run_dir / "massflow.txt", window=WINDOW)
        row.update(W=w.mass_rate_kg_s, W_err=w.mass_rate_stderr_kg_s)
    else:
        row.update(angle=r.results["angle_deg"], angle_err=r.results["angle_stderr_deg"])
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "runs"), help="run directories (default: runs)")
    ap.add_argument("--seeds", type=int, default=4, help="hopper runs per engine (default 4)")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side (default 2)")
    args = ap.parse_args()
    hopper, tumbler = str(ROOT / "inputs" / "hopper.yaml"), str(ROOT / "inputs" / "tumbler.yaml")
    jobs = [(hopper, e, s, args.out) for s in range(1, args.seeds + 1) for e in ("liggghts", "lammps")]
    jobs += [(tumbler, e, None, args.out) for e in ("liggghts", "lammps")]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(_run, jobs))
    hop = {e: [r for r in rows if r["engine"] == e and r["seed"] is not None] for e in ("liggghts", "lammps")}
    tum = {e: next(r for r in rows if r["engine"] == e and r["seed"] is None) for e in ("liggghts", "lammps")}

    def mean_err(vals: list[float]) -> tuple[float, float, float]:
        m, sd = statistics.fmean(vals), statistics.stdev(vals)
        return m, sd / math.sqrt(len(vals)), sd

    W = {e: mean_err([r["W"] for r in hop[e]]) for e in hop}
    diff = W["lammps"][0] / W["liggghts"][0] - 1
    derr = math.hypot(W["lammps"][1] / W["liggghts"][0], W["liggghts"][1] * W["lammps"][0] / W["liggghts"][0] ** 2)
    a = {e: (tum[e]["angle"], tum[e]["angle_err"]) for e in tum}
    dang = a["lammps"][0] - a["liggghts"][0]
    wall = {e: statistics.fmean(r["wall_s"] for r in hop[e]) for e in hop}
    table = [
        {"scene": "hopper", "quantity": f"W [g/s], mean of {args.seeds} seeds, window {WINDOW[0]}-{WINDOW[1]} s",
         "liggghts": f"{W['liggghts'][0] * 1e3:.2f} +/- {W['liggghts'][1] * 1e3:.2f}",
         "lammps": f"{W['lammps'][0] * 1e3:.2f} +/- {W['lammps'][1] * 1e3:.2f}",
         "difference": f"{diff:+.1%} +/- {derr:.1%}", "bound": f"{RATE_BOUND:.0%}", "pass": abs(diff) <= RATE_BOUND,
         "wall_liggghts_s": f"{wall['liggghts']:.0f}", "wall_lammps_s": f"{wall['lammps']:.0f}"},
        {"scene": "tumbler", "quantity": "angle [deg], one run each",
         "liggghts": f"{a['liggghts'][0]:.2f} +/- {a['liggghts'][1]:.2f}",
         "lammps": f"{a['lammps'][0]:.2f} +/- {a['lammps'][1]:.2f}",
         "difference": f"{dang:+.2f} +/- {math.hypot(a['lammps'][1], a['liggghts'][1]):.2f} deg",
         "bound": f"{ANGLE_BOUND} deg", "pass": abs(dang) <= ANGLE_BOUND,
         "wall_liggghts_s": f"{tum['liggghts']['wall_s']:.0f}", "wall_lammps_s": f"{tum['lammps']['wall_s']:.0f}"},
    ]
    RESULTS.mkdir(parents=True, exist_ok=True)
    write_csv(RESULTS / "crosscheck.csv", list(table[0]), table)
    per_seed = ["| engine | seed | W [g/s] (within-run stderr) | wall s |", "|---|---|---|---|"]
    per_seed += [f"| {r['engine']} | {r['seed']} | {r['W'] * 1e3:.2f} ({r['W_err'] * 1e3:.2f}) | {r['wall_s']:.0f} |"
                 for e in hop for r in hop[e]]
    lines = ["# Cross-engine check\n",
             f"`make crosscheck`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
             f"{args.jobs} runs side by side, one core each; {tum['liggghts']['version']}; {tum['lammps']['version']}.\n",
             "Default scenes; the same analysis for both engines; each engine uses its own rolling-friction model "
             "(LIGGGHTS CDT, LAMMPS SDS with the same torque cap). Hopper: error of the mean over seeds "
             f"(between-run sd: LIGGGHTS {W['liggghts'][2] * 1e3:.2f}, LAMMPS {W['lammps'][2] * 1e3:.2f} g/s). "
             "Wall times from the run manifests (a reused run keeps its original time).\n",
             "| scene | quantity | LIGGGHTS | LAMMPS | LAMMPS vs LIGGGHTS | bound | pass | wall s LIGGGHTS | wall s LAMMPS |",
             "|" + "---|" * 9]
    for r in table:
        lines.append(f"| {r['scene']} | {r['quantity']} | {r['liggghts']} | {r['lammps']} | {r['difference']} | "
                     f"{r['bound']} | {'yes' if r['pass'] else 'NO'} | {r['wall_liggghts_s']} | {r['wall_lammps_s']} |")
    lines += ["\n## Hopper runs\n"] + per_seed
    write_file(RESULTS / "crosscheck.md", "\n".join(lines) + "\n")
    print("\n".join(lines[3:]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
