"""Cross-engine check: the default hopper and tumbler scenes on LIGGGHTS and on LAMMPS.

    make crosscheck        (python benchmarks/crosscheck.py [--out runs])

Runs (or reuses) each scene on both engines through granflow's pipeline, then
writes benchmarks/results/crosscheck.{csv,md}: flow rates within 5 % and repose
angles within 1.5 deg of each other are the targets, with the wall time of
each engine beside them. Timings are figures, not assertions.
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import time
from pathlib import Path

from granflow.pipeline import run_scene
from granflow.scene import load_yaml, scene_from_dict

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
RATE_BOUND = 0.05  # relative
ANGLE_BOUND = 1.5  # deg


def run_both(scene_file: Path, out: Path) -> dict[str, dict]:
    rows = {}
    for engine in ("liggghts", "lammps"):
        data = load_yaml(scene_file)
        data["engine"] = engine
        r = run_scene(scene_from_dict(data, source=str(scene_file)), out, progress=False)
        m = r.manifest
        rows[engine] = {"results": r.results, "wall_s": m["wall_time_s"], "steps": m["steps"],
                        "version": m["engine_version"], "run_dir": str(r.run_dir), "reused": r.reused}
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "runs"), help="run directories (default: runs)")
    args = ap.parse_args()
    out = Path(args.out)
    table = []
    hop = run_both(ROOT / "inputs" / "hopper.yaml", out)
    w = {e: (v["results"]["mass_rate_kg_s"], v["results"]["mass_rate_stderr_kg_s"]) for e, v in hop.items()}
    diff = (w["lammps"][0] - w["liggghts"][0]) / w["liggghts"][0]
    sig = math.hypot(w["lammps"][1], w["liggghts"][1]) / w["liggghts"][0]
    table.append({"scene": "hopper", "quantity": "W [g/s]",
                  "liggghts": f"{w['liggghts'][0] * 1e3:.2f} +/- {w['liggghts'][1] * 1e3:.2f}",
                  "lammps": f"{w['lammps'][0] * 1e3:.2f} +/- {w['lammps'][1] * 1e3:.2f}",
                  "difference": f"{diff:+.1%} +/- {sig:.1%}", "bound": f"{RATE_BOUND:.0%}",
                  "pass": abs(diff) <= RATE_BOUND,
                  "wall_liggghts_s": f"{hop['liggghts']['wall_s']:.0f}", "wall_lammps_s": f"{hop['lammps']['wall_s']:.0f}"})
    tum = run_both(ROOT / "inputs" / "tumbler.yaml", out)
    a = {e: (v["results"]["angle_deg"], v["results"]["angle_stderr_deg"]) for e, v in tum.items()}
    d = a["lammps"][0] - a["liggghts"][0]
    table.append({"scene": "tumbler", "quantity": "angle [deg]",
                  "liggghts": f"{a['liggghts'][0]:.2f} +/- {a['liggghts'][1]:.2f}",
                  "lammps": f"{a['lammps'][0]:.2f} +/- {a['lammps'][1]:.2f}",
                  "difference": f"{d:+.2f} +/- {math.hypot(a['lammps'][1], a['liggghts'][1]):.2f} deg",
                  "bound": f"{ANGLE_BOUND} deg", "pass": abs(d) <= ANGLE_BOUND,
                  "wall_liggghts_s": f"{tum['liggghts']['wall_s']:.0f}", "wall_lammps_s": f"{tum['lammps']['wall_s']:.0f}"})
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / "crosscheck.csv", "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(table[0]))
        wr.writeheader()
        wr.writerows(table)
    head = "| scene | quantity | LIGGGHTS | LAMMPS | LAMMPS - LIGGGHTS | bound | pass | wall s LIGGGHTS | wall s LAMMPS |"
    lines = [f"# Cross-engine check\n",
             f"`make crosscheck`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
             f"one core per run; {hop['liggghts']['version']}; {hop['lammps']['version']}.\n",
             "Default scenes `inputs/hopper.yaml` and `inputs/tumbler.yaml`, the same analysis for both engines; "
             "each engine uses its own rolling-friction model (LIGGGHTS CDT, LAMMPS SDS with the same torque cap). "
             "Wall times come from the run manifests (a reused run keeps its original time).\n",
             head, "|" + "---|" * 9]
    for r in table:
        lines.append(f"| {r['scene']} | {r['quantity']} | {r['liggghts']} | {r['lammps']} | {r['difference']} | "
                     f"{r['bound']} | {'yes' if r['pass'] else 'NO'} | {r['wall_liggghts_s']} | {r['wall_lammps_s']} |")
    (RESULTS / "crosscheck.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[3:]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
