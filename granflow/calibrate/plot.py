"""The calibration's picture: each target's results against the parameter with the surrogate
and the target's band, and the objective (chi2) the answer minimises, with the answer and its
interval. Two parameters: the chi2 surface as contours with the evaluated points."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from granflow.view.canvas import figure, save_png

from .search import Answer, Evaluation, Search, from_unit
from .spec import Calibration


def plot(cal: Calibration, search: Search, evals: Sequence[Evaluation], answer: Answer | None, path: Path) -> Path:
    ok = [e for e in evals if e.ok]
    sur = search.surrogates(evals)
    if len(cal.parameters) == 2:
        return save_png(_plot2(cal, search, ok, sur, answer), path, dpi=110)
    n = len(cal.targets)
    fig = figure(6.4, 2.6 * (n + 1))
    axes = [fig.add_subplot(n + 1, 1, i + 1) for i in range(n + 1)]
    p = cal.parameters[0]
    xs = from_unit(search.cand, search.lows, search.highs)[:, 0]
    for i, (ax, t) in enumerate(zip(axes, cal.targets)):
        ax.errorbar([e.x[0] for e in ok], [e.values[i] for e in ok], yerr=[e.errors[i] or 0 for e in ok], fmt="o",
                    color="C0", capsize=2, label="evaluations (one run each)")
        if sur is not None:
            m, s = sur[i].predict(search.cand)
            ax.plot(xs, m, "C0-", lw=1, label="surrogate mean")
            ax.fill_between(xs, m - 2 * s, m + 2 * s, color="C0", alpha=0.15, label="its 2 sigma")
        ax.axhspan(t.value - t.error, t.value + t.error, color="C3", alpha=0.15)
        ax.axhline(t.value, color="C3", lw=1, label=f"target {t.value:g} +/- {t.error:g}")
        ax.set_ylabel(f"{t.name} [{t.result}]")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    if sur is not None:
        c2, _ = search.chi2(sur, search.cand)
        ax.plot(xs, c2, "k-", lw=1, label="chi2 of the surrogate")
    ax.plot([e.x[0] for e in ok], [search.measured_chi2(e) for e in ok], "o", color="0.5", ms=4,
            label="chi2 of each run")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel(f"{p.key}")
    ax.set_ylabel("chi2")
    for a in axes:
        if answer is not None:
            a.axvspan(answer.low[0], answer.high[0], color="C2", alpha=0.15)
            a.axvline(answer.x[0], color="C2", lw=1.5)
        a.set_xlim(p.low, p.high)
    if answer is not None:
        ax.plot([], [], color="C2", lw=1.5, label=f"answer {answer.x[0]:.4g} [{answer.low[0]:.4g}, {answer.high[0]:.4g}]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    _title(fig, f"calibration {cal.name} ({cal.optimiser}, {len(evals)} evaluations)", answer)
    return save_png(fig, path, dpi=110)


def _title(fig, title: str, answer: Answer | None) -> None:
    """The figure's title, in red with a second line where the answer misses a target."""
    missed = answer is not None and not all(answer.reached)
    fig.suptitle(title + ("\ntargets not reached: the answer is only the closest point" if missed else ""),
                 fontsize=10, color="C3" if missed else "black")


def _plot2(cal: Calibration, search: Search, ok: Sequence[Evaluation], sur, answer: Answer | None):
    fig = figure(6.0, 5.0)
    ax = fig.add_subplot(111)
    if sur is not None:
        c2, _ = search.chi2(sur, search.cand)
        g = int(round(len(search.cand) ** 0.5))
        xy = from_unit(search.cand, search.lows, search.highs)
        cs = ax.contourf(xy[:, 0].reshape(g, g), xy[:, 1].reshape(g, g), np.log10(1 + c2).reshape(g, g), 20,
                         cmap="viridis_r")
        fig.colorbar(cs, ax=ax, label="log10(1 + chi2) of the surrogate")
    ax.plot([e.x[0] for e in ok], [e.x[1] for e in ok], "wo", mec="k", ms=5, label="evaluations")
    if answer is not None:
        ax.plot(*answer.x, "r*", ms=12, label="answer")
        from matplotlib.patches import Rectangle

        ax.add_patch(Rectangle((answer.low[0], answer.low[1]), answer.high[0] - answer.low[0],
                               answer.high[1] - answer.low[1], fill=False, ec="r", lw=1))
    ax.set_xlabel(cal.parameters[0].key)
    ax.set_ylabel(cal.parameters[1].key)
    ax.legend(fontsize=7)
    _title(fig, f"calibration {cal.name} ({cal.optimiser})", answer)
    return fig
