"""A Dask sweep of 1,000 Shrimp designs (the optimum at two states each) on one local worker
process and on two, single-threaded each; the cluster start is not timed.

    python crates/python/bench/dask_sweep.py [DESIGNS]
"""

import pathlib
import sys
import time

from distributed import Client, LocalCluster

from quasistatic import dask as qsd

ROOT = pathlib.Path(__file__).resolve().parents[3]


def run(workers: int, grid: dict) -> float:
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        # Warm the workers (import, first task) before timing.
        qsd.sweep(ROOT / "models" / "shrimp.ron", {"max_trq": [1.0] * workers}, states=["flat"], client=client)
        t = time.perf_counter()
        df = qsd.sweep(ROOT / "models" / "shrimp.ron", grid, metric="optimize",
                       states=["step_front", "slope10"], chain="exact", client=client)
        dt = time.perf_counter() - t
        assert len(df) == 2 * len(grid["max_trq"]) * len(grid["m_body"])
        return dt


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    grid = {"max_trq": [1.0 + 2.0 * i / (n // 10) for i in range(n // 10)],
            "m_body": [2.0 + 0.1 * j for j in range(10)]}
    one = run(1, grid)
    two = run(2, grid)
    print(f"dask: {n} designs x 2 states: 1 worker {one:.2f} s, 2 workers {two:.2f} s, speed-up {one / two:.2f}x")


if __name__ == "__main__":
    main()
