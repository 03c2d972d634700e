"""The same workflow on a real SLURM cluster (one node, started by .ci/run), against a local run.

Run with ``pytest -m slurm`` after ``bash ../shared/tools/start-local-slurm.sh``: the test
fails (it is not skipped) when no SLURM answers.
"""

import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pandas as pd
import pytest
import xarray as xr
from numpy.testing import assert_array_equal

pytestmark = pytest.mark.slurm

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / ".test" / "config" / "sweep.yaml"


def _snakemake(workdir, *args, timeout=900):
    # outside timeout with SIGINT: Snakemake then cancels its SLURM jobs and exits, so a run
    # whose jobs are lost fails within minutes instead of waiting forever
    cases = f"cases_dir={ROOT / 'config' / 'cases'}"
    command = ["timeout", "-s", "INT", "-k", "60", str(timeout), sys.executable, "-m", "snakemake",
               "--snakefile", str(ROOT / "Snakefile"), "--directory", str(workdir),
               "--configfile", str(SWEEP), "--config", cases, *args]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0, (
        f"snakemake failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}"
    )
    return done


@pytest.fixture(scope="module")
def slurm():
    if shutil.which("sinfo") is None:
        pytest.fail(
            "no SLURM here: start one with `bash ../shared/tools/start-local-slurm.sh` (as .ci/run does)"
        )
    done = subprocess.run(["sinfo", "-h", "-o", "%P %a"], capture_output=True, text=True, check=False)
    if done.returncode != 0 or "up" not in done.stdout:
        pytest.fail(f"SLURM does not answer: {done.stdout} {done.stderr}")


def test_sweep_runs_as_slurm_jobs_and_matches_the_local_run(slurm, tmp_path):
    prefix = f"vbitest{uuid.uuid4().hex[:8]}"
    cluster, local = tmp_path / "cluster", tmp_path / "local"
    _snakemake(
        cluster, "--profile", str(ROOT / "profiles" / "slurm"), "--slurm-jobname-prefix", prefix,
        "--slurm-init-seconds-before-status-checks", "5", "--latency-wait", "5", "--jobs", "4",
    )  # fmt: skip
    _snakemake(local, "--profile", str(ROOT / "profiles" / "default"), "--cores", "2")

    records = subprocess.run(
        ["squeue", "--states=all", "-h", "-o", "%j|%k|%T"], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    ours = [line.split("|") for line in records if line.startswith(prefix)]
    simulate = [state for _, comment, state in ours if comment.startswith("rule_simulate_peaks")]
    assert len(simulate) == 3, f"expected the 3 batches as SLURM jobs, SLURM knows: {ours}"
    assert set(simulate) == {"COMPLETED"}
    assert any(comment.startswith("rule_aggregate") for _, comment, _ in ours)

    with (
        xr.open_dataset(cluster / "results" / "sweep.nc") as on_cluster,
        xr.open_dataset(local / "results" / "sweep.nc") as on_machine,
    ):
        assert on_cluster.sizes == on_machine.sizes and on_cluster.dynamic_amplification.size == 40
        for name in on_machine.data_vars:
            assert_array_equal(on_cluster[name].values, on_machine[name].values, err_msg=name)
    assert_array_equal(
        pd.read_csv(cluster / "results" / "sweep_peaks.csv").values,
        pd.read_csv(local / "results" / "sweep_peaks.csv").values,
    )
