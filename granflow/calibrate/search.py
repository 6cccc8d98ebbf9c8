"""Where to run next, and what the evaluations so far say: the surrogate, the optimisers and
the answer (pure given the evaluations: a calibration replays to the same proposals).

Parameters are searched in the unit box (each scaled from its bounds). For each target a
Gaussian process (scikit-learn: a constant times a squared-exponential kernel plus a white
noise term learned from the data, on top of each run's own stated error) models the mean
result against the parameters. The answer minimises

    chi2(x) = sum_i (mu_i(x) - t_i)^2 / (sigma_i^2 + s_i(x)^2)

(mu_i, s_i: the surrogate's mean and its uncertainty; t_i +/- sigma_i: the target), and its
interval is where chi2 <= chi2_min + 1 (2.30 for two parameters): it holds the target's
error bar and what the noisy runs leave unknown about the response. That interval means
something only where the targets are reached: a target counts as reached when the surrogate at
the answer, or a run by its own error bar, is within 2 sqrt(sigma_i^2 + s_i^2) of it (both
must miss: the surrogate's uncertainty leaves out that of its mean level). Where neither any
point of the box nor any run reaches every target, the box holds no calibrated value (the
answer is then only the closest point).

- ``gp``: Bayesian optimisation. A small space-filling start, then each round first the
  surrogate's best point (least chi2: a run there narrows the interval most), then the most
  uncertain points of the plausible region (chi2 within its 1-sigma rise), a tenth of the
  box apart.
- ``grid``: evenly spaced points in a coarse-to-fine order (1/2, then 1/4 and 3/4, ...).
- ``cmaes``: CMA-ES (pycma) on the measured chi2 of each run, generation by generation; its
  answer is the distribution's mean (one parameter searched beside an idle second coordinate:
  pycma's bounded search needs two).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

#: chi2 rise that bounds the answer's interval, by the number of parameters (1 sigma)
DELTA_CHI2 = {1: 1.0, 2: 2.30}
REACH_Z = 2.0  # a target is reached within this many combined sigmas (target's error and surrogate's)
MIN_SEPARATION = 0.1  # of the unit box, between the points of one round
REPEAT_SEPARATION = 0.01  # of the unit box, from a point already run (runs there are other fills)


@dataclass
class Evaluation:
    """One point of the search: the parameters, and each target's result there."""

    index: int
    x: tuple[float, ...]  # in the parameters' units
    seed: int  # the runs' run.seed
    values: list[float | None] = field(default_factory=list)  # per target (None: failed)
    errors: list[float | None] = field(default_factory=list)
    run_dirs: list[str] = field(default_factory=list)
    failed: str = ""

    @property
    def ok(self) -> bool:
        return not self.failed and all(v is not None for v in self.values)


@dataclass
class Answer:
    x: tuple[float, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    chi2_min: float
    at_bound: tuple[bool, ...]  # the interval reaches a bound of the search
    noise_sd: tuple[float, ...]  # per target: the scatter of single runs the surrogate learned
    prediction: tuple[tuple[float, float], ...]  # per target: surrogate mean and sd at x
    reached: tuple[bool, ...] = ()  # per target: the surrogate at x, or a run, within REACH_Z sigmas of it

    def half_width(self) -> tuple[float, ...]:
        return tuple((h - lo) / 2 for lo, h in zip(self.low, self.high))


def shortfall(rec: dict) -> str:
    """The targets a calibration record's answer does not reach, in words ('' when all are)."""
    ans = rec.get("answer") or {}
    return "; ".join(f"{t['name']} at best {m:.4g} +/- {sd:.2g} against {t['value']:g} +/- {t['error']:g} "
                     f"({abs(m - t['value']) / (t['error']**2 + sd**2) ** 0.5:.1f} sigma)"
                     for t, (m, sd), ok in zip(rec["targets"], ans.get("prediction", ()), ans.get("reached", ()))
                     if not ok)


#: an interval that reaches within this fraction of the span of both bounds spans the whole box
WHOLE_BOX = 0.05


def unconstrained(rec: dict) -> str:
    """The parameters a calibration record's answer leaves unconstrained, in words ('' where
    none is): their interval spans the whole search box, so the targets do not say where in
    it the value lies (a flat response within the targets' errors)."""
    ans = rec.get("answer") or {}
    out = []
    for p, lo, hi in zip(rec.get("parameters", ()), ans.get("low", ()), ans.get("high", ())):
        span = p["high"] - p["low"]
        if lo - p["low"] <= WHOLE_BOX * span and p["high"] - hi <= WHOLE_BOX * span:
            out.append(f"{p['key']}: its interval [{lo:.4g}, {hi:.4g}] spans the whole search box")
    return "; ".join(out)


class Surrogate:
    """A Gaussian process of one target's result over the unit box."""

    def __init__(self, u: np.ndarray, y: np.ndarray, yerr: np.ndarray, seed: int = 0) -> None:
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

        self.mean = float(y.mean())
        self.scale = float(y.std()) or max(float(np.abs(y).max()), 1.0) * 0.01 or 1.0
        z = (y - self.mean) / self.scale
        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(0.5, (0.05, 20.0))
                  + WhiteKernel(0.05, (1e-6, 2.0)))
        alpha = np.maximum((yerr / self.scale) ** 2, 1e-8)
        self.gp = GaussianProcessRegressor(kernel, alpha=alpha, normalize_y=False, n_restarts_optimizer=2,
                                           random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # sklearn's convergence notes on tiny samples
            self.gp.fit(u, z)
        self.white = float(self.gp.kernel_.k2.noise_level)

    @property
    def noise_sd(self) -> float:
        """The scatter of single runs beyond their stated errors [result units]."""
        return math.sqrt(self.white) * self.scale

    def predict(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean result and the uncertainty of that mean (the white noise taken out)."""
        m, s = self.gp.predict(u, return_std=True)
        latent = np.sqrt(np.maximum(s**2 - self.white, 0.0))
        return self.mean + self.scale * m, self.scale * latent


def unit(x: Sequence[float], lows: Sequence[float], highs: Sequence[float]) -> np.ndarray:
    return (np.asarray(x, float) - np.asarray(lows, float)) / (np.asarray(highs, float) - np.asarray(lows, float))


def from_unit(u: np.ndarray, lows: Sequence[float], highs: Sequence[float]) -> np.ndarray:
    return np.asarray(lows, float) + np.asarray(u, float) * (np.asarray(highs, float) - np.asarray(lows, float))


def candidates(k: int) -> np.ndarray:
    """The unit-box points the surrogate is read on."""
    if k == 1:
        return np.linspace(0.0, 1.0, 401)[:, None]
    g = np.linspace(0.0, 1.0, 61)
    a, b = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([a.ravel(), b.ravel()])


class Search:
    """The evaluations so far -> the answer, and the next points to run."""

    def __init__(self, lows: Sequence[float], highs: Sequence[float], targets: Sequence[tuple[float, float]],
                 seed: int = 1) -> None:
        self.lows, self.highs = tuple(lows), tuple(highs)
        self.targets = tuple(targets)  # (value, error)
        self.k = len(self.lows)
        self.seed = seed
        self.cand = candidates(self.k)
        self._fits: dict[tuple, list[Surrogate]] = {}  # the surrogates of evaluations already fitted

    # -- the surrogate and the answer ---------------------------------------
    def surrogates(self, evals: Sequence[Evaluation]) -> list[Surrogate] | None:
        ok = [e for e in evals if e.ok]
        if len(ok) < 2:
            return None
        key = tuple((e.x, tuple(e.values), tuple(e.errors)) for e in ok)
        if key not in self._fits:
            self._fits[key] = self._fit(ok)
        return self._fits[key]

    def _fit(self, ok: Sequence[Evaluation]) -> list[Surrogate]:
        u = np.array([unit(e.x, self.lows, self.highs) for e in ok])
        out = []
        for i in range(len(self.targets)):
            y = np.array([e.values[i] for e in ok], dtype=float)
            err = np.array([e.errors[i] or 0.0 for e in ok], dtype=float)
            out.append(Surrogate(u, y, err, self.seed))
        return out

    def chi2(self, sur: list[Surrogate], u: np.ndarray) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        preds = [s.predict(u) for s in sur]
        total = np.zeros(len(u))
        for z in self._z(preds):
            total += z**2
        return total, preds

    def _z(self, preds: list[tuple[np.ndarray, np.ndarray]]) -> list[np.ndarray]:
        """Per target: how many combined sigmas the surrogate is from it."""
        return [np.abs(m - t) / np.sqrt(e**2 + sd**2) for (m, sd), (t, e) in zip(preds, self.targets)]

    def measured_z(self, e: Evaluation) -> list[float]:
        """Per target: how many combined sigmas (the target's error and the run's own) a run is from it."""
        return [abs(v - t) / math.sqrt(er**2 + (ve or 0.0) ** 2)
                for v, ve, (t, er) in zip(e.values, e.errors, self.targets)]

    def _run_reaches(self, evals: Sequence[Evaluation]) -> list[bool]:
        """Per target: some run is within REACH_Z sigmas of it."""
        zs = [self.measured_z(e) for e in evals if e.ok]
        return [any(z[i] <= REACH_Z for z in zs) for i in range(len(self.targets))]

    def out_of_reach(self, evals: Sequence[Evaluation]) -> bool:
        """True when, after the space-filling start, neither any point of the box (even where the
        surrogate is uncertain) nor any run reaches every target: more runs would only refine
        the closest miss."""
        sur = self.surrogates(evals)
        ok = [e for e in evals if e.ok]
        if sur is None or len(ok) < len(self.start()):
            return False
        if any(all(z <= REACH_Z for z in self.measured_z(e)) for e in ok):
            return False
        _, preds = self.chi2(sur, self.cand)
        return not np.all(np.array(self._z(preds)) <= REACH_Z, axis=0).any()

    def answer(self, evals: Sequence[Evaluation]) -> Answer | None:
        sur = self.surrogates(evals)
        if sur is None:
            return None
        c2, preds = self.chi2(sur, self.cand)
        best = int(np.argmin(c2))
        inside = c2 <= c2[best] + DELTA_CHI2[self.k]
        lo_u, hi_u = self.cand[inside].min(axis=0), self.cand[inside].max(axis=0)
        at_bound = tuple(bool(lo_u[j] <= 0.0 or hi_u[j] >= 1.0) for j in range(self.k))
        return Answer(tuple(from_unit(self.cand[best], self.lows, self.highs).tolist()),
                      tuple(from_unit(lo_u, self.lows, self.highs).tolist()),
                      tuple(from_unit(hi_u, self.lows, self.highs).tolist()), float(c2[best]), at_bound,
                      tuple(s.noise_sd for s in sur),
                      tuple((float(m[best]), float(sd[best])) for m, sd in preds),
                      tuple(bool(z[best] <= REACH_Z) or run for z, run in zip(self._z(preds),
                                                                               self._run_reaches(evals))))

    # -- proposals ---------------------------------------------------------
    def start(self) -> np.ndarray:
        """The space-filling first points (unit box)."""
        if self.k == 1:
            return np.array([[0.5], [1 / 6], [5 / 6]])
        return np.array([[0.5, 0.5], [0.15, 0.2], [0.85, 0.8], [0.2, 0.85], [0.8, 0.15]])

    def propose_gp(self, evals: Sequence[Evaluation], n: int) -> list[tuple[float, ...]]:
        start = self.start()
        first = [tuple(from_unit(u, self.lows, self.highs).tolist()) for u in start[len(evals):len(evals) + n]]
        sur = self.surrogates(evals)
        if len(first) == n or sur is None:
            return first
        n -= len(first)
        c2, preds = self.chi2(sur, self.cand)
        spread = np.zeros(len(self.cand))
        for (_, sd), (_, e) in zip(preds, self.targets):
            spread += sd / e
        plausible = c2 <= c2.min() + DELTA_CHI2[self.k]
        done = [unit(e.x, self.lows, self.highs) for e in evals]
        chosen: list[np.ndarray] = [unit(x, self.lows, self.highs) for x in first]
        for _ in range(n):
            far = np.ones(len(self.cand), dtype=bool)
            for p in done:
                far &= np.linalg.norm(self.cand - p, axis=1) >= REPEAT_SEPARATION
            for p in chosen:
                far &= np.linalg.norm(self.cand - p, axis=1) >= MIN_SEPARATION
            if not far.any():
                break
            if not chosen and not first:
                # where the answer most likely is: there a run narrows the interval most
                pick = int(np.argmin(np.where(far, c2, np.inf)))
            elif (far & plausible).any():
                # then the most uncertain of what is still plausible
                pick = int(np.argmax(np.where(far & plausible, spread, -np.inf)))
            else:  # the plausible region is narrower than the points' spacing: next to the answer
                pick = int(np.argmin(np.where(far, c2, np.inf)))
            chosen.append(self.cand[pick])
        return first + [tuple(from_unit(u, self.lows, self.highs).tolist()) for u in chosen[len(first):]]

    def propose_grid(self, evals: Sequence[Evaluation], n: int, budget: int) -> list[tuple[float, ...]]:
        order = grid_order(self.k, budget)
        return [tuple(from_unit(u, self.lows, self.highs).tolist()) for u in order[len(evals):len(evals) + n]]

    def propose_cmaes(self, evals: Sequence[Evaluation], n: int) -> tuple[list[tuple[float, ...]], Answer | None]:
        """The next generation (whole), replayed from the evaluations; and CMA-ES's own answer."""
        es, pop = self._cma(evals)
        u = np.array(es.ask())[:, :self.k]
        return [tuple(from_unit(np.clip(x, 0, 1), self.lows, self.highs).tolist()) for x in u], None

    def cmaes_mean(self, evals: Sequence[Evaluation]) -> tuple[float, ...]:
        es, _ = self._cma(evals)
        return tuple(from_unit(np.clip(es.result.xfavorite[:self.k], 0, 1), self.lows, self.highs).tolist())

    def _cma(self, evals: Sequence[Evaluation]):
        import cma

        pop = cma_popsize(self.k)
        # pycma fails on one dimension with bounds (its step-size limits need two): one parameter
        # is searched with a second, idle coordinate that no evaluation depends on
        dim = max(2, self.k)
        # pycma takes seed 0 for "seed from the clock", which would ask other generations than the
        # evaluations ran: 0 is given pycma as another fixed seed
        seed = self.seed if self.seed else PYCMA_SEED_FOR_0
        es = cma.CMAEvolutionStrategy([0.5] * dim, 0.3, {"bounds": [0, 1], "popsize": pop, "seed": seed,
                                                         "verbose": -9})
        full = len(evals) // pop * pop
        for g in range(0, full, pop):
            gen = evals[g:g + pop]
            xs = es.ask()  # the generation the evaluations ran (the same seed asks the same)
            es.tell(xs, [self.measured_chi2(e) for e in gen])
        return es, pop

    def measured_chi2(self, e: Evaluation) -> float:
        if not e.ok:
            return 1e6
        return float(sum((v - t) ** 2 / er**2 for v, (t, er) in zip(e.values, self.targets)))


#: the fixed seed pycma gets for a calibration's seed 0 (pycma reads 0 as "from the clock")
PYCMA_SEED_FOR_0 = 2**31 - 1


def cma_popsize(k: int) -> int:
    """CMA-ES's default population, 4 + floor(3 ln k) (4 for one or two parameters)."""
    return 4 + int(3 * math.log(k))


def grid_order(k: int, budget: int) -> np.ndarray:
    """``budget`` grid points of the unit box, coarse to fine (each prefix spread evenly)."""
    if k == 1:
        pts = [0.5]
        level = 2
        while len(pts) < budget:
            step = 1.0 / 2**level
            pts += [i * step for i in range(1, 2**level, 2)]
            level += 1
        return np.array(pts[:budget])[:, None]
    m = max(2, int(math.ceil(math.sqrt(budget))))
    g = (np.arange(m) + 0.5) / m
    a, b = np.meshgrid(g, g, indexing="ij")
    pts = np.column_stack([a.ravel(), b.ravel()])
    order = np.argsort(np.abs(pts - 0.5).max(axis=1), kind="stable")
    return pts[order][:budget]
