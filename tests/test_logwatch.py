"""The log follower: incremental reads, warnings (one-line and LIGGGHTS' multi-line form), thermo rows."""

from __future__ import annotations

from pathlib import Path

from granflow.engines.logwatch import LogFollower

LOG = """LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26)
WARNING: 
\tThe contact model you specified is not located in any whitelist.
\tBecause of this the model will be run in an unoptimized version.

GRANFLOW PHASE fill
Step Atoms KinEng
       0        0            0
WARNING: Particle insertion: Less insertions than requested (./src/fix_insert.cpp:814)
     100       50    1.5e-06
Loop time of 0.5 on 1 procs for 100 steps with 50 atoms
"""


def test_multi_line_warning_is_one_warning_with_its_text(tmp_path: Path) -> None:
    p = tmp_path / "log.liggghts"
    p.write_text(LOG)
    st = LogFollower(p).poll()
    assert st.warnings == [
        "WARNING: The contact model you specified is not located in any whitelist. "
        "Because of this the model will be run in an unoptimized version.",
        "WARNING: Particle insertion: Less insertions than requested (./src/fix_insert.cpp:814)"]
    assert [r["Step"] for _, r in st.rows] == [0.0, 100.0] and st.phase == "fill"


def test_lines_arriving_in_pieces_give_the_same_state(tmp_path: Path) -> None:
    p = tmp_path / "log.liggghts"
    p.write_text("")
    f = LogFollower(p)
    for i in range(0, len(LOG), 7):
        with open(p, "a") as fh:
            fh.write(LOG[i:i + 7])
        f.poll()
    whole = LogFollower(p).poll()
    assert f.state.warnings == whole.warnings and f.state.rows == whole.rows


def test_finished_run_commands_are_kept_with_their_phase(tmp_path: Path) -> None:
    p = tmp_path / "log.lammps"
    p.write_text(LOG + "GRANFLOW PHASE discharge\nStep Atoms\n       0 50\n"
                 "Loop time of 2.25 on 2 procs for 400 steps with 48 atoms\nLoop time of bad\n")
    loops = LogFollower(p).poll().loops
    assert [tuple(lp) for lp in loops] == [(0.5, 1, 100, 50, "fill"), (2.25, 2, 400, 48, "discharge")]


def test_a_run_command_stopped_early_counts_the_steps_it_ran(tmp_path: Path) -> None:
    # granflow's stop ends a run command early; the engine still prints the planned count
    p = tmp_path / "log.liggghts"
    p.write_text("GRANFLOW PHASE rotate\nStep Atoms\n   16281 34150\n   17000 34150\n"
                 "WARNING: Forced restart written (./src/output.cpp:427)\n   17304 34150\n"
                 "Loop time of 13.2844 on 1 procs for 22580 steps with 34150 atoms\n"
                 "Step Atoms\n   17304 34150\n   19304 34150\nLoop time of 50.0 on 1 procs for 2000 steps with 34150 atoms\n")
    assert [(lp.seconds, lp.steps) for lp in LogFollower(p).poll().loops] == [(13.2844, 1023), (50.0, 2000)]


def test_a_warning_repeated_with_other_numbers_is_kept_once_with_its_count(tmp_path: Path) -> None:
    """LIGGGHTS' timestep check warns at every thermo row, each time with another percentage:
    the run's warnings (and what the command line shows) keep the first with a count."""
    log = tmp_path / "log.liggghts"
    log.write_text("".join(f"WARNING: time-step is {20 + k / 10:.1f} % of hertz time (./src/fix_check_timestep_gran.cpp:208)\n"
                           for k in range(378)) + "WARNING: Less insertions than requested (../fix_insert.cpp:123)\n")
    assert LogFollower(log).poll().warnings == [
        "WARNING: time-step is 20.0 % of hertz time (./src/fix_check_timestep_gran.cpp:208) (and 377 more like it)",
        "WARNING: Less insertions than requested (../fix_insert.cpp:123)"]
