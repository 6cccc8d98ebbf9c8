"""Dynamic angle of repose, flowing layer and flow regime of a rotating drum (SI units).

Geometry. The drum axis is one of x, y, z; the cross-section coordinates (u, v)
are the remaining axes in cyclic order -- axis x: (y, z); axis y: (z, x);
axis z: (x, y) -- and ``center`` is given in that order. Gravity (default -z for
axis x or y, -y for axis z) is projected into the cross-section and defines
"up"; (h, up) is the in-plane frame with h x up along +axis.

Free surface (one definition by default, ``definition="half_packing"``): particles
inside the axial range are projected into the cross-section and rotated into the
frame of the chord (s along the surface, n along its outward normal, centre at the
origin). In bins ``bin_width_d`` particle diameters wide along the central
``central_fraction`` of the chord, the solid-fraction profile phi(n) is computed
exactly for spheres (each sphere adds its cross-section area pi (r^2 - (n - n_i)^2)
at height n); the surface is where phi, scanning upwards from 3 d below the
current surface line, first drops below ``half_level`` x the bulk value (median phi
between 2 d and 5 d below the line). A line is fitted through the bin surfaces,
the chord frame is rotated onto it and the fit repeated until the rotation is
below 1e-4 rad. Particles flying above the bed barely change phi, so they do not
bias the surface. The alternative ``definition="percentile"`` takes the
``percentile``-th percentile of particle-centre heights n per bin (optionally of
particles with at least ``min_neighbours`` neighbours within
``neighbour_cutoff_d`` d). See ``analysis/README.md``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from granflow.dumps import DumpSeries, Frame
from granflow.errors import AnalysisError

__all__ = ["PLANE_AXES", "ReposeResult", "SurfaceFit", "fit_free_surface", "repose_angle",
           "repose_from_dumps", "correlated_mean"]

#: in-plane axes (u, v) per drum axis: the order ``center`` is given in
PLANE_AXES = {"x": ("y", "z"), "y": ("z", "x"), "z": ("x", "y")}
REGIMES = ("rolling", "cascading", "cataracting", "centrifuging", "unknown")


@dataclass
class ReposeResult:
    """Dynamic angle of repose [deg] with its standard error, flowing layer [m] and [d], regime."""

    angle_deg: float
    angle_stderr_deg: float | None
    frames: int
    per_frame_deg: list[float]
    flowing_layer_m: float | None
    flowing_layer_d: float | None
    regime: str
    diameter_m: float = 0.0
    definition: str = "half_packing"
    timesteps: list[int] = field(default_factory=list)
    frames_skipped: int = 0
    s_shape: float | None = None
    airborne_fraction: float | None = None
    centroid_offset: float | None = None  # median |centroid - axis| / R over frames
    omega_rad_s: float | None = None
    flowing_layer_note: str = ""  # why flowing_layer_m is None, if it is

    def to_dict(self) -> dict:
        """JSON-ready dict with the keys the pipeline stores."""
        return {
            "angle_deg": float(self.angle_deg),
            "angle_stderr_deg": None if self.angle_stderr_deg is None else float(self.angle_stderr_deg),
            "frames": int(self.frames),
            "per_frame_deg": [float(a) for a in self.per_frame_deg],
            "flowing_layer_m": None if self.flowing_layer_m is None else float(self.flowing_layer_m),
            "flowing_layer_d": None if self.flowing_layer_d is None else float(self.flowing_layer_d),
            "regime": self.regime,
        }


@dataclass
class SurfaceFit:
    """Free-surface line of one frame in the in-plane (h, up) frame centred on the drum axis [m].

    ``tangent`` points down the slope, ``normal`` out of the bed; the line is
    {x : x . normal = offset}. ``s``/``n``: bin centres and surface heights in the chord frame.
    """

    angle_deg: float
    tangent: np.ndarray
    normal: np.ndarray
    offset: float
    chord_half: float
    s: np.ndarray
    n: np.ndarray
    iterations: int


# --------------------------------------------------------------------------- statistics


def correlated_mean(values: Sequence[float]) -> tuple[float, float | None]:
    """Mean and standard error of a correlated series (e.g. per-frame angles).

    Batch means with batch length floor(sqrt(N)): stderr = sd(batch means)/sqrt(B),
    but never below the independent-sample value sd/sqrt(N). None if N < 2.
    """
    v = np.asarray(values, dtype=float)
    n = v.size
    if n == 0:
        raise AnalysisError("no values to average")
    mean = float(v.mean())
    if n < 2:
        return mean, None
    naive = float(v.std(ddof=1) / math.sqrt(n))
    b = int(math.isqrt(n))
    B = n // b
    if b < 2 or B < 2:
        return mean, naive
    bm = v[: B * b].reshape(B, b).mean(axis=1)
    return mean, max(naive, float(bm.std(ddof=1) / math.sqrt(B)))


# --------------------------------------------------------------------------- geometry


def _plane_frame(axis: str, gravity_dir: Sequence[float] | None) -> tuple[int, int, int, np.ndarray, np.ndarray]:
    """Axis index, in-plane indices (u, v) and the unit 'horizontal' and 'up' vectors in (u, v)."""
    if axis not in PLANE_AXES:
        raise AnalysisError(f"drum axis must be one of x, y, z, got {axis!r}")
    ia = "xyz".index(axis)
    iu, iv = ("xyz".index(c) for c in PLANE_AXES[axis])
    if gravity_dir is None:
        gravity_dir = (0.0, -1.0, 0.0) if axis == "z" else (0.0, 0.0, -1.0)
    g = np.asarray(gravity_dir, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)) or np.linalg.norm(g) == 0:
        raise AnalysisError(f"gravity direction must be 3 finite numbers, not all zero: {gravity_dir!r}")
    gp = np.array([g[iu], g[iv]])
    if np.linalg.norm(gp) < 0.5 * np.linalg.norm(g):
        raise AnalysisError(f"gravity {tuple(g)} is (nearly) along the drum axis {axis}: no free surface to measure")
    up = -gp / np.linalg.norm(gp)
    hor = np.array([up[1], -up[0]])
    return ia, iu, iv, hor, up


def _phi_profile(n_i: np.ndarray, r_i: np.ndarray, grid: np.ndarray, area: float) -> np.ndarray:
    """Solid fraction on ``grid`` of spheres at heights n_i (radii r_i) in a slab of cross-section ``area``."""
    if n_i.size == 0:
        return np.zeros_like(grid)
    dn = grid[None, :] - n_i[:, None]
    a = np.clip(r_i[:, None] ** 2 - dn * dn, 0.0, None)
    return math.pi * a.sum(axis=0) / area


def _neighbour_counts(P: np.ndarray, cand: np.ndarray, pool: np.ndarray, cutoff: float) -> np.ndarray:
    """Neighbours within ``cutoff`` of each point P[cand] among P[pool] (3-D, brute force in blocks).

    ``pool`` must contain every point that can be that close to a candidate (and the candidates)."""
    out = np.zeros(cand.size, dtype=np.int64)
    if cand.size == 0:
        return out
    c2 = cutoff * cutoff
    Q = P[pool]
    step = max(1, 2_000_000 // max(1, pool.size))  # keep the distance block near 50 MB
    for k in range(0, cand.size, step):
        idx = cand[k:k + step]
        d2 = ((P[idx, None, :] - Q[None, :, :]) ** 2).sum(axis=2)
        out[k:k + step] = (d2 <= c2).sum(axis=1) - 1
    return out


def _half_packing_heights(s: np.ndarray, n: np.ndarray, r: np.ndarray, edges: np.ndarray, line_n: float,
                          R: float, axial_len: float, d: float, half_level: float, smooth_d: float) -> np.ndarray:
    """Surface height per s-bin: where the smoothed solid fraction, scanned upwards from 3 d
    below ``line_n``, first drops below ``half_level`` x bulk (bulk = median between 2 d and 5 d
    below the line). Coordinates in the chord frame centred on the drum axis [m]; NaN if none."""
    heights = np.full(edges.size - 1, np.nan)
    step = d / 20
    grid = np.arange(line_n - 6 * d, line_n + 4 * d, step)
    sel = (n > grid[0] - d) & (n < grid[-1] + d)
    which = np.digitize(s, edges) - 1
    width = max(1, int(round(smooth_d * d / step)))
    kern = np.ones(width) / width
    profiles = []
    for k in range(edges.size - 1):
        m = sel & (which == k)
        prof = _phi_profile(n[m], r[m], grid, (edges[k + 1] - edges[k]) * axial_len)
        if width > 1:
            prof = np.convolve(prof, kern, mode="same")
        smax = max(abs(edges[k]), abs(edges[k + 1]))
        n_wall = -math.sqrt(max(R * R - smax * smax, 0.0))
        profiles.append((prof, grid > n_wall + 0.5 * d + 0.5 * smooth_d * d))
    deep = (grid >= line_n - 5 * d) & (grid <= line_n - 2 * d)
    vals = np.concatenate([p[deep & ins] for p, ins in profiles]) if profiles else np.empty(0)
    if vals.size == 0:
        return heights
    phi_b = float(np.median(vals))
    if phi_b <= 0:
        return heights
    level = half_level * phi_b
    for k, (prof, inside) in enumerate(profiles):
        start = np.nonzero(inside & (grid >= line_n - 3 * d))[0]
        if start.size == 0:
            continue
        j0 = start[0]
        below = np.nonzero(prof[j0:] < level)[0]
        if below.size == 0 or below[0] == 0:
            continue
        j = j0 + below[0]
        f0, f1 = prof[j - 1], prof[j]
        heights[k] = grid[j - 1] + (f0 - level) / (f0 - f1) * step
    return heights


def fit_free_surface(pq: np.ndarray, r: np.ndarray, axial: np.ndarray, R: float, axial_len: float, d: float, *,
                     definition: str = "half_packing", central_fraction: float = 0.6, bin_width_d: float = 3.0,
                     half_level: float = 0.5, percentile: float = 99.0, min_neighbours: int = 3,
                     neighbour_cutoff_d: float = 1.2, smooth_d: float = 1.0, max_iter: int = 8) -> SurfaceFit | None:
    """Fit the free-surface line of one frame (pure).

    ``pq``: (N, 2) particle centres in the (h, up) frame relative to the drum axis [m];
    ``r`` radii [m]; ``axial`` axial coordinates [m] (for neighbour counts); ``R`` drum
    radius [m]; ``axial_len`` length of the axial range used [m]; ``d`` diameter [m].
    Returns None when no free surface can be found (empty, centrifuged or full drum).
    """
    if definition not in ("half_packing", "percentile"):
        raise AnalysisError(f"free-surface definition must be 'half_packing' or 'percentile', got {definition!r}")
    if pq.shape[0] < 20:
        return None
    c = pq.mean(axis=0)
    if np.linalg.norm(c) < 0.05 * R:
        return None
    normal = -c / np.linalg.norm(c)
    tangent = np.array([normal[1], -normal[0]])
    P3 = np.column_stack([pq, axial]) if min_neighbours > 0 else None
    offset: float | None = None
    s_b = n_b = np.empty(0)
    for it in range(max_iter + 1):
        s = pq @ tangent
        n = pq @ normal
        if offset is None:  # first pass: one wide bin around the chord middle
            edges = np.array([-0.3 * R, 0.3 * R])
            line_n = float(np.percentile(n[np.abs(s) < 0.3 * R], 90)) if np.any(np.abs(s) < 0.3 * R) else None
            if line_n is None:
                return None
        else:
            if abs(offset) >= R - d:
                return None
            L = math.sqrt(R * R - offset * offset)
            half = central_fraction * L
            nb = max(3, int(2 * half / (bin_width_d * d)))
            edges = np.linspace(-half, half, nb + 1)
            line_n = offset
        centres = 0.5 * (edges[:-1] + edges[1:])
        heights = np.full(centres.size, np.nan)
        which = np.digitize(s, edges) - 1
        if definition == "half_packing":
            heights = _half_packing_heights(s, n, r, edges, line_n, R, axial_len, d, half_level, smooth_d)
        else:
            for k in range(centres.size):
                m = np.nonzero(which == k)[0]
                if min_neighbours > 0 and m.size:
                    near = m[n[m] > line_n - 4 * d]
                    cut = neighbour_cutoff_d * d
                    pool = np.nonzero((s >= edges[k] - cut) & (s < edges[k + 1] + cut) & (n > line_n - 4 * d - cut))[0]
                    cnt = _neighbour_counts(P3, near, pool, cut)
                    m = np.concatenate([m[n[m] <= line_n - 4 * d], near[cnt >= min_neighbours]])
                if m.size >= 5:
                    heights[k] = float(np.percentile(n[m], percentile))
        ok = np.isfinite(heights)
        if offset is None:
            if not ok.any():
                return None
            offset = float(heights[ok][0])
            continue
        if ok.sum() < 3:
            return None
        b, a = np.polyfit(centres[ok], heights[ok], 1)
        s_b, n_b = centres[ok], heights[ok]
        rot = math.atan(b)
        norm = math.hypot(1.0, b)
        tangent, normal = (tangent + b * normal) / norm, (normal - b * tangent) / norm
        offset = a / norm
        if abs(rot) < 1e-4:
            break
    down = tangent if tangent[1] < 0 else -tangent
    if down is not tangent:  # express the bin positions along the down-slope tangent
        s_b = -s_b[::-1]
        n_b = n_b[::-1]
    angle = math.degrees(math.atan2(abs(down[1]), abs(down[0])))
    L = math.sqrt(max(R * R - offset * offset, 0.0))
    return SurfaceFit(angle, down, normal, float(offset), L, s_b, n_b, it)


# --------------------------------------------------------------------------- per-frame extras


_S_BINS = 12  # bins over |s| <= 0.8 L for the S-shape profile


def _surface_residuals(pq: np.ndarray, r: np.ndarray, fit: SurfaceFit, R: float, axial_len: float, d: float,
                       half_level: float, smooth_d: float) -> np.ndarray:
    """Half-packing surface height minus the fitted line [m] in ``_S_BINS`` equal bins over |s| <= 0.8 L
    (NaN where none is found); bins sit at fixed fractions of the chord so frames can be averaged."""
    half = 0.8 * fit.chord_half
    edges = np.linspace(-half, half, _S_BINS + 1)
    tangent = np.array([fit.normal[1], -fit.normal[0]])
    h = _half_packing_heights(pq @ tangent, pq @ fit.normal, r, edges, fit.offset, R, axial_len, d,
                              half_level, smooth_d)
    return h - fit.offset


def _s_shape(mean_resid: np.ndarray, chord_half: float) -> float | None:
    """Max deviation between a cubic and a line fitted to the frame-averaged surface profile, per chord length."""
    cs = np.linspace(-0.8, 0.8, 2 * _S_BINS + 1)[1::2] * chord_half
    ok = np.isfinite(mean_resid)
    if ok.sum() < 6:
        return None
    cub = np.polyval(np.polyfit(cs[ok], mean_resid[ok], 3), cs[ok])
    lin = np.polyval(np.polyfit(cs[ok], mean_resid[ok], 1), cs[ok])
    return float(np.max(np.abs(cub - lin)) / (2 * chord_half))


# --------------------------------------------------------------------------- driver


#: Diameters left out of the default axial range at each end wall.
END_MARGIN_D = 2.0


def first_frame_scale(frame: Frame, axis: str, end_margin_d: float = END_MARGIN_D) -> tuple[float, tuple[float, float]]:
    """(diameter d [m], axial range [m]) that :func:`repose_angle` takes from its first frame
    with particles when neither is given: twice the median radius, and the particles' axial
    extent less ``end_margin_d`` d at each end. For analysing frames one at a time alike."""
    r = frame.radii(None)
    if r is None:
        raise AnalysisError(f"{frame.source}: timestep {frame.timestep}: no 'radius' column; give the particle diameter")
    d = float(2 * np.median(r))
    return d, _axial_range(frame.column(axis), d / 2, end_margin_d)


def _axial_range(axial: np.ndarray, r_med: float, end_margin_d: float) -> tuple[float, float]:
    """Particles' axial extent (centres +- r) less ``end_margin_d`` diameters at each end [m].

    If that leaves less than 2 d, the margins shrink (with a warning) so that 2 d remain;
    a bed shorter than 2 d is an AnalysisError."""
    lo = float(axial.min()) - r_med
    hi = float(axial.max()) + r_med
    d = 2 * r_med
    m = end_margin_d * d
    if hi - lo < 2 * d:
        raise AnalysisError(f"the bed is only {hi - lo:.3g} m long (< 2 particle diameters): give axial_range")
    if hi - lo - 2 * m < 2 * d:
        m_new = 0.5 * (hi - lo - 2 * d)
        warnings.warn(f"drum only {hi - lo:.3g} m long: end-wall margins cut from {end_margin_d:g} d to "
                      f"{m_new / d:.2f} d so that 2 d of the bed remain", stacklevel=3)
        m = m_new
    return lo + m, hi - m


def repose_angle(frames: Iterable[Frame], axis: str, center: Sequence[float], radius: float, *,
                 axial_range: tuple[float, float] | None = None, gravity_dir: Sequence[float] | None = None,
                 definition: str = "half_packing", central_fraction: float = 0.6, bin_width_d: float = 3.0,
                 half_level: float = 0.5, percentile: float = 99.0, min_neighbours: int = 3,
                 neighbour_cutoff_d: float = 1.2, smooth_d: float = 1.0, end_margin_d: float = END_MARGIN_D, diameter: float | None = None,
                 omega: float | None = None, froude: float | None = None, layer_method: str = "lab_zero",
                 layer_fraction: float = 0.1, layer_bin_d: float = 3.0, airborne_d: float = 2.0,
                 s_shape_threshold: float = 0.006, cataract_airborne: float = 0.05) -> ReposeResult:
    """Dynamic angle of repose [deg] of a rotating drum from dump frames.

    ``axis``: drum axis 'x'|'y'|'z'; ``center``: the axis position in the cross-section,
    in the order of :data:`PLANE_AXES` (axis x: (y, z); y: (z, x); z: (x, y)) [m];
    ``radius``: drum radius R [m]; ``axial_range`` (lo, hi) [m] along the axis, default
    the particles' axial extent less ``end_margin_d`` diameters at each end wall, and the
    diameter d (median, unless ``diameter`` [m] is given) both from the first frame with
    particles. Frames are processed one at a time (any iterable, e.g. a DumpSeries).
    Free-surface knobs: see the module docstring. Flowing layer (needs vx, vy, vz):
    pooled over frames, particles within ``layer_bin_d`` d of the chord middle, mean
    down-slope velocity in depth bins of d/2; ``layer_method="lab_zero"``: depth where
    the lab-frame velocity first changes sign; ``"relative"``: depth where the velocity
    relative to solid-body rotation (``omega`` [rad/s] about +axis, fitted to particles
    near the wall if None) falls below ``layer_fraction`` of its surface value.
    Regime: centrifuging if no surface is found in most frames and either the particles'
    centroid sits within 0.05 R of the axis (a ring on the wall) or ``froude`` >= 1; else
    cataracting if the airborne fraction (particles > ``airborne_d`` d above the
    surface line) exceeds ``cataract_airborne``; else cascading if the S-shape of the
    frame-averaged surface profile (max cubic-minus-line deviation per chord length)
    exceeds ``s_shape_threshold``;
    else rolling. Slumping (intermittent avalanches) is not detected.
    """
    if radius <= 0:
        raise AnalysisError(f"drum radius must be > 0, got {radius}")
    if len(center) != 2:
        raise AnalysisError(f"drum centre needs 2 coordinates ({', '.join(PLANE_AXES.get(axis, ('u', 'v')))}), got {len(center)}")
    if not 0 < central_fraction <= 1:
        raise AnalysisError(f"central_fraction must be in (0, 1], got {central_fraction}")
    if layer_method not in ("lab_zero", "relative"):
        raise AnalysisError(f"layer_method must be 'lab_zero' or 'relative', got {layer_method!r}")
    ia, iu, iv, hor, up = _plane_frame(axis, gravity_dir)
    M = np.vstack([hor, up])  # (u, v) -> (h, up)
    cu, cv = float(center[0]), float(center[1])
    vel_names = ("vx", "vy", "vz")

    # one pass, one frame in memory at a time; d and the default axial range come from
    # the first frame with particles
    d = float(diameter) if diameter is not None else None
    a_lo = a_hi = None
    if axial_range is not None:
        a_lo, a_hi = (float(v) for v in axial_range)
        if a_hi <= a_lo:
            raise AnalysisError(f"empty axial range {axial_range}")
    angles: list[float] = []
    steps: list[int] = []
    n_frames = skipped = 0
    resid_sum = np.zeros(_S_BINS)
    resid_cnt = np.zeros(_S_BINS)
    chord_halves: list[float] = []
    airborne: list[float] = []
    centroid: list[float] = []
    layer = _LayerSamples(layer_bin_d)
    for fr in frames:
        n_frames += 1
        if fr.natoms == 0:
            skipped += 1
            continue
        xyz = fr.positions()
        r = fr.radii(diameter)
        if r is None:
            raise AnalysisError(f"{fr.source}: timestep {fr.timestep}: no 'radius' column; give the particle diameter")
        if d is None:
            d = float(2 * np.median(r))
        if a_lo is None:
            a_lo, a_hi = _axial_range(xyz[:, ia], d / 2, end_margin_d)
        keep = (xyz[:, ia] >= a_lo) & (xyz[:, ia] <= a_hi)
        pq = np.column_stack([xyz[keep, iu] - cu, xyz[keep, iv] - cv]) @ M.T
        rk = r[keep]
        if pq.shape[0]:
            centroid.append(float(np.linalg.norm(pq.mean(axis=0)) / radius))
        fit = fit_free_surface(pq, rk, xyz[keep, ia], radius, a_hi - a_lo, d, definition=definition,
                               central_fraction=central_fraction, bin_width_d=bin_width_d, half_level=half_level,
                               percentile=percentile, min_neighbours=min_neighbours,
                               neighbour_cutoff_d=neighbour_cutoff_d, smooth_d=smooth_d)
        if fit is None:
            skipped += 1
            continue
        angles.append(fit.angle_deg)
        steps.append(int(fr.timestep))
        n_rel = pq @ fit.normal - fit.offset
        airborne.append(float(np.mean(n_rel > airborne_d * d)))
        res_k = _surface_residuals(pq, rk, fit, radius, a_hi - a_lo, d, half_level, smooth_d)
        good = np.isfinite(res_k)
        resid_sum[good] += res_k[good]
        resid_cnt[good] += 1
        chord_halves.append(fit.chord_half)
        if fr.has(*vel_names):
            vpq = np.column_stack([fr.column(vel_names[iu])[keep], fr.column(vel_names[iv])[keep]]) @ M.T
            layer.add(pq, vpq, n_rel, fit, d, radius)
        else:
            layer.complete = False

    if n_frames == 0:
        raise AnalysisError("no frames given")
    if d is None:
        raise AnalysisError(f"all {n_frames} frames are empty")
    cen = float(np.median(centroid)) if centroid else None  # centroid offset / R: ~0 for a ring on the wall
    ring = (cen is not None and cen < 0.05) or (froude is not None and froude >= 1)
    if not angles:
        regime = "centrifuging" if ring else "unknown"
        raise AnalysisError(f"no free surface found in any of {n_frames} frames (regime looks {regime})")
    mean, se = correlated_mean(angles)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_resid = np.where(resid_cnt > 0, resid_sum / resid_cnt, np.nan)
    s_shape = _s_shape(mean_resid, float(np.mean(chord_halves)))
    air = float(np.mean(airborne))
    if skipped > n_frames / 2 and ring:
        regime = "centrifuging"
    elif air > cataract_airborne:
        regime = "cataracting"
    elif s_shape is not None and s_shape > s_shape_threshold:
        regime = "cascading"
    elif s_shape is None:
        regime = "unknown"
    else:
        regime = "rolling"
    layer_m, w_est = (None, None)
    note = ""
    if layer.complete and layer.depth:
        layer_m, w_est = layer.thickness(d, radius, layer_method=layer_method, layer_fraction=layer_fraction,
                                         omega=omega)
        if layer_m is None:
            note = "no down-slope flow at the chord middle, or too few particles there"
    else:
        note = "the dump has no vx vy vz"
    return ReposeResult(
        angle_deg=mean, angle_stderr_deg=se, frames=len(angles), per_frame_deg=angles,
        flowing_layer_m=layer_m, flowing_layer_d=None if layer_m is None else layer_m / d,
        regime=regime, diameter_m=d, definition=definition, timesteps=steps,
        frames_skipped=skipped, s_shape=s_shape, airborne_fraction=air, centroid_offset=cen, omega_rad_s=w_est,
        flowing_layer_note=note,
    )


class _LayerSamples:
    """Velocities near the chord middle, pooled over frames, for the flowing-layer thickness."""

    def __init__(self, layer_bin_d: float) -> None:
        self.layer_bin_d = layer_bin_d
        self.depth: list[np.ndarray] = []
        self.u: list[np.ndarray] = []
        self.usb: list[np.ndarray] = []
        self.w_num = self.w_den = 0.0
        self.complete = True  # every frame with a surface had velocities

    def add(self, pq: np.ndarray, vpq: np.ndarray, n_rel: np.ndarray, fit: SurfaceFit, d: float, R: float) -> None:
        """Keep (depth, down-slope velocity, solid-body direction) of particles within layer_bin_d d of s = 0."""
        s = pq @ fit.tangent
        mid = np.abs(s) <= self.layer_bin_d * d
        depth = -n_rel
        self.depth.append(depth[mid])
        self.u.append((vpq @ fit.tangent)[mid])  # down-slope component
        # omega x r for unit omega about +axis ((h, up) is right-handed), on the down-slope tangent
        self.usb.append((np.column_stack([-pq[:, 1], pq[:, 0]]) @ fit.tangent)[mid])
        rho2 = (pq**2).sum(axis=1)
        passive = (np.sqrt(rho2) > 0.8 * R) & (depth > max(4 * d, 0.5 * (R + fit.offset)))
        cross = pq[:, 0] * vpq[:, 1] - pq[:, 1] * vpq[:, 0]
        self.w_num += float(cross[passive].sum())
        self.w_den += float(rho2[passive].sum())

    def thickness(self, d: float, R: float, *, layer_method: str, layer_fraction: float,
                  omega: float | None) -> tuple[float | None, float | None]:
        """Flowing-layer thickness [m] at the chord middle and the omega used or fitted [rad/s]."""
        depth = np.concatenate(self.depth)
        u = np.concatenate(self.u)
        w = omega if omega is not None else (self.w_num / self.w_den if self.w_den > 0 else None)
        if layer_method == "relative":
            if w is None:
                return None, None
            u = u - w * np.concatenate(self.usb)
        edges = np.arange(-0.5 * d, 2 * R, 0.5 * d)
        k = np.digitize(depth, edges) - 1
        ok = (k >= 0) & (k < edges.size - 1)
        cnt = np.bincount(k[ok], minlength=edges.size - 1)
        tot = np.bincount(k[ok], weights=u[ok], minlength=edges.size - 1)
        good = cnt >= 5
        if good.sum() < 3:
            return None, w
        zc = 0.5 * (edges[:-1] + edges[1:])[good]
        um = tot[good] / cnt[good]
        first = np.nonzero(zc >= 0)[0]
        if first.size == 0 or um[first[0]] <= 0:
            return None, w
        j0 = int(first[0])
        thresh = 0.0 if layer_method == "lab_zero" else layer_fraction * um[j0]
        below = np.nonzero(um[j0:] <= thresh)[0]
        if below.size == 0:
            return None, w
        j = j0 + int(below[0])
        z = zc[j - 1] + (um[j - 1] - thresh) / (um[j - 1] - um[j]) * (zc[j] - zc[j - 1])
        return float(max(z, 0.0)), w


def repose_from_dumps(paths, axis: str, center: Sequence[float], radius: float, *, start: int | None = None,
                      stop: int | None = None, step: int | None = None, progress: bool = False,
                      **kw) -> ReposeResult:
    """:func:`repose_angle` on the frames ``start:stop:step`` of dump file(s) (path, glob or list)."""
    series = DumpSeries(paths, progress=progress)
    if len(series) == 0:
        raise AnalysisError(f"{paths}: no complete frames")
    return repose_angle(series.iter(start, stop, step), axis, center, radius, **kw)
