"""Bulk density of a settled bed in a vertical silo (SI units: m, kg/m^3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from granflow.core.errors import AnalysisError

from .dumps import DumpSeries, describe_paths
from .frames import Frame

__all__ = ["bulk_density", "BulkDensityResult", "settled_bed_region", "auto_bulk_density", "bulk_density_from_dump"]


def _cap_fraction(h: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Fraction of a sphere of radius r whose centre is a distance h inside a plane (h<0: outside)."""
    hc = np.clip(h, -r, r)
    return (r + hc) ** 2 * (2 * r - hc) / (4 * r**3)


def bulk_density(frame: Frame, axis_center: tuple[float, float] | None, silo_radius: float, z_min: float,
                 z_max: float, density: float | None = None, *, method: str = "fraction") -> float:
    """Bulk density [kg/m^3] of the particles in a vertical cylinder (axis along z).

    The cylinder has axis at ``axis_center`` = (x, y) [m], radius ``silo_radius`` [m]
    (the measurement radius: the silo radius, or less to keep off the wall) and spans
    ``z_min``..``z_max`` [m]. ``method="fraction"`` (default) weights each sphere by the
    fraction of its volume inside: exact spherical-cap fractions at the two planes times
    a cap fraction at the curved side that treats the wall as locally flat (error of
    order r/silo_radius on the few spheres cut by it); ``"centres"`` counts whole spheres
    whose centres are inside. Particle mass: ``mass`` column, else radius and ``density``.
    """
    if not (silo_radius > 0 and z_max > z_min):
        raise AnalysisError(f"bulk-density cylinder is empty (radius {silo_radius} m, z {z_min}..{z_max} m)")
    m = frame.masses(density)
    if m is None:
        raise AnalysisError(f"{frame.source}: bulk density needs a 'mass' column or 'radius' and a particle density")
    x, y, z = frame.column("x"), frame.column("y"), frame.column("z")
    cx, cy = axis_center if axis_center is not None else (0.0, 0.0)
    rho = np.hypot(x - cx, y - cy)
    volume = math.pi * silo_radius**2 * (z_max - z_min)
    if method == "centres":
        inside = (rho <= silo_radius) & (z >= z_min) & (z <= z_max)
        return float(m[inside].sum() / volume)
    if method != "fraction":
        raise AnalysisError(f"bulk-density method must be 'fraction' or 'centres', got {method!r}")
    r = frame.radii()
    if r is None:
        raise AnalysisError(f"{frame.source}: method 'fraction' needs a 'radius' column; use method='centres'")
    fz = _cap_fraction(z_max - z, r) - _cap_fraction(z_min - z, r)
    fr = _cap_fraction(silo_radius - rho, r)
    return float(np.sum(m * fz * fr) / volume)


def bulk_density_from_dump(paths, frame: int = -1, **kw) -> "BulkDensityResult":
    """:func:`auto_bulk_density` of one frame (default the last) of dump file(s); keywords as that function."""
    series = DumpSeries(paths)
    if len(series) == 0:
        raise AnalysisError(f"{describe_paths(paths)}: no complete frames")
    return auto_bulk_density(series[frame], **kw)


@dataclass
class BulkDensityResult:
    """Bulk density [kg/m^3] and the cylinder it was measured in [m]."""

    bulk_density_kg_m3: float
    axis_center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float
    diameter: float
    packing_fraction: float | None = None
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"bulk_density_kg_m3": self.bulk_density_kg_m3, "axis_center": list(self.axis_center),
                "radius_m": self.radius, "z_min_m": self.z_min, "z_max_m": self.z_max,
                "diameter_m": self.diameter, "packing_fraction": self.packing_fraction}


def settled_bed_region(frame: Frame, axis_center: tuple[float, float] | None = None,
                       silo_radius: float | None = None, *, margin_d: float = 2.0, z_floor: float | None = None,
                       diameter: float | None = None, surface_percentile: float = 10.0
                       ) -> tuple[tuple[float, float], float, float, float, float]:
    """Pick a measurement cylinder inside a settled bed (vertical silo, axis along z).

    ``axis_center`` (x, y) [m] defaults to the middle of the particles' x and y extents,
    ``silo_radius`` [m] to the largest radial particle reach; ``z_floor`` [m] to the
    lowest particle bottom; d = median particle diameter (or ``diameter``). The free
    surface is the ``surface_percentile``-th percentile of the highest particle top in
    square columns 3 d wide inside radius R - margin d (robust to a heaped top). The
    cylinder: radius R - margin d, from z_floor + margin d to surface - margin d.
    Returns (axis_center, radius, z_min, z_max, d).
    """
    x, y, z = frame.column("x"), frame.column("y"), frame.column("z")
    if frame.natoms < 10:
        raise AnalysisError(f"{frame.source}: timestep {frame.timestep}: too few particles for a bed ({frame.natoms})")
    r = frame.radii(diameter)
    if r is None:
        raise AnalysisError(f"{frame.source}: need a 'radius' column or a particle diameter")
    d = float(diameter if diameter is not None else 2 * np.median(r))
    if axis_center is None:
        axis_center = (0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max()))
    cx, cy = axis_center
    rho = np.hypot(x - cx, y - cy)
    R = float(silo_radius if silo_radius is not None else np.max(rho + r))
    floor = float(z_floor if z_floor is not None else np.min(z - r))
    Rm = R - margin_d * d
    if Rm <= 0:
        raise AnalysisError(f"silo radius {R:.4g} m leaves nothing after a {margin_d} d margin")
    inner = rho <= Rm
    cell = 3 * d
    ix = np.floor((x[inner] - cx) / cell).astype(np.int64)
    iy = np.floor((y[inner] - cy) / cell).astype(np.int64)
    key = (ix - ix.min()) * (iy.max() - iy.min() + 1) + (iy - iy.min()) if ix.size else ix
    tops = (z + r)[inner]
    if tops.size == 0:
        raise AnalysisError("no particles inside the measurement radius")
    order = np.argsort(key, kind="stable")
    ks, starts = np.unique(key[order], return_index=True)
    col_top = np.maximum.reduceat(tops[order], starts)
    surface = float(np.percentile(col_top, surface_percentile))
    z_min, z_max = floor + margin_d * d, surface - margin_d * d
    if z_max <= z_min:
        raise AnalysisError(f"bed too shallow for a bulk-density volume: surface {surface:.4g} m, floor {floor:.4g} m, "
                            f"margins {margin_d} d = {margin_d * d:.3g} m")
    return (float(cx), float(cy)), Rm, z_min, z_max, d


def auto_bulk_density(frame: Frame, axis_center: tuple[float, float] | None = None,
                      silo_radius: float | None = None, density: float | None = None, *, margin_d: float = 2.0,
                      z_floor: float | None = None, method: str = "fraction") -> BulkDensityResult:
    """Bulk density [kg/m^3] of a settled bed in a cylinder chosen by :func:`settled_bed_region`."""
    center, Rm, z0, z1, d = settled_bed_region(frame, axis_center, silo_radius, margin_d=margin_d, z_floor=z_floor)
    rho_b = bulk_density(frame, center, Rm, z0, z1, density, method=method)
    rho_p = density
    if rho_p is None and frame.has("mass", "radius"):
        m, r = frame.column("mass"), frame.column("radius")
        rho_p = float(np.median(m / (4 / 3 * math.pi * r**3)))
    phi = rho_b / rho_p if rho_p else None
    return BulkDensityResult(rho_b, center, Rm, z0, z1, d, phi)
