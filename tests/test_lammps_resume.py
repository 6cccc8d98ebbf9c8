"""LAMMPS runs resume from their checkpoints: SIGKILL of a tiny real run, then ``run_scene`` again.

LAMMPS runs in-process, so the process killed is ``granflow run`` itself (as a node failure
would). The resumed run must start from a restart file (resumed.json, a resume deck with
``read_restart``, no fill or settle in its log) and give what the uninterrupted run gives:
on LAMMPS 22 Jul 2025 a restart is bit-reproducible here, so the joined outputs are equal.
"""

from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from granflow.run import rundir
from granflow.run.pipeline import run_dir_for, run_scene
from granflow.kinds.tumbler import spinup_split
from granflow.scene.plan import make_plan
from granflow.run.resume import CannotResume, Checkpoint, resume_context
from granflow.scene.loading import load_yaml, scene_from_dict
from test_faults import start_run, wait_for_line  # the same helpers as the LIGGGHTS fault tests

pytestmark = pytest.mark.lammps

SCENES = Path(__file__).resolve().parent / "scenes"



def lammps_scene(kind: str) -> dict:
    d = copy.deepcopy(load_yaml(SCENES / f"tiny_{kind}.yaml"))
    d["engine"] = "lammps"
    d["material"].pop("rolling_model", None)
    if kind == "hopper":
        # checkpoints every 2 table chunks (0.1 s); no early stop, so both runs end at the same step
        d["run"]["restart_interval"] = 0.1
        d["run"]["discharge"]["target_rel_error"] = None
    else:
        d["run"]["rotate"] = {"spinup": 0.1, "duration": 0.6, "target_stderr_deg": None}
        d["run"]["restart_interval"] = 0.25
    return d


def kill_mid_run(data: dict, tmp_path: Path, prefix: str) -> Path:
    """Start ``granflow run`` on the scene, SIGKILL it once the log has ``prefix``; the run directory."""
    f = tmp_path / "scene.yaml"
    f.write_text(yaml.safe_dump(data))
    out = tmp_path / "runs"
    d = run_dir_for(scene_from_dict(data), out)
    proc = start_run(f, out)
    wait_for_line(d, prefix, proc, timeout=300, log_name="log.lammps")
    os.kill(proc.pid, signal.SIGKILL)  # the engine runs inside this process
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not rundir.is_complete(d) and not (d / "manifest.json").exists()
    return d


def assert_resumed_not_rerun(r, d: Path, phase: str) -> int:
    resumed = json.loads((d / "resumed.json").read_text())
    assert r.manifest["resumed_from"] == resumed and len(resumed) == 1
    ck = resumed[0]
    assert ck["phase"] == phase and ck["deck"] == "in.resume001.lammps"
    assert ck["file"] == f"restart/{phase}.{ck['step']}.bin"
    assert not (d / "restart").exists()  # checkpoints are removed once the run is complete
    deck = (d / ck["deck"]).read_text()
    assert f"read_restart    {ck['file']}" in deck and "create_box" not in deck
    log = (d / "log.lammps").read_text()
    assert "GRANFLOW PHASE fill" not in log and ("GRANFLOW PHASE settle" in log) == (phase == "settle")
    assert (d / "log.part001.lammps").exists()  # the killed attempt's log is kept
    return ck["step"]


def assert_verified(d: Path) -> None:
    assert rundir.is_complete(d) and rundir.verify(d) == []
    p = subprocess.run([sys.executable, "-m", "granflow", "verify", str(d)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_sigkill_mid_discharge_then_resume_equals_uninterrupted(tmp_path):
    data = lammps_scene("hopper")
    ref = run_scene(scene_from_dict(data), tmp_path / "ref", progress=False)
    d = kill_mid_run(data, tmp_path, "GRANFLOW RESTART discharge")
    r = run_scene(scene_from_dict(data), tmp_path / "runs", progress=False)
    assert not r.reused
    step = assert_resumed_not_rerun(r, d, "discharge")
    plan = make_plan(scene_from_dict(data))
    s0 = int(next(ln.split()[3] for ln in (d / "log.part001.lammps").read_text().splitlines()
                  if ln.startswith("GRANFLOW MARK discharge_start")))
    assert step > s0
    # rows up to the checkpoint are the killed attempt's, the rest the resumed run's: one table,
    # equal to the uninterrupted run's (m0, n0 carried with the checkpoint; LAMMPS is bit-reproducible)
    a = np.loadtxt(d / "massflow.txt", comments="#")
    b = np.loadtxt(ref.run_dir / "massflow.txt", comments="#")
    assert a.shape == b.shape and np.all(np.diff(a[:, 0]) > 0)
    assert a[-1, 0] > (step - s0) * plan.dt
    np.testing.assert_array_equal(a, b)
    assert r.results["mass_rate_kg_s"] == ref.results["mass_rate_kg_s"]
    assert r.results["mass_rate_stderr_kg_s"] == ref.results["mass_rate_stderr_kg_s"]
    assert (d / "settled.dump").read_bytes() == (ref.run_dir / "settled.dump").read_bytes()
    assert_verified(d)


def test_sigkill_mid_rotation_then_resume_equals_uninterrupted(tmp_path):
    data = lammps_scene("tumbler")
    ref = run_scene(scene_from_dict(data), tmp_path / "ref", progress=False)
    d = kill_mid_run(data, tmp_path, "GRANFLOW RESTART measure")
    r = run_scene(scene_from_dict(data), tmp_path / "runs", progress=False)
    step = assert_resumed_not_rerun(r, d, "measure")
    # the drum angle continues from t_start of the killed attempt
    t_start = next(ln.split()[3] for ln in (d / "log.part001.lammps").read_text().splitlines()
                   if ln.startswith("GRANFLOW MARK rotate_start_time"))
    assert f"variable        t_start equal {t_start}" in (d / "in.resume001.lammps").read_text()
    frames = sorted(p.name for p in (ref.run_dir / "dump").glob("frame.*.dump"))
    assert sorted(p.name for p in (d / "dump").glob("frame.*.dump")) == frames
    assert any(int(n.split(".")[1]) > step for n in frames)
    # every frame, before and after the checkpoint, is the uninterrupted run's own
    assert all((d / "dump" / n).read_bytes() == (ref.run_dir / "dump" / n).read_bytes() for n in frames)
    assert r.results["frames"] == ref.results["frames"]
    assert r.results["angle_deg"] == ref.results["angle_deg"]
    assert_verified(d)


def test_lammps_checkpoint_without_its_values_is_run_again(tmp_path):
    """A checkpoint whose log lacks m0 and n0 (or the drum's t_start) cannot be resumed: run again."""
    data = lammps_scene("hopper")
    scene = scene_from_dict(data)
    plan = make_plan(scene)
    ck = Checkpoint("discharge", 5000, "restart/discharge.5000.bin", {"discharge_start": "2196"}, 0, [])
    with pytest.raises(CannotResume, match="lacks"):
        resume_context(scene, plan, ck)
    ok = resume_context(scene, plan, Checkpoint("discharge", 5000, ck.file, ck.marks, 0,
                                                ["0.0094247779607694506", "900"]))
    assert ok["m0"] == repr(0.0094247779607694506) and ok["n0"] == 900 and ok["s0"] == 2196
    tum = scene_from_dict(lammps_scene("tumbler"))
    with pytest.raises(CannotResume):
        resume_context(tum, make_plan(tum), Checkpoint("measure", 9000, "restart/measure.9000.bin",
                                                       {"measure_start": "4633"}, 0, []))


def test_run_scene_reruns_a_lammps_run_whose_checkpoint_cannot_be_resumed(tmp_path):
    data = lammps_scene("hopper")
    scene = scene_from_dict(data)
    from granflow.run.pipeline import EngineWarning, render

    d = run_dir_for(scene, (tmp_path / "runs").resolve())
    render(scene, d)
    # an interrupted attempt whose checkpoint line lacks m0 and n0 (as an older deck would print it)
    (d / "log.lammps").write_text("GRANFLOW MARK discharge_start 2196\nGRANFLOW RESTART discharge 5000\n")
    (d / "restart" / "discharge.5000.bin").write_bytes(b"LammpS RestartT\0" + bytes(48))  # a header, no more
    with pytest.warns(EngineWarning, match="cannot resume .*running it again from the start"):
        r = run_scene(scene, tmp_path / "runs", progress=False)
    assert r.manifest["resumed_from"] == [] and not (d / "resumed.json").exists()
    assert "GRANFLOW PHASE fill" in (d / "log.lammps").read_text()
    assert rundir.verify(d) == []


def test_sigkill_mid_spinup_then_resume_equals_uninterrupted(tmp_path):
    # a spin-up of two measuring chunks (0.25 s each) checkpoints like the measuring loop
    data = lammps_scene("tumbler")
    data["run"]["rotate"] = {"spinup": 0.5, "duration": 0.25, "target_stderr_deg": None}
    ref = run_scene(scene_from_dict(data), tmp_path / "ref", progress=False)
    d = kill_mid_run(data, tmp_path, "GRANFLOW RESTART spinup")
    r = run_scene(scene_from_dict(data), tmp_path / "runs", progress=False)
    assert_resumed_not_rerun(r, d, "spinup")
    deck = (d / "in.resume001.lammps").read_text()
    t_start = next(ln.split()[3] for ln in (d / "log.part001.lammps").read_text().splitlines()
                   if ln.startswith("GRANFLOW MARK rotate_start_time"))
    full, rem = spinup_split(make_plan(scene_from_dict(data)))  # one full chunk and a remainder
    assert f"variable        t_start equal {t_start}" in deck and "spinup_loop" not in deck
    assert full == 1 and f"run             {rem} post no" in deck
    frames = sorted(p.name for p in (ref.run_dir / "dump").glob("frame.*.dump"))
    assert frames and sorted(p.name for p in (d / "dump").glob("frame.*.dump")) == frames
    assert all((d / "dump" / n).read_bytes() == (ref.run_dir / "dump" / n).read_bytes() for n in frames)
    assert r.results["angle_deg"] == ref.results["angle_deg"]
    assert_verified(d)


@pytest.mark.parametrize("kind", ["hopper", "tumbler"])
def test_sigkill_while_settling_then_resume_equals_uninterrupted(tmp_path, kind):
    data = lammps_scene(kind)
    data["run"].setdefault("settle", {})["checkpoint_psteps"] = 5e4  # every chunk of these tiny beds
    data["run"]["settle"]["min_time"] = 0.05  # five chunks at least, so the kill lands in the settle
    assert make_plan(scene_from_dict(data)).settle_ckpt_every == 1
    ref = run_scene(scene_from_dict(data), tmp_path / "ref", progress=False)
    d = kill_mid_run(data, tmp_path, "GRANFLOW RESTART settle")
    r = run_scene(scene_from_dict(data), tmp_path / "runs", progress=False)
    assert_resumed_not_rerun(r, d, "settle")
    deck = (d / "in.resume001.lammps").read_text()
    assert "create_atoms" not in deck and "GRANFLOW SETTLED" in (d / "log.lammps").read_text()
    # the settle goes on from its checkpoint: what follows is the uninterrupted run's, bit for bit
    if kind == "hopper":
        assert "wall_plug" in deck
        assert (d / "settled.dump").read_bytes() == (ref.run_dir / "settled.dump").read_bytes()
        np.testing.assert_array_equal(np.loadtxt(d / "massflow.txt", comments="#"),
                                      np.loadtxt(ref.run_dir / "massflow.txt", comments="#"))
        assert r.results["mass_rate_kg_s"] == ref.results["mass_rate_kg_s"]
    else:
        frames = sorted(p.name for p in (ref.run_dir / "dump").glob("frame.*.dump"))
        assert frames and frames == sorted(p.name for p in (d / "dump").glob("frame.*.dump"))
        assert all((d / "dump" / n).read_bytes() == (ref.run_dir / "dump" / n).read_bytes() for n in frames)
        assert r.results["angle_deg"] == ref.results["angle_deg"]
    assert_verified(d)
