"""Sweeps on Dask equal the local run row for row, also when a worker dies mid-sweep."""

import os
import signal
import time

import pandas as pd
import pytest

import quasistatic as qs
from conftest import model

distributed = pytest.importorskip("distributed")
from quasistatic import dask as qsd  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


GRID = {"max_trq": [1.0, 1.5, 2.0, 3.0], "k_fork": [10.0, 20.0, 40.0]}


def test_optimize_on_two_workers_equals_the_local_run(client):
    states = ["slope10", None]
    local = qs.sweep(model("three_wheels"), GRID, metric="optimize", states=states, chain="exact")
    remote = qsd.sweep(model("three_wheels"), GRID, metric="optimize", states=states,
                       chain="exact", client=client, chunk=5)
    assert len(local) == 24
    assert list(local.columns[:3]) == ["max_trq", "k_fork", "state"]
    assert {"status", "max_ratio"} <= set(local.columns)
    pd.testing.assert_frame_equal(local, remote, check_exact=True)


def test_a_capability_metric_on_two_workers_equals_the_local_run(client):
    grid = {"max_trq": [1.0, 2.0], "m_body": [8.0, 10.0]}
    local = qs.sweep(model("three_wheels"), grid, metric="gradeability", mus=[0.5, 1.0])
    remote = qsd.sweep(model("three_wheels"), grid, metric="gradeability", mus=[0.5, 1.0],
                       client=client, chunk=1)
    pd.testing.assert_frame_equal(local, remote, check_exact=True)


def test_a_worker_killed_mid_sweep_is_retried(client):
    # Enough work that a worker is still busy when the first chunk is back (a design costs
    # a fraction of a millisecond since designs share the model's structure).
    grid = {"max_trq": [1.0 + 0.002 * i for i in range(1000)], "m_body": [8.0, 9.0, 10.0]}
    states = ["step_front", "slope10", "flat"]
    job = qsd.submit(model("shrimp"), grid, metric="optimize", states=states, chain="exact",
                     client=client, chunk=40)
    futures = job.futures
    before = client.run(os.getpid)
    deadline = time.time() + 120
    while not any(f.done() for f in futures) and time.time() < deadline:
        time.sleep(0.01)
    busy = [w for w, tasks in client.processing().items() if tasks]
    assert busy, "no worker was busy: the sweep ended before a worker could be killed"
    os.kill(before[busy[0]], signal.SIGKILL)
    pending_at_kill = sum(not f.done() for f in futures)
    remote = job.result()
    assert pending_at_kill > 0
    assert set(client.run(os.getpid).values()) != set(before.values()), "the worker was not replaced"
    local = qs.sweep(model("shrimp"), grid, metric="optimize", states=states, chain="exact")
    assert len(remote) == 9000  # 1000 x 3 designs, 3 states each
    pd.testing.assert_frame_equal(local, remote, check_exact=True)
