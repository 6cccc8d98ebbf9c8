"""The session fixture of a real one-node Slurm (benchmarks/slurm_cluster.py holds the cluster
itself, which the chaos soak uses too) and a stand-in scene runner for the executor's tests;
test modules import them (``from tests.slurm_cluster import slurm_cluster``)."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from benchmarks.slurm_cluster import ClusterUnavailable, SlurmCluster, ensure_installed, wait_for_jobs  # noqa: F401


@pytest.fixture(scope="session")
def slurm_cluster() -> Iterator[SlurmCluster]:
    """A running one-node Slurm; ``SLURM_CONF`` points at it while the session lasts."""
    root = Path(tempfile.mkdtemp(prefix="granflow-slurm-"))
    os.chmod(root, 0o755)
    cluster = SlurmCluster(root)
    try:
        ensure_installed()
        cluster.start()
    except ClusterUnavailable as err:
        cluster.stop()
        from conftest import part_unavailable

        part_unavailable(f"cannot start a test Slurm cluster: {err}")
    old = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(cluster.conf)
    try:
        yield cluster
    finally:
        if old is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = old
        cluster.stop()
        shutil.rmtree(root, ignore_errors=True)


# ---------------------------------------------------------------- stand-in scene runner

STANDIN_RUNNER = '''#!{python}
"""Stand-in for 'python -m granflow run POINT --out OUT --np N --quiet' (unit tests only).

Writes <out>/<kind>-<id>/manifest.json with results {{"friction_x10": ...}} after
STANDIN_DELAYS[tag] (or STANDIN_DELAY) seconds; exits 3 for point tags listed in STANDIN_FAIL; logs
'start TAG' / 'end TAG' lines to <out>/standin-runs.log.
"""
import json, os, sys, time
from pathlib import Path
import yaml
from granflow.scene.loading import scene_from_dict

args = sys.argv[1:]
assert args[:3] == ["-m", "granflow", "run"], args
point, out = Path(args[3]), Path(args[args.index("--out") + 1])
tag = point.stem
log = out / "standin-runs.log"
out.mkdir(parents=True, exist_ok=True)
with open(log, "a") as fh:
    fh.write(f"start {{tag}}\\n")
data = yaml.safe_load(point.read_text())
scene = scene_from_dict(data)
delays = json.loads(os.environ.get("STANDIN_DELAYS", "{{}}"))
time.sleep(float(delays.get(tag, os.environ.get("STANDIN_DELAY", "0"))))
if tag in os.environ.get("STANDIN_FAIL", "").split(","):
    sys.exit(3)
run_dir = out / f"{{scene.geometry.kind}}-{{scene.scene_id()}}"
run_dir.mkdir(parents=True, exist_ok=True)
manifest = {{"scene_id": scene.scene_id(), "np": int(args[args.index("--np") + 1]),
            "results": {{"friction_x10": data["material"]["friction"] * 10, "nested": {{"a": 1}}}}}}
(run_dir / "manifest.json").write_text(json.dumps(manifest))
with open(log, "a") as fh:
    fh.write(f"end {{tag}}\\n")
'''


def write_standin_runner(path: Path) -> Path:
    """Write the stand-in runner as an executable 'python' that only knows 'granflow run'."""
    import sys

    path.write_text(STANDIN_RUNNER.format(python=sys.executable))
    path.chmod(0o755)
    return path


def standin_modules(monkeypatch: pytest.MonkeyPatch) -> None:
    """Give the sweep store the stand-in runner's rules for a complete run and its directory."""
    import json
    import types

    from granflow.sweep import store

    rundir = types.ModuleType("standin_rundir")

    def is_complete(run_dir: Path) -> bool:
        try:
            return "results" in json.loads((Path(run_dir) / "manifest.json").read_text())
        except (OSError, ValueError):
            return False

    rundir.is_complete = is_complete  # type: ignore[attr-defined]
    rundir.read_results = lambda rd: json.loads((Path(rd) / "manifest.json").read_text())["results"]  # type: ignore[attr-defined]
    monkeypatch.setattr(store, "rundir", rundir)
    monkeypatch.setattr(store, "run_dir_for", lambda scene, out: Path(out) / f"{scene.geometry.kind}-{scene.scene_id()}")
