"""The heap against the gap between its plates (granflow.study.pile_gap): the line's fit and the
gap it implies, on heaps of known answer (tan theta = tan 20 deg + 0.8 d / W)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from granflow.study.collect import RunRecord
from granflow.study.pile_gap import gap_series, gap_table, implied_gap
from granflow.study.pile_study import _mean


def heap(gap: float | None, angle: float, seed: int = 1, err: float = 0.3) -> RunRecord:
    geo = {"kind": "pile", "base_diameter": 0.04} | ({"plate_gap": gap} if gap else {})
    scene = {"name": "h", "geometry": geo, "particles": {"normal": {"mean": 0.001, "sd": 0.0002}},
             "run": {"seed": seed}}
    sid = f"{gap}-{seed}"
    return RunRecord(Path(f"/nowhere/pile-{sid}"), {"name": "h", "scene_id": sid},
                     {"angle_deg": angle, "angle_stderr_deg": err}, scene, "s")


def angle_at(w_d: float) -> float:
    return math.degrees(math.atan(math.tan(math.radians(20.0)) + 0.8 / w_d))


def test_the_gap_line_and_the_gap_it_implies():
    plated = [heap(w * 1e-3, angle_at(w)) for w in (5, 10, 15)]
    open_fills = [heap(None, 20.0 + dv, seed=s) for s, dv in ((1, -0.2), (2, 0.2))]
    pts = [(r, r.results["angle_deg"], 0.3) for r in plated]
    ser = gap_series(pts, open_fills + plated, _mean)
    assert ser is not None and ser.with_open and len(ser.points) == 4
    assert ser.fit.form == "tan" and ser.fit.theta_inf_deg == pytest.approx(20.0, abs=0.05)
    assert ser.fit.slope == pytest.approx(0.8, rel=0.02)
    w = implied_gap(ser, angle_at(8.0), 0.5)
    assert w.length_d == pytest.approx(8.0, rel=0.03) and w.low_d < 8.0 < w.high_d
    table = gap_table(ser, angle_at(8.0), 0.5)
    assert table.rows[0][1] == "open (no plates)" and "d/W" in table.note and "W = 8" in table.note


def test_no_line_from_one_gap_or_from_open_heaps_alone():
    one = heap(0.005, 27.0)
    assert gap_series([(one, 27.0, 0.5)], [one], _mean) is None  # one distance, no open heap
    assert gap_series([(heap(None, 20.0), 20.0, 0.3)], [], _mean) is None  # no plates at all
    other = heap(None, 20.0)
    other.scene["geometry"]["base"] = "smooth"  # another set-up: not this heap without plates
    assert gap_series([(one, 27.0, 0.5)], [one, other], _mean) is None


def test_a_line_that_does_not_describe_the_heaps_gives_no_gap():
    """Heaps that rise at once between any plates (a step, not 1/W) make a bad line: said."""
    plated = [heap(w * 1e-3, 26.0, err=0.3) for w in (5, 10, 15, 20)]
    pts = [(r, 26.0, 0.3) for r in plated]
    ser = gap_series(pts, [heap(None, 20.0, seed=s) for s in (1, 2)] + plated, _mean)
    note = gap_table(ser, 25.2, 0.8).note
    assert "does not describe these heaps" in note and "is not an answer" in note
