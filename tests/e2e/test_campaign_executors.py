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


def test_a_dask_worker_unpacks_each_ssp_once_and_adds_variants(built_ssp):
    """A worker process keeps one unpacked FMU set per SSP content for all its runs
    (`campaign._worker_inputs`), growing it for another system variant."""
    from navloop.study import campaign

    campaign._WORKER_SETS.clear()
    try:
        first, record = campaign._worker_inputs(RunSpec(4, mode="both"), str(built_ssp))
        again, _ = campaign._worker_inputs(RunSpec(1, mode="ideal"), str(built_ssp))
        assert first is again and first.variants == {"full"} and len(first.entries) == 5 and record
        truth, _ = campaign._worker_inputs(RunSpec(4, mode=None, variant="truth-navigation"), str(built_ssp))
        assert truth is first and first.variants == {"full", "truth-navigation"}
        assert len(campaign._WORKER_SETS) == 1
    finally:
        for fmus in campaign._WORKER_SETS.values():
            fmus.cleanup()
        campaign._WORKER_SETS.clear()
