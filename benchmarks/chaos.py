"""Chaos soak: random faults during real sweeps, then every result present, verified and equal.

    python -m benchmarks.chaos [--seed 1] [--faults 50] [--repeats 2] [--no-slurm]

Tiny scenes of every experiment kind on both engines (tests/scenes/tiny_*.yaml; LAMMPS runs
in-process at one rank), each a sweep of ``--repeats`` seeds. First every sweep runs
undisturbed (the clean answers; reused from benchmarks/work/chaos/clean when there). Then
the same sweeps run into a fresh folder while faults are injected at random moments, drawn
from ``--seed`` (the fault log names each, so a failing sequence can be replayed):

- ``kill_engine``: SIGKILL of a running engine (LAMMPS at one rank: its granflow process);
- ``kill_run``: SIGKILL of a ``granflow run`` (its engine must die with it);
- ``kill_sweep``: SIGKILL of the ``granflow sweep`` (its runs must die with it);
- ``term_sweep``: SIGTERM to the sweep's whole process group, as at a Slurm time limit;
- ``truncate_dump``: an engine killed and its newest dump cut in the middle of a line;
- ``disk_full``: the run folder's file system (a tmpfs when run as root) filled up for a few
  seconds, then freed (the one manual step a user would take);
- ``second_sweep``: a second ``granflow sweep`` of the same file started alongside;
- on the real one-node Slurm that the tests start (root only): ``scancel`` of an array task,
  a restart of ``slurmd``, SIGKILL of a task's engine and SIGTERM of a task.

Each sweep command that ends is run again, unchanged, until it returns 0. Then: every point
complete and ``granflow verify`` passing; no engine process left; no finished result
rewritten (the manifest and results of every run, as first seen complete, are compared at
the end); each answer equal to the clean run's, bit for bit where the run never resumed
mid-phase, otherwise within its error (the mean difference in sigma over all points).

The faults and the soak's bookkeeping live in benchmarks/chaos_faults.py. Writes
benchmarks/results/chaos.{md,csv} (the figures) and chaos_faults.csv (the fault log).
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from benchmarks.chaos_faults import FAULTS, Soak, digest, processes_under, sweep_cmd
from benchmarks.common import csv_text, write_file

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
WORK = HERE / "work" / "chaos"
RESULTS = HERE / "results"
SCENES = ROOT / "tests" / "scenes"
KINDS = ("hopper", "tumbler", "pile")
ENGINES = ("liggghts", "lammps")
LOCAL_FAULTS = ("kill_engine", "kill_run", "kill_sweep", "term_sweep", "truncate_dump", "disk_full", "second_sweep")
SLURM_FAULTS = ("scancel_task", "restart_slurmd", "kill_engine", "term_task")
MAX_RERUNS = 12  # per sweep command, after the faults end


# --------------------------------------------------------------------------- scenes and sweeps


def sweep_files(folder: Path, kinds: tuple[str, ...], engines: tuple[str, ...], repeats: int) -> list[Path]:
    """One sweep file per kind and engine: the tiny test scene, ``repeats`` seeds."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for kind in kinds:
        base = yaml.safe_load((SCENES / f"tiny_{kind}.yaml").read_text())
        for engine in engines:
            scene = copy.deepcopy(base)
            scene["name"] = f"chaos-{kind}-{engine}"
            if kind == "hopper":
                # 5 d instead of the test's 4 d: at 4 d some fills arch over the orifice and
                # drain for too short a time to measure, fault or not
                scene["geometry"]["orifice_diameter"] = 0.010
            if engine == "lammps":
                scene["engine"] = "lammps"
                scene["material"].pop("rolling_model", None)  # a LIGGGHTS-only choice
            f = folder / f"chaos_{kind}_{engine}.yaml"
            f.write_text(yaml.safe_dump({"name": scene["name"], "base": scene, "repeats": repeats}, sort_keys=False))
            out.append(f)
    return out


def points(sweep_file: Path, out: Path) -> list[Any]:
    from granflow.sweep.spec import load_sweep
    from granflow.sweep.store import build_sweep

    return build_sweep(load_sweep(sweep_file), out).points


# --------------------------------------------------------------------------- phases


def run_clean(files: list[Path], out: Path) -> float:
    """Every sweep undisturbed (points already complete are reused); wall seconds."""
    t0 = time.monotonic()
    for f in files:
        r = subprocess.run(sweep_cmd(f, out), cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"clean sweep {f.name} failed:\n{r.stdout[-1500:]}\n{r.stderr[-1500:]}")
    return time.monotonic() - t0


def soak(s: Soak, kinds: tuple[str, ...], n_faults: int, mean_gap_s: float, *, slurm: bool = False,
         time_limit_s: float = 900.0) -> float:
    """Run the sweeps (one at a time) while ``n_faults`` faults of ``kinds`` are injected; then
    re-run each command until it returns 0. Returns the wall time of the phase [s]."""
    t0 = time.monotonic()
    todo = list(s.files)
    injected = 0
    while todo and time.monotonic() - t0 < time_limit_s:
        f = todo[0]
        p = s.procs.get(f)
        if p is not None and p.poll() is not None:
            s.watch_finished()
            if p.returncode == 0:
                if s.extra_alive():  # a second sweep of this file still at work: let it end
                    time.sleep(0.5)
                    s.reap_extra()
                    continue
                todo.pop(0)
                del s.procs[f]
                continue
            if s.runs[f] > MAX_RERUNS + n_faults:
                raise RuntimeError(f"{f.name}: still failing after {s.runs[f]} runs (logs in {s.logs or s.out.parent})")
        if p is None or p.poll() is not None:
            s.procs[f] = s.start(f, slurm=slurm)
        deadline = time.monotonic() + s.rng.expovariate(1.0 / mean_gap_s)
        while time.monotonic() < deadline and s.procs[f].poll() is None:
            time.sleep(0.2)
            s.watch_finished()
        if injected < n_faults and s.procs[f].poll() is None:
            order = list(kinds)
            s.rng.shuffle(order)
            used = {k: sum(f.kind == k for f in s.faults) for k in kinds}
            order.sort(key=used.__getitem__)  # the kinds least injected first: every kind is hit
            for k in order:
                if FAULTS[k](s):
                    injected += 1
                    break
        s.reap_extra()
    for p in [*s.procs.values(), *s.extra]:
        if p.poll() is None:
            p.wait(timeout=600)
    return time.monotonic() - t0


# --------------------------------------------------------------------------- checks


def check(s: Soak, clean_out: Path) -> dict[str, Any]:
    """Complete, verified, nothing rewritten, no engine left, answers against the clean runs."""
    time.sleep(1.0)
    left = processes_under(s.out.parent)
    rows: list[dict[str, Any]] = []
    dirs: list[str] = []
    for f in s.files:
        clean = {p.scene_id: p for p in points(f, clean_out)}
        for p in points(f, s.out):
            q = clean[p.scene_id]
            dirs.append(str(p.run_dir))
            man = json.loads((p.run_dir / "manifest.json").read_text()) if (p.run_dir / "manifest.json").exists() else {}
            res = json.loads((p.run_dir / "results.json").read_text()) if (p.run_dir / "results.json").exists() else {}
            ref = json.loads((q.run_dir / "results.json").read_text())
            kind = p.scene.kind
            for key, se_key in kind.answers.items():
                a, b = res.get(key), ref.get(key)
                sa, sb = res.get(se_key) or 0.0, ref.get(se_key) or 0.0
                sigma = math.hypot(sa, sb)
                rows.append({"sweep": f.stem, "point": p.tag, "run_dir": p.run_dir.name,
                             "complete": man.get("status") == "complete", "answer": key, "chaos": a, "clean": b,
                             "bitwise": a == b, "diff_sigma": (abs(a - b) / sigma if a is not None and b is not None
                                                               and sigma > 0 else (0.0 if a == b else math.inf)),
                             "resumed": bool(man.get("resumed_from"))})
    verify = subprocess.run([sys.executable, "-m", "granflow", "verify", *dirs], cwd=ROOT, capture_output=True,
                            text=True)
    rewritten = [d for d, h in s.finished.items() if digest(Path(d)) != h]
    return {"rows": rows, "verify_rc": verify.returncode, "verify_tail": (verify.stdout + verify.stderr)[-800:],
            "left_engines": left["engine"], "left_runs": left["run"], "rewritten": rewritten}


# --------------------------------------------------------------------------- disk and Slurm


def mount_tmpfs(path: Path, size_mb: int) -> Path | None:
    """A small tmpfs at ``path`` (root only); None where it cannot be mounted."""
    path.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0 or not shutil.which("mount"):
        return None
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_mb}m", "granflow-chaos", str(path)],
                       capture_output=True, text=True)
    return path if r.returncode == 0 else None


def unmount(path: Path | None) -> None:
    if path is not None:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


def start_slurm(root: Path) -> Any:
    """The tests' one-node Slurm (benchmarks/slurm_cluster.py), or None with the reason printed."""
    from benchmarks.slurm_cluster import ClusterUnavailable, SlurmCluster, ensure_installed

    try:
        ensure_installed()
        cl = SlurmCluster(root)
        cl.start()
        return cl
    except (ClusterUnavailable, OSError, subprocess.SubprocessError) as err:
        print(f"Slurm faults left out: {err}", flush=True)
        return None


# --------------------------------------------------------------------------- report


def figures(name: str, s: Soak, c: dict[str, Any], wall: float, clean_wall: float) -> dict[str, Any]:
    """The soak's figures for one phase (local or Slurm)."""
    rows = c["rows"]
    n = len(rows)
    done = sum(r["complete"] for r in rows)
    bit = sum(r["bitwise"] for r in rows)
    finite = [r["diff_sigma"] for r in rows if math.isfinite(r["diff_sigma"])]
    others = [r["diff_sigma"] for r in rows if not r["bitwise"] and math.isfinite(r["diff_sigma"])]
    lost = n - done + len(c["rewritten"])
    ok = lost == 0 and c["verify_rc"] == 0 and not c["left_engines"] and len(finite) == n
    out: dict[str, Any] = {
        "phase": name, "sweeps": len(s.files), "points": n, "faults": len(s.faults),
        "survived": len(s.faults) if ok else 0, "complete": done, "verified": c["verify_rc"] == 0,
        "lost_or_rewritten": lost, "engines_left": len(c["left_engines"]),
        "reruns": sum(max(0, k - 1) for k in s.runs.values()), "bitwise": bit,
        "resumed": sum(r["resumed"] for r in rows),
        "mean_sigma_others": round(sum(others) / len(others), 3) if others else 0.0,
        "max_sigma": round(max(finite), 3) if finite else 0.0,
        "wall_s": round(wall, 1), "clean_wall_s": round(clean_wall, 1),
        "lost_wall_s": round(max(0.0, wall - clean_wall), 1)}
    for k in FAULTS:
        out[f"n_{k}"] = sum(f.kind == k for f in s.faults)
    return out


def summarise(figs: list[dict[str, Any]], checks: list[dict[str, Any]], args: argparse.Namespace) -> str:
    lines = ["# Chaos soak\n",
             f"`python -m benchmarks.chaos --seed {args.seed} --faults {args.faults} --repeats {args.repeats}"
             f"{' --no-slurm' if args.no_slurm else ''}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
             f"{os.cpu_count()} cores. The fault log: `chaos_faults.csv`.\n"]
    for f, c in zip(figs, checks):
        lines += [f"## {f['phase']}\n",
                  f"{f['sweeps']} sweeps, {f['points']} points ({', '.join(sorted({r['sweep'] for r in c['rows']}))}).\n",
                  "| fault | injected |", "|---|---:|"]
        lines += [f"| {k} | {f['n_' + k]} |" for k in FAULTS if f["n_" + k]]
        lines += [f"| **all** | **{f['faults']}** |", "",
                  "| figure | value |", "|---|---:|",
                  f"| faults survived (every point complete, verified, equal) | {f['survived']} / {f['faults']} |",
                  f"| points complete | {f['complete']} / {f['points']} |",
                  f"| `granflow verify` | {'passes' if f['verified'] else 'FAILS'} |",
                  f"| results lost or rewritten | {f['lost_or_rewritten']} |",
                  f"| engines left running | {f['engines_left']} |",
                  f"| sweep commands re-run | {f['reruns']} |",
                  f"| answers bit for bit equal | {f['bitwise']} / {f['points']} |",
                  f"| points resumed from a checkpoint | {f['resumed']} |",
                  f"| mean difference of the others | {f['mean_sigma_others']:.2f} sigma |",
                  f"| largest difference | {f['max_sigma']:.2f} sigma |",
                  f"| wall time with faults / undisturbed | {f['wall_s']:.0f} s / {f['clean_wall_s']:.0f} s |",
                  f"| wall time lost to faults | {f['lost_wall_s']:.0f} s |", ""]
        if not f["verified"]:
            lines += ["```", c["verify_tail"], "```", ""]
    lines.append("Bit for bit: a run that restarted a phase from its start, or never stopped, repeats the "
                 "undisturbed run exactly (same seed, same deck, a deterministic engine at one rank). A run "
                 "resumed from a checkpoint inside a phase may differ in the last digits (neighbour lists "
                 "rebuilt at another step), so its answer is compared within its error instead.")
    return "\n".join(lines) + "\n"


def table_csv(rows: list[dict[str, Any]]) -> str:
    return csv_text(list(rows[0]) if rows else ["phase"], rows, lineterminator="\n")


def fault_csv(phases: list[tuple[str, Soak, dict[str, Any], float, float]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["phase", "t_s", "fault", "target", "note"])
    for name, s, *_ in phases:
        for f in s.faults:
            w.writerow([name, f.t_s, f.kind, f.target, f.note])
    return buf.getvalue()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1, help="seed of the fault sequence (default 1)")
    ap.add_argument("--faults", type=int, default=50, help="faults in all (default 50; a fifth on Slurm)")
    ap.add_argument("--repeats", type=int, default=2, help="seeds per sweep (default 2)")
    ap.add_argument("--gap", type=float, default=4.0, help="mean seconds between faults (default 4)")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--no-slurm", action="store_true", help="leave out the Slurm phase")
    args = ap.parse_args(argv)
    kinds = tuple(k for k in args.kinds.split(",") if k)
    engines = tuple(e for e in args.engines.split(",") if e)
    WORK.mkdir(parents=True, exist_ok=True)
    files = sweep_files(WORK / "sweeps", kinds, engines, args.repeats)
    clean_out = WORK / "clean"
    print(f"undisturbed: {len(files)} sweeps into {clean_out}", flush=True)
    t_clean = clean_runs(files, clean_out)
    print(f"  {t_clean:.0f} s undisturbed", flush=True)
    rng = random.Random(args.seed)
    phases = []
    n_slurm = 0 if args.no_slurm else max(4, args.faults // 5)
    local_root = WORK / f"local-{args.seed}"
    shutil.rmtree(local_root, ignore_errors=True)
    disk = mount_tmpfs(local_root / "disk", 256)
    out = (disk or local_root) / "runs"
    out.mkdir(parents=True)
    s = Soak(out=out, files=files, rng=rng, disk=disk, logs=local_root / "logs")
    print(f"local soak: {args.faults - n_slurm} faults, mean gap {args.gap:g} s, seed {args.seed}"
          f"{'' if disk else ' (no tmpfs: no disk-full faults)'}", flush=True)
    try:
        wall = soak(s, LOCAL_FAULTS, args.faults - n_slurm, args.gap)
        phases.append(("local", s, check(s, clean_out), wall, t_clean))
        print(f"  local soak done in {wall:.0f} s", flush=True)
    finally:
        if disk is not None:
            keep = WORK / f"local-{args.seed}-runs"
            shutil.rmtree(keep, ignore_errors=True)
            shutil.copytree(out, keep, symlinks=True)
            unmount(disk)
    if n_slurm:
        slurm_root = WORK / f"slurm-{args.seed}"
        shutil.rmtree(slurm_root, ignore_errors=True)
        cl = start_slurm(slurm_root / "cluster")
        if cl is not None:
            try:
                files_s = [f for f in files if "liggghts" in f.name] or files
                s2 = Soak(out=slurm_root / "runs", files=files_s, rng=rng, slurm=cl)
                s2.out.mkdir(parents=True)
                print(f"Slurm soak: {n_slurm} faults", flush=True)
                wall = soak(s2, SLURM_FAULTS, n_slurm, args.gap * 2, slurm=True)
                phases.append(("Slurm", s2, check(s2, clean_out), wall, t_clean * len(files_s) / len(files)))
            finally:
                cl.stop()
    RESULTS.mkdir(exist_ok=True)
    figs = [figures(*ph) for ph in phases]
    md = summarise(figs, [ph[2] for ph in phases], args)
    write_file(RESULTS / "chaos.md", md)
    write_file(RESULTS / "chaos.csv", table_csv(figs))
    write_file(RESULTS / "chaos_faults.csv", fault_csv(phases))
    print(md)
    return 0 if all(f["survived"] == f["faults"] for f in figs) else 1


def clean_runs(files: list[Path], out: Path) -> float:
    """The undisturbed answers, and their wall time: kept in ``out`` with the sweeps they were
    made for; made afresh when the sweeps changed."""
    stamp = out / "clean.json"
    names = sorted(f.read_text() for f in files)
    if stamp.exists():
        meta = json.loads(stamp.read_text())
        if meta.get("sweeps") == names:
            run_clean(files, out)  # all reused: seconds
            return float(meta["wall_s"])
    shutil.rmtree(out, ignore_errors=True)
    wall = run_clean(files, out)
    stamp.write_text(json.dumps({"sweeps": names, "wall_s": wall}))
    return wall


if __name__ == "__main__":
    sys.exit(main())
