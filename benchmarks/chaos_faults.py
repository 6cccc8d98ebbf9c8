"""The chaos soak's faults and bookkeeping (benchmarks/chaos.py drives them): finding the
engines and ``granflow run`` processes under a folder, the soak's state and fault log, and
one function per fault, each returning False where it has nothing to hit."""

from __future__ import annotations

import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from granflow.core import processes

ROOT = Path(__file__).resolve().parent.parent


def sweep_cmd(sweep_file: Path, out: Path, *, slurm: bool = False) -> list[str]:
    cmd = [sys.executable, "-m", "granflow", "sweep", str(sweep_file), "--out", str(out)]
    return cmd + (["--executor", "slurm", "--poll", "1"] if slurm else ["--jobs", "2"])


# --------------------------------------------------------------------------- processes


def _cmdline(pid: int) -> list[str]:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def _cwd(pid: int) -> str:
    try:
        return os.readlink(f"/proc/{pid}/cwd")
    except OSError:
        return ""


def processes_under(root: Path) -> dict[str, list[int]]:
    """Live engines (granflow's own rule: an engine program working under ``root``) and
    ``granflow run`` processes (their output root under ``root``), by pid."""
    root_s = os.path.realpath(root)
    found: dict[str, list[int]] = {"engine": processes.engines_in(root, below=True), "run": []}
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        pid = int(entry)
        argv = _cmdline(pid)
        if not argv or not argv[0]:
            continue
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state == "Z":
            continue
        if "granflow" in argv and "run" in argv and any(a.startswith(root_s) for a in argv):
            found["run"].append(pid)
            if "lammps" in " ".join(argv) or _uses_lammps(argv):
                found["engine"].append(pid)  # LAMMPS at one rank runs inside granflow
    return found


def _uses_lammps(argv: list[str]) -> bool:
    """A ``granflow run`` of a LAMMPS point (the point file names its engine)."""
    for a in argv:
        if a.endswith(".yaml") and os.path.isfile(a):
            try:
                return "engine: lammps" in Path(a).read_text()
            except OSError:
                return False
    return False


def _kill(pid: int, sig: int) -> bool:
    try:
        os.kill(pid, sig)
        return True
    except ProcessLookupError:
        return False


# --------------------------------------------------------------------------- bookkeeping


@dataclass
class Fault:
    t_s: float
    kind: str
    target: str
    note: str = ""


@dataclass
class Soak:
    """The state of one soak: its folders, random stream, live sweep commands and the log."""

    out: Path
    files: list[Path]
    rng: random.Random
    disk: Path | None = None  # a tmpfs mount holding ``out`` (None: no disk-full faults)
    slurm: Any = None
    t0: float = field(default_factory=time.monotonic)
    faults: list[Fault] = field(default_factory=list)
    procs: dict[Path, subprocess.Popen] = field(default_factory=dict)
    extra: list[subprocess.Popen] = field(default_factory=list)
    runs: dict[Path, int] = field(default_factory=dict)  # sweep commands started, by file
    finished: dict[str, str] = field(default_factory=dict)  # run dir -> digest when first seen complete
    logs: Path | None = None  # where the sweep commands' output goes (default: beside ``out``)

    def now(self) -> float:
        return time.monotonic() - self.t0

    def note(self, kind: str, target: str, note: str = "") -> None:
        f = Fault(round(self.now(), 2), kind, target, note)
        self.faults.append(f)
        print(f"  [{f.t_s:7.1f} s] {kind:<15} {target} {note}", flush=True)

    def start(self, f: Path, *, slurm: bool = False, second: bool = False) -> subprocess.Popen:
        env = dict(os.environ, **(self.slurm.env if self.slurm else {}))
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        logs = self.logs or self.out.parent
        logs.mkdir(parents=True, exist_ok=True)
        logf = open(logs / f"{f.stem}.{'slurm' if slurm else 'local'}.log", "ab")
        p = subprocess.Popen(sweep_cmd(f, self.out, slurm=slurm), stdout=logf, stderr=subprocess.STDOUT,
                             env=env, cwd=ROOT, start_new_session=True)
        logf.close()
        if not second:
            self.runs[f] = self.runs.get(f, 0) + 1
        return p

    def extra_alive(self) -> bool:
        return any(p.poll() is None for p in self.extra)

    def reap_extra(self) -> None:
        self.extra = [p for p in self.extra if p.poll() is None]

    def watch_finished(self) -> None:
        """Remember the digest of every run as it is first seen complete."""
        for mf in self.out.glob("*/manifest.json"):
            key = str(mf.parent)
            if key not in self.finished:
                d = digest(mf.parent)
                if d:
                    self.finished[key] = d


def digest(run_dir: Path) -> str | None:
    """sha256 of a complete run's manifest and results (None while not complete)."""
    h = hashlib.sha256()
    try:
        man = (run_dir / "manifest.json").read_bytes()
        if json.loads(man).get("status") != "complete":
            return None
        h.update(man)
        h.update((run_dir / "results.json").read_bytes())
    except (OSError, ValueError):
        return None
    return h.hexdigest()


def running_dirs(out: Path) -> list[Path]:
    """Run folders without a complete manifest: the runs under way or interrupted."""
    return [d for d in sorted(out.iterdir()) if d.is_dir() and d.name not in ("sweeps", "superseded")
            and not (d / "manifest.json").exists()]


# --------------------------------------------------------------------------- faults


def _signal_one(s: Soak, role: str, kind: str, sig: int, note: str) -> bool:
    """Send ``sig`` to one live process of ``role`` ("engine" or "run"), drawn from the seed."""
    pids = processes_under(s.out)[role]
    if not pids:
        return False
    pid = s.rng.choice(sorted(pids))
    where = f"pid {pid} ({os.path.basename(_cwd(pid))})" if role == "engine" else f"granflow run pid {pid}"
    s.note(kind, where, note)
    _kill(pid, sig)
    return True


def f_kill_engine(s: Soak) -> bool:
    return _signal_one(s, "engine", "kill_engine", signal.SIGKILL, "SIGKILL")


def f_kill_run(s: Soak) -> bool:
    return _signal_one(s, "run", "kill_run", signal.SIGKILL, "SIGKILL")


def _primary(s: Soak) -> tuple[Path, subprocess.Popen] | None:
    live = [(f, p) for f, p in s.procs.items() if p.poll() is None]
    return s.rng.choice(live) if live else None


def f_kill_sweep(s: Soak) -> bool:
    hit = _primary(s)
    if hit is None:
        return False
    s.note("kill_sweep", hit[0].stem, "SIGKILL")
    _kill(hit[1].pid, signal.SIGKILL)
    return True


def f_term_sweep(s: Soak) -> bool:
    hit = _primary(s)
    if hit is None:
        return False
    s.note("term_sweep", hit[0].stem, "SIGTERM to the process group")
    try:
        os.killpg(hit[1].pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    return True


def f_truncate_dump(s: Soak) -> bool:
    procs = processes_under(s.out)
    dirs = running_dirs(s.out)
    cands = [(d, sorted((p for p in d.rglob("*") if p.is_file() and "dump" in p.name and p.stat().st_size > 64),
                        key=lambda p: p.stat().st_mtime)) for d in dirs]
    cands = [(d, dumps) for d, dumps in cands if dumps]
    if not cands:
        return False
    d, dumps = s.rng.choice(cands)
    for pid in procs["engine"]:
        if _cwd(pid).startswith(os.path.realpath(d)) or pid in procs["run"]:
            _kill(pid, signal.SIGKILL)  # the crash that leaves a cut dump behind
    time.sleep(0.2)
    dump = dumps[-1]
    size = dump.stat().st_size
    cut = s.rng.randrange(size // 2, size)
    with open(dump, "r+b") as fh:
        fh.truncate(cut)
    s.note("truncate_dump", f"{d.name}/{dump.relative_to(d)}", f"{size} -> {cut} bytes")
    return True


def f_disk_full(s: Soak) -> bool:
    if s.disk is None:
        return False
    ballast = s.disk / "ballast"
    free = shutil.disk_usage(s.disk).free
    try:
        with open(ballast, "wb") as fh:
            block = b"\0" * (1 << 20)
            while True:
                fh.write(block)
    except OSError:
        pass  # full (or already full: then what filled it shows in the runs' folders)
    hold = s.rng.uniform(2.0, 6.0)
    s.note("disk_full", str(s.disk), f"{free / 1e6:.0f} MB filled for {hold:.1f} s")
    time.sleep(hold)
    ballast.unlink(missing_ok=True)
    return True


def f_second_sweep(s: Soak) -> bool:
    hit = _primary(s)
    if hit is None:
        return False
    s.extra.append(s.start(hit[0], second=True))
    s.note("second_sweep", hit[0].stem, "a second 'granflow sweep' of the same file")
    return True


def f_scancel_task(s: Soak) -> bool:
    res = subprocess.run(["squeue", "-h", "-t", "RUNNING", "-o", "%i"], env=s.slurm.env, capture_output=True,
                         text=True, timeout=30)
    tasks = [t for t in res.stdout.split() if "_" in t]
    if not tasks:
        return False
    task = s.rng.choice(sorted(tasks))
    subprocess.run(["scancel", task], env=s.slurm.env, capture_output=True, timeout=30)
    s.note("scancel_task", task)
    return True


def f_restart_slurmd(s: Soak) -> bool:
    if "slurmd" not in s.slurm.procs:
        return False
    s.slurm.restart("slurmd")
    s.note("restart_slurmd", s.slurm.hostname, "TERM, then started again")
    return True


def f_term_task(s: Soak) -> bool:
    return _signal_one(s, "run", "term_task", signal.SIGTERM, "SIGTERM, as at a time limit")


FAULTS: dict[str, Callable[[Soak], bool]] = {
    "kill_engine": f_kill_engine, "kill_run": f_kill_run, "kill_sweep": f_kill_sweep, "term_sweep": f_term_sweep,
    "truncate_dump": f_truncate_dump, "disk_full": f_disk_full, "second_sweep": f_second_sweep,
    "scancel_task": f_scancel_task, "restart_slurmd": f_restart_slurmd, "term_task": f_term_task,
}
