"""Generated figures of the calibration benchmark on a known answer
(benchmarks/results/calibration.csv, written by ``python -m benchmarks.calibration``)."""

from __future__ import annotations

from pathlib import Path

from benchmarks.figures_blocks import RESULTS, WORDS, block, read_csv

ORDINAL = {1: "1st", 2: "2nd", 3: "3rd"}
NAMES = {"gp": "the Gaussian-process search", "grid": "the grid", "cmaes": "CMA-ES"}


def _nth(n: float | str, within: float) -> str:
    """When the answer settled within ``within`` of the truth (an empty cell: never)."""
    if not isinstance(n, float):
        return "not within the budget"
    k = int(n)
    return f"within {within:g} from its {ORDINAL.get(k, f'{k}th')} evaluation on"


@block("calibration-recovery", "calibration.csv")
def calibration_recovery(results: Path = RESULTS) -> str:
    """README and docs: the target, and each optimiser's answer, interval and evaluations to answer."""
    rows = [r for r in read_csv(results, "calibration.csv") if r["problem"] == "engine"]
    first = rows[0]
    fills = int(first["target_fills"])
    parts = []
    for r in rows:
        what = f"{r['answer']:.3g}"
        if r["optimiser"] == "cmaes":  # its answer is its mean; the interval is the surrogate's
            what = (f"mean {what} (the surrogate on its runs {r['surrogate_best']:.3g} "
                    f"[{r['low']:.3g}, {r['high']:.3g}])")
        else:
            what += f" [{r['low']:.3g}, {r['high']:.3g}]"
        cover = "" if r["low"] <= r["truth"] <= r["high"] else ", its interval short of the truth"
        parts.append(f"{NAMES.get(r['optimiser'], r['optimiser'])} {what}, "
                     f"{_nth(r['evaluations_to_answer'], r['within'])}{cover}")
    return (f"a target of {WORDS.get(fills, str(fills))} fills ({first['target_value']:.2f} +/- "
            f"{first['target_error']:.2f} deg), {int(first['evaluations'])} evaluations each: " + "; ".join(parts))


@block("calibration-synthetic", "calibration_synthetic.csv")
def calibration_synthetic(results: Path = RESULTS) -> str:
    """README and docs: how often each optimiser recovers the truth on the synthetic response, for
    a one-fill target and a many-fill one, beside a perfect optimiser."""
    rows = read_csv(results, "calibration_synthetic.csv")
    cases = sorted({int(r["target_fills"]) for r in rows})
    parts = []
    for f in cases:
        mine = [r for r in rows if int(r["target_fills"]) == f]
        seeds = sorted({int(r["seed"]) for r in mine})
        perfect = sum(r["perfect_optimiser_within"] == "True" for r in mine if r["optimiser"] == mine[0]["optimiser"])
        reached = {o: sum(isinstance(r["evaluations_to_answer"], float) for r in mine if r["optimiser"] == o)
                   for o in dict.fromkeys(r["optimiser"] for r in mine)}
        got = ", ".join(f"{NAMES.get(o, o)} {k}" for o, k in reached.items())
        parts.append(f"with a target of {WORDS.get(f, str(f))} fill{'s' if f > 1 else ''}, {got} of {len(seeds)} "
                     f"seeds (a perfect optimiser {perfect})")
    return "; ".join(parts)
