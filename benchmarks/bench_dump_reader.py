"""Benchmark: read a large LAMMPS/LIGGGHTS ``dump custom`` file with granflow and with alternatives.

    python -m benchmarks.bench_dump_reader [--size-mb 200] [--readers granflow,ovito,pandas,mdanalysis]

Generates (once, cached in benchmarks/work/, gitignored) two dumps of at least
``--size-mb`` MB: one whose atom count changes from frame to frame (what DEM runs
with insertion and discharge write) and one with a constant count (MDAnalysis'
DumpReader requires a fixed atom count, so it is compared on that file only), and a
gzip copy of each (level 6, what ``gzip`` does by default).
Each reader runs in its own process, reads every frame fully into numbers and reports
the whole process's wall time (start-up and imports included, as a user waits for it),
the reading's own wall time, MB/s of the uncompressed text on the whole process, CPU
(user and system, whole process), its peak RSS and the RSS it had after imports (so the
difference is what reading cost), plus a checksum so all readers are seen to read the
same numbers. Medians over ``--repeat`` interleaved runs. Writes
benchmarks/results/dump_reader.csv and .md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
WORK = HERE / "work"
RESULTS = HERE / "results"
COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]


# --------------------------------------------------------------------------- generation


def _block(nmax: int, seed: int) -> tuple[bytes, np.ndarray]:
    """Text of nmax atom lines (LAMMPS style: %g-like values, trailing space) and line-end offsets."""
    rng = np.random.default_rng(seed)
    a = np.column_stack([
        np.arange(1, nmax + 1), rng.integers(1, 3, nmax), rng.uniform(-0.05, 0.05, (nmax, 2)),
        rng.uniform(0, 0.3, nmax), rng.normal(0, 0.2, (nmax, 3)), rng.uniform(0.0009, 0.0011, nmax),
    ])
    fmt = "%d %d " + " ".join(["%.6g"] * 7) + " \n"
    text = "".join(fmt % tuple(row) for row in a.tolist()).encode()
    ends = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == 10) + 1
    return text, ends


def generate(path: Path, size_mb: float, variable: bool, seed: int = 1) -> dict:
    """Write frames until the file holds ``size_mb`` MB; counts vary (variable) or stay fixed."""
    nmax = 40000
    text, ends = _block(nmax, seed)
    rng = np.random.default_rng(seed + 1)
    target = size_mb * 1e6
    written, frames, atoms = 0, 0, 0
    tmp = path.with_suffix(".part")
    with open(tmp, "wb") as fh:
        while written < target:
            n = int(rng.integers(15000, nmax)) if variable else 30000
            if variable and frames % 37 == 5:
                n = 0  # an empty frame now and then
            head = (f"ITEM: TIMESTEP\n{frames * 1000}\nITEM: NUMBER OF ATOMS\n{n}\n"
                    f"ITEM: BOX BOUNDS ff ff ff\n-0.05 0.05\n-0.05 0.05\n0 0.3\n"
                    f"ITEM: ATOMS {' '.join(COLUMNS)}\n").encode()
            fh.write(head)
            fh.write(text[: ends[n - 1]] if n else b"")
            written += len(head) + (int(ends[n - 1]) if n else 0)
            frames += 1
            atoms += n
    tmp.rename(path)
    meta = {"frames": frames, "atoms": atoms, "bytes": path.stat().st_size, "variable": variable}
    path.with_suffix(".json").write_text(json.dumps(meta))
    return meta


def ensure(path: Path, size_mb: float, variable: bool) -> dict:
    meta_p = path.with_suffix(".json")
    if path.exists() and meta_p.exists():
        meta = json.loads(meta_p.read_text())
        if meta["bytes"] >= size_mb * 1e6 and meta["bytes"] == path.stat().st_size:
            return meta
    return generate(path, size_mb, variable)


# --------------------------------------------------------------------------- readers (run in a child)


def read_granflow(path: str) -> tuple[int, int, float]:
    from granflow.analysis.dumps import DumpSeries
    frames = atoms = 0
    check = 0.0
    for fr in DumpSeries(path):
        frames += 1
        atoms += fr.natoms
        check += float(fr.column("x").sum())
    return frames, atoms, check


def read_pandas(path: str) -> tuple[int, int, float]:
    """What a typical user writes: scan lines, collect each frame's atom lines, pd.read_csv them."""
    import io
    import pandas as pd
    frames = atoms = 0
    check = 0.0
    import gzip
    with (gzip.open(path, "rt") if path.endswith(".gz") else open(path)) as fh:
        while True:
            line = fh.readline()
            if not line:
                break
            if line.startswith("ITEM: NUMBER OF ATOMS"):
                n = int(fh.readline())
            elif line.startswith("ITEM: ATOMS"):
                cols = line.split()[2:]
                lines = [fh.readline() for _ in range(n)]
                df = pd.read_csv(io.StringIO("".join(lines)), sep=r"\s+", header=None, names=cols) if n else \
                    pd.DataFrame(columns=cols)
                frames += 1
                atoms += len(df)
                check += float(df["x"].sum()) if n else 0.0
    return frames, atoms, check


def read_mdanalysis(path: str) -> tuple[int, int, float]:
    import warnings
    warnings.filterwarnings("ignore")
    import MDAnalysis as mda
    u = mda.Universe(path, format="LAMMPSDUMP", lammps_coordinate_convention="unscaled")
    frames = atoms = 0
    check = 0.0
    xlo = -0.05  # MDAnalysis moves the box origin to 0: add the file's xlo back for the checksum
    for ts in u.trajectory:
        frames += 1
        atoms += ts.n_atoms
        check += float(ts.positions[:, 0].astype(np.float64).sum()) + xlo * ts.n_atoms
    return frames, atoms, check


def read_ovito(path: str) -> tuple[int, int, float]:
    """OVITO's own LAMMPS dump importer (the ``ovito`` wheel), frame by frame."""
    from ovito.io import import_file
    pipeline = import_file(path)
    frames = atoms = 0
    check = 0.0
    for f in range(pipeline.source.num_frames):
        data = pipeline.compute(f)
        frames += 1
        if data.particles is not None and data.particles.count:
            atoms += data.particles.count
            check += float(np.asarray(data.particles.positions)[:, 0].astype(np.float64).sum())
    return frames, atoms, check


READERS = {"granflow": read_granflow, "ovito": read_ovito, "pandas": read_pandas, "mdanalysis": read_mdanalysis}


def child(reader: str, path: str) -> None:
    import resource
    fn = READERS[reader]
    # import what the reader needs before the baseline RSS is taken
    if reader == "granflow":
        import granflow.analysis.dumps  # noqa: F401
        import pyarrow.csv  # noqa: F401  (imported by the first large frame: an import, like the others here)
    elif reader == "pandas":
        import pandas  # noqa: F401
    elif reader == "ovito":
        import ovito.io  # noqa: F401
    else:
        import MDAnalysis  # noqa: F401
    base = _rss_now_mb()
    t0 = time.perf_counter()
    frames, atoms, check = fn(path)
    wall = time.perf_counter() - t0
    ru = resource.getrusage(resource.RUSAGE_SELF)
    print(json.dumps({"frames": frames, "atoms": atoms, "check": check, "wall_s": wall,
                      "rss_after_import_mb": base, "peak_rss_mb": ru.ru_maxrss / 1024.0,
                      "user_s": ru.ru_utime, "sys_s": ru.ru_stime}))


def _rss_now_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


# --------------------------------------------------------------------------- driver


def gzipped(path: Path) -> Path:
    """A gzip copy (level 6) of a generated dump, made once."""
    gz = path.with_name(path.name + ".gz")
    if not gz.exists() or gz.stat().st_mtime < path.stat().st_mtime:
        import gzip
        import shutil
        tmp = gz.with_suffix(".part")
        with open(path, "rb") as src, gzip.open(tmp, "wb", compresslevel=6) as dst:
            shutil.copyfileobj(src, dst, 1 << 22)
        tmp.rename(gz)
    return gz


def run_child(reader: str, path: Path, env: dict) -> dict:
    """One reader in its own process; adds the whole process's wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, __file__, "--child", reader, str(path)], capture_output=True,
                          text=True, env=env)
    process_s = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr.strip()[-1500:])
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    r["process_s"] = process_s
    return r


def median_run(runs: list[dict]) -> dict:
    """The run of median whole-process time, with the largest peak RSS of all runs."""
    runs = sorted(runs, key=lambda r: r["process_s"])
    mid = dict(runs[(len(runs) - 1) // 2])
    mid["peak_rss_mb"] = max(r["peak_rss_mb"] for r in runs)
    return mid


FIELDS = ["file", "reader", "status", "size_mb", "frames", "atoms", "process_s", "read_s", "mb_per_s", "user_s",
          "sys_s", "peak_rss_mb", "read_rss_mb", "checksum_x"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size-mb", type=float, default=200.0, help="minimum size of each generated dump [MB]")
    ap.add_argument("--readers", default="granflow,ovito,pandas,mdanalysis")
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per reader and file, interleaved; medians are reported (default 3)")
    ap.add_argument("--no-gzip", action="store_true", help="leave out the gzip-compressed files")
    ap.add_argument("--child", nargs=2, metavar=("READER", "PATH"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(*args.child)
        return 0
    # imported here: the reader children run this file as a plain script, and must not pay for it
    from benchmarks.common import write_csv, write_file

    WORK.mkdir(exist_ok=True)
    RESULTS.mkdir(exist_ok=True)
    t = time.perf_counter()
    files: dict[str, tuple[Path, dict]] = {}
    for label, variable in (("variable", True), ("constant", False)):
        path = WORK / f"dump_{label}.txt"
        meta = ensure(path, args.size_mb, variable)
        files[label] = (path, meta)
        if not args.no_gzip:
            files[label + ".gz"] = (gzipped(path), meta)
    print(f"dumps ready in {time.perf_counter() - t:.1f} s", flush=True)
    readers = [r for r in args.readers.split(",") if r]
    rows = []
    env = dict(os.environ, PYTHONPATH=str(HERE.parent) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for label, (path, meta) in files.items():
        runs: dict[str, list[dict]] = {}
        failed: dict[str, str] = {}
        for _ in range(args.repeat):
            for reader in readers:
                if reader == "mdanalysis" and (meta["variable"] or label.endswith(".gz")):
                    continue  # MDAnalysis' DumpReader needs a fixed atom count; its slowest case is enough
                if reader in failed:
                    continue
                try:
                    r = run_child(reader, path, env)
                except RuntimeError as err:
                    print(f"{reader} on {label}: failed\n{err}", flush=True)
                    failed[reader] = str(err)[-200:]
                    continue
                print(label, reader, f"{r['process_s']:.2f} s", flush=True)
                runs.setdefault(reader, []).append(r)
        for reader, msg in failed.items():
            rows.append({"file": label, "reader": reader, "status": "failed: " + msg})
        for reader in readers:
            if reader not in runs:
                continue
            r = median_run(runs[reader])
            ok = r["frames"] == meta["frames"] and r["atoms"] == meta["atoms"]
            rows.append({"file": label, "reader": reader, "status": "ok" if ok else "WRONG COUNTS",
                         "size_mb": round(meta["bytes"] / 1e6, 1), "frames": r["frames"], "atoms": r["atoms"],
                         "process_s": round(r["process_s"], 2), "read_s": round(r["wall_s"], 2),
                         "mb_per_s": round(meta["bytes"] / 1e6 / r["process_s"], 1),
                         "user_s": round(r["user_s"], 2), "sys_s": round(r["sys_s"], 2),
                         "peak_rss_mb": round(r["peak_rss_mb"], 1),
                         "read_rss_mb": round(r["peak_rss_mb"] - r["rss_after_import_mb"], 1),
                         "checksum_x": f"{r['check']:.6e}"})
    write_csv(RESULTS / "dump_reader.csv", FIELDS, [{k: row.get(k, "") for k in FIELDS} for row in rows])
    frame_mb = 40000 * 80 / 1e6
    md = [
        "# Dump reader benchmark",
        "",
        f"`python -m benchmarks.bench_dump_reader --size-mb {args.size_mb:g} --repeat {args.repeat}`, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores (load average {os.getloadavg()[0]:.1f} at the end), Python {platform.python_version()}.",
        "",
        f"Medians of {args.repeat} interleaved runs per reader and file. Every reader parses all frames into numbers "
        "(granflow: all 9 columns; OVITO: its particle properties; pandas: a DataFrame of all columns; MDAnalysis: "
        "positions), each in its own process. `process s`: the whole process, start-up and imports included "
        "(MB/s is the uncompressed text over it); `read s`: the reading alone; CPU is the whole process's; "
        "`read RSS` = peak RSS minus RSS after imports. The variable-count file has 15 000-40 000 atoms per frame "
        f"and an empty frame now and then (largest frame about {frame_mb:.1f} MB of text); `.gz`: the same file "
        "gzip-compressed. MDAnalysis' DumpReader requires a fixed atom count, so it runs only on the plain "
        "constant-count file (30 000 atoms per frame).",
        "",
        "| file | reader | MB | frames | process s | read s | MB/s | user s | sys s | peak RSS MB | read RSS MB "
        "| checksum(x) | status |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|",
    ]
    for r in rows:
        if r.get("status", "").startswith("failed"):
            md.append(f"| {r['file']} | {r['reader']} | | | | | | | | | | | {r['status'][:60]} |")
            continue
        md.append(f"| {r['file']} | {r['reader']} | {r['size_mb']} | {r['frames']} | {r['process_s']} | "
                  f"{r['read_s']} | {r['mb_per_s']} | {r['user_s']} | {r['sys_s']} | {r['peak_rss_mb']} | "
                  f"{r['read_rss_mb']} | {r['checksum_x']} | {r['status']} |")
    md.append("")
    write_file(RESULTS / "dump_reader.md", "\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
