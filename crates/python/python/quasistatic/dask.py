"""Design sweeps on a Dask cluster: the grid of ``quasistatic.sweep`` in chunks of designs,
the model text shipped once per worker, one DataFrame equal row for row to the local run.

>>> from quasistatic import dask as qsd
>>> df = qsd.sweep("models/shrimp.ron", params={"max_trq": [1.0, 2.0]},
...                metric="optimize", states=["flat", "step_front"])      # doctest: +SKIP

Without ``client`` it starts a ``LocalCluster`` (one single-threaded worker process per
core) for the call; with ``client=Client("tcp://scheduler:8786")`` it runs on that cluster,
whose workers need ``pip install quasistatic`` of the same version. A worker that dies is
replaced and its chunks run again (Dask's ``allowed-failures``); a chunk that raises is
retried ``retries`` times.
"""

from __future__ import annotations

import math
import os
import pickle
from typing import Any, Dict, List, Optional, Sequence

from . import _native
from ._sweep import Job, columns_of, prepare

__all__ = ["sweep", "submit", "SweepFutures"]


def _chunk_rows(text: str, job: Job, start: int, designs: List[List[float]]) -> bytes:
    """One task: the rows of a chunk of designs, on the worker's thread (Dask gives the
    parallelism), as columns (the client then joins lists instead of walking 20,000 rows in
    Python: 0.29 s of a 10,000-design sweep, on the client alone), pickled: Dask walks a
    returned list or dict element by element, which cost more than the designs themselves
    (1.1 s for 20,000 rows against 0.07 s as bytes)."""
    rows = job.run(designs, offset=start, parallel=False, text=text)
    return pickle.dumps(columns_of(rows), protocol=pickle.HIGHEST_PROTOCOL)


class SweepFutures:
    """A sweep submitted to a cluster: ``futures`` (one per chunk) and :meth:`result`."""

    def __init__(self, job: Job, futures: list, client, owned=None) -> None:
        self.job = job
        self.futures = futures
        self.client = client
        self._owned = owned

    def result(self):
        """Waits for every chunk and returns the table (closing a cluster started for it)."""
        try:
            parts = self.client.gather(self.futures)
            # The chunks' columns come pickled by this module's own tasks (`_chunk_rows`).
            return self.job.frame_columns([pickle.loads(part) for part in parts])
        finally:
            if self._owned is not None:
                client, cluster = self._owned
                client.close()
                cluster.close()


def submit(model, params, metric: str = "optimize", states: Optional[Sequence[Optional[str]]] = None,
           client=None, chunk: Optional[int] = None, retries: int = 2, **options) -> SweepFutures:
    """Submits a sweep (see :func:`sweep`) and returns at once."""
    job = prepare(model, params, metric, states, **options)
    owned = None
    if client is None:
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
        owned = (client, cluster)
    try:
        n = len(job.designs)
        if chunk is None:
            workers = max(1, sum(client.nthreads().values()))
            chunk = max(1, math.ceil(n / (4 * workers)))
        if chunk < 1:
            raise ValueError(f"chunk is {chunk}\nhelp: give a positive number of designs per task")
        # The model text goes to every worker once; the tasks refer to it.
        text = client.scatter(job.text, broadcast=True)
        slim = Job("", job.file, job.names, [], job.metric, job.options)
        starts = list(range(0, n, chunk))
        futures = client.map(
            _chunk_rows,
            [text] * len(starts),
            [slim] * len(starts),
            starts,
            [job.designs[s:s + chunk] for s in starts],
            retries=retries,
            pure=False,
        )
    except BaseException:
        if owned is not None:
            owned[0].close()
            owned[1].close()
        raise
    return SweepFutures(job, futures, client, owned)


def sweep(model, params, metric: str = "optimize", states: Optional[Sequence[Optional[str]]] = None,
          client=None, chunk: Optional[int] = None, retries: int = 2, **options):
    """:func:`quasistatic.sweep` on a Dask cluster: the same arguments, the same table.

    ``client``: a ``distributed.Client`` (None starts a local cluster for the call);
    ``chunk``: designs per task (default: about four tasks per worker thread); ``retries``:
    how often a chunk that raised runs again.
    """
    return submit(model, params, metric, states, client=client, chunk=chunk, retries=retries, **options).result()
