"""The static angle of repose of a heap (a poured pile) from one dump frame.

The heap stands on a horizontal base about a vertical axis. Its surface is read as the
highest bead top (z + r) in each column of a square grid one bead diameter wide over the
base (columns of equal area, so that the highest of a column's beads lies about as far
below the surface everywhere: bins of distance from the axis would hold more beads, and
read higher, the farther out they are). The columns are grouped in ``sectors`` equal
sectors of azimuth; in each a straight line of height against distance from the axis is
fitted between ``inner`` and ``outer`` of the heap's foot radius, leaving out the rounded
top and the foot where the flank meets the base; columns more than ``HOLE_D`` d below the
line (gaps in the surface layer) are left out and the line fitted again, twice. Beads that
stand no higher than 1.5 d, or whose surface falls less than ``MIN_DROP_D`` d over the fitted
range (a flat layer, or a ring higher away from the axis), are no heap (:class:`NoHeap`). The angle is the mean of the sectors' angles, its error their
standard deviation over sqrt(sectors); one line through every sector's profile is given too.
A heap between two parallel plates (a quasi-2D heap: ``ridge_gap``, the plates normal to y
at y = cy +/- gap/2) is a ridge along y with two flanks falling in +x and -x: the distance is
|x - cx| and the "sectors" are the strips one bead diameter wide between the plates on either
side. Works on any LAMMPS or LIGGGHTS dump with positions (radii from a radius or diameter column,
or ``diameter``). Lengths in the dump's units (m for granflow's runs), angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from granflow.core.errors import AnalysisError

from .frames import Frame

#: the flank fitted: from this fraction of the foot radius (the top left out) ...
INNER = 0.25
#: ... to this fraction (the foot left out)
OUTER = 0.7
SECTORS = 16
#: a column whose highest bead lies this many diameters below its sector's line is a gap in
#: the surface layer (the bead that would cover it sits in the next column), not the surface
HOLE_D = 1.0
#: a heap's flank falls outward by at least this many bead diameters over the fitted range;
#: a surface that falls less (or rises: a ring) cannot be told from its own roughness
#: (a few tenths of a diameter) and is no heap
MIN_DROP_D = 1.0
#: what beads that stand no higher than 1.5 d make instead of a heap (``NoHeap.shape``)
SCATTERED = "scattered, none stacked more than 1.5 diameters high"


class NoHeap(AnalysisError):
    """The beads on the base make no heap (a scattered layer): a result, not a failed analysis."""

    def __init__(self, message: str, n_on_base: int, shape: str) -> None:
        super().__init__(message)
        self.n_on_base = n_on_base
        self.shape = shape  # what they make instead, in a few words


@dataclass(frozen=True)
class HeapAngle:
    angle_deg: float  # mean over sectors
    angle_stderr_deg: float | None
    per_sector_deg: tuple[float, ...]
    angle_fit_deg: float  # one line through every sector's profile
    intercept_m: float  # that line's height at the axis, above the base
    fit_range_m: tuple[float, float]  # the distances from the axis fitted
    height_m: float  # of the highest bead top above the base
    foot_radius_m: float  # where the flank meets the base (or the base's edge)
    line_rms_d: float  # of the profile about each sector's line, in bead diameters
    n_heap: int  # beads on the base
    diameter_m: float
    ridge_gap_m: float | None = None  # a heap between plates this far apart: distances are |x - cx|

    def to_dict(self) -> dict:
        out = asdict(self)
        out["per_sector_deg"] = list(self.per_sector_deg)
        out["fit_range_m"] = list(self.fit_range_m)
        return out


def heap_angle(frame: Frame, base_radius: float, center: Sequence[float] = (0.0, 0.0), base_z: float = 0.0,
               diameter: float | None = None, sectors: int = SECTORS, inner: float = INNER,
               outer: float = OUTER, ridge_gap: float | None = None) -> HeapAngle:
    """The heap's angle of repose in ``frame``: beads within ``base_radius`` (+ 1 d) of the
    vertical axis through ``center`` (x, y) and above ``base_z`` - d/2 make the heap; with
    ``ridge_gap`` [m] the heap is a ridge between plates normal to y (beads within gap/2 + 1 d
    of y = center[1] and within ``base_radius`` + 1 d of x = center[0]; ``sectors`` unused)."""
    if not 0 <= inner < outer <= 1:
        raise AnalysisError(f"need 0 <= inner < outer <= 1, got {inner}, {outer}")
    if ridge_gap is not None and not ridge_gap > 0:
        raise AnalysisError(f"the plates' gap must be above 0, got {ridge_gap:g}")
    r = frame.radii(diameter)
    if r is None:
        raise AnalysisError(f"{frame.source}: no radius or diameter column; pass the bead diameter")
    xyz = frame.positions()
    d = float(2 * np.median(r)) if len(r) else 0.0
    on = on_base(xyz, d, base_radius, center, base_z, ridge_gap)
    if on.sum() < 20:
        raise AnalysisError(f"{frame.source}: only {int(on.sum())} beads on the base: no heap to measure")
    lowest = float((xyz[on, 2] - r[on]).min()) - base_z
    if lowest > 2 * d:
        raise AnalysisError(f"{frame.source}: timestep {frame.timestep}: no bead rests on the base at z = {base_z:g} "
                            f"(the lowest bottom is {lowest / d:.3g} bead diameters above it): the beads are still "
                            "falling, or the base is elsewhere (give its height)")
    keys, col_rho, col_top = surface_columns(xyz[on], r[on], d, center, base_z, ridge_gap)
    if ridge_gap is None:
        cx, cy = (keys[:, 0] + 0.5) * d, (keys[:, 1] + 0.5) * d
        col_sec = np.minimum(((np.arctan2(cy, cx) + math.pi) / (2 * math.pi) * sectors).astype(int), sectors - 1)
    else:  # a strip one d wide between the plates, on either side of the ridge
        rows = max(1, int(round(ridge_gap / d)))
        col_sec = np.clip(keys[:, 1], 0, rows - 1) * 2 + (keys[:, 0] >= 0)
        sectors = 2 * rows
    # the foot: where columns stop standing more than 1.5 d above the base (or the base's edge)
    tall = col_rho[col_top > 1.5 * d]
    if tall.size == 0:
        raise NoHeap(f"{frame.source}: no heap: none of the {int(on.sum())} beads on the base stands more than "
                     "1.5 bead diameters high (they lie scattered, as elastic beads poured from a height do): "
                     "there is no flank to measure", int(on.sum()), SCATTERED)
    foot = min(base_radius, float(np.percentile(tall, 98)) + 0.5 * d) if tall.size else base_radius
    sel = (col_rho >= inner * foot) & (col_rho <= outer * foot)
    if (outer - inner) * foot < 3 * d:
        raise AnalysisError(f"{frame.source}: the heap's flank spans fewer than 3 bead diameters "
                            f"(foot at {foot:.3g}); a wider base or more beads are needed")
    angles, resid, xs, ys = [], [], [], []
    for k in range(sectors):
        ok = sel & (col_sec == k)
        if ok.sum() < 5 or np.ptp(col_rho[ok]) < 2 * d:
            continue
        slope, icpt = np.polyfit(col_rho[ok], col_top[ok], 1)
        for _ in range(2):  # a column whose top bead sits a diameter under the line is a hole in the surface layer
            keep = ok & (col_top - (slope * col_rho + icpt) > -HOLE_D * d)
            if keep.sum() < 5:
                break
            ok = keep
            slope, icpt = np.polyfit(col_rho[ok], col_top[ok], 1)
        angles.append(math.degrees(math.atan(-slope)))
        resid.append(col_top[ok] - (slope * col_rho[ok] + icpt))
        xs.append(col_rho[ok])
        ys.append(col_top[ok])
    if len(angles) < 3:
        raise AnalysisError(f"{frame.source}: fewer than 3 " + ("sectors" if ridge_gap is None else "strips")
                            + " hold a flank profile")
    a = np.array(angles)
    slope_all, icpt_all = np.polyfit(np.concatenate(xs), np.concatenate(ys), 1)
    drop = -slope_all * (outer - inner) * foot / d  # the flank's fall over the fitted range [d]
    if drop < MIN_DROP_D:
        shape = (f"rises outward by {-drop:.2g} bead diameters: the beads lie in a ring, higher away from the "
                 "axis (poured elastic beads bounce out of its middle)" if drop < 0 else
                 f"falls by only {drop:.2g} bead diameters: the beads lie in a flat layer")
        raise NoHeap(f"{frame.source}: no heap: over the flank fitted ({inner:.0%} to {outer:.0%} of the foot "
                     f"radius) the surface {shape}, where a heap's flank falls by more than {MIN_DROP_D:g}: there "
                     "is no flank to measure", int(on.sum()),
                     "in a ring, higher away from the axis" if drop < 0 else "in a flat layer")
    rms = float(np.sqrt(np.mean(np.concatenate(resid) ** 2)) / d)
    return HeapAngle(float(a.mean()), float(a.std(ddof=1) / math.sqrt(len(a))), tuple(float(x) for x in a),
                     math.degrees(math.atan(-slope_all)), float(icpt_all), (inner * foot, outer * foot),
                     float(col_top.max()), foot, rms, int(on.sum()), d, ridge_gap)


def on_base(xyz: np.ndarray, d: float, base_radius: float, center: Sequence[float] = (0.0, 0.0),
            base_z: float = 0.0, ridge_gap: float | None = None) -> np.ndarray:
    """Pure: the mask of the beads at ``xyz`` [m] that make the heap: above ``base_z`` - d/2
    and within ``base_radius`` + d of the vertical axis through ``center``; with ``ridge_gap``
    [m], within ``base_radius`` + d of x = center[0] and gap/2 + d of y = center[1]."""
    u, v = xyz[:, 0] - center[0], xyz[:, 1] - center[1]
    above = xyz[:, 2] > base_z - 0.5 * d
    if ridge_gap is None:
        return above & (np.hypot(u, v) <= base_radius + d)
    return above & (np.abs(u) <= base_radius + d) & (np.abs(v) <= ridge_gap / 2 + d)


def surface_columns(xyz: np.ndarray, r: np.ndarray, d: float, center: Sequence[float] = (0.0, 0.0),
                    base_z: float = 0.0, ridge_gap: float | None = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pure: the surface of the beads at ``xyz`` (radii ``r``) [m] as the highest bead top above
    ``base_z`` in each column of a square grid ``d`` wide with a corner on the axis through
    ``center``: (the columns' grid indices, shape (n, 2); their centres' distance from the axis
    [m]; their tops [m]). With ``ridge_gap`` the grid's y rows start at the lower plate
    (y = center[1] - gap/2) and the distance is |x - center[0]|."""
    u, v = xyz[:, 0] - center[0], xyz[:, 1] - center[1]
    if ridge_gap is not None:
        v = v + ridge_gap / 2  # the strips' edges on the plates
    cell = np.floor(np.column_stack([u, v]) / d).astype(np.int64)
    keys, inv = np.unique(cell, axis=0, return_inverse=True)
    top = np.full(len(keys), -np.inf)
    np.maximum.at(top, inv.ravel(), xyz[:, 2] + r - base_z)
    cx, cy = (keys[:, 0] + 0.5) * d, (keys[:, 1] + 0.5) * d
    return keys, (np.abs(cx) if ridge_gap is not None else np.hypot(cx, cy)), top
