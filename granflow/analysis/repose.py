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
bias the surface (:mod:`granflow.analysis.surface`). The alternative ``definition="percentile"`` takes the
``percentile``-th percentile of particle-centre heights n per bin (optionally of
particles with at least ``min_neighbours`` neighbours within
``neighbour_cutoff_d`` d). ``definition="top_view"`` fits the grains seen from above in
slices across the whole depth, as the drum reference's first author does
(:mod:`granflow.analysis.topview`). See ``analysis/README.md``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from granflow.core.errors import AnalysisError

from .drumquality import Drift, SurfaceQuality, drift, kink, line_rms, surface_quality, wall_speed_ratios
from .dumps import DumpSeries, describe_paths
from .flowlayer import LayerSamples
from .frames import Frame
from .stats import correlated_mean
from .surface import (PLANE_AXES, S_BINS, fit_free_surface, plane_frame, residual_centres,
                      s_shape as surface_s_shape, surface_residuals)

__all__ = ["PLANE_AXES", "ReposeResult", "CrossSection", "cross_section", "repose_angle", "repose_from_dumps",
           "correlated_mean", "first_frame_scale"]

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
    drift: Drift | None = None  # the angle's trend over the frames
    quality: SurfaceQuality | None = None  # how well a line describes the surface; warnings
    wall_speed_ratio: float | None = None  # beads on the wall: their speed over the wall's (1: no slip)
    wall_speed_ratio_stderr: float | None = None
    wall_beads: int = 0  # bead-frames the ratio is the mean of

    @property
    def warnings(self) -> list[str]:
        """What makes the angle doubtful (an empty list: nothing found)."""
        return list(self.quality.warnings) if self.quality is not None else []

    def to_dict(self) -> dict:
        """JSON-ready dict with the keys the pipeline stores."""
        out = {
            "angle_deg": float(self.angle_deg),
            "angle_stderr_deg": None if self.angle_stderr_deg is None else float(self.angle_stderr_deg),
            "frames": int(self.frames),
            "per_frame_deg": [float(a) for a in self.per_frame_deg],
            "flowing_layer_m": None if self.flowing_layer_m is None else float(self.flowing_layer_m),
            "flowing_layer_d": None if self.flowing_layer_d is None else float(self.flowing_layer_d),
            "regime": self.regime,
            "s_shape": self.s_shape,
            "wall_speed_ratio": self.wall_speed_ratio,
            "wall_speed_ratio_stderr": self.wall_speed_ratio_stderr,
        }
        if self.drift is not None:
            out.update(self.drift.to_dict())
        if self.quality is not None:
            out.update(self.quality.to_dict())
        return out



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


@dataclass
class CrossSection:
    """A frame's particles in a drum's cross-section: centres ``pq`` (N, 2) [m] in the (h, up)
    frame (module docstring) relative to the axis, velocities ``vpq`` there [m/s] (None without
    vx vy vz), radii ``r`` [m] and axial positions ``axial`` [m]."""

    pq: np.ndarray
    vpq: np.ndarray | None
    r: np.ndarray
    axial: np.ndarray


def cross_section(frame: Frame, axis: str, center: Sequence[float], gravity_dir: Sequence[float] | None = None,
                  diameter: float | None = None, axial_range: tuple[float, float] | None = None) -> CrossSection:
    """The particles of ``frame`` (inside ``axial_range`` [m], all without it) projected onto
    the cross-section of a drum about ``axis`` through ``center`` (in the order of PLANE_AXES)."""
    ia, iu, iv, hor, up = plane_frame(axis, gravity_dir)
    M = np.vstack([hor, up])  # (u, v) -> (h, up)
    xyz = frame.positions()
    r = frame.radii(diameter)
    if r is None:
        raise AnalysisError(f"{frame.source}: timestep {frame.timestep}: no 'radius' column; give the particle diameter")
    keep = (np.ones(frame.natoms, bool) if axial_range is None
            else (xyz[:, ia] >= axial_range[0]) & (xyz[:, ia] <= axial_range[1]))
    pq = np.column_stack([xyz[keep, iu] - float(center[0]), xyz[keep, iv] - float(center[1])]) @ M.T
    vel = ("vx", "vy", "vz")
    vpq = (np.column_stack([frame.column(vel[iu])[keep], frame.column(vel[iv])[keep]]) @ M.T
           if frame.has(*vel) else None)
    return CrossSection(pq, vpq, r[keep], xyz[keep, ia])


def repose_angle(frames: Iterable[Frame], axis: str, center: Sequence[float], radius: float, *,
                 axial_range: tuple[float, float] | None = None, gravity_dir: Sequence[float] | None = None,
                 definition: str = "half_packing", central_fraction: float = 0.6, bin_width_d: float = 3.0,
                 half_level: float = 0.5, percentile: float = 99.0, min_neighbours: int = 3,
                 neighbour_cutoff_d: float = 1.2, smooth_d: float = 1.0, end_margin_d: float | None = None, diameter: float | None = None,
                 omega: float | None = None, froude: float | None = None, layer_method: str = "lab_zero",
                 layer_fraction: float = 0.1, layer_bin_d: float = 3.0, airborne_d: float = 2.0,
                 s_shape_threshold: float = 0.006, cataract_airborne: float = 0.05,
                 timestep: float | None = None) -> ReposeResult:
    """Dynamic angle of repose [deg] of a rotating drum from dump frames.

    ``axis``: drum axis 'x'|'y'|'z'; ``center``: the axis position in the cross-section,
    in the order of :data:`PLANE_AXES` (axis x: (y, z); y: (z, x); z: (x, y)) [m];
    ``radius``: drum radius R [m]; ``axial_range`` (lo, hi) [m] along the axis, default
    the particles' axial extent less ``end_margin_d`` diameters at each end wall (default
    END_MARGIN_D; none for ``definition="top_view"``, which measures up to the walls), and the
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
    plane_frame(axis, gravity_dir)  # refuses a bad axis or gravity before any frame is read
    if end_margin_d is None:
        end_margin_d = 0.0 if definition == "top_view" else END_MARGIN_D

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
    resid_sum = np.zeros(S_BINS)
    resid_cnt = np.zeros(S_BINS)
    chord_halves: list[float] = []
    airborne: list[float] = []
    centroid: list[float] = []
    rms_d: list[float] = []  # per frame: the bins' rms about the line [d]
    depth_d: list[float] = []  # per frame: the bed's depth at the chord's middle [d]
    slip: list[np.ndarray] = []  # wall beads' speed over the wall's
    layer = LayerSamples(layer_bin_d)
    for fr in frames:
        n_frames += 1
        if fr.natoms == 0:
            skipped += 1
            continue
        if d is None or a_lo is None:
            r = fr.radii(diameter)
            if r is None:
                raise AnalysisError(f"{fr.source}: timestep {fr.timestep}: no 'radius' column; give the particle diameter")
            d = float(2 * np.median(r)) if d is None else d
            if a_lo is None:
                a_lo, a_hi = _axial_range(fr.column(axis), d / 2, end_margin_d)
        cs = cross_section(fr, axis, center, gravity_dir, diameter, (a_lo, a_hi))
        pq, rk, vpq = cs.pq, cs.r, cs.vpq
        if pq.shape[0]:
            centroid.append(float(np.linalg.norm(pq.mean(axis=0)) / radius))
        fit = fit_free_surface(pq, rk, cs.axial, radius, a_hi - a_lo, d, definition=definition,
                               central_fraction=central_fraction, bin_width_d=bin_width_d, half_level=half_level,
                               percentile=percentile, min_neighbours=min_neighbours,
                               neighbour_cutoff_d=neighbour_cutoff_d, smooth_d=smooth_d, axial_bounds=(a_lo, a_hi))
        if fit is None:
            skipped += 1
            continue
        angles.append(fit.angle_deg)
        steps.append(int(fr.timestep))
        n_rel = pq @ fit.normal - fit.offset
        airborne.append(float(np.mean(n_rel > airborne_d * d)))
        res_k = surface_residuals(pq, rk, fit, radius, a_hi - a_lo, d, half_level, smooth_d)
        good = np.isfinite(res_k)
        resid_sum[good] += res_k[good]
        resid_cnt[good] += 1
        chord_halves.append(fit.chord_half)
        if (rms := line_rms(fit.s, fit.n)) is not None:
            rms_d.append(rms / d)
        depth_d.append((radius + fit.offset) / d)
        if vpq is not None:
            layer.add(pq, vpq, n_rel, fit, d, radius)
            if omega:
                # the drum turns the way that lifts the bed on the surface's high side, whatever
                # sign the caller's omega has
                turning = abs(omega) * (1.0 if fit.tangent[0] < 0 else -1.0)
                slip.append(wall_speed_ratios(pq, vpq, rk, radius, turning, d, -n_rel, radius + fit.offset))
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
    s_shape = surface_s_shape(mean_resid, float(np.mean(chord_halves)))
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
    dr = drift(angles, steps, timestep, omega)
    chord = float(np.mean(chord_halves))
    quality = surface_quality(rms_d, kink(mean_resid, residual_centres(chord), central_fraction * chord),
                              s_shape, s_shape_threshold, angles, depth_d, dr)
    ratio = ratio_se = None
    wall_n = sum(x.size for x in slip)
    if wall_n:
        per_frame = [float(np.mean(x)) for x in slip if x.size]
        ratio, ratio_se = correlated_mean(per_frame)
    return ReposeResult(
        angle_deg=mean, angle_stderr_deg=se, frames=len(angles), per_frame_deg=angles,
        flowing_layer_m=layer_m, flowing_layer_d=None if layer_m is None else layer_m / d,
        regime=regime, diameter_m=d, definition=definition, timesteps=steps,
        frames_skipped=skipped, s_shape=s_shape, airborne_fraction=air, centroid_offset=cen, omega_rad_s=w_est,
        flowing_layer_note=note, drift=dr, quality=quality, wall_speed_ratio=ratio,
        wall_speed_ratio_stderr=ratio_se, wall_beads=wall_n,
    )



def repose_from_dumps(paths, axis: str, center: Sequence[float], radius: float, *, start: int | None = None,
                      stop: int | None = None, step: int | None = None, progress: bool = False,
                      **kw) -> ReposeResult:
    """:func:`repose_angle` on the frames ``start:stop:step`` of dump file(s) (path, glob or list)."""
    series = DumpSeries(paths, progress=progress)
    if len(series) == 0:
        raise AnalysisError(f"{describe_paths(paths)}: no complete frames")
    return repose_angle(series.iter(start, stop, step), axis, center, radius, **kw)
