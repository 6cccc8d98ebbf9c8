"""granflow's own time around a run, against a bare engine run of the same deck.

    python -m benchmarks.overhead [--repeats 3] [--defaults]

For each scene (the tiny test scenes; with --defaults also inputs/hopper.yaml and
inputs/tumbler.yaml, once each), early stopping off so that both run the same steps:
``granflow run SCENE --quiet`` into a fresh folder, timed as a whole process, and the same deck (``granflow render``) run bare with ``liggghts -in``, timed
the same way. granflow's own time is the difference; the manifest's ``timings`` split it into
start-up (interpreter, imports, the scene's validation), rendering (plan, deck, meshes),
following (the time around the engine's own wall time: starting it, reading its log, the
stability and early-stop checks), analysis and checksums; what is left is the manifest and
the process's exit. Their sum (``parts_s``: the whole process less the engine's wall time
as granflow timed it) is granflow's own time measured on one run; the difference of the
two whole processes (``own_s``) is the figure a user sees, but on runs of minutes it is
swamped by the engine's own run-to-run spread (a few %). Medians over the repeats.

granflow is byte-compiled first, as ``make setup`` and a regular pip install leave it (this
machine sets PYTHONDONTWRITEBYTECODE, under which an editable install would compile its modules
again in every process). Without --defaults, the default scenes' rows of the last run are kept,
with the date they were measured.

Writes benchmarks/results/overhead.{csv,md}; ``--report-only`` rewrites the .md from the .csv.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import ROOT
from granflow.core.files import atomic_write_text

RESULTS = ROOT / "benchmarks" / "results"
TINY = [ROOT / "tests" / "scenes" / f"tiny_{k}.yaml" for k in ("hopper", "tumbler", "pile")]
DEFAULTS = [ROOT / "inputs" / "hopper.yaml", ROOT / "inputs" / "tumbler.yaml"]
PARTS = ("startup_s", "render_s", "around_engine_s", "analysis_s", "checksums_s")
#: granflow's CPU while the engine runs (following its log, the checks): on its own core, not wall time
CPU = "following_cpu_s"


def timed(cmd: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {r.stderr[-500:]}")
    return time.perf_counter() - t0


def without_early_stop(scene: Path, work: Path) -> Path:
    """A copy of the scene that runs its full length: granflow and the bare engine then run
    the same steps (an early stop would end granflow's run sooner than the bare deck's)."""
    import yaml

    data = yaml.safe_load(scene.read_text())
    run = data.setdefault("run", {})
    kind = data["geometry"]["kind"]
    if kind == "hopper":
        run.setdefault("discharge", {})["target_rel_error"] = None
    elif kind == "tumbler":
        run.setdefault("rotate", {})["target_stderr_deg"] = None
    out = work / scene.name
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def one(scene: Path, work: Path) -> dict[str, Any]:
    py = sys.executable
    scene = without_early_stop(scene, work)
    out = work / "runs"
    wall = timed([py, "-m", "granflow", "run", str(scene), "--out", str(out), "--quiet"], work)
    run_dir = next(p for p in out.iterdir() if (p / "manifest.json").exists())
    man = json.loads((run_dir / "manifest.json").read_text())
    deck = work / "bare"
    timed([py, "-m", "granflow", "render", str(scene), "-o", str(deck)], work)
    # what granflow makes before the engine starts: the output folders and the early-stop control file
    for sub in ["restart", *[d for d in ("dump",)]]:
        (deck / sub).mkdir(exist_ok=True)
    (deck / "control.in").write_text("variable gf_stop equal 0\n")
    bare = timed([shutil.which("liggghts") or "liggghts", "-in", "in.liggghts", "-log", "log.liggghts",
                  "-echo", "none"], deck)
    t = man.get("timings") or {}
    row = {"scene": scene.name, "particles": man["results"].get("n_particles") or man["results"].get("n_poured"),
           "granflow_wall_s": wall, "bare_engine_wall_s": bare, "engine_s": man["wall_time_s"],
           "own_s": wall - bare}
    for k in (*PARTS, CPU):
        row[k] = t.get(k)
    row["rest_s"] = wall - man["wall_time_s"] - sum(t.get(k) or 0.0 for k in PARTS)
    row["parts_s"] = wall - man["wall_time_s"]
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--defaults", action="store_true", help="also the default scenes (about 15 min), once each")
    ap.add_argument("--report-only", action="store_true", help="rewrite overhead.md from overhead.csv")
    args = ap.parse_args(argv)
    if args.report_only:
        rows = read_rows()
        atomic_write_text(RESULTS / "overhead.csv", to_csv(rows))
        atomic_write_text(RESULTS / "overhead.md", report(rows, args))
        print(report(rows, args))
        return 0
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "granflow")], check=True,
                   stdout=subprocess.DEVNULL)
    now = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    rows = []
    scenes = [(s, args.repeats) for s in TINY] + ([(s, 1) for s in DEFAULTS] if args.defaults else [])
    for scene, n in scenes:
        runs = []
        for _ in range(n):
            with tempfile.TemporaryDirectory(prefix="gf-overhead-") as tmp:
                runs.append(one(scene, Path(tmp)))
        med = {k: (statistics.median([r[k] for r in runs if r[k] is not None])
                   if isinstance(runs[0][k], (int, float)) or runs[0][k] is None else runs[0][k]) for k in runs[0]}
        med["repeats"] = n
        med["measured"] = now
        med["compiled"] = "yes"
        rows.append(med)
        print(f"{scene.name}: granflow {med['granflow_wall_s']:.2f} s, bare engine {med['bare_engine_wall_s']:.2f} s, "
              f"own {med['own_s']:.2f} s", flush=True)
    if not args.defaults:
        rows += kept_defaults()
    RESULTS.mkdir(parents=True, exist_ok=True)
    atomic_write_text(RESULTS / "overhead.csv", to_csv(rows))
    md = report(rows, args)
    atomic_write_text(RESULTS / "overhead.md", md)
    print(md)
    return 0


def read_rows() -> list[dict[str, Any]]:
    """overhead.csv's rows; a row from before the ``measured`` column gets the date in overhead.md's header."""
    with open(RESULTS / "overhead.csv") as fh:
        rows = [{k: (float(v) if k not in ("scene", "measured", "compiled") and v not in ("", None) else (v or None))
                 for k, v in r.items()} for r in csv.DictReader(fh)]
    header = (RESULTS / "overhead.md").read_text() if (RESULTS / "overhead.md").exists() else ""
    stamp = re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", header)
    for r in rows:
        if r.get("parts_s") is None:  # files from before parts_s had a column for it
            r["parts_s"] = r["granflow_wall_s"] - r["engine_s"]
        if not r.get("measured"):
            r["measured"] = stamp.group(0) if stamp else None
            r["compiled"] = "no"  # rows from before the benchmark byte-compiled granflow
    return rows


def kept_defaults() -> list[dict[str, Any]]:
    """The default scenes' rows of the last run (none if it had none)."""
    if not (RESULTS / "overhead.csv").exists():
        return []
    names = {p.name for p in DEFAULTS}
    return [r for r in read_rows() if r["scene"] in names]


def to_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def report(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    lines = ["# granflow's own time around a run\n",
             f"`python -m benchmarks.overhead --repeats {args.repeats}{' --defaults' if args.defaults else ''}`, "
             f"{os.cpu_count()} CPUs, nothing else running "
             "(figures are whole-process wall times; medians of the repeats; the default scenes once each; "
             "each row's date is when it was measured; compiled: granflow's modules byte-compiled beforehand, "
             "as an install leaves them).\n",
             "| scene | measured | compiled | particles | granflow run [s] | bare engine [s] | difference [s] | granflow's parts [s] "
             "| parts / engine | start-up | render | following | analysis | checksums | manifest, exit "
             "| following, CPU |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        f = lambda k: f"{r[k]:.2f}" if r.get(k) is not None else "n/a"  # noqa: E731
        lines.append(f"| {r['scene']} | {r.get('measured') or 'n/a'} | {r.get('compiled') or 'n/a'} | {r['particles']:.0f} | {r['granflow_wall_s']:.2f} | {r['bare_engine_wall_s']:.2f} | "
                     f"{r['own_s']:.2f} | {r['parts_s']:.2f} | {r['parts_s'] / r['engine_s']:.1%} | {f('startup_s')} | "
                     f"{f('render_s')} | {f('around_engine_s')} | {f('analysis_s')} | {f('checksums_s')} | "
                     f"{f('rest_s')} | {f(CPU)} |")
    lines.append("\ndifference = granflow's whole process less the bare engine's (what a user sees; on the runs of "
                 "minutes the engine's own spread between two runs, a few %, swamps it); granflow's parts = the "
                 "whole process less the engine's wall time as granflow timed it, split by the manifest's "
                 "`timings`. following, CPU: granflow's CPU while the engine ran, on the other core.")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
