"""The one place that opens a Dask client for the package's jobs.

A job with ``threads`` cores starts ``LocalCluster(n_workers=threads, threads_per_worker=1)``
(processes, no dashboard), so ``snakemake --cores 2`` never runs more than two busy workers; with
a scheduler address the same tasks go to an existing cluster instead.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator

__all__ = ["dask_client"]


@contextlib.contextmanager
def dask_client(threads: int, scheduler: str | None = None) -> Iterator:
    """A ``distributed.Client`` on a local cluster of ``threads`` single-threaded workers, or on
    ``scheduler`` when given; closed (and the cluster shut down) on exit."""
    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            client = stack.enter_context(Client(scheduler))
        else:
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=int(threads),
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                )
            )
            client = stack.enter_context(Client(cluster))
        yield client
