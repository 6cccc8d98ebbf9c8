"""The CLI with each engine: relative output folders, --engine override, engine listing."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCENES = Path(__file__).resolve().parent / "scenes"


@pytest.mark.lammps
def test_lammps_run_with_a_relative_out_folder(tmp_path):
    # the in-process LAMMPS runner changes the working directory while it runs
    p = subprocess.run([sys.executable, "-m", "granflow", "run", str(SCENES / "tiny_hopper.yaml"),
                        "--engine", "lammps", "--out", "runs", "--json", "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    data = json.loads(p.stdout)
    d = Path(data["run_dir"])
    assert d.is_absolute() and d.parent == (tmp_path / "runs").resolve()
    assert (d / "in.lammps").exists() and (d / "manifest.json").exists() and not (d / "meshes").exists()
    assert data["results"]["mass_rate_kg_s"] > 0


@pytest.mark.liggghts
@pytest.mark.lammps
def test_engines_lists_both_with_versions():
    p = subprocess.run([sys.executable, "-m", "granflow", "engines", "--json"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = {r["engine"]: r for r in json.loads(p.stdout)}
    assert "LIGGGHTS-PUBLIC 3.8.0" in rows["liggghts"]["version"]
    assert rows["lammps"]["version"].startswith("LAMMPS (") and rows["lammps"]["GRANULAR"] is True


def test_a_reader_that_goes_away_gets_no_error_line(tmp_path):
    """`granflow check SCENE | head -1`: the pipe closes before granflow writes; no
    "Broken pipe" error and no traceback on stderr."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "granflow", "check", str(SCENES / "tiny_hopper.yaml")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # before the interpreter has even started
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert "Broken pipe" not in err and "Traceback" not in err and "BrokenPipeError" not in err


def test_the_help_texts_constants_match_the_analysis():
    """granflow.cli.analysis states two defaults without importing the analysis (start-up time)."""
    from granflow.analysis.stopping import CHECK_ROWS
    from granflow.cli import analysis
    from granflow.kinds.hopper import DischargePhase

    assert analysis.CHECK_ROWS_HELP == CHECK_ROWS
    assert analysis.MIN_DURATION_HELP == DischargePhase.model_fields["min_duration"].default
