"""What a run will cost, said before it starts: particle-steps from the plan, core hours at
the rate this machine's finished runs reached."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from granflow.run.cost import MIN_WORK, Rate, core_hours, describe, measured_rate, work
from granflow.scene.loading import load_scene
from granflow.scene.plan import make_plan

ROOT = Path(__file__).resolve().parent.parent


def fake_run(root: Path, name: str, *, engine="liggghts", kind="tumbler", n=10_000, steps=100_000,
             cpu=500.0, np=1, manifest=True) -> None:
    d = root / name
    d.mkdir(parents=True)
    (d / "plan.json").write_text(json.dumps({"n_particles": n}))
    if manifest:
        (d / "manifest.json").write_text(json.dumps({"engine": engine, "kind": kind, "np": np, "steps": steps,
                                                     "engine_cpu_s": cpu}))


def test_work_and_core_hours():
    assert work(30_000, 400_000) == 1.2e10
    assert core_hours(3.6e9, Rate(1e6, 1)) == pytest.approx(1.0)


def test_the_rate_is_the_median_of_the_finished_heavy_one_rank_runs_of_the_engine_and_kind(tmp_path):
    fake_run(tmp_path, "a", cpu=500.0)  # 1e9 particle-steps in 500 s: 2e6 per s
    fake_run(tmp_path, "b", cpu=1000.0)  # 1e6
    fake_run(tmp_path, "c", cpu=250.0)  # 4e6
    fake_run(tmp_path, "tiny", n=100, steps=1000, cpu=0.01)  # start-up more than stepping: left out
    fake_run(tmp_path, "two-ranks", np=2, cpu=1.0)
    fake_run(tmp_path, "lammps", engine="lammps", cpu=1.0)
    fake_run(tmp_path, "unfinished", cpu=1.0, manifest=False)
    fake_run(tmp_path, "hopper", kind="hopper", cpu=100.0)
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "manifest.json").write_text("{")
    assert work(100, 1000) < MIN_WORK
    assert measured_rate(tmp_path, "liggghts", "tumbler") == Rate(2e6, 3, "tumbler")
    assert measured_rate(tmp_path, "liggghts", "pile") == Rate(3e6, 4, None)  # no pile run: every kind
    assert measured_rate(tmp_path, "lammps", "tumbler") == Rate(1e9, 1, "tumbler")
    assert measured_rate(tmp_path / "none", "liggghts") is None


def test_check_says_what_the_scene_will_cost(tmp_path):
    scene = load_scene(ROOT / "inputs" / "tumbler.yaml")
    plan = make_plan(scene)
    steps = plan.kind.spinup_steps + plan.kind.rotate_steps
    fake_run(tmp_path, "a", n=plan.n_particles, steps=steps, cpu=3600.0)  # one core-hour for this very work
    line = describe(scene, plan, tmp_path)
    assert f"{plan.n_particles} particles x up to {steps} steps (rotate and measure)" in line
    assert "about 1 core-hours" in line and "1 finished liggghts tumbler run(s)" in line
    p = subprocess.run([sys.executable, "-m", "granflow", "check", str(ROOT / "inputs" / "tumbler.yaml"),
                        "--runs", str(tmp_path / "none")], capture_output=True, text=True)
    assert p.returncode == 0 and "no finished liggghts run in" in p.stdout, p.stdout + p.stderr
