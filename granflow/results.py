"""Headline numbers of a finished run, computed from the files in its run directory.

Hopper: steady discharge rate from ``massflow.txt`` and the bulk density of the
settled bed (``settled.dump``). Tumbler: dynamic angle of repose from ``dump/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .plan import Plan
from .scene import Hopper, Scene

#: Files whose checksums the manifest records, per geometry (dump frames added by glob).
HOPPER_OUTPUTS = ["massflow.txt", "settled.dump"]


def output_files(scene: Scene, run_dir: Path) -> list[str]:
    """Outputs the results were computed from (relative names)."""
    if isinstance(scene.geometry, Hopper):
        return [n for n in HOPPER_OUTPUTS if (run_dir / n).exists()]
    return sorted(str(p.relative_to(run_dir)) for p in (run_dir / "dump").glob("frame.*.dump"))


def analyse(scene: Scene, plan: Plan, run_dir: Path, early_stop: dict | None = None) -> dict[str, Any]:
    """Compute the run's results (a JSON-able dict with units in the key names). An
    early-stopped run is analysed up to the check that stopped it (see :mod:`granflow.earlystop`)."""
    from .earlystop import analysed_part

    until_s, frames = analysed_part(early_stop)
    if isinstance(scene.geometry, Hopper):
        return _hopper(scene, plan, run_dir, until_s)
    return _tumbler(scene, plan, run_dir, frames)


def _hopper(scene: Scene, plan: Plan, run_dir: Path, until_s: float | None = None) -> dict[str, Any]:
    from .dumps import read_frames
    from .earlystop import hopper_answer
    from .flowrate import auto_bulk_density, flowrate_from_massflow, read_massflow

    geo = scene.geometry
    frame = next(iter(read_frames(run_dir / "settled.dump")))
    bulk = auto_bulk_density(frame, axis_center=(0.0, 0.0), silo_radius=geo.silo_diameter / 2,
                             density=scene.material.density, z_floor=geo.cone_height)
    if until_s is None:
        rate = flowrate_from_massflow(run_dir / "massflow.txt", bulk_density_kg_m3=bulk.bulk_density_kg_m3)
    else:
        tab = read_massflow(run_dir / "massflow.txt")
        rate = hopper_answer(tab.time, tab.mass, tab.count, until_s, scene.run.discharge,
                             bulk_density_kg_m3=bulk.bulk_density_kg_m3, source=tab.source)
    out = rate.to_dict()
    out["analysed_until_s"] = until_s  # None: the whole discharge
    out.update({
        "kind": "hopper",
        "bulk_density_kg_m3": bulk.bulk_density_kg_m3,
        "packing_fraction": bulk.packing_fraction,
        "bulk_density_volume": bulk.to_dict(),
        "n_particles": plan.n_particles,
        "orifice_diameter_m": geo.orifice_diameter,
        "particle_diameter_m": plan.d_mean,
    })
    return out


def _tumbler(scene: Scene, plan: Plan, run_dir: Path, frames: int | None = None) -> dict[str, Any]:
    from . import repose
    from .errors import AnalysisError

    geo = scene.geometry
    files = sorted((run_dir / "dump").glob("frame.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    try:
        res = repose.repose_from_dumps(files[:frames],
                                       axis="y", center=(0.0, 0.0), radius=geo.radius,
                                       omega=plan.omega, froude=plan.froude)
    except AnalysisError as e:
        if "centrifuging" not in str(e):
            raise
        # No free surface in any frame: the bed turns with the drum. That is a result, not a failure.
        return {"kind": "tumbler", "angle_deg": None, "angle_stderr_deg": None, "frames": None,
                "per_frame_deg": [], "flowing_layer_m": None, "flowing_layer_d": None,
                "regime": "centrifuging", "note": str(e), "froude": plan.froude, "omega_rad_s": plan.omega,
                "gravity_m_s2": plan.g, "n_particles": plan.n_particles}
    out = res.to_dict()
    out.update({"kind": "tumbler", "froude": plan.froude, "omega_rad_s": plan.omega,
                "gravity_m_s2": plan.g, "n_particles": plan.n_particles})
    return out


def headline(results: dict[str, Any]) -> str:
    """One line with the run's main number and its uncertainty."""
    if results.get("kind") == "hopper":
        w, e = results.get("mass_rate_kg_s"), results.get("mass_rate_stderr_kg_s")
        rho = results.get("bulk_density_kg_m3")
        s = f"flow rate W = {w * 1e3:.3f} +/- {e * 1e3:.3f} g/s" if w is not None else "flow rate: n/a"
        if rho:
            s += f", bulk density {rho:.0f} kg/m^3"
        return s
    a, e = results.get("angle_deg"), results.get("angle_stderr_deg")
    s = f"dynamic angle of repose {a:.2f} +/- {e:.2f} deg" if a is not None else "angle: n/a"
    return s + f" at Fr = {results.get('froude', float('nan')):.3g}" + (
        f" ({results['regime']})" if results.get("regime") else "")
