"""Validation against the literature: reference data loaders and the pure study maths.

Reference data live in ``validation/`` (``beverloo.yaml``, ``drum_sunday2020.csv``,
``drum_sunday2020.yaml``), every number with its source and confidence.

The maths is pure (numbers in, dataclasses out; no I/O):

- :func:`fit_beverloo`: weighted straight-line fit of W^(2/5) against D, giving
  C and k with uncertainties from the fit covariance and the bulk density spread;
- :func:`compare_beverloo`: each point's W against Beverloo at C, k with that
  point's own measured bulk density (ratio, pass within a band);
- :func:`compare_cone`: a conical hopper's W over the flat one against the
  Rose & Tanaka factor band;
- :func:`compare_drum`: drum angles against the reference at the same Froude
  number (linear in log10 Fr), pass within a band in degrees;
- :func:`gravity_collapse`: at one Fr, the spread of the angle across gravity levels.

SI units: kg/s, kg/m^3, m, m/s^2; angles in degrees.
"""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from . import physics
from .errors import AnalysisError, GranflowError

CONFIDENCES = ("primary", "secondary", "recalled", "assumed")


class ReferenceDataError(GranflowError):
    """A reference data file in ``validation/`` is missing, malformed or lacks a source."""


# ---------------------------------------------------------------- reference data

def validation_dir() -> Path:
    """The ``validation/`` folder of the checkout (next to ``templates/``)."""
    from .paths import project_root

    return project_root() / "validation"


@dataclass(frozen=True)
class Value:
    """A reference number with its band, source and confidence."""

    value: float
    source: str
    confidence: str
    range: tuple[float, float] | None = None
    #: the study's pass band when it differs from the literature range (with its own source)
    target: tuple[float, float] | None = None
    target_source: str = ""


@dataclass(frozen=True)
class BeverlooReference:
    """Contents of ``validation/beverloo.yaml``."""

    c: Value
    k: Value
    tolerance: float  # relative band for W / W_Beverloo
    silo_to_orifice_min: float
    silo_minus_orifice_min_d: float
    fill_to_silo_min: float
    fill_to_particle_min: float
    fill_to_orifice_min: float
    validity_source: str
    cone_source: str
    cone_confidence: str
    phi_d_range_deg: tuple[float, float]
    phi_d_source: str
    raw: dict[str, Any] = field(default_factory=dict, repr=False)


def _need(data: dict[str, Any], key: str, where: str) -> Any:
    if not isinstance(data, dict) or key not in data:
        raise ReferenceDataError(f"{where}: '{key}' is missing")
    return data[key]


def _value(data: dict[str, Any], key: str, where: str) -> Value:
    node = _need(data, key, where)
    for k in ("value", "source", "confidence"):
        _need(node, k, f"{where}: {key}")
    conf = node["confidence"]
    if conf not in CONFIDENCES:
        raise ReferenceDataError(f"{where}: {key}.confidence: {conf!r} is not one of {', '.join(CONFIDENCES)}")
    rng, tgt = node.get("range"), node.get("target")
    if tgt is not None:
        _need(node, "target_source", f"{where}: {key}")
    return Value(float(node["value"]), str(node["source"]), conf,
                 None if rng is None else (float(rng[0]), float(rng[1])),
                 None if tgt is None else (float(tgt[0]), float(tgt[1])), str(node.get("target_source", "")))


def load_beverloo(path: Path | str | None = None) -> BeverlooReference:
    """Read ``validation/beverloo.yaml`` (or ``path``); every number must carry a source."""
    path = Path(path) if path is not None else validation_dir() / "beverloo.yaml"
    where = str(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ReferenceDataError(f"{where}: cannot read reference file ({e.strerror})") from None
    except yaml.YAMLError as e:
        raise ReferenceDataError(f"{where}: invalid YAML ({e})") from None
    if not isinstance(data, dict):
        raise ReferenceDataError(f"{where}: must be a YAML mapping")
    val = _need(data, "validity", where)
    cmp_ = _need(data, "comparison", where)
    cone = _need(data, "cone_factor", where)
    for node, name in ((val, "validity"), (cone, "cone_factor")):
        _need(node, "source", f"{where}: {name}")
    _need(cmp_, "tolerance_source", f"{where}: comparison")
    phi = _need(cone, "phi_d_deg_range", f"{where}: cone_factor")
    _need(cone, "phi_d_source", f"{where}: cone_factor")
    return BeverlooReference(
        c=_value(data, "C", where), k=_value(data, "k", where),
        tolerance=float(_need(cmp_, "tolerance", f"{where}: comparison")),
        silo_to_orifice_min=float(_need(val, "silo_to_orifice_min", f"{where}: validity")),
        silo_minus_orifice_min_d=float(_need(val, "silo_minus_orifice_min_d", f"{where}: validity")),
        fill_to_silo_min=float(_need(val, "fill_to_silo_min", f"{where}: validity")),
        fill_to_particle_min=float(_need(val, "fill_to_particle_min", f"{where}: validity")),
        fill_to_orifice_min=float(_need(val, "fill_to_orifice_min", f"{where}: validity")),
        validity_source=str(val["source"]), cone_source=str(cone["source"]),
        cone_confidence=str(_need(cone, "confidence", f"{where}: cone_factor")),
        phi_d_range_deg=(float(phi[0]), float(phi[1])), phi_d_source=str(cone["phi_d_source"]),
        raw=data)


@dataclass(frozen=True)
class DrumReference:
    """Reference dynamic angles against Froude number, with the comparison bands."""

    froude: np.ndarray
    omega_rpm: np.ndarray
    angle_deg: np.ndarray
    angle_err_deg: np.ndarray
    flowing_layer_d: np.ndarray
    regime: tuple[str, ...]
    sources: tuple[str, ...]
    confidences: tuple[str, ...]
    angle_tolerance_deg: float
    collapse_tolerance_deg: float
    setup: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def source(self) -> str:
        """The distinct sources of the rows, joined."""
        return "; ".join(dict.fromkeys(self.sources))

    @property
    def confidence(self) -> str:
        return ", ".join(dict.fromkeys(self.confidences))


DRUM_COLUMNS = ("froude", "omega_rpm", "angle_deg", "angle_err_deg", "flowing_layer_d", "regime",
                "source", "confidence")


def load_drum_reference(csv_path: Path | str | None = None,
                        meta_path: Path | str | None = None) -> DrumReference:
    """Read ``validation/drum_sunday2020.csv`` and its ``.yaml`` companion (bands, set-up)."""
    csv_path = Path(csv_path) if csv_path is not None else validation_dir() / "drum_sunday2020.csv"
    meta_path = Path(meta_path) if meta_path is not None else csv_path.with_suffix(".yaml")
    try:
        with open(csv_path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as e:
        raise ReferenceDataError(f"{csv_path}: cannot read reference file ({e.strerror})") from None
    if not rows:
        raise ReferenceDataError(f"{csv_path}: no rows")
    missing = [c for c in DRUM_COLUMNS if c not in rows[0]]
    if missing:
        raise ReferenceDataError(f"{csv_path}: column(s) {', '.join(missing)} missing")
    for i, r in enumerate(rows):
        if not (r["source"] or "").strip():
            raise ReferenceDataError(f"{csv_path}: row {i + 2}: empty source")
        if r["confidence"] not in CONFIDENCES:
            raise ReferenceDataError(f"{csv_path}: row {i + 2}: confidence {r['confidence']!r} is not one of "
                                     f"{', '.join(CONFIDENCES)}")
    try:
        num = {c: np.array([float(r[c]) for r in rows]) for c in DRUM_COLUMNS[:5]}
    except ValueError as e:
        raise ReferenceDataError(f"{csv_path}: a number does not parse ({e})") from None
    order = np.argsort(num["froude"])
    try:
        meta = yaml.safe_load(meta_path.read_text()) or {}
    except OSError as e:
        raise ReferenceDataError(f"{meta_path}: cannot read reference file ({e.strerror})") from None
    cmp_ = _need(meta, "comparison", str(meta_path))
    return DrumReference(
        froude=num["froude"][order], omega_rpm=num["omega_rpm"][order], angle_deg=num["angle_deg"][order],
        angle_err_deg=num["angle_err_deg"][order], flowing_layer_d=num["flowing_layer_d"][order],
        regime=tuple(rows[i]["regime"] for i in order), sources=tuple(rows[i]["source"] for i in order),
        confidences=tuple(rows[i]["confidence"] for i in order),
        angle_tolerance_deg=float(_need(cmp_, "angle_tolerance_deg", f"{meta_path}: comparison")),
        collapse_tolerance_deg=float(_need(cmp_, "collapse_tolerance_deg", f"{meta_path}: comparison")),
        setup=meta)


# ---------------------------------------------------------------- straight-line fit

@dataclass(frozen=True)
class LinearFit:
    """y = slope x + intercept, weighted least squares."""

    slope: float
    intercept: float
    cov: np.ndarray  # 2x2 covariance of (slope, intercept)
    chi2: float
    dof: int
    scaled: bool  # covariance multiplied by chi2/dof (> 1)

    @property
    def slope_err(self) -> float:
        return float(math.sqrt(self.cov[0, 0]))

    @property
    def intercept_err(self) -> float:
        return float(math.sqrt(self.cov[1, 1]))


def weighted_line_fit(x: Sequence[float], y: Sequence[float], sigma_y: Sequence[float]) -> LinearFit:
    """Weighted straight-line fit with weights 1/sigma^2.

    The covariance is (A^T W A)^-1 from the stated errors; when the scatter is
    larger than they allow (reduced chi^2 > 1) it is scaled up by chi^2/dof, so
    the uncertainty never claims more than the data show.
    """
    x, y, s = (np.asarray(v, dtype=float) for v in (x, y, sigma_y))
    if not (x.shape == y.shape == s.shape) or x.ndim != 1:
        raise ValueError("x, y and sigma_y must be 1-D sequences of the same length")
    if len(x) < 2:
        raise AnalysisError(f"a straight-line fit needs at least 2 points, got {len(x)}")
    if np.any(~np.isfinite(s)) or np.any(s <= 0):
        raise AnalysisError("every point needs a positive finite standard error")
    if np.ptp(x) == 0:
        raise AnalysisError("all points have the same x: no slope can be fitted")
    w = 1.0 / s**2
    a = np.column_stack([x, np.ones_like(x)])
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    slope, intercept = cov @ (a.T @ (w * y))
    chi2 = float(np.sum(w * (y - slope * x - intercept) ** 2))
    dof = len(x) - 2
    scaled = dof > 0 and chi2 / dof > 1.0
    if scaled:
        cov = cov * (chi2 / dof)
    return LinearFit(float(slope), float(intercept), cov, chi2, dof, scaled)


# ---------------------------------------------------------------- Beverloo

@dataclass(frozen=True)
class BeverlooFit:
    """C and k from the straight line W^(2/5) = a D + b.

    a = (C rho_b sqrt(g))^(2/5), b = -k d a. ``c_err`` combines the fit and the
    standard error of the mean bulk density; ``c_err_fit`` is the fit part alone.
    """

    c: float
    c_err: float
    c_err_fit: float
    k: float
    k_err: float
    slope: float  # (kg/s)^(2/5) / m
    intercept: float  # (kg/s)^(2/5)
    line: LinearFit
    bulk_density_kg_m3: float  # mean over the points
    bulk_density_spread_kg_m3: float  # sample standard deviation over the points
    bulk_density_stderr_kg_m3: float  # standard error of that mean
    particle_diameter_m: float
    gravity_m_s2: float
    n_points: int

    def predict(self, orifice_diameter: float | np.ndarray) -> np.ndarray:
        """W [kg/s] of the fitted law at D [m] (0 below D = k d)."""
        free = np.clip(np.asarray(orifice_diameter, dtype=float) - self.k * self.particle_diameter_m, 0, None)
        return self.c * self.bulk_density_kg_m3 * math.sqrt(self.gravity_m_s2) * free**2.5

    def to_dict(self) -> dict[str, Any]:
        d = {k: v for k, v in asdict(self).items() if k != "line"}
        d.update(slope_err=self.line.slope_err, intercept_err=self.line.intercept_err,
                 chi2=self.line.chi2, dof=self.line.dof, covariance_scaled=self.line.scaled)
        return d


def w25(rate: np.ndarray, rate_err: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """W^(2/5) and its standard error 0.4 W^(-3/5) sigma_W."""
    rate, rate_err = np.asarray(rate, dtype=float), np.asarray(rate_err, dtype=float)
    if np.any(rate <= 0):
        raise AnalysisError("every flow rate must be positive for the W^(2/5) fit")
    return rate**0.4, 0.4 * rate**-0.6 * rate_err


def fit_beverloo(orifice_diameter: Sequence[float], rate: Sequence[float], rate_err: Sequence[float],
                 particle_diameter: float, bulk_density: Sequence[float] | float,
                 gravity: float = physics.STANDARD_GRAVITY) -> BeverlooFit:
    """Fit C and k of Beverloo's law to measured rates.

    D [m], W and sigma_W [kg/s], d [m], rho_b [kg/m^3] (one per point, averaged;
    its standard error of the mean enters sigma_C), g [m/s^2].
    C = a^(5/2) / (rho_b sqrt g) and k = -b / (a d), with errors from the 2x2
    covariance of (a, b) by linear propagation.
    """
    d_arr = np.asarray(orifice_diameter, dtype=float)
    y, sy = w25(np.asarray(rate, dtype=float), np.asarray(rate_err, dtype=float))
    line = weighted_line_fit(d_arr, y, sy)
    a, b = line.slope, line.intercept
    if a <= 0:
        raise AnalysisError(f"W^(2/5) does not grow with D (slope {a:.3g}): no Beverloo fit")
    rho = np.atleast_1d(np.asarray(bulk_density, dtype=float))
    if np.any(rho <= 0):
        raise AnalysisError("bulk densities must be positive")
    rho_mean = float(rho.mean())
    rho_sd = float(rho.std(ddof=1)) if len(rho) > 1 else 0.0
    rho_se = rho_sd / math.sqrt(len(rho)) if len(rho) > 1 else 0.0
    sg = math.sqrt(gravity)
    c = a**2.5 / (rho_mean * sg)
    c_err_fit = c * 2.5 * line.slope_err / a
    c_err = c * math.hypot(2.5 * line.slope_err / a, rho_se / rho_mean)
    k = -b / (a * particle_diameter)
    jac = np.array([b / (a**2 * particle_diameter), -1.0 / (a * particle_diameter)])  # dk/da, dk/db
    k_err = float(math.sqrt(jac @ line.cov @ jac))
    return BeverlooFit(c=c, c_err=c_err, c_err_fit=c_err_fit, k=k, k_err=k_err, slope=a, intercept=b,
                       line=line, bulk_density_kg_m3=rho_mean, bulk_density_spread_kg_m3=rho_sd,
                       bulk_density_stderr_kg_m3=rho_se, particle_diameter_m=particle_diameter,
                       gravity_m_s2=gravity, n_points=len(d_arr))


@dataclass(frozen=True)
class BeverlooPoint:
    """One measured rate against Beverloo at the reference C, k."""

    orifice_diameter_m: float
    d_over_particle: float
    rate_kg_s: float
    rate_err_kg_s: float
    bulk_density_kg_m3: float
    predicted_kg_s: float
    ratio: float  # measured / predicted
    ratio_err: float
    passed: bool
    tolerance: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def compare_beverloo(orifice_diameter: Sequence[float], rate: Sequence[float], rate_err: Sequence[float],
                     particle_diameter: float, bulk_density: Sequence[float], *, c: float = 0.58,
                     k: float = 1.5, tolerance: float = 0.10,
                     gravity: float = physics.STANDARD_GRAVITY) -> list[BeverlooPoint]:
    """Each point's W [kg/s] against C rho_b sqrt(g) (D - k d)^(5/2) with its own rho_b.

    Passes when |W / W_B - 1| <= tolerance. A point with D <= k d (no predicted
    flow) fails with an infinite ratio.
    """
    out = []
    for dd, w, e, rho in zip(orifice_diameter, rate, rate_err, bulk_density, strict=True):
        pred = physics.beverloo_rate(float(rho), float(dd), particle_diameter, c=c, k=k, gravity=gravity)
        ratio = float(w) / pred if pred > 0 else math.inf
        ratio_err = float(e) / pred if pred > 0 else math.inf
        out.append(BeverlooPoint(float(dd), float(dd) / particle_diameter, float(w), float(e), float(rho),
                                 pred, ratio, ratio_err, bool(abs(ratio - 1.0) <= tolerance), tolerance))
    return out


@dataclass(frozen=True)
class ValidityCheck:
    """Whether a flat-bottomed silo is inside the Beverloo screening limits."""

    silo_to_orifice: float
    silo_minus_orifice_d: float
    fill_to_silo: float
    fill_to_particle: float
    fill_to_orifice: float
    ok: bool
    problems: tuple[str, ...]


def beverloo_validity(silo_diameter: float, orifice_diameter: float, particle_diameter: float,
                      fill_height: float, ref: BeverlooReference) -> ValidityCheck:
    """Check silo diameter > 2.5 D and > D + 30 d, and h > 1.2 Ds or (h/d > 20 and h/D > 2); SI lengths."""
    ds, dd, d, h = silo_diameter, orifice_diameter, particle_diameter, fill_height
    p = []
    if not ds / dd > ref.silo_to_orifice_min:
        p.append(f"silo diameter {ds * 1e3:.4g} mm is not above {ref.silo_to_orifice_min:g} D = "
                 f"{ref.silo_to_orifice_min * dd * 1e3:.4g} mm")
    if not (ds - dd) / d > ref.silo_minus_orifice_min_d:
        p.append(f"silo diameter - D = {(ds - dd) / d:.1f} d is not above {ref.silo_minus_orifice_min_d:g} d")
    tall = h / ds > ref.fill_to_silo_min
    deep = h / d > ref.fill_to_particle_min and h / dd > ref.fill_to_orifice_min
    if not (tall or deep):
        p.append(f"fill height {h * 1e3:.4g} mm: h/Ds = {h / ds:.2f}, h/d = {h / d:.1f}, h/D = {h / dd:.2f} "
                 f"(need h/Ds > {ref.fill_to_silo_min:g}, or h/d > {ref.fill_to_particle_min:g} and "
                 f"h/D > {ref.fill_to_orifice_min:g})")
    return ValidityCheck(ds / dd, (ds - dd) / d, h / ds, h / d, h / dd, not p, tuple(p))


# ---------------------------------------------------------------- cone

@dataclass(frozen=True)
class ConeComparison:
    """W_cone / W_flat measured, against the Rose & Tanaka factor over a phi_d band."""

    half_angle_deg: float
    ratio: float
    ratio_err: float
    factor_low: float
    factor_high: float
    tolerance: float
    passed: bool

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def compare_cone(rate_cone: float, rate_cone_err: float, rate_flat: float, rate_flat_err: float,
                 half_angle_deg: float, phi_d_range_deg: tuple[float, float],
                 tolerance: float = 0.10) -> ConeComparison:
    """Measured W_cone / W_flat [-] at the same D against F = (tan alpha tan phi_d)^-0.35.

    F is evaluated over ``phi_d_range_deg``; the comparison passes when the
    ratio lies within [F_low (1 - tol), F_high (1 + tol)].
    """
    if rate_flat <= 0:
        raise AnalysisError("the flat-bottomed rate must be positive")
    ratio = rate_cone / rate_flat
    ratio_err = ratio * math.hypot(rate_cone_err / rate_cone if rate_cone else 0.0, rate_flat_err / rate_flat)
    fs = [physics.cone_factor(half_angle_deg, phi) for phi in np.linspace(*phi_d_range_deg, 41)]
    lo, hi = min(fs), max(fs)
    return ConeComparison(half_angle_deg, ratio, ratio_err, lo, hi, tolerance,
                          bool(lo * (1 - tolerance) <= ratio <= hi * (1 + tolerance)))


# ---------------------------------------------------------------- drum

def reference_angle_at(froude: float, ref_froude: Sequence[float], ref_angle: Sequence[float],
                       ref_err: Sequence[float] | None = None) -> tuple[float, float | None]:
    """Reference angle [deg] (and error) at Fr, linear in log10(Fr); no extrapolation."""
    fr = np.asarray(ref_froude, dtype=float)
    order = np.argsort(fr)
    fr, ang = fr[order], np.asarray(ref_angle, dtype=float)[order]
    if not froude > 0:
        raise AnalysisError(f"Froude number must be positive, got {froude}")
    lf = math.log10(froude)
    lfr = np.log10(fr)
    tol = 1e-9
    if lf < lfr[0] - tol or lf > lfr[-1] + tol:
        raise AnalysisError(f"Fr = {froude:.3g} is outside the reference range "
                            f"{fr[0]:.3g}-{fr[-1]:.3g} (no extrapolation)")
    lf = min(max(lf, lfr[0]), lfr[-1])
    angle = float(np.interp(lf, lfr, ang))
    if ref_err is None:
        return angle, None
    err = float(np.interp(lf, lfr, np.asarray(ref_err, dtype=float)[order]))
    return angle, err


@dataclass(frozen=True)
class DrumPoint:
    """One drum run against the reference at its Froude number."""

    froude: float
    gravity_g: float  # multiples of standard gravity
    angle_deg: float
    angle_err_deg: float | None
    reference_deg: float | None
    reference_err_deg: float | None
    diff_deg: float | None
    tolerance_deg: float
    passed: bool | None  # None: outside the reference range
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def compare_drum(froude: Sequence[float], angle_deg: Sequence[float], angle_err_deg: Sequence[float | None],
                 gravity_g: Sequence[float], ref: DrumReference,
                 tolerance_deg: float | None = None) -> list[DrumPoint]:
    """Each run's angle [deg] against the reference at the same Fr; |diff| <= tolerance passes."""
    tol = ref.angle_tolerance_deg if tolerance_deg is None else tolerance_deg
    out = []
    for fr, a, e, g in zip(froude, angle_deg, angle_err_deg, gravity_g, strict=True):
        try:
            ra, re = reference_angle_at(float(fr), ref.froude, ref.angle_deg, ref.angle_err_deg)
        except AnalysisError as err:
            out.append(DrumPoint(float(fr), float(g), float(a), e, None, None, None, tol, None, str(err)))
            continue
        diff = float(a) - ra
        out.append(DrumPoint(float(fr), float(g), float(a), e, ra, re, diff, tol, bool(abs(diff) <= tol)))
    return out


@dataclass(frozen=True)
class CollapseGroup:
    """Angles at one Froude number and several gravity levels."""

    froude: float
    gravity_g: tuple[float, ...]
    angle_deg: tuple[float, ...]
    spread_deg: float  # max - min
    tolerance_deg: float
    passed: bool

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def gravity_collapse(froude: Sequence[float], gravity_g: Sequence[float], angle_deg: Sequence[float],
                     tolerance_deg: float = 1.0, rel_tol: float = 1e-3) -> list[CollapseGroup]:
    """Group runs by Fr (equal within ``rel_tol``); for each Fr run at >= 2 gravity levels,
    the spread max - min of the angle [deg] must be <= ``tolerance_deg``."""
    fr, g, a = (np.asarray(v, dtype=float) for v in (froude, gravity_g, angle_deg))
    if not (fr.shape == g.shape == a.shape):
        raise ValueError("froude, gravity_g and angle_deg must have the same length")
    groups: list[list[int]] = []
    for i in np.argsort(fr, kind="stable"):
        if groups and abs(fr[i] - fr[groups[-1][0]]) <= rel_tol * fr[groups[-1][0]]:
            groups[-1].append(int(i))
        else:
            groups.append([int(i)])
    out = []
    for idx in groups:
        if len({round(float(g[i]), 9) for i in idx}) < 2:
            continue
        idx = sorted(idx, key=lambda i: g[i])
        spread = float(a[idx].max() - a[idx].min())
        out.append(CollapseGroup(float(fr[idx[0]]), tuple(float(g[i]) for i in idx),
                                 tuple(float(a[i]) for i in idx), spread, tolerance_deg,
                                 bool(spread <= tolerance_deg)))
    return out
