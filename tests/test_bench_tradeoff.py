"""The run-time-against-error benchmark's pure parts: the grid, the Pareto front, the
choice of the fast profile, the error against the reference and the Loop-line parser.
(The benchmark's figures themselves are output, never asserted.)"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import tradeoff as t  # noqa: E402


def test_grid_has_the_reference_first_and_each_knob_varied_alone() -> None:
    grid = {"E": [7e10, 7e9, 5e6], "dt": [0.05, 0.4], "engine": ["liggghts", "lammps"], "np": [1, 2],
            "interval": [0.1]}
    pts = t.points_for("hopper", grid, base_dt=0.15)
    ref = pts[0]
    assert "reference" in ref.tags and (ref.E, ref.dt) == (7e10, 0.05)
    assert len(set(pts)) == len(pts)  # duplicates merged
    prod = t.Point("hopper", 5e6, 0.15)
    merged = next(p for p in pts if p == prod)
    assert {"engine", "np"} <= set(merged.tags)  # the production point is on two axes
    assert t.Point("hopper", 5e6, 0.15, np=2) in pts and t.Point("hopper", 5e6, 0.15, engine="lammps") in pts
    assert t.Point("hopper", 5e6, 0.4) in pts and t.Point("hopper", 7e9, 0.05) in pts  # E at the ref dt
    assert t.Point("hopper", 5e6, 0.15, interval=0.1) in pts
    # ref (= E 7e10), E 7e9 and 5e6 at dt 5 % (= dt-axis 5 %), dt 40 %, the production point, lammps, np 2, interval
    assert len(pts) == 1 + 2 + 1 + 1 + 1 + 1 + 1


def test_pareto_front() -> None:
    cost = [100, 10, 50, 10, 200]
    err = [0.0, 0.05, 0.01, 0.08, 0.0]
    assert t.pareto(cost, err) == [True, True, True, False, False]
    assert t.pareto([1, 1], [0.1, 0.1]) == [True, True]  # ties dominate nothing


def _rows(values: list[tuple[float, float, float]], kind: str = "hopper") -> list[dict]:
    rows = [{"kind": kind, "value": v, "stderr": e, "cost_s": c, "tags": "reference" if i == 0 else "dt"}
            for i, (v, e, c) in enumerate(values)]
    t.with_errors(rows)
    return rows


def test_errors_are_relative_for_the_rate_and_absolute_for_the_angle() -> None:
    rows = _rows([(20.0, 0.2, 1000), (21.0, 0.3, 50)])
    assert rows[0]["err"] == 0 and rows[1]["err"] == pytest.approx(0.05)
    assert rows[1]["err_sigma"] == pytest.approx(math.hypot(0.3 / 20, 0.2 * 21 / 400))
    ang = _rows([(38.0, 0.3, 1000), (39.5, 0.4, 50)], kind="tumbler")
    assert ang[1]["err"] == pytest.approx(1.5) and ang[1]["err_sigma"] == pytest.approx(0.5)


def test_fast_profile_is_the_cheapest_within_the_bound_including_its_uncertainty() -> None:
    rows = _rows([(20.0, 0.1, 1000), (20.2, 0.1, 50), (20.1, 0.1, 200), (22.0, 0.1, 10), (20.5, 0.3, 20)])
    fast = t.choose_fast(rows, bound=0.03, speedup=10)
    assert fast is rows[1]  # 22.0 is 10 % off; 20.5 +/- 0.3 could be 4 % off
    assert t.choose_fast(_rows([(20.0, 0.1, 1000), (25.0, 0.1, 10)]), 0.03, 10) is None
    slow = t.choose_fast(_rows([(20.0, 0.1, 1000), (20.1, 0.1, 500)]), 0.03, 10)
    assert slow is not None and slow["cost_s"] == 500  # within the bound but not 10x cheaper: reported


def test_loop_lines_are_summed(tmp_path: Path) -> None:
    (tmp_path / "log.liggghts").write_text(
        "run 100\nLoop time of 2.0 on 1 procs for 1000 steps with 500 atoms, finish time x\n"
        "Loop time of 1.5 on 1 procs for 500 steps with 400 atoms\nLoop time of bad\n")
    secs, psteps, procs = t.loop_stats(tmp_path)
    assert secs == pytest.approx(3.5) and psteps == 1000 * 500 + 500 * 400 and procs == 1


def test_quick_grid_scenes_are_valid_and_the_reference_is_the_costliest() -> None:
    for kind in ("hopper", "tumbler"):
        grid = t.GRIDS["quick"][kind]
        pts = t.points_for(kind, grid, base_dt=0.15)
        est = {p: t.estimate_s(kind, t.scene_data(p, None)) for p in pts}
        assert max(est, key=est.get) == pts[0]
