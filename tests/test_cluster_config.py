"""The Dask configuration of pmmkit's clusters (pmmkit.simulation.cluster), without Dask: the
setting is a plain mapping, and a cluster of threads is refused (tests/test_dask.py starts
real clusters when Dask is installed)."""

import pytest

from pmmkit.simulation.cluster import TRIM_VARIABLE, dask_config, local_cluster


def test_the_configuration_removes_only_the_trim_threshold_from_the_workers():
    assert TRIM_VARIABLE == "MALLOC_TRIM_THRESHOLD_"
    assert dask_config() == {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def test_the_configuration_is_the_one_dask_reads():
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    with dask.config.set(dask_config()):
        env = dask.config.get("distributed.nanny.pre-spawn-environ")
        assert env[TRIM_VARIABLE] is None
        assert "OMP_NUM_THREADS" in env  # Dask's other defaults are kept
    # and it was set for the block only
    assert dask.config.get("distributed.nanny.pre-spawn-environ")[TRIM_VARIABLE] is not None


def test_a_cluster_of_threads_is_refused():
    with pytest.raises(ValueError, match="worker processes"):
        local_cluster(processes=False)
