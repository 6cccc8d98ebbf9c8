"""One MPI rank against two on the reference drum (issue 18: do two ranks pay at 30 000 beads?).

    python -m benchmarks.drum_ranks --from runs/tumbler-<hash> [--seconds 150] [--ranks 1 2]

``--from`` is a drum run that was interrupted after its bed settled (it holds
``restart/settled.bin``), e.g. a point of ``make drum``. For each rank count, a copy of it is
resumed by ``granflow run --np N`` from that checkpoint (the spin-up, the rotating bed of the
real scene) and stopped after ``--seconds`` of wall time; the log's thermo rows, timed as they
appear, give the steps per second of the rotating bed (the first row after the resume left
out: it includes reading the restart). The copies are thrown away; the run itself is not
touched. The machine should have a free core per rank.

Writes benchmarks/results/drum_ranks.{csv,md}: steps/s, particle-steps/s per core, the speed-up
of N ranks over one and what a point of the reference series then costs.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import ROOT, write_results
from granflow.engines.logwatch import LogFollower
from granflow.run import rundir

FIELDS = ["ranks", "atoms", "rows", "seconds", "steps", "steps_per_s", "psteps_per_s_per_core", "speedup",
          "efficiency", "source_run", "machine_cores"]


def copy_interrupted(src: Path, out_root: Path) -> Path:
    """A copy of an interrupted run directory (without its dumps) under ``out_root``."""
    if rundir.is_complete(src):
        raise SystemExit(f"{src}: a complete run; give an interrupted one (it keeps restart/settled.bin)")
    if not (src / "restart" / "settled.bin").is_file():
        raise SystemExit(f"{src}: no restart/settled.bin: the bed has not settled in it yet")
    dst = out_root / src.name
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("dump", "superseded", "*.dump"))
    for f in dst.glob("restart/*.bin"):
        if f.name != "settled.bin":
            f.unlink()  # resume from the settled bed: the same start for every rank count
    (dst / "dump").mkdir(exist_ok=True)
    return dst


def measure(src: Path, ranks: int, seconds: float) -> dict[str, Any]:
    """Resume a copy of ``src`` on ``ranks`` ranks for ``seconds``; its rotating bed's speed."""
    with tempfile.TemporaryDirectory(prefix="drum-ranks-") as tmp:
        run = copy_interrupted(src, Path(tmp))
        log = run / "log.liggghts"
        cmd = [sys.executable, "-m", "granflow", "run", str(run / "scene.yaml"), "--out", tmp, "--np", str(ranks),
               "--quiet", "--time-limit", str(seconds)]
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                env={**os.environ, "PYTHONPATH": str(ROOT)})
        rows: list[tuple[float, int]] = []
        follower = None
        parts = len(list(run.glob("log.part*")))  # the resume keeps the old log as the next part
        atoms = 0
        while proc.poll() is None:
            time.sleep(0.25)
            if follower is None:
                if len(list(run.glob("log.part*"))) == parts or not log.exists():
                    continue
                follower = LogFollower(log)
            state = follower.poll()
            if state.last_row and state.phase in ("spinup", "rotate", "measure") and (not rows or state.step != rows[-1][1]):
                rows.append((time.monotonic(), state.step))
                atoms = int(state.last_row.get("Atoms") or state.last_row.get("atoms") or atoms)
        proc.communicate()
    rows = rows[1:]  # the first row comes right after reading the restart
    if len(rows) < 3:
        raise SystemExit(f"{ranks} rank(s): only {len(rows)} thermo rows in {seconds} s; give more --seconds")
    dt = rows[-1][0] - rows[0][0]
    steps = rows[-1][1] - rows[0][1]
    return {"ranks": ranks, "atoms": atoms, "rows": len(rows), "seconds": round(dt, 2), "steps": steps,
            "steps_per_s": steps / dt, "psteps_per_s_per_core": steps * atoms / dt / ranks,
            "source_run": src.name, "machine_cores": os.cpu_count()}


def report(rows: list[dict[str, Any]]) -> str:
    one = next((r for r in rows if r["ranks"] == 1), rows[0])
    lines = ["# One MPI rank against two on the reference drum",
             "",
             f"`python -m benchmarks.drum_ranks --from runs/{one['source_run']}`: the rotating bed of that drum "
             f"point ({one['atoms']} atoms: grains and lining beads), resumed from its settled checkpoint on each "
             f"rank count; LIGGGHTS 3.8.0, {one['machine_cores']} cores.",
             "",
             "| ranks | steps/s | particle-steps/s per core | speed-up | parallel efficiency |",
             "|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['ranks']} | {r['steps_per_s']:.1f} | {r['psteps_per_s_per_core'] / 1e6:.2f} M "
                     f"| {r['speedup']:.2f} | {r['efficiency']:.0%} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from", dest="src", type=Path, required=True, help="an interrupted drum run with restart/settled.bin")
    ap.add_argument("--seconds", type=float, default=150.0, help="wall time of each measurement [s] (default 150)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args(argv)
    rows = [measure(args.src.resolve(), n, args.seconds) for n in args.ranks]
    base = next((r for r in rows if r["ranks"] == 1), rows[0])
    for r in rows:
        r["speedup"] = r["steps_per_s"] / base["steps_per_s"]
        r["efficiency"] = r["speedup"] / (r["ranks"] / base["ranks"])
    write_results("drum_ranks", FIELDS, rows, report(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
