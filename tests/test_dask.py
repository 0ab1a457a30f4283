"""Batches on Dask distributed (``pip install "pmmkit[dask]"``): a LocalCluster of two worker
processes gives the indices of the in-process batch, to the last bit; pmmkit's clusters
(pmmkit.simulation.cluster) start their workers without Dask's MALLOC_TRIM_THRESHOLD_."""

import numpy as np
import pytest

distributed = pytest.importorskip("dask.distributed")

from pmmkit.simulation.manoeuvres import simulate_batch  # noqa: E402

pytestmark = pytest.mark.slow  # starts a LocalCluster of two worker processes


def test_a_batch_on_a_local_dask_cluster_equals_the_in_process_batch(kvlcc2):
    rng = np.random.default_rng(2)
    B = 16
    mc = kvlcc2.with_values(Yv=-0.315 * (1 + 0.05 * rng.standard_normal(B)),
                            Nr=-0.049 * (1 + 0.05 * rng.standard_normal(B)))
    kw = dict(rudder_deg=35.0, side=np.where(rng.random(B) < 0.5, "starboard", "port"),
              chunk_size=4)
    here = simulate_batch(mc, "turning", **kw)
    from pmmkit.simulation.cluster import local_cluster

    # pmmkit's cluster (a LocalCluster of two worker processes): one with Dask's default
    # configuration would also leave MALLOC_TRIM_THRESHOLD_ in this process's environment,
    # for every process the later tests start
    with local_cluster(n_workers=2, threads_per_worker=1) as cluster, \
            distributed.Client(cluster) as client:
        with distributed.get_task_stream(client) as stream:
            there = simulate_batch(mc, "turning", executor=client.get_executor(), **kw)
        # four chunks of four ships, each one task on a worker of the cluster
        assert len(stream.data) == 4
        assert {t["worker"] for t in stream.data} <= set(client.scheduler_info()["workers"])
    assert set(there) == set(here)
    for k in here:
        assert np.array_equal(there[k], here[k], equal_nan=True), k


def test_a_pmmkit_cluster_starts_its_workers_without_the_trim_threshold(monkeypatch):
    """local_cluster: the workers' environment has no MALLOC_TRIM_THRESHOLD_ (Dask's default
    65536 makes a batch 2-3x slower; benchmarks/results_dask.md), Dask's other variables stay,
    and the process that starts them is left without it too."""
    import os

    from pmmkit.simulation.cluster import TRIM_VARIABLE, local_cluster

    monkeypatch.delenv(TRIM_VARIABLE, raising=False)
    with local_cluster(n_workers=2) as cluster, distributed.Client(cluster) as client:
        env = client.run(lambda: {k: os.environ.get(k) for k in (TRIM_VARIABLE,
                                                                  "OPENBLAS_NUM_THREADS")})
        client.restart()  # the nanny keeps the setting for a new worker process
        again = client.run(lambda: os.environ.get(TRIM_VARIABLE))
    assert len(env) == 2
    assert all(e[TRIM_VARIABLE] is None for e in env.values()), env
    expected = os.environ.get("OPENBLAS_NUM_THREADS", "1")  # Dask's default, or this process'
    assert all(e["OPENBLAS_NUM_THREADS"] == expected for e in env.values()), env
    assert set(again.values()) == {None}
    assert TRIM_VARIABLE not in os.environ


def test_a_pmmkit_cluster_says_when_its_workers_inherit_the_trim_threshold(monkeypatch):
    import os

    from pmmkit.errors import PmmkitWarning
    from pmmkit.simulation.cluster import TRIM_VARIABLE, local_cluster

    monkeypatch.setenv(TRIM_VARIABLE, "65536")
    with pytest.warns(PmmkitWarning, match="inherit MALLOC_TRIM_THRESHOLD_=65536"):
        cluster = local_cluster(n_workers=1)
    with cluster, distributed.Client(cluster) as client:
        env = client.run(lambda: os.environ.get(TRIM_VARIABLE))
    assert set(env.values()) == {"65536"}  # the warning is true: a child inherits it
