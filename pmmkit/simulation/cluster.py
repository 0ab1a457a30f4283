"""Dask clusters whose workers run a batch at the speed of a plain process.

Dask's nanny starts each worker process with the variables of its configuration
``distributed.nanny.pre-spawn-environ`` set, and its default there is
``MALLOC_TRIM_THRESHOLD_=65536``. glibc reads that variable once, when the process starts:
with it, glibc hands the free memory at the top of its heap back to the system as soon as it
exceeds 64 KiB, and setting it at all turns off glibc's sliding threshold for large blocks
(blocks above 128 KiB are then mapped and unmapped by the system on every allocation). A batch
of manoeuvres allocates and frees thousands of such arrays per time step, and runs 2-3x
slower in a process started with the variable set (benchmarks/results_dask.md).
``LocalCluster(env=...)`` and ``distributed.nanny.environ`` set variables after the worker
process has started, too late for glibc.

:func:`dask_config` is the configuration that removes the variable from the workers'
environment (glibc's default behaviour); :func:`local_cluster` starts a ``LocalCluster`` under
it. Its workers keep the setting when the nanny restarts them. Give the configuration before a
cluster's workers are started::

    import dask
    from pmmkit.simulation.cluster import dask_config
    dask.config.set(dask_config())          # before the first LocalCluster of the process

or for a ``dask worker`` started from a shell, in its Dask configuration (YAML)::

    distributed:
      nanny:
        pre-spawn-environ:
          MALLOC_TRIM_THRESHOLD_: null

Dask itself is optional (``pip install "pmmkit[dask]"``): this module imports it inside its
functions only.
"""

from __future__ import annotations

import os
import warnings

from pmmkit.errors import PmmkitWarning

__all__ = ["TRIM_VARIABLE", "dask_config", "local_cluster"]

#: The glibc variable Dask sets in its workers by default.
TRIM_VARIABLE = "MALLOC_TRIM_THRESHOLD_"

_KEY = "distributed.nanny.pre-spawn-environ." + TRIM_VARIABLE


def dask_config() -> dict:
    """The Dask configuration under which a nanny starts its workers without
    ``MALLOC_TRIM_THRESHOLD_`` (glibc's default memory behaviour).

    Returns
    -------
    dict
        ``{"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}``, for
        ``dask.config.set``: a None value removes the variable from what the nanny sets
        before it starts a worker process. The other variables of Dask's default (one BLAS
        thread per worker) stay.
    """
    return {_KEY: None}


def local_cluster(n_workers: int = 2, threads_per_worker: int = 1, **kwargs):
    """A ``dask.distributed.LocalCluster`` of worker processes without Dask's
    ``MALLOC_TRIM_THRESHOLD_`` (see the module's text).

    Parameters
    ----------
    n_workers : int
        Worker processes (default 2, one a core of the project machine).
    threads_per_worker : int
        Threads of each worker (default 1: a chunk of a batch holds the GIL).
    **kwargs
        Any other keyword of ``LocalCluster`` (``dashboard_address=None`` is the default
        here: no web server); ``processes`` must stay True, the setting is one of worker
        processes.

    Returns
    -------
    distributed.LocalCluster
        A running cluster; use it as a context manager, with ``Client(cluster)`` and
        ``client.get_executor()`` as the ``executor`` of a batch.

    Warns
    -----
    PmmkitWarning
        When this process has ``MALLOC_TRIM_THRESHOLD_`` in its environment: a worker
        process inherits it (the shell set it, or a Dask cluster started earlier in this
        process with Dask's default configuration, whose nanny sets it in the process
        that starts the workers).
    """
    if not kwargs.get("processes", True):
        raise ValueError("local_cluster: the setting is one of worker processes; "
                         "processes=False runs the workers in this process")
    # deferred: Dask is an optional dependency (pmmkit[dask])
    import dask
    from distributed import LocalCluster

    if TRIM_VARIABLE in os.environ:
        warnings.warn(f"the workers inherit {TRIM_VARIABLE}={os.environ[TRIM_VARIABLE]} from "
                      "this process (set by the shell, or by a Dask cluster started earlier in "
                      "this process with Dask's default configuration): a batch runs up to 3x "
                      f"slower with it; start the process without it, or call "
                      "dask.config.set(pmmkit.simulation.cluster.dask_config()) before the "
                      "first cluster", PmmkitWarning, stacklevel=2)
    kwargs.setdefault("dashboard_address", None)
    # the nanny reads the configuration when it is made (inside LocalCluster's start) and
    # keeps it for every restart of its worker
    with dask.config.set(dask_config()):
        return LocalCluster(n_workers=n_workers, threads_per_worker=threads_per_worker,
                            processes=True, **kwargs)
