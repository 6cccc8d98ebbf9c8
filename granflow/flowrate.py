"""Hopper discharge rate and bulk density (SI units throughout).

Two sources of a cumulative discharge curve:

* a massflow table (``massflow.txt``: ``time_s mass_kg count``, ``#`` comments),
  written by both engines' runs;
* dump frames: particles counted once, the first time their centre is seen below
  ``outlet_z`` (by ``id``). A particle deleted before any dump shows it below the
  outlet is not counted, so dump at least every (fall time from outlet to the
  deletion plane).

The rate is measured on an automatically found steady window and its standard
error from batch means; see :func:`steady_window` and :func:`batch_rate` and
``analysis/README.md``. Pure computations take arrays; the ``*_from_*`` functions
do the file I/O.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field, replace
from typing import Iterable, Sequence

import numpy as np

from granflow.dumps import DumpSeries, Frame
from granflow.errors import AnalysisError, DumpError

__all__ = [
    "FlowRateResult", "MassflowTable", "BulkDensityResult",
    "read_massflow", "is_massflow_table", "steady_window", "batch_rate", "discharge_rate",
    "flowrate_from_massflow", "discharge_from_frames", "flowrate_from_dumps",
    "particle_masses", "bulk_density", "settled_bed_region", "auto_bulk_density", "bulk_density_from_dump",
]

PathLike = str | os.PathLike


# --------------------------------------------------------------------------- results


@dataclass
class FlowRateResult:
    """Steady discharge rate. Rates [kg/s], [1/s]; window [s]; bulk density [kg/m^3]."""

    mass_rate_kg_s: float | None
    mass_rate_stderr_kg_s: float | None
    number_rate_per_s: float | None
    number_rate_stderr_per_s: float | None
    window_s: tuple[float, float]
    bulk_density_kg_m3: float | None = None
    n_batches: int = 0
    n_samples: int = 0
    source: str = ""
    #: Early-stop checks whose variance the standard errors are pooled over (0: not pooled).
    pooled_checks: int = 0

    def to_dict(self) -> dict:
        """JSON-ready dict with the keys the pipeline stores."""
        pooled = {"stderr_pooled_over_checks": self.pooled_checks} if self.pooled_checks else {}
        return {
            "mass_rate_kg_s": _f(self.mass_rate_kg_s),
            "mass_rate_stderr_kg_s": _f(self.mass_rate_stderr_kg_s),
            "number_rate_per_s": _f(self.number_rate_per_s),
            "number_rate_stderr_per_s": _f(self.number_rate_stderr_per_s),
            "window_s": [float(self.window_s[0]), float(self.window_s[1])],
            "bulk_density_kg_m3": _f(self.bulk_density_kg_m3),
        } | pooled


def _f(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass
class MassflowTable:
    """A cumulative discharge record: time [s], mass [kg], particle count."""

    time: np.ndarray
    mass: np.ndarray | None
    count: np.ndarray | None
    source: str = ""


# --------------------------------------------------------------------------- massflow file


def is_massflow_table(path: PathLike) -> bool:
    """True if the file looks like a massflow table rather than a dump (first data line numeric, 3 columns)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    if head[:2] == b"\x1f\x8b" or head.lstrip().startswith(b"ITEM:"):
        return False
    if head.lstrip().startswith(b"#") and all(
            not ln.strip() or ln.lstrip().startswith("#") for ln in head.decode("ascii", "replace").splitlines()):
        return True  # only comments so far: a (possibly empty) table, read_massflow will say what is wrong
    for line in head.decode("ascii", "replace").splitlines():
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        try:
            return len([float(w) for w in s.split()]) == 3
        except ValueError:
            return False
    return False


def read_massflow(path: PathLike) -> MassflowTable:
    """Read ``time_s mass_kg count`` rows (whitespace separated, ``#`` comments) [s, kg, -]."""
    path = str(path)
    rows: list[list[float]] = []
    try:
        fh = open(path, encoding="ascii", errors="replace")
    except OSError as err:
        raise DumpError(f"{path}: cannot open massflow table: {err.strerror or err}") from None
    with fh:
        for k, line in enumerate(fh, 1):
            s = line.split("#", 1)[0].strip()
            if not s:
                continue
            words = s.split()
            try:
                vals = [float(w) for w in words]
            except ValueError:
                raise DumpError(f"{path}:{k}: massflow table wants numbers 'time_s mass_kg count', got {s[:60]!r}") from None
            if len(vals) != 3:
                raise DumpError(f"{path}:{k}: massflow table wants 3 columns (time_s mass_kg count), got {len(vals)}")
            rows.append(vals)
    if len(rows) < 2:
        raise DumpError(f"{path}: massflow table has {len(rows)} data rows; need at least 2")
    a = np.asarray(rows)
    if np.any(np.diff(a[:, 0]) <= 0):
        k = int(np.argmax(np.diff(a[:, 0]) <= 0))
        raise DumpError(f"{path}: massflow times must increase (row {k + 2} of the data)")
    return MassflowTable(a[:, 0], a[:, 1], a[:, 2], source=path)


# --------------------------------------------------------------------------- pure computations


def _local_slopes(t: np.ndarray, y: np.ndarray, half: float) -> np.ndarray:
    """OLS slope of y(t) over samples within +-half of each t_i (NaN where the window leaves the data)."""
    out = np.full(t.size, np.nan)
    lo = np.searchsorted(t, t - half, side="left")
    hi = np.searchsorted(t, t + half, side="right")
    ct = np.concatenate([[0.0], np.cumsum(t)])
    cy = np.concatenate([[0.0], np.cumsum(y)])
    ctt = np.concatenate([[0.0], np.cumsum(t * t)])
    cty = np.concatenate([[0.0], np.cumsum(t * y)])
    n = hi - lo
    ok = (t - half >= t[0]) & (t + half <= t[-1]) & (n >= 3)
    st, sy, stt, sty = (c[hi] - c[lo] for c in (ct, cy, ctt, cty))
    den = n * stt - st * st
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (n * sty - st * sy) / den
    out[ok & (den > 0)] = s[ok & (den > 0)]
    return out


def steady_window(t: Sequence[float], y: Sequence[float], *, smooth_fraction: float = 0.1,
                  tolerance: float = 0.1, central_fraction: float = 0.5,
                  min_fraction: float = 0.2, max_tolerance: float = 0.3, bridge: bool = True) -> tuple[float, float]:
    """Steady part of a cumulative discharge curve y(t); returns (t_start, t_end) [s].

    Rule: (1) the active span runs from the last sample before y first rises to the
    first sample at y's final value; (2) a local slope is fitted (OLS) around every
    sample over ``smooth_fraction`` of the span; (3) the reference slope is the median
    local slope in the central ``central_fraction`` of the span; (4) the window is the
    contiguous run of samples around the span's centre whose local slope is within
    ``tol`` of the reference, where tol = min(max(tolerance, 3 x robust sd (1.4826 MAD) of
    the central local slopes about a quadratic trend / reference), max_tolerance), so
    noise alone does not cut the window but a drifting rate does; the run is carried
    across an excursion that is one passing fluctuation (:func:`_bridged_run`: shorter
    than the smoothing window, within 2 tol of the reference, and followed by at least
    half a smoothing window back inside tol), which a start-up ramp or an emptying silo,
    never coming back, is not (``bridge=False``: never carried across); (5) it must cover
    at least ``min_fraction`` of the span, else AnalysisError.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size != y.size or t.size < 10:
        raise AnalysisError(f"need at least 10 samples of the cumulative discharge, got {t.size}")
    rises = np.nonzero(np.diff(y) > 0)[0]
    if rises.size < 2:
        raise AnalysisError("nothing was discharged (the cumulative curve never rises)")
    i0 = int(rises[0])
    i1 = int(np.nonzero(y >= y[-1])[0][0])
    ts, ys = t[i0:i1 + 1], y[i0:i1 + 1]
    if ts.size < 10:
        raise AnalysisError(f"the discharge spans only {ts.size} samples; need at least 10")
    span = ts[-1] - ts[0]
    half = max(0.5 * smooth_fraction * span, 1.5 * float(np.median(np.diff(ts))))
    slopes = _local_slopes(ts, ys, half)
    mid = 0.5 * (ts[0] + ts[-1])
    central = np.abs(ts - mid) <= 0.5 * central_fraction * span
    cs = slopes[central & np.isfinite(slopes)]
    if cs.size < 3:
        raise AnalysisError("too few samples in the middle of the discharge to fit a local slope")
    ref = float(np.median(cs))
    if ref <= 0:
        raise AnalysisError("the discharge rate in the middle of the run is not positive")
    tc = ts[central & np.isfinite(slopes)]
    resid = cs - np.polyval(np.polyfit(tc, cs, 2), tc)  # detrended: a drifting rate is not "noise"
    noise = 1.4826 * float(np.median(np.abs(resid - np.median(resid))))
    tol = min(max(tolerance, 3.0 * noise / ref), max_tolerance)
    good = np.isfinite(slopes) & (np.abs(slopes - ref) <= tol * ref)
    c = int(np.argmin(np.abs(ts - mid)))
    if not good[c]:
        cands = np.nonzero(good & central)[0]
        if cands.size == 0:
            raise AnalysisError("no steady discharge window: the local rate never settles near its median")
        c = int(cands[np.argmin(np.abs(cands - c))])
    a, b = _bridged_run(ts, np.abs(slopes - ref) / ref, good, c, gap=2.0 * half if bridge else 0.0,
                        min_run=half, cap=2.0 * tol)
    if ts[b] - ts[a] < min_fraction * span:
        raise AnalysisError(
            f"no steady discharge window: the steady part ({ts[b] - ts[a]:.3g} s) is under "
            f"{min_fraction:.0%} of the discharge ({span:.3g} s)"
        )
    return float(ts[a]), float(ts[b])


def _bridged_run(t: np.ndarray, dev: np.ndarray, good: np.ndarray, c: int, *, gap: float,
                 min_run: float, cap: float) -> tuple[int, int]:
    """Pure: (first, last) index of the run of ``good`` samples around index ``c``, carried
    across each stretch of bad samples that lasts at most ``gap`` [s] from the last good
    sample to the next, whose relative deviations ``dev`` stay within ``cap``, and after
    which at least ``min_run`` [s] of good samples follow. A stretch where ``dev`` is NaN
    (no local slope: the ends of the record) is never crossed."""
    n = t.size

    def run_end(i: int, step: int) -> int:
        while 0 <= i + step < n and good[i + step]:
            i += step
        return i

    ends = []
    for step in (-1, 1):
        e = run_end(c, step)
        while True:
            j = e + step
            while 0 <= j < n and not good[j] and np.isfinite(dev[j]):
                j += step
            if not 0 <= j < n or not good[j] or abs(t[j] - t[e]) > gap:
                break
            if np.max(dev[min(e, j) + 1:max(e, j)]) > cap:
                break
            k = run_end(j, step)
            if abs(t[k] - t[j]) < min_run:
                break
            e = k
        ends.append(e)
    return ends[0], ends[1]


def batch_rate(t: Sequence[float], y: Sequence[float], window: tuple[float, float],
               n_batches: int = 10) -> tuple[float, float, int]:
    """Mean rate of a cumulative curve over ``window`` and its batch-means standard error.

    The window is cut into ``n_batches`` equal-time batches (fewer if a batch would hold
    fewer than 3 samples, at least 2); each batch's rate is its increment over its
    duration (y linearly interpolated at the batch edges). Rate = mean of batch rates
    (= total increment / window length); stderr = sd(batch rates) / sqrt(B). Batches
    much longer than the correlation time of the increments make this honest for
    cumulative, autocorrelated data. Returns (rate, stderr, B) in units of y per s.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t0, t1 = window
    n_in = int(np.count_nonzero((t >= t0) & (t <= t1)))
    B = min(n_batches, (n_in - 1) // 3)
    if B < 2:
        raise AnalysisError(f"steady window holds {n_in} samples; need at least 7 for a standard error")
    edges = np.linspace(t0, t1, B + 1)
    ye = np.interp(edges, t, y)
    rates = np.diff(ye) / np.diff(edges)
    return float(rates.mean()), float(rates.std(ddof=1) / math.sqrt(B)), B


def discharge_rate(t: Sequence[float], mass: Sequence[float] | None, count: Sequence[float] | None, *,
                   window: tuple[float, float] | None = None, n_batches: int = 10,
                   bulk_density_kg_m3: float | None = None, source: str = "", **window_kw) -> FlowRateResult:
    """Steady mass and number discharge rates from cumulative mass [kg] and count vs time [s].

    The steady window is found on the mass curve (the count curve when mass is None)
    unless given; both rates use the same window. ``window_kw`` go to :func:`steady_window`.
    """
    t = np.asarray(t, dtype=float)
    if mass is None and count is None:
        raise AnalysisError("need a cumulative mass or count to measure a discharge rate")
    if t.size > 1 and np.any(np.diff(t) <= 0):
        raise AnalysisError("discharge times must increase strictly")
    primary = np.asarray(mass if mass is not None else count, dtype=float)
    if window is None:
        window = steady_window(t, primary, **window_kw)
    mr = ms = nr = ns = None
    B = 0
    if mass is not None:
        mr, ms, B = batch_rate(t, mass, window, n_batches)
    if count is not None:
        nr, ns, B = batch_rate(t, count, window, n_batches)
    n = int(np.count_nonzero((t >= window[0]) & (t <= window[1])))
    return FlowRateResult(mr, ms, nr, ns, (float(window[0]), float(window[1])), bulk_density_kg_m3,
                          n_batches=B, n_samples=n, source=source)


def onset_window(t: Sequence[float], y: Sequence[float], *, smooth_s: float = 0.1,
                 tolerance: float = 0.1) -> tuple[float, float]:
    """Steady part of a discharge still under way: from the flow's onset to the last sample [s].

    For a table that ends while the silo is still flowing (a run stopped early, or one being
    watched). Reference rate: the mean rate over the second half of the table's time span.
    Onset: the first sample whose local rate (OLS over ``smooth_s`` [s]) is within
    ``tolerance`` of it. The window starts ``smooth_s / 2`` after it, past the samples that
    picked it: they were picked for running high, and including them biases the rate up
    (by 0.12 of its error on synthetic tables read at 0.6 s, tests/test_early_stop_checks.py).
    Unlike :func:`steady_window` the end is never cut by a passing fluctuation, so the
    window only grows as the table does. AnalysisError if the flow has
    no onset yet, or if the last ``smooth_s`` runs below ``1 - 2 tolerance`` of the rest of
    the second half (the silo is emptying: use :func:`steady_window` on the whole discharge).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size < 10:
        raise AnalysisError(f"need at least 10 samples of the cumulative discharge, got {t.size}")
    t_end = float(t[-1])
    half_t = 0.5 * (t_end + float(t[0]))
    ref = (y[-1] - float(np.interp(half_t, t, y))) / (t_end - half_t)
    if ref <= 0:
        raise AnalysisError("nothing was discharged in the second half of the table")
    t_tail = t_end - smooth_s
    if t_tail - half_t >= smooth_s:  # the last smooth_s against the rest of the second half
        y_tail = float(np.interp(t_tail, t, y))
        before = (y_tail - float(np.interp(half_t, t, y))) / (t_tail - half_t)
        if (y[-1] - y_tail) / smooth_s < (1.0 - 2.0 * tolerance) * before:
            raise AnalysisError("the discharge rate is falling at the end of the table (the silo is emptying)")
    slopes = _local_slopes(t, y, 0.5 * smooth_s)
    ok = np.nonzero(np.isfinite(slopes) & (slopes >= (1.0 - tolerance) * ref))[0]
    if ok.size == 0:
        raise AnalysisError("the discharge has not reached a steady rate yet")
    return min(float(t[ok[0]]) + 0.5 * smooth_s, t_end), t_end


def running_rate(t: np.ndarray, mass: np.ndarray | None, count: np.ndarray | None, until: float,
                 record_interval: float, n_batches: int = 10, **kw) -> FlowRateResult:
    """Pure: the discharge rate of the rows up to ``until`` [s] over :func:`onset_window`: what
    an early stop decides on, and the answer of a run it stopped."""
    sel = rows_until(t, until, record_interval)
    primary = mass if mass is not None else count
    if primary is None:
        raise AnalysisError("need a cumulative mass or count to measure a discharge rate")
    window = onset_window(np.asarray(t)[sel], np.asarray(primary)[sel])
    return discharge_rate(np.asarray(t)[sel], None if mass is None else np.asarray(mass)[sel],
                          None if count is None else np.asarray(count)[sel], window=window,
                          n_batches=n_batches, **kw)


#: A prefix of a discharge has a steady rate to measure once its onset window covers at
#: least this share of its span (before, most of the table is start-up).
STEADY_SHARE = 0.5


def prefix_rate(t: np.ndarray, mass: np.ndarray | None, count: np.ndarray | None, until: float,
                record_interval: float, n_batches: int = 10, **kw) -> FlowRateResult | None:
    """Pure: :func:`running_rate` of the rows up to ``until`` [s], or None where no steady
    rate can be measured yet: under 20 rows, no onset, a silo already emptying, or an onset
    window shorter than STEADY_SHARE of ``until``."""
    if int(rows_until(t, until, record_interval).sum()) < 20:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = running_rate(t, mass, count, until, record_interval, n_batches, **kw)
    except (AnalysisError, ValueError):
        return None
    w0, w1 = res.window_s
    primary, err = ((res.mass_rate_kg_s, res.mass_rate_stderr_kg_s) if mass is not None
                    else (res.number_rate_per_s, res.number_rate_stderr_per_s))
    if w1 - w0 < STEADY_SHARE * until or not primary or err is None:
        return None
    return res


def pooled_running_rate(t: np.ndarray, mass: np.ndarray | None, count: np.ndarray | None,
                        ends: Sequence[float], record_interval: float, n_batches: int = 10,
                        prefixes: dict[float, FlowRateResult | None] | None = None, **kw) -> FlowRateResult:
    """Pure: the rate of the rows up to the last of ``ends`` [s] (:func:`running_rate`), with
    standard errors from the variance per unit time pooled over the prefixes ending at each
    of ``ends`` that has a steady rate (:func:`prefix_rate`).

    A steady flow's batch-means variance times the window length, D = stderr^2 T_w, is one
    quantity whatever the window; its estimate from 10 batches scatters by about a quarter.
    A run stopped when its own estimate first dips below a target stops on a low one, and
    its error bar is then too small. The mean of D over the checks made so far scatters
    less and is what early stopping decides on and reports: stderr = sqrt(mean D / T_w)
    (``benchmarks/early_stop_calibration.py`` measures the difference on data with a known
    answer). ``pooled_checks`` of the result counts the prefixes pooled; ``kw`` go to
    :func:`running_rate`. ``prefixes``, kept by a caller whose table only grows (a watcher),
    remembers the earlier prefixes' rates, so that each new end costs one more.
    """
    ends = sorted(float(e) for e in ends)
    if not ends:
        raise AnalysisError("need at least one prefix end to pool the standard error over")
    memo = {} if prefixes is None else prefixes

    def rate_to(end: float) -> FlowRateResult | None:
        if end not in memo:
            memo[end] = prefix_rate(t, mass, count, end, record_interval, n_batches, **kw)
        return memo[end]

    last = rate_to(ends[-1])
    if last is None:
        raise AnalysisError(f"the discharge up to {ends[-1]:.3g} s has no steady rate to measure yet")
    earlier = [r for r in map(rate_to, ends[:-1]) if r is not None]
    tw = last.window_s[1] - last.window_s[0]

    def pooled(stderr_of) -> float | None:
        if stderr_of(last) is None:
            return None
        d = [x for x in (_variance_time(stderr_of(r), r) for r in [last] + earlier) if x is not None]
        return math.sqrt(sum(d) / len(d) / tw)

    return replace(last, mass_rate_stderr_kg_s=pooled(lambda r: r.mass_rate_stderr_kg_s),
                   number_rate_stderr_per_s=pooled(lambda r: r.number_rate_stderr_per_s),
                   pooled_checks=1 + len(earlier))


def _variance_time(stderr: float | None, res: FlowRateResult) -> float | None:
    """Pure: a rate's batch-means variance times its window length, stderr^2 T_w
    [(unit/s)^2 s], or None where it has no standard error."""
    return None if stderr is None else stderr ** 2 * (res.window_s[1] - res.window_s[0])


def rows_until(t: np.ndarray, until: float, record_interval: float) -> np.ndarray:
    """Pure: mask of the massflow rows at or before ``until`` [s], with half a
    ``record_interval`` [s] of slack for the engine's rounding of times."""
    return np.asarray(t) <= until + 0.5 * record_interval


def flowrate_from_massflow(path: PathLike, *, until_s: float | None = None, record_interval: float | None = None,
                           **kw) -> FlowRateResult:
    """Steady discharge rate from a ``massflow.txt`` table; keywords as :func:`discharge_rate`.
    ``until_s``: only the rows up to that discharge time [s] (within half a ``record_interval``
    [s], by default the table's median row spacing), from the flow's onset (:func:`running_rate`).
    A run stopped early reports its error pooled over its checks:
    :func:`granflow.earlystop.hopper_answer`."""
    tab = read_massflow(path)
    if until_s is not None:
        if kw.get("window") is not None:
            raise AnalysisError("give a window or the time the run was stopped (until), not both")
        ri = float(np.median(np.diff(tab.time))) if record_interval is None else record_interval
        return running_rate(tab.time, tab.mass, tab.count, until_s, ri, source=tab.source, **kw)
    return discharge_rate(tab.time, tab.mass, tab.count, source=tab.source, **kw)


# --------------------------------------------------------------------------- from dumps


def particle_masses(frame: Frame, density: float | None = None) -> np.ndarray | None:
    """Per-particle mass [kg]: the ``mass`` column, else 4/3 pi r^3 density from ``radius``
    (or ``diameter``); None if neither is possible."""
    if frame.has("mass"):
        return frame.column("mass")
    r = frame.radii() if density is not None else None
    return None if r is None else 4.0 / 3.0 * math.pi * r**3 * density


def frame_time(frame: Frame, timestep: float | None) -> float:
    """Time of a frame [s]: its ``ITEM: TIME`` if written, else timestep number x ``timestep`` [s]."""
    if frame.time is not None:
        return float(frame.time)
    if timestep is None:
        raise AnalysisError(f"{frame.source}: the dump has no time (ITEM: TIME); give the engine timestep [s]")
    return frame.timestep * float(timestep)


def discharge_from_frames(frames: Iterable[Frame], outlet_z: float, density: float | None = None,
                          timestep: float | None = None) -> MassflowTable:
    """Cumulative discharge from dump frames: ids ever seen with centre z < ``outlet_z`` [m].

    Each id counts once, at the first frame where it is below the outlet (particles
    already below in the first frame count at that time: an offset, no effect on the
    rate). Mass per particle as :func:`particle_masses`; mass is None if unknown.
    """
    seen = np.zeros(0, dtype=bool)  # seen[id]: id already counted
    n_seen = 0
    times: list[float] = []
    masses: list[float] = []
    counts: list[int] = []
    m_total = 0.0
    have_mass = True
    for fr in frames:
        times.append(frame_time(fr, timestep))
        if fr.natoms:
            for need in ("id", "z"):
                if not fr.has(need):
                    fr.column(need)  # raises DumpError naming the frame and columns
            below = fr.column("z") < outlet_z
            ids = fr.column("id")[below].astype(np.int64)
            if ids.size:
                if ids.min() < 0:
                    raise DumpError(f"{fr.source}: timestep {fr.timestep}: negative particle id")
                if ids.max() >= seen.size:
                    seen = np.concatenate([seen, np.zeros(max(int(ids.max()) + 1 - seen.size, seen.size), bool)])
                new = ~seen[ids]
                ids_new, first = np.unique(ids[new], return_index=True)  # duplicate ids count once
                if ids_new.size:
                    m = particle_masses(fr, density)
                    if m is None:
                        have_mass = False
                    else:
                        m_total += float(m[below][new][first].sum())
                    seen[ids_new] = True
                    n_seen += int(ids_new.size)
        masses.append(m_total)
        counts.append(n_seen)
    if len(times) < 2:
        raise AnalysisError("need at least 2 frames to measure a discharge rate")
    return MassflowTable(np.asarray(times), np.asarray(masses) if have_mass else None,
                         np.asarray(counts, dtype=float))


def flowrate_from_dumps(paths, outlet_z: float, density: float | None = None, timestep: float | None = None,
                        progress: bool = False, **kw) -> FlowRateResult:
    """Steady discharge rate from dump file(s) (path, glob or list); keywords as :func:`discharge_rate`."""
    series = DumpSeries(paths, progress=progress)
    tab = discharge_from_frames(series, outlet_z, density=density, timestep=timestep)
    return discharge_rate(tab.time, tab.mass, tab.count, source=repr(series), **kw)


# --------------------------------------------------------------------------- bulk density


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
    m = particle_masses(frame, density)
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
        raise AnalysisError(f"{paths}: no complete frames")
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
