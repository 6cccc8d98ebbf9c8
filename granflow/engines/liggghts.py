"""Run LIGGGHTS 3.8.0 (Debian ``liggghts``) as a subprocess, following its log."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Callable

from .. import processes
from ..errors import BlowUpError, EngineError, EngineNotFound
from . import EngineRun
from .logwatch import LogFollower, LogState, nonfinite

LIGGGHTS = "liggghts"
MPIRUN = "mpirun.openmpi"  # Debian's OpenMPI: the MPI LIGGGHTS was built with


def find_liggghts() -> dict:
    """Executable, version and MPI launcher of the installed LIGGGHTS."""
    exe = shutil.which(LIGGGHTS)
    if exe is None:
        raise EngineNotFound("LIGGGHTS not found: install Debian's 'liggghts' package (make setup does)")
    try:
        out = subprocess.run([exe, "-log", "none"], input="", capture_output=True, text=True, timeout=30).stdout
    except subprocess.TimeoutExpired:
        out = ""
    version = next((ln.strip() for ln in out.splitlines() if ln.startswith("LIGGGHTS")), "LIGGGHTS (unknown version)")
    return {"engine": "liggghts", "path": exe, "version": version,
            "mpi": shutil.which(MPIRUN) and f"OpenMPI ({shutil.which(MPIRUN)})"}


def mpi_env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    return env


def command(deck: Path, np: int, log_name: str) -> list[str]:
    exe = shutil.which(LIGGGHTS)
    if exe is None:
        raise EngineNotFound("LIGGGHTS not found: install Debian's 'liggghts' package (make setup does)")
    cmd = [exe, "-in", deck.name, "-log", log_name, "-echo", "log"]
    # Line-buffered stdout: an 'ERROR on proc N' printed just before MPI_Abort is
    # otherwise lost in the stdio buffer (and the log may not have it either).
    stdbuf = shutil.which("stdbuf")
    if stdbuf:
        cmd = [stdbuf, "-oL", "-eL"] + cmd
    if np > 1:
        mpirun = shutil.which(MPIRUN)
        if mpirun is None:
            raise EngineNotFound(f"{MPIRUN} not found: MPI runs of LIGGGHTS need Debian's OpenMPI")
        cmd = [mpirun, "-np", str(np), "--oversubscribe", "--bind-to", "none"] + cmd
    return cmd


def run_deck(deck: Path, workdir: Path, *, np: int = 1, log_name: str = "log.liggghts",
             total_steps: int | None = None, progress: bool = True, timeout: float | None = None,
             watch: Callable[[LogState], None] | None = None) -> EngineRun:
    """Run ``deck`` (a file in ``workdir``) and return once the engine has exited.

    ``watch`` is called with the log state about twice a second; it may raise
    (e.g. BlowUpError) to stop the run. Raises EngineError with the engine's own
    ERROR line when the run fails.
    """
    cmd = command(deck, np, log_name)
    log_path = workdir / log_name
    log_path.unlink(missing_ok=True)
    follower = LogFollower(log_path)
    bar = _bar(total_steps, progress)
    t0 = time.monotonic()
    with open(workdir / "stdout.txt", "wb") as out:
        proc = processes.start(cmd, cwd=workdir, stdout=out, stderr=subprocess.STDOUT, env=mpi_env())
        try:
            while True:
                try:
                    rc = proc.wait(timeout=0.5)
                    break
                except subprocess.TimeoutExpired:
                    pass
                state = follower.poll()
                _update_bar(bar, state)
                bad = nonfinite(state.last_row)
                if bad:
                    raise BlowUpError(f"numerical blow-up: {', '.join(bad)} became NaN/inf at step {state.step}")
                if watch is not None:
                    watch(state)
                if timeout is not None and time.monotonic() - t0 > timeout:
                    raise EngineError(f"time limit of {timeout:.0f} s reached at step {state.step}",
                                      exit_status=None, log_tail=tail(log_path))
        except BaseException:
            _kill(proc)
            if bar is not None:
                bar.close()
            raise
    wall = time.monotonic() - t0
    state = follower.poll()
    _update_bar(bar, state, final=True)
    if bar is not None:
        bar.close()
    if state.errors or rc != 0 or state.fail:
        screen_errors = [ln.strip() for ln in tail(workdir / "stdout.txt", 200).splitlines()
                         if ln.startswith("ERROR")]
        if state.errors:
            msg = state.errors[0]
        elif screen_errors:
            msg = screen_errors[0]
        elif state.fail:
            msg = f"run stopped: {state.fail[0]}"
        elif rc < 0:
            msg = f"LIGGGHTS was killed by signal {signal.Signals(-rc).name}"
        else:
            stdout_tail = tail(workdir / "stdout.txt", 5)
            msg = f"LIGGGHTS exited with status {rc}" + (f": {stdout_tail.splitlines()[-1]}" if stdout_tail else "")
        raise EngineError(f"LIGGGHTS: {msg}", exit_status=rc, log_tail=tail(log_path))
    if not state.done:
        raise EngineError("LIGGGHTS ended before the deck's last phase (no 'GRANFLOW DONE' in the log)",
                          exit_status=rc, log_tail=tail(log_path))
    return EngineRun(exit_status=rc, wall_time_s=wall, version=state.version, command=cmd,
                     log_path=log_path, warnings=state.warnings, steps=state.step)


def tail(path: Path, n: int = 20) -> str:
    """Last ``n`` lines of a text file ('' if absent)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            size = fh.tell()
            fh.seek(max(0, size - 16384))
            lines = fh.read().decode("utf-8", "replace").splitlines()
    except FileNotFoundError:
        return ""
    return "\n".join(lines[-n:])


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=5)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def _bar(total: int | None, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, dynamic_ncols=True, leave=False,
                bar_format="{desc} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} steps [{elapsed}<{remaining}]"
                if total else None)


def _update_bar(bar, state: LogState, final: bool = False) -> None:
    if bar is None:
        return
    if state.phase:
        bar.set_description_str(f"{state.phase:>9}", refresh=False)
    target = bar.total if (final and bar.total) else state.step
    if bar.total and target > bar.total:
        bar.total = target
    if target > bar.n:
        bar.update(target - bar.n)
