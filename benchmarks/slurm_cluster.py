"""A real one-node Slurm cluster for the tests and the chaos soak: install, configure, start, stop.

``SlurmCluster`` writes a private munge key, a one-node ``slurm.conf`` for this
machine and starts ``munged``, ``slurmctld`` and ``slurmd`` in the foreground
as child processes (no systemd), all with their state, sockets, logs and ports
private to one temporary folder, so a system Slurm or a second test session
on the same machine is left alone. ``slurm_cluster`` is a session fixture that
(tests/slurm_cluster.py) yields the running cluster with ``SLURM_CONF`` exported;
benchmarks/chaos.py starts one of its own.

If the daemons are missing and we are root, Debian's ``slurm-wlm`` and
``munge`` are installed with apt-get. The fixture skips only when the
daemons really cannot run (no packages and no root, or a daemon dies); the
skip message carries the reason and the daemon's log tail.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd")
DEBIAN_PACKAGES = ("slurm-wlm", "munge")


class ClusterUnavailable(RuntimeError):
    """The daemons cannot run here; the message says why."""


def _which(name: str) -> str | None:
    return shutil.which(name) or next(
        (str(p) for d in ("/usr/sbin", "/sbin", "/usr/local/sbin")
         if (p := Path(d) / name).is_file() and os.access(p, os.X_OK)), None)


def ensure_installed(timeout_s: float = 300.0) -> None:
    """Install Debian's slurm-wlm and munge if a daemon or client is missing."""
    if all(_which(n) for n in (*DAEMONS, "sbatch", "squeue", "sinfo")):
        return
    if os.geteuid() != 0:
        raise ClusterUnavailable("slurm-wlm/munge not installed and not root, cannot apt-get install them")
    if not shutil.which("apt-get"):
        raise ClusterUnavailable("slurm-wlm/munge not installed and no apt-get on this machine")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    steps = (["apt-get", "update", "-qq"],
             ["apt-get", "install", "-y", "-qq", "--no-install-recommends", *DEBIAN_PACKAGES])
    for cmd in steps:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout_s)
        if proc.returncode != 0:
            raise ClusterUnavailable(f"{' '.join(cmd)} failed ({proc.returncode}): "
                                     f"{(proc.stdout + proc.stderr)[-1500:]}")
    missing = [n for n in (*DAEMONS, "sbatch") if not _which(n)]
    if missing:
        raise ClusterUnavailable(f"installed {DEBIAN_PACKAGES} but still missing: {missing}")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("", 0))
        return int(s.getsockname()[1])


def _available_memory_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) // 1024
    raise ClusterUnavailable("no MemAvailable in /proc/meminfo")


def _tail(path: Path, n: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return "(no log)"


class SlurmCluster:
    """One-node Slurm with private ports, key, sockets and state under ``root``."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.hostname = socket.gethostname().split(".")[0]
        self.cpus = os.cpu_count() or 1
        self.conf = root / "etc" / "slurm.conf"
        self.munge_socket = root / "munge" / "munge.socket"
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.logs = {"munged": root / "log" / "munged.log",
                     "slurmctld": root / "log" / "slurmctld.log",
                     "slurmd": root / "log" / "slurmd.log"}

    @property
    def env(self) -> dict[str, str]:
        """Environment for Slurm clients talking to this cluster."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    # -- configuration -------------------------------------------------
    def write_config(self) -> None:
        """Write the munge key and a one-node slurm.conf for this machine."""
        for sub in ("etc", "munge", "log", "state", "spool", "run"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)
        os.chmod(self.root / "munge", 0o700)
        key = self.root / "etc" / "munge.key"
        if not key.exists():
            key.write_bytes(os.urandom(1024))
            os.chmod(key, 0o400)
        nproc = int(subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip() or self.cpus)
        self.cpus = nproc
        mem = max(256, int(_available_memory_mb() * 0.8))
        r = self.root
        lines = [
            "ClusterName=granflowtest",
            f"SlurmctldHost={self.hostname}(127.0.0.1)",  # no DNS needed for this host's name
            f"SlurmctldPort={_free_port()}",
            f"SlurmdPort={_free_port()}",
            "SlurmUser=root",
            "SlurmdUser=root",
            "AuthType=auth/munge",
            "CredType=cred/munge",
            f"AuthInfo=socket={self.munge_socket}",
            f"StateSaveLocation={r / 'state'}",
            f"SlurmdSpoolDir={r / 'spool'}",
            f"SlurmctldPidFile={r / 'run' / 'slurmctld.pid'}",
            f"SlurmdPidFile={r / 'run' / 'slurmd.pid'}",
            f"SlurmctldLogFile={self.logs['slurmctld']}",
            f"SlurmdLogFile={self.logs['slurmd']}",
            "SlurmctldDebug=info",
            "SlurmdDebug=info",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_CPU",
            "SchedulerType=sched/builtin",
            "MpiDefault=none",
            "JobCompType=jobcomp/filetxt",
            f"JobCompLoc={r / 'log' / 'jobcomp.txt'}",
            "AccountingStorageType=accounting_storage/none",
            "JobAcctGatherType=jobacct_gather/none",
            "ReturnToService=2",
            "SlurmdParameters=config_overrides",
            "SchedulerParameters=sched_interval=2",
            "MinJobAge=600",
            "KillWait=5",
            "InactiveLimit=0",
            f"NodeName={self.hostname} NodeAddr=127.0.0.1 CPUs={nproc} RealMemory={mem} State=UNKNOWN",
            f"PartitionName=debug Nodes={self.hostname} Default=YES MaxTime=INFINITE State=UP",
        ]
        self.conf.write_text("\n".join(lines) + "\n")

    # -- daemons -------------------------------------------------------
    def _spawn(self, name: str, argv: list[str]) -> None:
        log = self.logs[name]
        out = open(log.with_suffix(".stdout"), "wb")
        self.procs[name] = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                            env=self.env, start_new_session=True)
        out.close()

    def _check_alive(self, name: str) -> None:
        proc = self.procs[name]
        if proc.poll() is not None:
            log = self.logs[name]
            raise ClusterUnavailable(
                f"{name} exited with status {proc.returncode}; log tail:\n{_tail(log)}\n"
                f"stdout tail:\n{_tail(log.with_suffix('.stdout'))}")

    def start(self, timeout_s: float = 60.0) -> None:
        """Start munged, slurmctld and slurmd; return once the node is idle."""
        if os.geteuid() != 0:
            raise ClusterUnavailable("slurmd must run as root to start jobs; tests are not running as root")
        self.write_config()
        r = self.root
        self._spawn("munged", [_which("munged") or "munged", "-F", "-f",
                               f"--key-file={r / 'etc' / 'munge.key'}",
                               f"--socket={self.munge_socket}",
                               f"--pid-file={r / 'run' / 'munged.pid'}",
                               f"--seed-file={r / 'munge' / 'munged.seed'}",
                               f"--log-file={self.logs['munged']}"])
        self._wait(lambda: self.munge_socket.exists(), "munged", 15.0)
        self._spawn("slurmctld", [_which("slurmctld") or "slurmctld", "-D", "-i", "-f", str(self.conf)])
        self._wait(lambda: self._run(["scontrol", "ping"]).returncode == 0
                   and "UP" in self._run(["scontrol", "ping"]).stdout, "slurmctld", timeout_s)
        self._spawn_slurmd()
        self._wait(self.node_idle, "slurmd", timeout_s)

    def _spawn_slurmd(self) -> None:
        self._spawn("slurmd", [_which("slurmd") or "slurmd", "-D", "-f", str(self.conf), "-N", self.hostname])

    def _stop_daemon(self, name: str, grace_s: float = 10.0) -> None:
        """TERM one daemon, then KILL its process group after ``grace_s``."""
        proc = self.procs[name]
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=5)

    def restart(self, name: str) -> None:
        """Stop ``slurmd`` and start it again, as an administrator would; running jobs go on."""
        if name != "slurmd":
            raise ValueError(f"only slurmd is restarted, not {name}")
        self._stop_daemon(name, grace_s=15.0)
        self._spawn_slurmd()

    def node_idle(self) -> bool:
        """True when sinfo reports this cluster's node as idle."""
        res = self._run(["sinfo", "-h", "-N", "-o", "%T"])
        return res.returncode == 0 and res.stdout.strip().rstrip("*") == "idle"

    def _run(self, argv: list[str]) -> subprocess.CompletedProcess[str]:
        return subprocess.run(argv, env=self.env, capture_output=True, text=True, timeout=30)

    def _wait(self, ready, name: str, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for n in self.procs:
                self._check_alive(n)
            if ready():
                return
            time.sleep(0.25)
        raise ClusterUnavailable(f"{name} not ready after {timeout_s:.0f} s; log tail:\n{_tail(self.logs[name])}")

    def stop(self) -> None:
        """Cancel jobs and stop the daemons (TERM, then KILL), newest first."""
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            try:
                self._run(["scancel", "--user", "root"])
            except (OSError, subprocess.TimeoutExpired):
                pass
        for name in reversed(list(self.procs)):
            self._stop_daemon(name)
        self.procs.clear()

    def log_tails(self) -> str:
        """All daemon log tails, for failure messages."""
        return "\n".join(f"--- {n}\n{_tail(p)}" for n, p in self.logs.items())


def wait_for_jobs(job_id: str, env: dict[str, str], timeout_s: float = 120.0) -> None:
    """Block until ``squeue`` no longer lists ``job_id`` (or any of its array tasks)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        res = subprocess.run(["squeue", "-h", "-j", job_id, "-o", "%i %T"], env=env,
                             capture_output=True, text=True, timeout=30)
        if res.returncode == 0 and not res.stdout.strip():
            return
        if res.returncode != 0 and "Invalid job id" in res.stderr:
            return
        time.sleep(0.5)
    raise TimeoutError(f"job {job_id} still queued after {timeout_s:.0f} s")


