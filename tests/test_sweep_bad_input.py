"""Bad sweep files through the CLI: each is refused before anything runs, with one line
naming the key, exit status 1, no traceback and no output folder.

The scene-level checks (types, NaN, sizes, geometry, injection) have their own suite in
test_scene_validation.py; here they reach the scenes through a sweep's base and points.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import pytest
import yaml

from granflow.sweep import local, slurm

from test_sweep import BASE  # the same tiny base scene as the API-level sweep tests

GRID = {"material.friction": [0.3, 0.5]}


def sweep(**sections: Any) -> dict[str, Any]:
    return {"base": copy.deepcopy(BASE), "grid": copy.deepcopy(GRID)} | sections


def base_with(key: str, value: Any) -> dict[str, Any]:
    """A sweep whose inline base scene has ``key`` (dotted) set to ``value``."""
    data = sweep()
    node = data["base"]
    *parents, last = key.split(".")
    for p in parents:
        node = node.setdefault(p, {})
    node[last] = value
    return data


# (sweep mapping or raw bytes, text the one-line error must contain)
CASES: list[tuple[Any, str]] = [
    # the file itself
    (b"", "sweep file is empty"),
    (b"\x00\x01\x02binary", "binary content"),
    (b"\xff\xfe not utf-8", "not a UTF-8 text file"),
    (b"grid: [unclosed\n", "invalid YAML"),
    (b"- a\n- list\n", "a sweep must be a YAML mapping"),
    (b"!!python/object/apply:os.system ['id']\n", "invalid YAML"),
    (b"base: a.yaml\ngrid: {material.friction: [0.3]}\ngrid: {material.friction: [0.5]}\n",
     "key 'grid' given twice (first on line 2)"),
    # top level
    ({"grid": GRID}, "'base' is missing"),
    (sweep(grdi=GRID), "unknown top-level key 'grdi'"),
    (sweep(name="a b"), "name: 'a b' must be"),
    (sweep(name="x; shell id"), "name: 'x; shell id' must be"),
    (sweep(repeats=0), "repeats: must be an integer"),
    (sweep(repeats=-2), "repeats"),
    (sweep(repeats=1.5), "repeats"),
    (sweep(repeats="3"), "repeats"),
    ({"base": 3, "grid": GRID}, "base: must be a scene mapping or a path"),
    # base paths stay in the sweep's folder
    ({"base": "../outside.yaml", "grid": GRID}, "leaves the sweep file's folder"),
    ({"base": "sub/../../outside.yaml", "grid": GRID}, "leaves the sweep file's folder"),
    ({"base": "/etc/passwd", "grid": GRID}, "absolute path"),
    ({"base": "link.yaml", "grid": GRID}, "leaves the sweep file's folder"),  # symlink to ../outside.yaml
    ({"base": "", "grid": GRID}, "base: empty path"),
    ({"base": "missing.yaml", "grid": GRID}, "cannot read scene file"),
    # grid / zip / points
    (sweep(grid={"material.friction": []}), "non-empty list"),
    (sweep(grid={"material.friction": 0.3}), "non-empty list"),
    (sweep(grid={"material friction": [0.3]}), "dotted scene key"),
    (sweep(grid={"material.friction": [0.3]}, zip={"material.friction": [0.4]}), "both grid and zip"),
    (sweep(zip={"material.restitution": [0.3, 0.4], "material.density": [1000]}), "equal lengths"),
    (sweep(points=[{"material.friction": 0.3}]), "also in grid"),
    (sweep(grid={"material.frictoin": [0.3]}), "frictoin"),
    (sweep(grid={"material.friction": [0.3, float("nan")]}), "material.friction"),
    (sweep(grid={"material.friction": [0.3, float("inf")]}), "material.friction"),
    (sweep(grid={"material.friction": [0.3, -0.2]}), "material.friction"),
    (sweep(grid={"material.friction": [0.3, "high"]}), "material.friction"),
    (sweep(grid={"geometry.orifice_diameter": [0.016, 0.0]}), "orifice_diameter"),
    (sweep(grid={"geometry.orifice_diameter": [0.016, 0.05]}), "orifice"),  # wider than the silo
    (sweep(grid={"particles.diameter": [0.004, -0.001]}), "particles.diameter"),
    (sweep(points=[{"name": "p1; shell rm -rf /"}]), "name: value"),
    (sweep(points=[{"description": "ok\nshell id"}]), "description: must be one line"),
    (sweep(points=[{"engine": "liggghts; shell id"}]), "engine: value"),
    (sweep(points=[{"run.timestep_fraction": 5.0}]), "run.timestep_fraction: timestep"),
    # the base scene, inline
    (base_with("material.youngs_modulus", float("nan")), "material.youngs_modulus"),
    (base_with("material.poisson_ratio", 0.7), "material.poisson_ratio"),
    (base_with("geometry.silo_diameter", -0.04), "geometry.silo_diameter"),
    (base_with("geometry.kind", "funnel"), "geometry: geometry 'kind'"),
    (base_with("particles.count", 0), "particles.count"),
    (base_with("materail.friction", 0.4), "materail"),
    # slurm section
    (sweep(slurm={"partition": "short; rm -rf /"}), "slurm.partition"),
    (sweep(slurm={"account": "$(whoami)"}), "slurm.account"),
    (sweep(slurm={"time": "1h"}), "slurm.time"),
    (sweep(slurm={"max_concurrent": 0}), "max_concurrent"),
    (sweep(slurm={"qos": "high"}), "unknown key 'qos'"),
    (sweep(slurm={"extra": ["#SBATCH --mem=4G; rm -rf /"]}), "refused"),
    (sweep(slurm={"extra": ["echo hi"]}), "refused"),
    (sweep(slurm={"extra": ["#SBATCH --array=0-9"]}), "sets --array itself"),
    (sweep(slurm={"modules": ["gcc; reboot"]}), "modules"),
    (sweep(slurm={"python": "python3"}), "absolute path"),
]


@pytest.mark.parametrize("data, expect", CASES, ids=[f"{i:02d}-{c[1][:40]}" for i, c in enumerate(CASES)])
def test_bad_sweep_is_one_line_and_launches_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch, data: Any,
                                                   expect: str) -> None:
    from granflow.cli import main

    def launched(*a: Any, **k: Any) -> None:
        raise AssertionError("a bad sweep file reached the executor")

    monkeypatch.setattr(local, "run_local", launched)
    monkeypatch.setattr(slurm, "run_slurm", launched)
    folder = tmp_path / "study"
    folder.mkdir()
    (tmp_path / "outside.yaml").write_text(yaml.safe_dump(BASE))
    os.symlink(tmp_path / "outside.yaml", folder / "link.yaml")
    f = folder / "bad.yaml"
    f.write_bytes(data if isinstance(data, bytes) else yaml.safe_dump(data, allow_unicode=True).encode())
    out = tmp_path / "runs"
    rc = main(["sweep", str(f), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1
    assert err and [ln for ln in err if ln.startswith("granflow: error: ")] == [err[-1]], err
    assert expect in err[-1], err[-1]
    assert "Traceback" not in "\n".join(err)
    assert not out.exists()


def test_the_suite_is_large_enough() -> None:
    assert len(CASES) >= 40


def test_a_base_file_beside_the_sweep_file_is_accepted(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """The control case: the same folder layout with an allowed base path gets through to the dry run."""
    from granflow.cli import main

    monkeypatch.setattr(local, "run_local", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "b.yaml").write_text(yaml.safe_dump(BASE))
    f = tmp_path / "ok.yaml"
    f.write_text(yaml.safe_dump({"base": "scenes/b.yaml", "grid": GRID}))
    (tmp_path / "no-results").mkdir()
    rc = main(["sweep", str(f), "--out", str(tmp_path / "runs"), "--dry-run", "--results", str(tmp_path / "no-results")])
    out = capsys.readouterr().out
    assert rc == 0 and "2 points, 2 to run" in out
    # what each point will cost is said before anything runs (no finished or recorded run to time it by)
    assert out.count("particle-steps (no finished or recorded liggghts run to time it by)") == 2


def test_a_scene_warning_shared_by_the_points_is_shown_once(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """A warning every point's scene gives (a timestep fraction above 20 %) is one line naming
    all the points; one that only some give names those."""
    from granflow.cli import main

    monkeypatch.setattr(local, "run_local", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    f = tmp_path / "warn.yaml"
    data = base_with("run.timestep_fraction", 0.5)
    data["grid"] = {"material.friction": [0.3, 0.4, 0.5]}
    f.write_text(yaml.safe_dump(data))
    assert main(["sweep", str(f), "--out", str(tmp_path / "runs"), "--dry-run"]) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if "timestep" in ln]
    assert len(err) == 1 and err[0].startswith("granflow: warning: all 3 sweep points: run.timestep_fraction"), err
    data = sweep(grid={"run.timestep_fraction": [0.1, 0.5]})
    f.write_text(yaml.safe_dump(data))
    assert main(["sweep", str(f), "--out", str(tmp_path / "runs"), "--dry-run"]) == 0
    err = [ln for ln in capsys.readouterr().err.splitlines() if "timestep" in ln]
    assert err == [ln for ln in err if ln.startswith("granflow: warning: sweep point 1 (run.timestep_fraction=0.5)")]
    assert len(err) == 1, err
