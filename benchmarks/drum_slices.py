"""The dynamic angle across a drum's width: do the end plates hold up a layer near them, or
the whole bed? (issue 18: the form of the end-wall fit).

    python -m benchmarks.drum_slices RUN_DIR... [--slices 5]

For each complete drum run, the free surface is fitted in ``--slices`` equal slabs between
the end plates (no end margin: the slabs next to the plates are the point), with the
run's own analysis (granflow.analysis.repose, over all its dump frames). If the plates only
held up a boundary layer, the slabs beside them would read well above the middle ones; if
they hold up the whole bed (sidewall friction acting across a narrow flowing layer, as in
Taberlet et al. 2003, PRL 91:264301: tan theta = mu + mu_w h / W), every slab reads about the
same, and the drum's mean angle moves with the distance between the plates.

Writes benchmarks/results/drum_slices.{csv,md}. Units: mm, deg.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.common import drum_run, write_results
from granflow.analysis.repose import repose_angle
from granflow.run import rundir

FIELDS = ["run", "length_mm", "froude", "gravity_g", "slice", "lo_mm", "hi_mm", "angle_deg", "stderr_deg",
          "whole_deg", "whole_stderr_deg"]


def slices(run: Path, n: int) -> list[dict[str, Any]]:
    """The angle in ``n`` slabs between the plates of a complete drum run, and the run's own."""
    scene, d, frames = drum_run(run)
    geo = scene["geometry"]
    if geo.get("end_walls") == "periodic":
        raise SystemExit(f"{run}: not a drum with end plates")
    res = rundir.read_manifest(run)["results"]
    L = float(geo["length"])
    n = max(1, min(n, int(L / (2 * d))))  # a slab keeps at least two bead diameters
    edges = np.linspace(-L / 2, L / 2, n + 1)
    rows = []
    for k, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the surface checks' warnings are the run's, not this slab's
            r = repose_angle(frames, "y", (0.0, 0.0), float(geo["radius"]), axial_range=(lo, hi), end_margin_d=0.0,
                             diameter=d)
        rows.append({"run": run.name, "length_mm": L * 1e3, "froude": geo["froude"], "gravity_g": scene.get("gravity", 1.0),
                     "slice": k, "lo_mm": lo * 1e3, "hi_mm": hi * 1e3, "angle_deg": r.angle_deg,
                     "stderr_deg": r.angle_stderr_deg, "whole_deg": res["angle_deg"],
                     "whole_stderr_deg": res["angle_stderr_deg"]})
    return rows


def report(rows: list[dict[str, Any]], n: int) -> str:
    lines = ["# The angle across the drum's width",
             "",
             f"`python -m benchmarks.drum_slices {' '.join('runs/' + r for r in dict.fromkeys(x['run'] for x in rows))} "
             f"--slices {n}`: the free surface fitted in {n} equal slabs between the end plates (no end margin), "
             "over all of each run's frames; 'whole' is the run's own answer (its end margins left out).",
             "",
             "| run | plates apart [mm] | Fr | g [g0] | " + " | ".join(f"slab {k + 1} [deg]" for k in range(n))
             + " | middle slab - outer slabs [deg] | whole [deg] |",
             "|---|---:|---:|---:|" + "---:|" * n + "---:|---:|"]
    for run in dict.fromkeys(r["run"] for r in rows):
        rs = [r for r in rows if r["run"] == run]
        mid = rs[len(rs) // 2]["angle_deg"]
        outer = (rs[0]["angle_deg"] + rs[-1]["angle_deg"]) / 2
        gap = f"{mid - outer:+.1f}" if len(rs) >= 3 else "n/a"
        cells = [f"{r['angle_deg']:.1f} +/- {r['stderr_deg']:.1f}" for r in rs] + [""] * (n - len(rs))
        lines.append(f"| {run} | {rs[0]['length_mm']:g} | {rs[0]['froude']:g} | {rs[0]['gravity_g']:g} | "
                     + " | ".join(cells) + f" | {gap} | {rs[0]['whole_deg']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="complete drum runs with end plates")
    ap.add_argument("--slices", type=int, default=5, help="slabs between the plates (default 5; fewer where the "
                                                          "drum is narrow: a slab keeps at least 2 bead diameters)")
    args = ap.parse_args(argv)
    rows = []
    for run in args.runs:
        rows += slices(run, args.slices)
    write_results("drum_slices", FIELDS, rows, report(rows, max(r["slice"] for r in rows) + 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
