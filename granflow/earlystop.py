"""End a run once its answer is known: a watcher that reads the outputs while the engine runs.

The deck includes ``control.in`` in its measuring loop; the watcher rewrites it with
``gf_stop = 1`` once the hopper's steady rate has a relative standard error below
``run.discharge.target_rel_error``, or the drum's running angle a standard error below
``run.rotate.target_stderr_deg``. The engine then leaves the loop and finishes cleanly.

The decision never depends on how fast the engine ran or when the watcher looked: the
criterion is evaluated at fixed points of simulated progress (every :data:`CHECK_ROWS`
rows of the hopper's massflow table after ``min_duration``; every drum frame after
``min_frames``), each on the data up to that point only, in order, however many of them
have passed since the last poll. The run's answer is then computed from the data up to
the point that stopped it (``until_s`` / ``frames_used`` in the manifest's ``early_stop``;
the hopper's rate from the flow's onset to the stop, its error pooled over the checks made,
:func:`granflow.flowrate.pooled_running_rate`);
what the engine wrote while the stop was on its way is kept but not analysed. The same
engine output therefore always gives the same stop and the same answer.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .errors import GranflowError
from .plan import Plan
from .rundir import atomic_write_text
from .scene import DischargePhase, Hopper, RotatePhase, Scene

CONTROL = "control.in"
#: Consecutive checks that must meet the target before a run is stopped.
CONFIRM = 3
#: Massflow rows between two hopper checks (0.05 s at the default record interval): three
#: confirming checks then add 20 rows of new data, not the same estimate read three times.
CHECK_ROWS = 10


def write_control(run_dir: Path, stop: bool) -> None:
    atomic_write_text(run_dir / CONTROL, f"variable gf_stop equal {1 if stop else 0}\n")


def hopper_checkpoint(k: int, run: DischargePhase) -> float:
    """Pure: the discharge time [s] of the hopper's k-th early-stop check (k = 0, 1, ...)."""
    return run.min_duration + k * CHECK_ROWS * run.record_interval


def hopper_checks_until(until: float, run: DischargePhase) -> list[float]:
    """Pure: the discharge times [s] of the hopper's early-stop checks up to ``until`` [s]."""
    out: list[float] = []
    while (c := hopper_checkpoint(len(out), run)) <= until + 0.5 * run.record_interval:
        out.append(c)
    return out


def hopper_meets_target(t: np.ndarray, mass: np.ndarray, count: np.ndarray, until: float,
                        run: DischargePhase, prefixes: dict | None = None,
                        pool: bool = True) -> tuple[bool, float | None]:
    """Pure: whether the rows up to the check at ``until`` [s] measure a steady rate to the
    target relative error, and that relative error (None where no steady rate can be measured
    yet). The error is pooled over the checks so far (:func:`granflow.flowrate.pooled_running_rate`):
    deciding on each check's own estimate stops runs on its low fluctuations. ``prefixes``:
    see :func:`~granflow.flowrate.pooled_running_rate`. ``pool=False``: the check's own
    estimate, the rule before pooling (for comparison)."""
    from .flowrate import pooled_running_rate

    try:
        ends = hopper_checks_until(until, run) if pool else [until]
        res = pooled_running_rate(t, mass, count, ends, run.record_interval, prefixes=prefixes)
    except (GranflowError, ValueError):
        return False, None
    if not res.mass_rate_kg_s or res.mass_rate_stderr_kg_s is None:
        return False, None
    rel = res.mass_rate_stderr_kg_s / res.mass_rate_kg_s
    return rel < float(run.target_rel_error or 0.0), rel


def hopper_answer(t: np.ndarray, mass: np.ndarray | None, count: np.ndarray | None, until: float,
                  run: DischargePhase, pool: bool = True, **kw):
    """Pure: the rate a hopper stopped at ``until`` [s] reports (a FlowRateResult): the rows
    up to it, with the error pooled over the early-stop checks before it and ``until`` itself,
    or with ``pool=False`` its own. ``kw`` go to :func:`~granflow.flowrate.running_rate`."""
    from .flowrate import pooled_running_rate

    half = 0.5 * run.record_interval
    earlier = [c for c in hopper_checks_until(until, run) if c < until - half] if pool else []
    return pooled_running_rate(t, mass, count, earlier + [until], run.record_interval, **kw)


def first_hopper_stop(t: np.ndarray, mass: np.ndarray, count: np.ndarray,
                      run: DischargePhase, pool: bool = True) -> dict[str, Any] | None:
    """Pure: the early stop a whole massflow table calls for (None: it never does). What the
    watcher decides while the run goes on, in one call; for tests and for checking a run.
    ``pool``: see :func:`hopper_meets_target`."""
    return _Checks(pool).hopper(t, mass, count, run)


def first_drum_stop(angles: list[float | None], rot: RotatePhase) -> dict[str, Any] | None:
    """Pure: the early stop a drum run's per-frame angles [deg] (None: a frame without a free
    surface), in frame order, call for (None: they never do); the watcher's decision in one call."""
    return _Checks().drum(angles, rot)


class _Checks:
    """The checks made so far: the next checkpoint and how many in a row met the target."""

    def __init__(self, pool: bool = True) -> None:
        self.pool = pool
        self.k = 0  # next hopper checkpoint; for a drum, the next frame count minus min_frames
        self.below = 0
        self.prefixes: dict = {}  # the hopper's rates up to each check made

    def record(self, ok: bool) -> bool:
        """Record one check; True once CONFIRM checks in a row have met the target."""
        self.k += 1
        self.below = self.below + 1 if ok else 0
        return self.below >= CONFIRM

    def hopper(self, t: np.ndarray, mass: np.ndarray, count: np.ndarray,
               run: DischargePhase) -> dict[str, Any] | None:
        """Make every hopper check the table reaches that is not made yet; the stop, if one calls for it."""
        while (until := hopper_checkpoint(self.k, run)) <= t[-1] + 0.5 * run.record_interval:
            ok, rel = hopper_meets_target(t, mass, count, until, run, self.prefixes, self.pool)
            if self.record(ok):
                how = " (pooled)" if self.pool else ""
                return {"reason": f"relative stderr {rel:.3g}{how} < {run.target_rel_error} on {CONFIRM} checks",
                        "until_s": float(until)}
        return None

    def drum(self, angles: list[float | None], rot: RotatePhase) -> dict[str, Any] | None:
        """Make every drum check the frames reach that is not made yet (one per frame from
        ``min_frames``, each on the frames up to it); the stop, if one calls for it."""
        from .repose import correlated_mean

        while (n := rot.min_frames + self.k) <= len(angles):
            seen = [a for a in angles[:n] if a is not None]
            se = correlated_mean(seen)[1] if len(seen) >= 3 else None
            if self.record(se is not None and se < float(rot.target_stderr_deg or 0.0)):
                return {"reason": f"angle stderr {se:.3g} deg < {rot.target_stderr_deg} on {CONFIRM} checks",
                        "frames_used": n}
        return None


class EarlyStop:
    """Callable watch hook for the engine runners (``watch(state)``)."""

    def __init__(self, scene: Scene, plan: Plan, run_dir: Path, every_s: float = 2.0) -> None:
        self.scene, self.plan, self.run_dir = scene, plan, run_dir
        self.every_s = every_s  # how often to look; it changes no decision, only their latency
        self._next = 0.0
        self.stopped: dict | None = None
        self._checks = _Checks()
        self._angles: list[float | None] = []  # per drum frame seen, in order (None: no surface)
        self._frame_geometry: tuple[float, tuple[float, float]] | None = None
        write_control(run_dir, False)

    @property
    def enabled(self) -> bool:
        if isinstance(self.scene.geometry, Hopper):
            return self.scene.run.discharge.target_rel_error is not None
        return self.scene.run.rotate.target_stderr_deg is not None

    def __call__(self, state) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self.every_s
        self.check(state.phase)

    def finish(self) -> None:
        """After the engine has ended: the checks it ran past before the watcher saw them (a
        stop found here still sets what is analysed, so that the answer is the same however
        fast the engine ran)."""
        self.check("discharge" if isinstance(self.scene.geometry, Hopper) else "measure", final=True)

    def check(self, phase: str, final: bool = False) -> None:
        if self.stopped is not None or not self.enabled:
            return
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # e.g. a frame cut short while the engine writes it
                if isinstance(self.scene.geometry, Hopper):
                    verdict = self._hopper() if phase == "discharge" else None
                else:
                    verdict = self._tumbler(final) if phase == "measure" else None
        except (GranflowError, ValueError, OSError, StopIteration):
            verdict = None  # a file still being written: the same checks are made at the next look
        if verdict is not None:
            if final:
                verdict["found_after_engine_end"] = True  # the engine ran past it before it was seen
            self.stopped = verdict
            if not final:
                write_control(self.run_dir, True)

    def _hopper(self) -> dict | None:
        from .flowrate import read_massflow

        tab = read_massflow(self.run_dir / "massflow.txt")
        return self._checks.hopper(tab.time, tab.mass, tab.count, self.scene.run.discharge)

    def _tumbler(self, final: bool) -> dict | None:
        files = sorted((self.run_dir / "dump").glob("frame.*.dump"), key=lambda p: int(p.name.split(".")[1]))
        if not final:
            files = files[:-1]  # the newest may still be being written
        self._add_angles(files)
        return self._checks.drum(self._angles, self.scene.run.rotate)

    def _add_angles(self, files: list[Path]) -> None:
        """Per-frame angles of the frames not yet seen, with the diameter and axial range of
        the first frame, as :func:`granflow.repose.repose_angle` takes them over a run."""
        from .dumps import read_frames
        from .errors import AnalysisError
        from .repose import first_frame_scale, repose_angle

        geo = self.scene.geometry
        for i in range(len(self._angles), len(files)):
            fr = next(iter(read_frames(files[i])))
            if self._frame_geometry is None:
                if fr.natoms == 0:
                    self._angles.append(None)
                    continue
                self._frame_geometry = first_frame_scale(fr, "y")  # the drum axis is y
            d, ax = self._frame_geometry
            try:
                res = repose_angle([fr], "y", (0.0, 0.0), geo.radius, diameter=d, axial_range=ax,
                                   omega=self.plan.omega, froude=self.plan.froude)
                self._angles.append(res.per_frame_deg[0])
            except AnalysisError:
                self._angles.append(None)  # no free surface in this frame


def analysed_part(early_stop: dict | None) -> tuple[float | None, int | None]:
    """(discharge time [s], number of drum frames) up to which an early-stopped run is
    analysed; None where all of it is (no early stop, or a run from before checkpoints)."""
    if not early_stop:
        return None, None
    until = early_stop.get("until_s")
    frames = early_stop.get("frames_used")
    return (None if until is None else float(until)), (None if frames is None else int(frames))

