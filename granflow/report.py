"""Validation report: run directories -> one self-contained HTML page and a Markdown summary.

``granflow report SWEEP_DIR_OR_RUN_DIRS... -o OUT`` reads each complete run's
``manifest.json``, ``results.json`` and ``scene.yaml`` (nothing is typed in),
compares them with the reference data in ``validation/`` through
:mod:`granflow.validation`, and writes ``OUT/report.html`` (figures embedded as
base64 PNG, drawn with matplotlib's Agg canvas) and ``OUT/report.md``.

An input is a sweep directory (``<out>/sweeps/<name>-<hash>/`` with
``points.json``), a sweep file (``.yaml``, located under ``--runs``), or a run
directory. Hopper runs give the Beverloo study (flat bottoms) and the cone
comparison (conical bottoms); tumbler runs give the angle against Froude
number, the collapse across gravity levels and the angle time series.
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from . import __version__, physics, rundir
from . import validation as val
from .errors import GranflowError, RunDirError

REPORT_HTML = "report.html"
REPORT_MD = "report.md"


class ReportError(GranflowError):
    """The report's inputs are missing, not runs, or cannot be combined."""


# ---------------------------------------------------------------- reading run directories

@dataclass
class RunRecord:
    """One complete run directory, as the report sees it."""

    run_dir: Path
    manifest: dict[str, Any]
    results: dict[str, Any]
    scene: dict[str, Any]
    study: str
    overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def kind(self) -> str:
        return str(self.manifest.get("kind") or self.results.get("kind"))

    @property
    def label(self) -> str:
        return f"{self.manifest.get('name', '?')} ({self.manifest.get('scene_id', self.run_dir.name)})"

    @property
    def gravity_g(self) -> float:
        """Gravity as a multiple of standard gravity."""
        return float(self.scene.get("gravity", 1.0))


@dataclass
class Inputs:
    """The records found, grouped by study, plus what was left out and why."""

    studies: dict[str, list[RunRecord]]
    sources: dict[str, str]
    skipped: dict[str, list[str]]


def read_run(run_dir: Path, study: str, overrides: dict[str, Any] | None = None) -> RunRecord:
    """Load one complete, intact run directory; RunDirError naming the problem otherwise."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: no such run directory")
    problems = rundir.verify(run_dir)
    if problems:
        raise RunDirError("; ".join(problems) + ": not a complete, intact run, so it cannot be reported")
    manifest = rundir.read_manifest(run_dir) or {}
    try:
        results = json.loads((run_dir / rundir.RESULTS).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise RunDirError(f"{run_dir}: {rundir.RESULTS} is unreadable ({e})") from None
    try:
        scene = yaml.safe_load((run_dir / "scene.yaml").read_text())
    except (OSError, yaml.YAMLError) as e:
        raise RunDirError(f"{run_dir}: scene.yaml is unreadable ({e})") from None
    if not isinstance(results, dict) or not isinstance(scene, dict):
        raise RunDirError(f"{run_dir}: results.json or scene.yaml is not a mapping")
    kind = manifest.get("kind") or results.get("kind")
    if kind not in ("hopper", "tumbler"):
        raise RunDirError(f"{run_dir}: unknown run kind {kind!r}")
    return RunRecord(run_dir, manifest, results, scene, study, dict(overrides or {}))


def _sweep_runs(sweep_dir: Path) -> tuple[str, list[tuple[Path, dict[str, Any], str]]]:
    """(sweep name, [(run dir, overrides, point tag)]) from a sweep directory's points.json."""
    try:
        index = json.loads((sweep_dir / "points.json").read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ReportError(f"{sweep_dir}: points.json is unreadable ({e})") from None
    out_root = sweep_dir.parent.parent  # <out>/sweeps/<name>-<hash>
    runs = []
    for tag, p in sorted(index.get("points", {}).items()):
        recorded = Path(p["run_dir"])
        rd = recorded if recorded.is_absolute() and recorded.is_dir() else out_root / recorded.name
        runs.append((rd, p.get("overrides") or {}, tag))
    return str(index.get("sweep", sweep_dir.name)), runs


def _sweep_file_dir(path: Path, runs_root: Path) -> Path:
    from .sweep import build_sweep, load_sweep

    sweep = build_sweep(load_sweep(path), runs_root)
    if not (sweep.dir / "points.json").exists():
        raise ReportError(f"{path}: its sweep directory {sweep.dir} does not exist under {runs_root}; "
                          f"run 'granflow sweep {path} --out {runs_root}' first")
    return sweep.dir


def collect(paths: Sequence[Path | str], *, runs_root: Path | str = "runs",
            allow_incomplete: bool = False) -> Inputs:
    """Find the runs behind each input path.

    A sweep with incomplete points raises RunDirError listing them, unless
    ``allow_incomplete``: then they are left out and named in the report (as is
    a sweep file whose sweep was never run).
    """
    if not paths:
        raise ReportError("no inputs: give sweep directories, sweep files or run directories")
    studies: dict[str, list[RunRecord]] = {}
    sources: dict[str, str] = {}
    skipped: dict[str, list[str]] = {}
    seen: set[Path] = set()
    for raw in paths:
        path = Path(raw)
        if path.is_file() and path.suffix in (".yaml", ".yml"):
            try:
                path = _sweep_file_dir(path, Path(runs_root))
            except ReportError as e:
                if not allow_incomplete:
                    raise
                skipped.setdefault(path.stem, []).append(str(e))
                continue
        if not path.exists():
            raise ReportError(f"{path}: no such sweep or run directory")
        if (path / "points.json").is_file():
            name, runs = _sweep_runs(path)
            sources[name] = str(path)
            bad = []
            for rd, overrides, tag in runs:
                try:
                    rec = read_run(rd, name, overrides)
                except RunDirError as e:
                    bad.append(f"point {tag}: {e}")
                    continue
                if rd.resolve() not in seen:
                    seen.add(rd.resolve())
                    studies.setdefault(name, []).append(rec)
            if bad and not allow_incomplete:
                raise RunDirError(f"{path}: {len(bad)} of {len(runs)} points are not complete runs "
                                  f"({bad[0]}); finish the sweep or pass --allow-incomplete")
            if bad:
                skipped[name] = bad
            if not studies.get(name) and not allow_incomplete:
                raise RunDirError(f"{path}: no point of this sweep is a complete run")
        elif path.is_dir() and ((path / rundir.MANIFEST).exists() or (path / rundir.SCENE_JSON).exists()
                                or (path / rundir.FAILED).exists()):
            rec = read_run(path, "")
            rec.study = f"{rec.kind}-runs"
            sources.setdefault(rec.study, "run directories given on the command line")
            if path.resolve() not in seen:
                seen.add(path.resolve())
                studies.setdefault(rec.study, []).append(rec)
        else:
            raise ReportError(f"{path}: neither a sweep directory (points.json) nor a run directory "
                              f"({rundir.MANIFEST})")
    if not studies:
        raise ReportError("none of the inputs holds a complete run"
                          + (f" ({next(iter(skipped.values()))[0]})" if skipped else ""))
    return Inputs(studies, sources, skipped)


# ---------------------------------------------------------------- report model

@dataclass
class Figure:
    title: str
    caption: str
    png_base64: str


@dataclass
class Table:
    title: str
    columns: list[str]
    rows: list[list[str]]
    note: str = ""


@dataclass
class Check:
    """One comparison against a target: status is 'pass', 'fail' or 'n/a'."""

    name: str
    target: str
    value: str
    status: str
    source: str
    confidence: str


@dataclass
class Study:
    name: str
    kind: str
    source: str
    engines: list[str]
    runs: list[dict[str, str]]
    scene_yaml: str
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        return {s: sum(c.status == s for c in self.checks) for s in ("pass", "fail", "n/a")}


@dataclass
class Report:
    title: str
    generated: str
    granflow_version: str
    studies: list[Study]
    skipped: dict[str, list[str]]
    references: list[dict[str, str]]

    @property
    def counts(self) -> dict[str, int]:
        out = {"pass": 0, "fail": 0, "n/a": 0}
        for s in self.studies:
            for k, v in s.counts.items():
                out[k] += v
        return out


def _status(passed: bool | None) -> str:
    return "n/a" if passed is None else ("pass" if passed else "fail")


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return format(x, spec)


def _pm(x: Any, e: Any, spec: str = ".3g") -> str:
    if x is None:
        return "n/a"
    return f"{_fmt(x, spec)} ± {_fmt(e, spec)}" if e is not None else _fmt(x, spec)


# ---------------------------------------------------------------- figures

def _figure(width: float = 6.4, height: float = 4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    return base64.b64encode(buf.getvalue()).decode("ascii")


# ---------------------------------------------------------------- common study parts

def _study_shell(name: str, kind: str, source: str, recs: list[RunRecord]) -> Study:
    engines = sorted({f"{r.manifest.get('engine', '?')}: {r.manifest.get('engine_version', '?')}" for r in recs})
    runs = []
    for r in recs:
        m = r.manifest
        runs.append({
            "run": r.label, "run_dir": str(r.run_dir),
            "overrides": ", ".join(f"{k} = {v}" for k, v in r.overrides.items()) or "(base)",
            "engine": f"{m.get('engine', '?')} (np {m.get('np', '?')})",
            "wall_time": _fmt(m.get("wall_time_s"), ".1f") + " s",
            "steps": str(m.get("steps", "?")),
            "granflow": str(m.get("granflow_version", "?")),
        })
    scene_yaml = yaml.safe_dump(recs[0].scene, sort_keys=False) if recs else ""
    return Study(name=name, kind=kind, source=source, engines=engines, runs=runs, scene_yaml=scene_yaml)


def _geo(r: RunRecord) -> dict[str, Any]:
    return r.scene.get("geometry") or {}


# ---------------------------------------------------------------- hopper

def hopper_study(name: str, source: str, recs: list[RunRecord], ref: val.BeverlooReference,
                 flat_pool: list[RunRecord]) -> Study:
    """Beverloo comparison, fit of W^(2/5) against D, cone factor; from hopper runs."""
    st = _study_shell(name, "hopper", source, recs)
    c_ref, k_ref = ref.c.value, ref.k.value
    src_ck = f"C: {ref.c.source}; k: {ref.k.source}"
    flat = [r for r in recs if _geo(r).get("bottom", "flat") == "flat"]
    cone = [r for r in recs if _geo(r).get("bottom") == "conical"]
    rows, pts = [], []
    for r in sorted(flat, key=lambda r: r.results.get("orifice_diameter_m", 0)):
        res, geo = r.results, _geo(r)
        if res.get("mass_rate_kg_s") is None or not res.get("bulk_density_kg_m3"):
            st.notes.append(f"{r.label}: no steady flow rate or bulk density in results.json; left out")
            continue
        d, dd = float(res["particle_diameter_m"]), float(res["orifice_diameter_m"])
        g = r.gravity_g * physics.STANDARD_GRAVITY
        cmp_ = val.compare_beverloo([dd], [res["mass_rate_kg_s"]], [res.get("mass_rate_stderr_kg_s") or 0.0], d,
                                    [res["bulk_density_kg_m3"]], c=c_ref, k=k_ref, tolerance=ref.tolerance,
                                    gravity=g)[0]
        vchk = val.beverloo_validity(float(geo["silo_diameter"]), dd, d,
                                     float(geo.get("fill_height") or float("nan")), ref)
        pts.append((r, cmp_, g))
        rows.append([r.label, _fmt(dd * 1e3, ".3g"), _fmt(dd / d, ".3g"),
                     _pm(res["mass_rate_kg_s"] * 1e3, (res.get("mass_rate_stderr_kg_s") or 0) * 1e3),
                     _fmt(res["bulk_density_kg_m3"], ".0f"), _fmt(res.get("packing_fraction"), ".3f"),
                     _fmt(cmp_.predicted_kg_s * 1e3, ".4g"), _pm(cmp_.ratio, cmp_.ratio_err),
                     _status(cmp_.passed).upper(), "ok" if vchk.ok else "; ".join(vchk.problems)])
        st.checks.append(Check(f"W / W_Beverloo at D = {dd * 1e3:.3g} mm ({r.label})",
                               f"abs(ratio - 1) <= {ref.tolerance:.0%} (C = {c_ref}, k = {k_ref}, measured rho_b)",
                               _pm(cmp_.ratio, cmp_.ratio_err), _status(cmp_.passed), src_ck,
                               f"{ref.c.confidence}; band: assumed"))
        if not vchk.ok:
            st.notes.append(f"{r.label}: outside the Beverloo validity limits ({'; '.join(vchk.problems)}): "
                            "its comparison is indicative only")
    if rows:
        st.tables.append(Table("Flat-bottomed discharge against Beverloo",
                               ["run", "D [mm]", "D/d", "W [g/s]", "rho_b [kg/m^3]", "packing", "W_B [g/s]",
                                "W / W_B", "within band", "validity limits"], rows,
                               f"W_B = C rho_b sqrt(g) (D - k d)^(5/2) with C = {c_ref}, k = {k_ref} and each "
                               f"run's own measured bulk density; band ±{ref.tolerance:.0%}."))
    fit = _beverloo_fit(st, pts, ref)
    if pts:
        st.figures.append(_fig_rate(pts, fit, c_ref, k_ref))
    if fit is not None:
        st.figures.append(_fig_w25(pts, fit))
    series = _fig_massflow(recs)
    if series is not None:
        st.figures.append(series)
    if cone:
        _cone_part(st, cone, flat_pool, ref)
    return st


def _beverloo_fit(st: Study, pts: list, ref: val.BeverlooReference) -> val.BeverlooFit | None:
    if not pts:
        return None
    ds = {round(p[1].orifice_diameter_m / (p[0].results["particle_diameter_m"]), 6) for p in pts}
    dpart = {round(p[0].results["particle_diameter_m"], 12) for p in pts}
    grav = {round(p[2], 9) for p in pts}
    if len(dpart) > 1 or len(grav) > 1:
        st.notes.append("runs differ in particle diameter or gravity: no single Beverloo fit")
        return None
    if len(ds) < 2:
        st.notes.append(f"Beverloo fit of W^(2/5) against D needs at least 2 orifice diameters "
                        f"({len(ds)} given): not fitted")
        st.checks.append(Check("fitted C and k", "needs >= 2 orifice diameters", "not fitted", "n/a",
                               "", ""))
        return None
    d = pts[0][0].results["particle_diameter_m"]
    if any(not p[1].rate_err_kg_s for p in pts):
        st.notes.append("a run has no flow-rate standard error: the weighted Beverloo fit is not done")
        return None
    try:
        fit = val.fit_beverloo([p[1].orifice_diameter_m for p in pts], [p[1].rate_kg_s for p in pts],
                               [p[1].rate_err_kg_s for p in pts], d,
                               [p[1].bulk_density_kg_m3 for p in pts], gravity=pts[0][2])
    except GranflowError as e:
        st.notes.append(f"Beverloo fit failed: {e}")
        return None
    st.tables.append(Table("Beverloo fit of W^(2/5) against D", ["quantity", "value", "reference"], [
        ["C", _pm(fit.c, fit.c_err), f"{ref.c.value} (range {ref.c.range[0]}-{ref.c.range[1]}; {ref.c.confidence})"],
        ["k", _pm(fit.k, fit.k_err), f"{ref.k.value} (range {ref.k.range[0]}-{ref.k.range[1]}; {ref.k.confidence})"],
        ["slope (C rho_b sqrt g)^(2/5)", _pm(fit.slope, fit.line.slope_err), ""],
        ["intercept -k d (C rho_b sqrt g)^(2/5)", _pm(fit.intercept, fit.line.intercept_err), ""],
        ["rho_b mean ± spread (sd)", f"{fit.bulk_density_kg_m3:.0f} ± {fit.bulk_density_spread_kg_m3:.0f} kg/m^3",
         "measured in each settled bed"],
        ["chi^2 / dof", f"{fit.line.chi2:.3g} / {fit.line.dof}" + (" (errors scaled up)" if fit.line.scaled else ""),
         ""],
        ["points", str(fit.n_points), ""],
    ], "Weighted fit with sigma(W^(2/5)) = 0.4 W^(-3/5) sigma_W; C's error includes the standard error of the "
       f"mean bulk density ({fit.c_err_fit:.2g} from the fit alone)."))
    if fit.line.dof == 0:
        st.notes.append("the Beverloo fit has 2 points: the line passes through both, so C's and k's errors "
                        "come from the rates' standard errors alone; use 3 or more orifices")
    for q, v, e, r in (("C", fit.c, fit.c_err, ref.c), ("k", fit.k, fit.k_err, ref.k)):
        if r.target is not None:
            st.checks.append(Check(f"fitted {q} within the study target", f"{r.target[0]} to {r.target[1]}",
                                   _pm(v, e), _status(r.target[0] <= v <= r.target[1]), r.target_source,
                                   "assumed"))
        else:
            st.checks.append(Check(f"fitted {q} in the quoted range", f"{r.range[0]} to {r.range[1]}", _pm(v, e),
                                   _status(r.range[0] <= v <= r.range[1]), r.source, r.confidence))
    return fit


def _fig_rate(pts: list, fit: val.BeverlooFit | None, c: float, k: float) -> Figure:
    fig = _figure()
    ax = fig.add_subplot(111)
    dd = np.array([p[1].orifice_diameter_m for p in pts])
    w = np.array([p[1].rate_kg_s for p in pts])
    e = np.array([p[1].rate_err_kg_s for p in pts])
    d = pts[0][0].results["particle_diameter_m"]
    rho = float(np.mean([p[1].bulk_density_kg_m3 for p in pts]))
    g = pts[0][2]
    x = np.linspace(max(k * d, 0.5 * dd.min()), 1.1 * dd.max(), 200)
    ax.plot(x * 1e3, [physics.beverloo_rate(rho, xi, d, c=c, k=k, gravity=g) * 1e3 for xi in x], "k--",
            label=f"Beverloo C = {c}, k = {k} (mean rho_b {rho:.0f})")
    if fit is not None:
        ax.plot(x * 1e3, fit.predict(x) * 1e3, "C1-", label=f"fit C = {fit.c:.3f}, k = {fit.k:.2f}")
    ax.errorbar(dd * 1e3, w * 1e3, yerr=e * 1e3, fmt="o", color="C0", capsize=3, label="granflow runs")
    ax.set_xlabel("orifice diameter D [mm]")
    ax.set_ylabel("mass flow rate W [g/s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return Figure("Flow rate against orifice diameter",
                  f"Measured steady discharge rates (points, ±1 standard error) against Beverloo at the "
                  f"reference C, k with the mean measured bulk density; d = {d * 1e3:.3g} mm.", _png(fig))


def _fig_w25(pts: list, fit: val.BeverlooFit) -> Figure:
    fig = _figure()
    ax = fig.add_subplot(111)
    dd = np.array([p[1].orifice_diameter_m for p in pts])
    y, sy = val.w25(np.array([p[1].rate_kg_s for p in pts]), np.array([p[1].rate_err_kg_s for p in pts]))
    x = np.linspace(min(0.0, -fit.intercept / fit.slope), 1.1 * dd.max(), 50)
    ax.plot(x * 1e3, fit.slope * x + fit.intercept, "C1-", label=f"fit: k d = {fit.k * fit.particle_diameter_m * 1e3:.2f} mm")
    ax.errorbar(dd * 1e3, y, yerr=sy, fmt="o", color="C0", capsize=3, label="granflow runs")
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel("orifice diameter D [mm]")
    ax.set_ylabel("W^(2/5) [(kg/s)^(2/5)]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return Figure("W^(2/5) against D with the weighted fit",
                  "The intercept on the D axis is k d; the slope is (C rho_b sqrt g)^(2/5).", _png(fig))


def _fig_massflow(recs: list[RunRecord]) -> Figure | None:
    """Discharged mass against time per run (massflow.txt), the steady window drawn thick."""
    from .flowrate import read_massflow

    fig = _figure()
    ax = fig.add_subplot(111)
    drawn = 0
    for i, r in enumerate(recs):
        path = r.run_dir / "massflow.txt"
        if not path.exists():
            continue
        try:
            tab = read_massflow(path)
        except GranflowError:
            continue
        if tab.mass is None:
            continue
        t, m = np.asarray(tab.time), np.asarray(tab.mass) * 1e3
        ax.plot(t, m, "-", color=f"C{i % 10}", lw=1,
                label=f"D = {r.results.get('orifice_diameter_m', float('nan')) * 1e3:.3g} mm, "
                      f"{_geo(r).get('bottom', 'flat')}")
        win = r.results.get("window_s")
        if win:
            sel = (t >= win[0]) & (t <= win[1])
            ax.plot(t[sel], m[sel], "-", color=f"C{i % 10}", lw=4, alpha=0.5)
        drawn += 1
    if not drawn:
        return None
    ax.set_xlabel("time since the orifice opened [s]")
    ax.set_ylabel("discharged mass [g]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return Figure("Discharged mass against time",
                  "Cumulative mass through the outlet per run (massflow.txt); the thick part is the steady "
                  "window the rate was fitted over.", _png(fig))


def _cone_part(st: Study, cone: list[RunRecord], flat_pool: list[RunRecord], ref: val.BeverlooReference) -> None:
    rows = []
    for r in cone:
        res, geo = r.results, _geo(r)
        if res.get("mass_rate_kg_s") is None:
            st.notes.append(f"{r.label}: no steady flow rate; left out of the cone comparison")
            continue
        dd, d = float(res["orifice_diameter_m"]), float(res["particle_diameter_m"])
        alpha = float(geo["cone_half_angle"])
        match = [f for f in flat_pool if f.results.get("mass_rate_kg_s")
                 and _geo(f).get("bottom", "flat") == "flat"
                 and math.isclose(f.results["orifice_diameter_m"], dd, rel_tol=1e-6)
                 and math.isclose(f.results["particle_diameter_m"], d, rel_tol=1e-6)
                 and math.isclose(f.gravity_g, r.gravity_g, rel_tol=1e-9)
                 and f.scene.get("material") == r.scene.get("material")]  # not another study's beads
        if match:
            f = match[0]
            w_flat, e_flat = f.results["mass_rate_kg_s"], f.results.get("mass_rate_stderr_kg_s") or 0.0
            basis = f"measured flat run {f.label}"
        else:
            w_flat = physics.beverloo_rate(res["bulk_density_kg_m3"], dd, d, c=ref.c.value, k=ref.k.value,
                                           gravity=r.gravity_g * physics.STANDARD_GRAVITY)
            e_flat = 0.0
            basis = "Beverloo at the reference C, k (no flat run at this D)"
        cc = val.compare_cone(res["mass_rate_kg_s"], res.get("mass_rate_stderr_kg_s") or 0.0, w_flat, e_flat,
                              alpha, ref.phi_d_range_deg, ref.tolerance)
        rows.append([r.label, _fmt(alpha, ".3g"), _fmt(dd * 1e3, ".3g"),
                     _pm(res["mass_rate_kg_s"] * 1e3, (res.get("mass_rate_stderr_kg_s") or 0) * 1e3),
                     _fmt(w_flat * 1e3, ".4g"), basis, _pm(cc.ratio, cc.ratio_err),
                     f"{cc.factor_low:.3f}-{cc.factor_high:.3f}", _status(cc.passed).upper()])
        st.checks.append(Check(f"cone factor at alpha = {alpha:g} deg ({r.label})",
                               f"W_cone / W_flat in [{cc.factor_low:.3f}, {cc.factor_high:.3f}] ±{ref.tolerance:.0%} "
                               f"(phi_d {ref.phi_d_range_deg[0]:g}-{ref.phi_d_range_deg[1]:g} deg)",
                               _pm(cc.ratio, cc.ratio_err), _status(cc.passed),
                               f"{ref.cone_source}; phi_d: {ref.phi_d_source}",
                               f"{ref.cone_confidence}; phi_d assumed"))
    if rows:
        st.tables.append(Table("Conical hopper against the flat-bottomed rate",
                               ["run", "alpha [deg]", "D [mm]", "W_cone [g/s]", "W_flat [g/s]", "flat rate from",
                                "W_cone / W_flat", "F band", "within band"], rows,
                               "F = (tan(alpha) tan(phi_d))^(-0.35) (Rose & Tanaka, as given by Nedderman) over "
                               "the phi_d range of validation/beverloo.yaml."))


# ---------------------------------------------------------------- tumbler

def tumbler_study(name: str, source: str, recs: list[RunRecord], ref: val.DrumReference) -> Study:
    """Angle against Froude number, collapse across g, and the per-frame angle series."""
    st = _study_shell(name, "tumbler", source, recs)
    usable = []
    for r in recs:
        if r.results.get("angle_deg") is None or r.results.get("froude") is None:
            st.notes.append(f"{r.label}: no angle or Froude number in results.json; left out")
            continue
        usable.append(r)
    usable.sort(key=lambda r: (r.results["froude"], r.gravity_g))
    diam = [_diameter(r) for r in usable]
    pts = val.compare_drum([r.results["froude"] for r in usable], [r.results["angle_deg"] for r in usable],
                           [r.results.get("angle_stderr_deg") for r in usable], [r.gravity_g for r in usable], ref)
    rows = []
    for r, p, d in zip(usable, pts, diam):
        layer_ref = None
        if p.reference_deg is not None:
            layer_ref = val.reference_angle_at(p.froude, ref.froude, ref.flowing_layer_d)[0]
        rows.append([r.label, _fmt(p.froude, ".3g"), _fmt(p.gravity_g, ".3g"), _fmt(d * 1e3 if d else None, ".3g"),
                     _ends(r),
                     _pm(p.angle_deg, p.angle_err_deg, ".3g"), _pm(p.reference_deg, p.reference_err_deg, ".3g"),
                     _fmt(p.diff_deg, "+.2f"), _status(p.passed).upper(), str(r.results.get("regime") or "n/a"),
                     f"{_fmt(r.results.get('flowing_layer_d'), '.3g')} / {_fmt(layer_ref, '.3g')}"])
        st.checks.append(Check(f"angle at Fr = {p.froude:.3g}, {p.gravity_g:g} g ({r.label})",
                               f"abs(angle - reference) <= {p.tolerance_deg:g} deg"
                               + (f" (reference {p.reference_deg:.2f} deg)" if p.reference_deg is not None else ""),
                               f"{p.angle_deg:.2f} deg" + (f" ({p.diff_deg:+.2f})" if p.diff_deg is not None else ""),
                               _status(p.passed), ref.source, ref.confidence + "; band assumed"))
        if p.note:
            st.notes.append(f"{r.label}: {p.note}")
    if rows:
        st.tables.append(Table("Dynamic angle of repose against the reference",
                               ["run", "Fr", "g [g0]", "d [mm]", "ends (rolling model)", "angle [deg]", "reference [deg]", "diff [deg]",
                                "within band", "regime", "flowing layer [d] run / ref"], rows,
                               "Reference interpolated linearly in log10(Fr) between the tabulated points "
                               "(no extrapolation)."))
    by_d: dict[tuple[float, str], list[int]] = {}
    for i, d in enumerate(diam):  # the collapse compares runs that differ in g (and omega) only
        by_d.setdefault((round(d or 0.0, 12), _ends(usable[i])), []).append(i)
    crow = []
    for (d, ends), idx in by_d.items():
        groups = val.gravity_collapse([usable[i].results["froude"] for i in idx], [usable[i].gravity_g for i in idx],
                                      [usable[i].results["angle_deg"] for i in idx], ref.collapse_tolerance_deg)
        for grp in groups:
            crow.append([_fmt(grp.froude, ".3g"), _fmt(d * 1e3, ".3g"), ends, ", ".join(f"{g:g}" for g in grp.gravity_g),
                         ", ".join(f"{a:.2f}" for a in grp.angle_deg), f"{grp.spread_deg:.2f}",
                         _status(grp.passed).upper()])
            st.checks.append(Check(f"collapse on Fr at Fr = {grp.froude:.3g} (d = {d * 1e3:.3g} mm, {ends})",
                                   f"max - min over g = {', '.join(f'{g:g}' for g in grp.gravity_g)} "
                                   f"<= {grp.tolerance_deg:g} deg", f"{grp.spread_deg:.2f} deg",
                                   _status(grp.passed),
                                   "Brucks et al. 2007 (collapse on Fr; APS DFD 2005 abstract)",
                                   "primary (qualitative); band assumed"))
    if crow:
        st.tables.append(Table("Collapse across gravity at one Froude number",
                               ["Fr", "d [mm]", "ends (rolling model)", "g [g0]", "angles [deg]", "spread [deg]", "within band"], crow))
    else:
        st.checks.append(Check("collapse on Fr across gravity", "runs at >= 2 gravity levels at one Fr",
                               "no such runs", "n/a", "Brucks et al. 2007", "primary (qualitative)"))
    if recs:
        st.tables.append(_setup_table(recs, ref.setup))
    if usable:
        st.figures.append(_fig_angle_fr(usable, diam, ref))
        st.figures.append(_fig_series(usable, ref))
    return st


#: (label, path in scene.yaml, path in the reference's yaml, scale for display)
SETUP_ROWS = [
    ("drum diameter [mm]", ("geometry", "radius"), ("setup", "drum_diameter_m"), 2e3, 1e3),
    ("fill fraction", ("geometry", "fill_fraction"), ("setup", "fill_fraction"), 1, 1),
    ("particle diameter [mm]", ("particles", "diameter"), ("setup", "particle_diameter_m"), 1e3, 1e3),
    ("end walls", ("geometry", "end_walls"), None, None, None),
    ("density [kg/m^3]", ("material", "density"), ("material", "density_kg_m3"), 1, 1),
    ("Young's modulus [MPa]", ("material", "youngs_modulus"), ("material", "youngs_modulus_pa"), 1e-6, 1e-6),
    ("Poisson ratio", ("material", "poisson_ratio"), ("material", "poisson_ratio"), 1, 1),
    ("restitution", ("material", "restitution"), ("material", "restitution"), 1, 1),
    ("restitution, wall", ("material", "wall", "restitution"), ("material", "restitution_wall"), 1, 1),
    ("sliding friction", ("material", "friction"), ("material", "friction"), 1, 1),
    ("sliding friction, wall", ("material", "wall", "friction"), ("material", "friction_wall"), 1, 1),
    ("rolling friction", ("material", "rolling_friction"), ("material", "rolling_friction"), 1, 1),
    ("twisting friction", ("material", "twisting_friction"), ("material", "twisting_friction"), 1, 1),
]


def _dig(data: Any, path: Sequence[str]) -> Any:
    for k in path:
        data = data.get(k) if isinstance(data, dict) else None
    return data


def _setup_table(recs: list[RunRecord], ref_setup: dict[str, Any]) -> Table:
    """The runs' drum and material beside the reference's (a wall value left out = the particle one)."""
    rows = []
    for label, spath, rpath, sscale, rscale in SETUP_ROWS:
        vals = []
        for r in recs:
            v = _dig(r.scene, spath)
            if v is None and spath[:2] == ("material", "wall"):
                v = _dig(r.scene, ("material", spath[2]))
            vals.append(v)
        shown = sorted({_fmt(v * sscale, ".4g") if isinstance(v, (int, float)) and sscale else str(v) for v in vals})
        rv = _dig(ref_setup, rpath) if rpath else None
        ref_s = _fmt(rv * rscale, ".4g") if isinstance(rv, (int, float)) else ("n/a" if rv is None else str(rv))
        rows.append([label, ", ".join(shown), ref_s])
    return Table("Set-up against the reference's", ["quantity", "runs", "reference"], rows,
                 "Differences here (coarser beads, softer or stiffer contacts, end walls) can move the angle "
                 "by more than the band; see the study's scene files for why each was chosen.")


def _ends(r: RunRecord) -> str:
    """The drum's end walls (periodic, frictionless or rough), plus the rolling model where it is
    not LIGGGHTS' constant-torque default: what, besides g, keeps two drum runs apart."""
    ends = str((r.scene.get("geometry") or {}).get("end_walls") or "rough")
    model = (r.scene.get("material") or {}).get("rolling_model")
    return ends if model in (None, "cdt") else f"{ends}, {model} rolling"


def _diameter(r: RunRecord) -> float | None:
    parts = r.scene.get("particles") or {}
    if parts.get("diameter"):
        return float(parts["diameter"])
    dist = parts.get("distribution") or []
    return float(np.mean([c["diameter"] for c in dist])) if dist else None


def _fig_angle_fr(recs: list[RunRecord], diam: list[float | None], ref: val.DrumReference) -> Figure:
    fig = _figure()
    ax = fig.add_subplot(111)
    ax.errorbar(ref.froude, ref.angle_deg, yerr=ref.angle_err_deg, fmt="s", mfc="none", color="k", capsize=3,
                label="Sunday et al. 2020 (DEM, secondary)")
    ax.fill_between(ref.froude, ref.angle_deg - ref.angle_tolerance_deg, ref.angle_deg + ref.angle_tolerance_deg,
                    color="grey", alpha=0.15, label=f"±{ref.angle_tolerance_deg:g} deg band")
    keys = sorted({(r.gravity_g, d or 0.0, _ends(r)) for r, d in zip(recs, diam)})
    markers = "o^vD<>p*h"
    for i, (g, d, ends) in enumerate(keys):
        sel = [r for r, dd in zip(recs, diam) if r.gravity_g == g and (dd or 0.0) == d and _ends(r) == ends]
        sel.sort(key=lambda r: r.results["froude"])
        ax.errorbar([r.results["froude"] for r in sel], [r.results["angle_deg"] for r in sel],
                    yerr=[r.results.get("angle_stderr_deg") or 0.0 for r in sel], fmt=markers[i % len(markers)] + "-",
                    color=f"C{i}", capsize=3, label=f"granflow, {g:g} g, d = {d * 1e3:.3g} mm, {ends}")
    ax.set_xscale("log")
    ax.set_xlabel("Froude number Fr = omega^2 R / g")
    ax.set_ylabel("dynamic angle of repose [deg]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return Figure("Dynamic angle against Froude number",
                  "Runs at each gravity level (±1 standard error) with the reference angles and their band.",
                  _png(fig))


def _fig_series(recs: list[RunRecord], ref: val.DrumReference) -> Figure:
    fig = _figure(6.4, 4.2)
    ax = fig.add_subplot(111)
    for i, r in enumerate(recs):
        series = r.results.get("per_frame_deg") or []
        dt = float(((r.scene.get("run") or {}).get("dump") or {}).get("interval") or 1.0)
        t = np.arange(len(series)) * dt
        ax.plot(t, series, "o-", ms=3, color=f"C{i % 10}",
                label=f"Fr {r.results['froude']:.3g}, {r.gravity_g:g} g: {r.results['angle_deg']:.1f} deg")
        try:
            ra, _ = val.reference_angle_at(r.results["froude"], ref.froude, ref.angle_deg)
            ax.axhline(ra, color=f"C{i % 10}", ls=":", lw=1)
        except GranflowError:
            pass
    ax.set_xlabel("time after spin-up [s] (frame index x dump interval)")
    ax.set_ylabel("angle per frame [deg]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return Figure("Angle time series per run",
                  "Free-surface angle of each analysed dump frame (per_frame_deg); dotted lines: the reference "
                  "angle at the run's Fr.", _png(fig))


# ---------------------------------------------------------------- whole report

def build_report(inputs: Inputs, title: str = "granflow validation report") -> Report:
    """Studies from the collected runs, compared with the reference data."""
    bev = val.load_beverloo()
    drum = val.load_drum_reference()
    flat_pool = [r for recs in inputs.studies.values() for r in recs
                 if r.kind == "hopper" and _geo(r).get("bottom", "flat") == "flat"]
    studies = []
    for name, recs in inputs.studies.items():
        src = inputs.sources.get(name, "")
        hop = [r for r in recs if r.kind == "hopper"]
        tum = [r for r in recs if r.kind == "tumbler"]
        if hop:
            studies.append(hopper_study(name if not tum else f"{name} (hopper)", src, hop, bev, flat_pool))
        if tum:
            studies.append(tumbler_study(name if not hop else f"{name} (tumbler)", src, tum, drum))
        for s in studies[-(bool(hop) + bool(tum)):]:
            for bad in inputs.skipped.get(name, []):
                s.notes.append(f"left out (not a complete run): {bad}")
    refs = [
        {"what": "Beverloo C", "value": f"{bev.c.value} ({bev.c.range[0]}-{bev.c.range[1]})",
         "source": bev.c.source, "confidence": bev.c.confidence},
        {"what": "Beverloo k", "value": f"{bev.k.value} ({bev.k.range[0]}-{bev.k.range[1]})",
         "source": bev.k.source, "confidence": bev.k.confidence},
        {"what": "Beverloo validity limits", "value": f"Ds > {bev.silo_to_orifice_min:g} D, Ds - D > "
         f"{bev.silo_minus_orifice_min_d:g} d; h > {bev.fill_to_silo_min:g} Ds or (h/d > {bev.fill_to_particle_min:g}"
         f" and h/D > {bev.fill_to_orifice_min:g})", "source": bev.validity_source, "confidence": "recalled"},
        {"what": "cone factor", "value": f"(tan alpha tan phi_d)^-0.35, phi_d {bev.phi_d_range_deg[0]:g}-"
         f"{bev.phi_d_range_deg[1]:g} deg", "source": f"{bev.cone_source}; phi_d: {bev.phi_d_source}",
         "confidence": f"{bev.cone_confidence}; phi_d assumed"},
        {"what": "drum angle against Fr", "value": ", ".join(f"{f:g}: {a:g}" for f, a in zip(drum.froude, drum.angle_deg)),
         "source": drum.source, "confidence": drum.confidence},
    ]
    return Report(title=title, generated=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                  granflow_version=__version__, studies=studies, skipped=inputs.skipped, references=refs)


def _env():
    from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

    from .paths import templates_dir

    env = Environment(loader=FileSystemLoader(str(templates_dir())), undefined=StrictUndefined,
                      autoescape=select_autoescape(["html.j2"]), keep_trailing_newline=True,
                      trim_blocks=True, lstrip_blocks=True)
    env.filters["md"] = _md_cell
    return env


def _md_cell(value: Any) -> str:
    """Text safe inside a Markdown table cell (pipes escaped, one line)."""
    return " ".join(str(value).split()).replace("|", "\\|")


def render_html(report: Report) -> str:
    """The self-contained HTML page (no external resources)."""
    return _env().get_template("report/report.html.j2").render(report=report)


def render_markdown(report: Report) -> str:
    """The Markdown summary (tables and checks; figures are in the HTML)."""
    return _env().get_template("report/report.md.j2").render(report=report)


def write_report(report: Report, out_dir: Path | str) -> tuple[Path, Path]:
    """Write report.html and report.md into ``out_dir`` atomically; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    html, md = out / REPORT_HTML, out / REPORT_MD
    rundir.atomic_write_text(html, render_html(report))
    rundir.atomic_write_text(md, render_markdown(report))
    return html, md


# ---------------------------------------------------------------- CLI

def register(subparsers: "argparse._SubParsersAction[argparse.ArgumentParser]") -> argparse.ArgumentParser:
    """Add the ``report`` subcommand to the main CLI."""
    p = subparsers.add_parser(
        "report", help="validation report (HTML + Markdown) from sweep or run directories",
        description="Compare complete runs with the reference data in validation/ and write OUT/report.html "
                    "(self-contained, figures embedded) and OUT/report.md. Each input is a sweep directory "
                    "(runs/sweeps/<name>-<hash>), a sweep file (located under --runs) or a run directory.")
    p.add_argument("inputs", nargs="+", metavar="SWEEP_DIR_OR_RUN_DIR", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path, metavar="OUT", help="folder to write the report into")
    p.add_argument("--runs", type=Path, default=Path("runs"),
                   help="output root that sweep files were run into (default: runs)")
    p.add_argument("--allow-incomplete", action="store_true",
                   help="report the complete points of a sweep and list the others (and sweeps not run "
                        "yet) instead of refusing")
    p.add_argument("--title", default="granflow validation report")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    """``granflow report``: 0 when written (pass/fail is in the report, not the exit code)."""
    inputs = collect(args.inputs, runs_root=args.runs, allow_incomplete=args.allow_incomplete)
    report = build_report(inputs, title=args.title)
    html, md = write_report(report, args.output)
    c = report.counts
    print(f"wrote {html} and {md}: {len(report.studies)} studies, {c['pass']} pass, {c['fail']} fail, "
          f"{c['n/a']} n/a")
    return 0
