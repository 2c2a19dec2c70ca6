"""Campaign executors: the local process pool and Dask give the same bit-identical records."""
import pytest

from navloop.study.campaign import run_campaign
from navloop.study.runs import RunSpec

SHORT = (("PursuitGuidance.duration_s", 30.0),)


def _strip(outcomes):
    return [{k: v for k, v in o.items() if k not in ("wall_time_s", "cpu_time_s")} for o in outcomes]


def test_dask_matches_the_process_pool(built_ssp, tmp_path):
    pytest.importorskip("dask.distributed")
    specs = [RunSpec(n, mode="uncompensated", seed=5, overrides=SHORT) for n in (1, 4)]
    local = run_campaign(specs, built_ssp, tmp_path / "local", workers=2, progress=False)
    dask = run_campaign(specs, built_ssp, tmp_path / "dask", workers=1, executor="dask", progress=False)
    assert [o["status"] for o in dask] == ["ok", "ok"]
    assert [o["isolated"] for o in dask] == [True, True]  # local Dask workers are not daemons
    assert _strip(local) == _strip(dask)


@pytest.mark.slow
def test_a_scheduler_address_runs_on_that_cluster_with_the_ssp_shipped(built_ssp, tmp_path):
    """`--scheduler ADDRESS` alone selects Dask (no --executor needed); the SSP goes to the
    workers with the tasks; the records equal the process pool's bit for bit."""
    pytest.importorskip("dask.distributed")
    import dask
    from dask.distributed import LocalCluster

    specs = [RunSpec(4, mode="both", seed=2, overrides=SHORT)]
    local = run_campaign(specs, built_ssp, tmp_path / "local", workers=1, progress=False)
    with dask.config.set({"distributed.worker.daemon": False}):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            remote = run_campaign(specs, built_ssp, tmp_path / "remote", scheduler=cluster.scheduler_address,
                                  progress=False)
    assert [o["status"] for o in remote] == ["ok"]
    assert _strip(local) == _strip(remote)
