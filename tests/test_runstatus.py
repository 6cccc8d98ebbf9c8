"""`granflow status`: where run directories stand, read without touching them. The states
of a real run (running, killed, resumed, complete) are checked in test_faults.py; here the
progress arithmetic, the lock probe and the search for run directories."""

from __future__ import annotations

from pathlib import Path

import pytest

from granflow.run import rundir
from granflow.engines.logwatch import LogState
from granflow.scene.plan import make_plan
from granflow.run.status import _attempt_state, holder, progress, run_dirs
from granflow.scene.loading import load_scene

SCENES = Path(__file__).resolve().parent / "scenes"


def test_drum_progress_counts_spin_up_then_measurement_and_the_time_left():
    scene = load_scene(SCENES / "tiny_tumbler.yaml")
    plan = make_plan(scene)
    start = 1000
    spun = plan.kind.spinup_steps // 4
    st = LogState(step=start + spun, phase="rotate")
    # the last long run command did 2000 steps in 4 s: 500 steps/s (not the short one after it)
    out = progress(scene, plan, st, {"spinup_start": str(start)}, [(1.0, 10), (4.0, 2000), (0.5, 20)])
    assert out.startswith(f"spin-up {spun * plan.dt:.3g} of {plan.kind.spinup_steps * plan.dt:.3g} s")
    left_s = (plan.kind.spinup_steps - spun + plan.kind.rotate_steps) / 500.0
    minutes = round(left_s / 60)
    assert (f"about {minutes // 60} h {minutes % 60:02d} min left" if minutes >= 60
            else f"about {max(minutes, 1)} min left") in out and "500 steps/s" in out
    # one chunk run through a pause (twice as long) among the last three long ones does not set the speed
    paused = progress(scene, plan, st, {"spinup_start": str(start)}, [(4.0, 2000), (8.0, 2000), (4.0, 2000)])
    assert "500 steps/s" in paused
    m0 = start + plan.kind.spinup_steps
    st = LogState(step=m0 + plan.kind.rotate_steps // 2, phase="measure")
    out = progress(scene, plan, st, {"spinup_start": str(start), "measure_start": str(m0)}, [])
    assert out == f"measuring {plan.kind.rotate_steps // 2 * plan.dt:.3g} of {plan.kind.rotate_steps * plan.dt:.3g} s"
    # before the rotation, only the phase and the step: fill and settle end on a criterion
    assert progress(scene, plan, LogState(step=42, phase="settle"), {}, [(4.0, 2000)]) == "settle, step 42"


def test_a_resumed_attempt_counts_from_the_first_attempt_s_marks_and_its_own_speed(tmp_path: Path):
    # the first attempt started measuring at step 1000 and checkpointed at 5000; an older deck
    # re-marked the resumed measurement at its own first step, which must not restart the count
    (tmp_path / "log.part001.liggghts").write_text(
        "GRANFLOW PHASE measure\nGRANFLOW MARK measure_start 1000\n"
        "Loop time of 8.0 on 1 procs for 4000 steps with 10 atoms\nGRANFLOW RESTART measure 5000\n")
    (tmp_path / "log.liggghts").write_text(
        "GRANFLOW PHASE measure\nGRANFLOW MARK measure_start 5000\nStep Atoms\n5000 10\n"
        "Loop time of 2.0 on 1 procs for 2000 steps with 10 atoms\nStep Atoms\n7000 10\n")
    st, marks, loops = _attempt_state(tmp_path, "log.liggghts")
    assert st.step == 7000 and marks["measure_start"] == "1000" and loops == [(2.0, 2000)]
    (tmp_path / "log.liggghts").write_text("GRANFLOW PHASE measure\nStep Atoms\n5000 10\n")
    assert _attempt_state(tmp_path, "log.liggghts")[2] == [(8.0, 4000)]  # none yet: the last attempt's
    # a resume into the spin-up: an earlier attempt's fill (few contacts, fast) does not set its speed
    (tmp_path / "log.part002.liggghts").write_text(
        "GRANFLOW PHASE fill\nLoop time of 1.0 on 1 procs for 4000 steps with 10 atoms\n"
        "GRANFLOW PHASE rotate\nLoop time of 10.0 on 1 procs for 2000 steps with 10 atoms\n"
        "GRANFLOW PHASE fill\nLoop time of 1.0 on 1 procs for 4000 steps with 10 atoms\n")
    (tmp_path / "log.liggghts").write_text("GRANFLOW PHASE rotate\nStep Atoms\n9000 10\n")
    assert _attempt_state(tmp_path, "log.liggghts")[2] == [(10.0, 2000)]
    (tmp_path / "log.liggghts").write_text("GRANFLOW PHASE measure\nStep Atoms\n9000 10\n")
    assert _attempt_state(tmp_path, "log.liggghts")[2] == [(8.0, 4000)]  # the first attempt's measure
    (tmp_path / "log.liggghts").write_text("GRANFLOW PHASE settle\nStep Atoms\n9000 10\n")
    assert _attempt_state(tmp_path, "log.liggghts")[2] == [(1.0, 4000), (10.0, 2000), (1.0, 4000)]  # none settled


def test_hopper_progress_is_in_seconds_of_discharge_at_most_the_scene_duration():
    scene = load_scene(SCENES / "tiny_hopper.yaml")
    plan = make_plan(scene)
    n = round(0.25 / plan.dt)
    out = progress(scene, plan, LogState(step=500 + n, phase="discharge"), {"discharge_start": "500"}, [])
    assert out == f"discharge 0.25 of {scene.run.discharge.duration:.3g} s (at most)"


def test_pile_progress_is_the_lift_in_seconds_then_the_rest():
    scene = load_scene(SCENES / "tiny_pile.yaml")
    plan = make_plan(scene)
    lift = plan.kind.lift_steps
    assert lift > 0
    out = progress(scene, plan, LogState(step=900 + lift // 2, phase="lift"), {"lift_start": "900"},
                   [(2.0, 1000)])
    assert out.startswith(f"lift {lift // 2 * plan.dt:.3g} of {lift * plan.dt:.3g} s, then the heap settles")
    left_min = max(round((lift - lift // 2) / 500.0 / 60), 1)
    assert f"about {left_min} min left at 500 steps/s" in out
    rest = progress(scene, plan, LogState(step=900 + lift + 5, phase="rest"), {"lift_start": "900"}, [(2.0, 1000)])
    assert rest.startswith("the heap settles (at most") and "left" not in rest


def test_holder_sees_a_held_lock_and_leaves_a_free_one_free(tmp_path: Path):
    d = tmp_path / "hopper-x"
    assert holder(d) is None  # no lock file
    with rundir.locked(d):
        who = holder(d)
        assert who is not None and who.split()[0] == str(__import__("os").getpid())
    assert holder(d) is None
    with rundir.locked(d):  # the probe did not keep it
        pass


def test_an_engine_still_ending_after_its_run_is_not_a_run_going(tmp_path: Path):
    # an engine (or OpenMPI's orted) inherits the run's lock and may outlive the run by a moment
    import fcntl
    import os

    from granflow.core import processes

    d = tmp_path / "hopper-x"
    with rundir.locked(d):
        child = processes.start(["sleep", "30"])
        assert holder(d) is not None  # the run itself is going
    try:
        fd = os.open(d / rundir.LOCK, os.O_RDONLY)
        with pytest.raises(BlockingIOError):  # the lock is still held, by the child alone
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        os.close(fd)
        assert holder(d) is None
    finally:
        child.kill()
        child.wait()


def test_run_dirs_are_found_below_the_folder_but_not_inside_attempts_kept_aside(tmp_path: Path):
    for p in ("a/hopper-1", "a/b/tumbler-2", rundir.SUPERSEDED + "/hopper-3-x", "a/hopper-1/dump/deep"):
        (tmp_path / p).mkdir(parents=True)
    for p in ("a/hopper-1", "a/b/tumbler-2", rundir.SUPERSEDED + "/hopper-3-x", "a/hopper-1/dump/deep"):
        (tmp_path / p / rundir.SCENE_JSON).write_text("{}")
    assert run_dirs(tmp_path) == [tmp_path / "a/b/tumbler-2", tmp_path / "a/hopper-1"]


@pytest.mark.parametrize("args", [["status", "{tmp}"], ["status", "{tmp}", "--all", "--json"]])
def test_cli_status_of_an_empty_folder(tmp_path: Path, capsys, args):
    from granflow.cli import main

    assert main([a.format(tmp=tmp_path) for a in args]) == 0
    out = capsys.readouterr().out
    assert ("no run directories" in out) if "--json" not in args else out.strip() == "[]"
    assert main(["status", str(tmp_path / "missing")]) == 1


def test_cli_status_lists_a_run_below_two_named_folders_once(tmp_path: Path, capsys):
    from granflow.cli import main

    d = tmp_path / "runs" / "bench" / "hopper-1"
    d.mkdir(parents=True)
    (d / rundir.SCENE_JSON).write_text("{}")
    assert main(["status", str(tmp_path / "runs"), str(tmp_path / "runs" / "bench"), "--all"]) == 0
    out = capsys.readouterr().out
    assert out.count("runs/bench/hopper-1 ") == 1 and out.strip().endswith("1 unreadable"), out


def test_cli_prune_checks_every_folder_before_removing_anything(tmp_path: Path, capsys):
    from granflow.cli import main

    kept = tmp_path / "runs" / rundir.SUPERSEDED / "hopper-1-20261214T000000Z"
    kept.mkdir(parents=True)
    (kept / "log.liggghts").write_text("x")
    assert main(["prune", str(tmp_path / "runs"), str(tmp_path / "missing"), "--yes"]) == 1
    assert "missing is not a folder of run directories" in capsys.readouterr().err and kept.exists()
    # named twice (the folder and the one holding it): removed once, no error the second time
    assert main(["prune", str(tmp_path), str(tmp_path / "runs"), "--yes"]) == 0
    assert capsys.readouterr().out.count("removed ") == 1 and not kept.exists()


def test_a_run_stopped_by_the_user_is_interrupted_not_failed(tmp_path: Path):
    """granflow records a Ctrl-C or SIGTERM in failed.json (type KeyboardInterrupt, no
    manifest); status calls that run interrupted, and a real error still failed."""
    import json
    import shutil

    from granflow.run.status import status_of

    d = tmp_path / "hopper-1"
    d.mkdir()
    shutil.copy(SCENES / "tiny_hopper.yaml", d / rundir.SCENE_YAML)
    (d / rundir.FAILED).write_text(json.dumps({"status": "failed", "error": "KeyboardInterrupt",
                                               "type": "KeyboardInterrupt"}))
    st = status_of(d)
    assert st.state == "interrupted" and "runs again from the start" in st.detail
    (d / rundir.FAILED).write_text(json.dumps({"status": "failed", "error": "ERROR: Lost atoms",
                                               "type": "EngineError"}))
    st = status_of(d)
    assert st.state == "failed" and "Lost atoms" in st.detail
