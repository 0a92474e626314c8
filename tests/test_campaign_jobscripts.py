"""Batch job scripts for --cluster pbs / sge / lsf / slurm, checked without a batch system.

Only Slurm runs for real here (tests/test_campaign_slurm.py); for the other schedulers the test
renders the job script dask-jobqueue would submit from our options and checks every directive a
campaign's ``cluster:`` section sets: queue, account/project, wall time in the scheduler's own
format, memory, and the run's MPI ranks booked as CPUs while the Dask worker keeps one thread.
"""

from pathlib import Path

import pytest

dask_jobqueue = pytest.importorskip("dask_jobqueue")

from silo_lmp.campaign import CampaignError  # noqa: E402
from silo_lmp.campaign.engine import _lsf_walltime, jobqueue_options  # noqa: E402
from silo_lmp.campaign.spec import Cluster, campaign_from_dict  # noqa: E402

#: directives expected for queue "debug", account "proj42", 00:30:00, 3GB, 2 ranks per run
EXPECTED = {
    "slurm": ["#SBATCH -p debug", "#SBATCH -A proj42", "#SBATCH --cpus-per-task=2", "#SBATCH --mem=3G",
              "#SBATCH -t 00:30:00"],
    "pbs": ["#PBS -q debug", "#PBS -A proj42", "#PBS -l select=1:ncpus=2:mem=3GB", "#PBS -l walltime=00:30:00"],
    "sge": ["#$ -q debug", "#$ -P proj42", "#$ -l h_rt=00:30:00", "#$ -pe smp 2"],
    "lsf": ["#BSUB -q debug", '#BSUB -P "proj42"', "#BSUB -n 2", "#BSUB -W 00:30"],
}


def job_script(kind: str, tmp_path: Path, **over) -> str:
    spec = Cluster(kind=kind, queue="debug", account="proj42", walltime="00:30:00", memory="3GB",
                   job_extra=("-pe smp 2",) if kind == "sge" else (), **over)
    name, kw = jobqueue_options(spec, ranks=2, folder=tmp_path)
    kw.pop("local_directory")  # a cluster option, not a job option
    job = getattr(dask_jobqueue, name).job_cls(scheduler="tcp://127.0.0.1:8786", name="w", **kw)
    return job.job_script()


@pytest.mark.parametrize("kind", sorted(EXPECTED))
def test_job_script_books_queue_account_walltime_memory_and_ranks(kind, tmp_path):
    script = job_script(kind, tmp_path)
    lines = script.splitlines()
    for directive in EXPECTED[kind]:
        assert directive in lines, f"{kind}: {directive!r} missing from\n{script}"
    # one Dask thread per job: the run's ranks are mpirun's, not the worker's
    assert "--nthreads 1" in script
    assert str(tmp_path / "cluster-logs") in script


def test_lsf_walltime_is_hours_minutes():
    assert _lsf_walltime("01:30:00") == "01:30"
    assert _lsf_walltime("00:59:01") == "01:00"  # seconds round up: never book less than asked
    assert _lsf_walltime("90") == "90"  # already LSF's minutes


def test_bad_walltime_names_the_key():
    with pytest.raises(CampaignError, match=r"cluster\.walltime = '1h'.*hours:minutes:seconds"):
        campaign_from_dict({"scene": {"grains": {"n": 150}, "container": {"width": 12, "hole": 4}},
                            "cluster": {"kind": "pbs", "walltime": "1h"}}, source="c.yaml")
