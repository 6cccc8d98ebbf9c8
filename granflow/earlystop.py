"""End a run once its answer is known: a watcher that reads the outputs while the engine runs.

The deck includes ``control.in`` in its measuring loop; the watcher rewrites it with
``gf_stop = 1`` once the hopper's steady rate has a relative standard error below
``run.discharge.target_rel_error``, or the drum's running angle a standard error below
``run.rotate.target_stderr_deg``. The engine then leaves the loop and finishes cleanly.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

from .errors import GranflowError
from .plan import Plan
from .rundir import atomic_write_text
from .scene import Hopper, Scene

CONTROL = "control.in"
#: Consecutive checks that must meet the target before a run is stopped.
CONFIRM = 3


def write_control(run_dir: Path, stop: bool) -> None:
    atomic_write_text(run_dir / CONTROL, f"variable gf_stop equal {1 if stop else 0}\n")


class EarlyStop:
    """Callable watch hook for the engine runners (``watch(state)``)."""

    def __init__(self, scene: Scene, plan: Plan, run_dir: Path, every_s: float = 2.0) -> None:
        self.scene, self.plan, self.run_dir = scene, plan, run_dir
        self.every_s = every_s
        self._next = 0.0
        self.stopped: dict | None = None
        self._below = 0
        self._seen = 0  # rows or frames seen at the last check
        write_control(run_dir, False)

    @property
    def enabled(self) -> bool:
        if isinstance(self.scene.geometry, Hopper):
            return self.scene.run.discharge.target_rel_error is not None
        return self.scene.run.rotate.target_stderr_deg is not None

    def __call__(self, state) -> None:
        if self.stopped is not None or not self.enabled:
            return
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self.every_s
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                verdict = self._hopper(state) if isinstance(self.scene.geometry, Hopper) else self._tumbler(state)
            except (GranflowError, ValueError, OSError, StopIteration):
                verdict = None
        if verdict is not None:
            self.stopped = verdict
            write_control(self.run_dir, True)

    def _hopper(self, state) -> dict | None:
        if state.phase != "discharge":
            return None
        from .flowrate import read_massflow, discharge_rate

        run = self.scene.run.discharge
        tab = read_massflow(self.run_dir / "massflow.txt")
        if len(tab.time) < 20 or tab.time[-1] < run.min_duration or len(tab.time) == self._seen:
            return None  # too early, or nothing new since the last check
        self._seen = len(tab.time)
        res = discharge_rate(tab.time, tab.mass, tab.count)
        w0, w1 = res.window_s
        if w1 - w0 < 0.5 * tab.time[-1]:
            return None  # steady part not yet established: the window may still move
        if res.mass_rate_kg_s and res.mass_rate_stderr_kg_s is not None:
            rel = res.mass_rate_stderr_kg_s / res.mass_rate_kg_s
            # Stopping the first time a noisy error estimate dips below the target biases the
            # reported error low: the target must hold on CONFIRM consecutive checks.
            self._below = self._below + 1 if rel < run.target_rel_error else 0
            if self._below >= CONFIRM:
                return {"reason": f"relative stderr {rel:.3g} < {run.target_rel_error} on {CONFIRM} checks",
                        "discharge_time_s": float(tab.time[-1])}
        return None

    def _tumbler(self, state) -> dict | None:
        if state.phase != "measure":
            return None
        from .repose import repose_angle
        from .dumps import read_frames

        rot = self.scene.run.rotate
        files = sorted((self.run_dir / "dump").glob("frame.*.dump"), key=lambda p: int(p.name.split(".")[1]))
        files = files[:-1]  # the newest may still be being written
        if len(files) < rot.min_frames or len(files) == self._seen:
            return None
        self._seen = len(files)
        res = repose_angle(read_frames(files), "y", (0.0, 0.0), self.scene.geometry.radius,
                           omega=self.plan.omega, froude=self.plan.froude)
        ok = res.angle_stderr_deg is not None and res.angle_stderr_deg < rot.target_stderr_deg
        self._below = self._below + 1 if ok else 0
        if self._below >= CONFIRM:
            return {"reason": f"angle stderr {res.angle_stderr_deg:.3g} deg < {rot.target_stderr_deg} "
                              f"on {CONFIRM} checks", "frames": len(files)}
        return None
