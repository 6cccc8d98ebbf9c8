"""Real Slurm: the test cluster itself, and sweeps submitted to it as job arrays."""

from __future__ import annotations

import subprocess
from pathlib import Path

try:  # tests/ is a plain folder (pytest puts it on sys.path) or a package
    from slurm_cluster import SlurmCluster, slurm_cluster, wait_for_jobs  # noqa: F401 (fixture)
except ImportError:  # pragma: no cover
    from tests.slurm_cluster import SlurmCluster, slurm_cluster, wait_for_jobs  # noqa: F401


def test_cluster_runs_a_throttled_array(slurm_cluster: SlurmCluster, tmp_path: Path) -> None:
    """sbatch --array=0-3%2 --wrap: four tasks run and each writes its own output file."""
    res = subprocess.run(
        ["sbatch", "--parsable", "--array=0-3%2", f"--chdir={tmp_path}",
         "--output=task_%a.out", "--wrap", 'echo "task=$SLURM_ARRAY_TASK_ID job=$SLURM_ARRAY_JOB_ID"'],
        env=slurm_cluster.env, capture_output=True, text=True, timeout=30)
    assert res.returncode == 0, res.stderr
    job_id = res.stdout.strip().split(";")[0]
    assert job_id.isdigit()
    wait_for_jobs(job_id, slurm_cluster.env, timeout_s=60)
    outputs = sorted(tmp_path.glob("task_*.out"))
    assert [p.name for p in outputs] == [f"task_{i}.out" for i in range(4)], slurm_cluster.log_tails()
    for i, p in enumerate(outputs):
        assert p.read_text().strip() == f"task={i} job={job_id}"
