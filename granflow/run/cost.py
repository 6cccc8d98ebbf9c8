"""What a run will cost before it starts: the particle-steps of its measuring phases, and core
hours at the rate this machine's finished runs of the same engine reached.

Low-Fr drums are slow in rotation and a large bed is slow per step; ``granflow check`` and
``granflow sweep --dry-run`` say so before a core is spent."""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import rundir

#: finished runs lighter than this many particle-steps are start-up more than stepping: not
#: used to measure the rate
MIN_WORK = 1e8


@dataclass(frozen=True)
class Rate:
    """Particle-steps per engine CPU-second, the median over ``runs`` finished runs."""

    per_core_s: float
    runs: int
    kind: str | None = None  # the experiment kind of those runs (None: of every kind)


def work(n_particles: int, steps: int) -> float:
    """Pure: particle-steps of ``steps`` time steps of ``n_particles`` particles."""
    return float(n_particles) * float(steps)


def core_hours(particle_steps: float, rate: Rate) -> float:
    """Pure: core hours of ``particle_steps`` at ``rate``."""
    return particle_steps / rate.per_core_s / 3600.0


def measured_rate(runs_root: Path, engine: str, kind: str | None = None) -> Rate | None:
    """The rate of the finished one-rank ``engine`` runs under ``runs_root`` heavier than
    MIN_WORK (their particles x steps over their engine CPU seconds), of experiment ``kind``
    where there are any, else of every kind; None where there is none."""
    rates: dict[str, list[float]] = {}
    for manifest in sorted(Path(runs_root).glob(f"*/{rundir.MANIFEST}")):
        try:
            m = json.loads(manifest.read_text())
            n = json.loads((manifest.parent / rundir.PLAN).read_text())["n_particles"]
            cpu, steps = m.get("engine_cpu_s"), m.get("steps")
        except (OSError, ValueError, KeyError, TypeError):
            continue  # a run of another granflow, or one being written: not a measurement
        if m.get("engine") != engine or m.get("np", 1) != 1 or not cpu or not steps:
            continue
        if work(n, steps) >= MIN_WORK:
            rates.setdefault(str(m.get("kind")), []).append(work(n, steps) / cpu)
    chosen = rates.get(kind or "") or [r for rs in rates.values() for r in rs]
    return Rate(statistics.median(chosen), len(chosen), kind if kind in rates else None) if chosen else None


def estimate(scene: Any, plan: Any, rate: Rate | None) -> tuple[float, float | None]:
    """Pure: (particle-steps of the scene's measuring phases, their core hours at ``rate`` or None)."""
    ps = work(plan.n_particles, scene.kind.measure_steps(plan))
    return ps, None if rate is None else core_hours(ps, rate)


def describe(scene: Any, plan: Any, runs_root: Path, rate: Rate | None = None) -> str:
    """One line: the measuring phases' particle-steps and, where ``runs_root`` holds finished
    runs of the scene's engine (or ``rate`` is given), their core hours."""
    rate = rate or measured_rate(runs_root, scene.engine, scene.geometry.kind)
    ps, hours = estimate(scene, plan, rate)
    phases = " and ".join(scene.kind.measuring)
    line = (f"work: {plan.n_particles} particles x up to {scene.kind.measure_steps(plan)} steps ({phases}) = "
            f"{ps:.3g} particle-steps, the fill and settle on top")
    if rate is None or hours is None:
        return line + f"; no finished {scene.engine} run in {runs_root} to measure this machine's rate from"
    which = f"{scene.engine} {rate.kind}" if rate.kind else scene.engine
    return (line + f"; about {hours:.2g} core-hours at {rate.per_core_s:.3g} particle-steps "
            f"per core-second (the median of {rate.runs} finished {which} run(s) in {runs_root})")
