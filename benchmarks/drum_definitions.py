"""Would the drum reference's own way of measuring the angle read our beds differently?
(issue 18: is part of the gap in the definition of the angle?)

    python -m benchmarks.drum_definitions RUN_DIR...

For each complete drum run, the same dump frames are read four ways
(granflow.analysis.repose): granflow's answer (the half-packing surface over the central 60 %
of the chord, 2 d left out at each end wall), the same without the end margins, the same over
the central 70 % (the window of the reference author's trim), and the
reference's first author's measurement (``definition="top_view"``: the grains seen from above
in 2 d slices across the whole depth, 15 % trimmed at each end of the surface, a line refitted
without 3-sigma outliers; cecilysunday/chrono-isae, matlab/drum/find_angle_of_repose.m, her
later drum; not confirmed for the 2020 paper). The differences are paired (same frames), so
their error is the batch-means error of the per-frame differences.

Writes benchmarks/results/drum_definitions.{csv,md}. Units: mm, deg.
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
from granflow.analysis.stats import correlated_mean

#: the readings, by column stem: (what it is, repose_angle's keywords)
READINGS = {
    "granflow": ("half-packing, central 60 %, 2 d end margins (granflow's answer)", {}),
    "no_margin": ("half-packing, central 60 %, no end margins", {"end_margin_d": 0.0}),
    "window_70": ("half-packing, central 70 %, no end margins (the reference author's window)",
                  {"end_margin_d": 0.0, "central_fraction": 0.7}),
    "top_view": ("grains seen from above, 2 d slices over the whole depth, 15 % trim (the reference author's)",
                 {"definition": "top_view"}),
}
FIELDS = (["run", "engine", "rolling_model", "length_mm", "froude", "gravity_g", "friction", "frames"]
          + [f"{k}_{v}" for k in READINGS for v in ("deg", "stderr_deg")]
          + ["top_view_minus_granflow_deg", "top_view_minus_granflow_stderr_deg"])


def readings(run: Path) -> dict[str, Any]:
    """The three readings of a complete drum run's frames, and the paired difference."""
    scene, d, frames = drum_run(run)
    geo = scene["geometry"]
    row: dict[str, Any] = {
        "run": run.name, "engine": scene.get("engine", "liggghts"),
        "rolling_model": scene.get("material", {}).get("rolling_model", "cdt"),
        "length_mm": float(geo["length"]) * 1e3, "froude": geo["froude"], "gravity_g": scene.get("gravity", 1.0),
        "friction": scene.get("material", {}).get("friction"), "frames": len(frames)}
    per_frame = {}
    for key, (_, kw) in READINGS.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the surface checks' warnings are the run's own
            r = repose_angle(frames, "y", (0.0, 0.0), float(geo["radius"]), diameter=d, **kw)
        row[f"{key}_deg"], row[f"{key}_stderr_deg"] = r.angle_deg, r.angle_stderr_deg
        per_frame[key] = dict(zip(r.timesteps, r.per_frame_deg))
    both = sorted(set(per_frame["top_view"]) & set(per_frame["granflow"]))
    diff = np.array([per_frame["top_view"][t] - per_frame["granflow"][t] for t in both])
    row["top_view_minus_granflow_deg"], row["top_view_minus_granflow_stderr_deg"] = correlated_mean(list(diff))
    return row


def report(rows: list[dict[str, Any]]) -> str:
    lines = ["# The drum's angle read four ways",
             "",
             f"`python -m benchmarks.drum_definitions {' '.join('runs/' + r['run'] for r in rows)}`: "
             "the same frames of each run read as " + "; ".join(f"**{k}**: {v[0]}" for k, v in READINGS.items()) + ".",
             "",
             "| run | engine, rolling | plates apart [mm] | Fr | mu_s | frames | granflow [deg] | no margins [deg] "
             "| central 70 % [deg] | top view [deg] | top view - granflow [deg] |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        cells = [f"{r[f'{k}_deg']:.2f} +/- {r[f'{k}_stderr_deg']:.2f}" for k in READINGS]
        lines.append(f"| {r['run']} | {r['engine']}, {r['rolling_model']} | {r['length_mm']:g} | {r['froude']:g} "
                     f"| {r['friction']:g} | {r['frames']} | " + " | ".join(cells)
                     + f" | {r['top_view_minus_granflow_deg']:+.2f} +/- {r['top_view_minus_granflow_stderr_deg']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="complete drum runs")
    args = ap.parse_args(argv)
    rows = [readings(run) for run in args.runs]
    write_results("drum_definitions", FIELDS, rows, report(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
