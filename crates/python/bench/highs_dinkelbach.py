"""The certified optimum of the Shrimp against the strongest Python formulation the speed issue
names: Dinkelbach on one warm-started HiGHS model per state, on the same reduced system
``M U = R`` (``Pipeline.reduce``). Both minimise ``max_i |T_i| / N_i`` subject to
``N_i >= n_min`` and ``|m_k| <= max_trq``; the optima are checked to agree.

    pip install highspy            # not a test dependency
    python crates/python/bench/highs_dinkelbach.py [STATES]

It prints the median time per state of each, and their ratio, twice: end to end from Python
(the reduction included on both sides), and given the same ``M``, ``R`` (HiGHS on reduced
systems computed beforehand; ours the exact chain less the reduction it starts with, from
``Pipeline.bench``, timed in Rust). HiGHS's model is built once per state (``passModel``);
each Dinkelbach step changes the level's 12 coefficients and re-solves from the previous basis.
"""

import pathlib
import statistics
import sys
import time

import highspy
import numpy as np

import quasistatic as qs

ROOT = pathlib.Path(__file__).resolve().parents[3]
N_MIN = 0.01  # the chains' default n_min
MAX_TRQ = 0.5  # models/shrimp.ron's max_trq


def highs_dinkelbach(h: "highspy.Highs", reduced: dict) -> float:
    """The optimal max |T_i|/N_i by Dinkelbach on one HiGHS model (variables U, then t)."""
    m, r = reduced["M"], reduced["R"]
    unknowns = reduced["unknowns"]
    n = m.shape[1]
    col = {(u["joint"], u["kind"]): k for k, u in enumerate(unknowns)}
    wheels = [(col[(u["joint"], "normal")], col[(u["joint"], "tangential")])
              for u in unknowns if u["kind"] == "normal"]
    inf = highspy.kHighsInf
    lower = np.full(n + 1, -inf)
    upper = np.full(n + 1, inf)
    for k, u in enumerate(unknowns):
        if u["kind"] == "torque":
            lower[k], upper[k] = -MAX_TRQ, MAX_TRQ
        elif u["kind"] == "normal":
            lower[k] = N_MIN
    cost = np.zeros(n + 1)
    cost[n] = 1.0
    # Rows: M U = R, then +-T_i - lam N_i - t <= 0 (lam = 0 to start).
    rows = [list(zip(range(n), m[i])) for i in range(m.shape[0])]
    row_lower = list(r)
    row_upper = list(r)
    for ni, ti in wheels:
        for sign in (1.0, -1.0):
            rows.append([(ti, sign), (ni, 0.0), (n, -1.0)])
            row_lower.append(-inf)
            row_upper.append(0.0)
    lp = highspy.HighsLp()
    lp.num_col_ = n + 1
    lp.num_row_ = len(rows)
    lp.col_cost_ = cost
    lp.col_lower_ = lower
    lp.col_upper_ = upper
    lp.row_lower_ = np.array(row_lower)
    lp.row_upper_ = np.array(row_upper)
    # Column-wise (CSC) matrix; the level entries are kept even when zero.
    by_col = [[] for _ in range(n + 1)]
    for i, row in enumerate(rows):
        for j, v in row:
            if v != 0.0 or i >= m.shape[0]:
                by_col[j].append((i, v))
    start, index, value = [0], [], []
    for entries in by_col:
        for i, v in entries:
            index.append(i)
            value.append(v)
        start.append(len(index))
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.array(start)
    lp.a_matrix_.index_ = np.array(index)
    lp.a_matrix_.value_ = np.array(value)
    h.clearModel()
    h.passModel(lp)
    first = m.shape[0]
    # The first solve (level 0) gives a feasible point; its ratio starts Dinkelbach from
    # above, where the level problem's optimum t is negative until the ratio is optimal.
    lam = None
    for _ in range(50):
        for w, (ni, _) in enumerate(wheels):
            h.changeCoeff(first + 2 * w, ni, -(lam or 0.0))
            h.changeCoeff(first + 2 * w + 1, ni, -(lam or 0.0))
        h.run()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return float("nan")
        x = np.array(h.getSolution().col_value)
        t = x[n]
        ratio = max(abs(x[ti]) / x[ni] for ni, ti in wheels)
        if lam is not None and t >= -1e-9 * max(1.0, float(np.max(np.abs(r)))):
            return lam
        lam = ratio
    return float("nan")


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    p = qs.Pipeline.load(ROOT / "models" / "shrimp.ron")
    states = [p.state(name, set={"pitch": 0.1 * i / count})
              for i in range(count) for name in ("step_front", "slope10")]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    # Each in its own loop over the states, so that neither runs on the other's cold caches.
    # End to end, from Python: our exact chain (reduction, solution space, LPs, verification)
    # against the reduction from Python and Dinkelbach on HiGHS.
    # One untimed pass of each first: the first calls fill caches and per-thread buffers.
    for s in states[:50]:
        p.optimize(s, chain="exact")
        highs_dinkelbach(h, p.reduce(s))
    ours, theirs, results, optima = [], [], [], []
    for s in states:
        t = time.perf_counter()
        results.append(p.optimize(s, chain="exact"))
        ours.append(time.perf_counter() - t)
    for s in states:
        t = time.perf_counter()
        optima.append(highs_dinkelbach(h, p.reduce(s)))
        theirs.append(time.perf_counter() - t)
    # Given the same M, R: HiGHS from the reduced systems computed beforehand; ours the chain
    # less the reduction it starts with, both medians of Pipeline.bench (timed in Rust).
    reduced = [p.reduce(s) for s in states]
    theirs_given = []
    for r in reduced:
        t = time.perf_counter()
        highs_dinkelbach(h, r)
        theirs_given.append(time.perf_counter() - t)
    ours_given = []
    for s in states:
        b = p.bench(s, chain="exact", repeat=25)
        ours_given.append((b["optimize_us"] - b["reduce_us"]) * 1e-6)
    worst = max(abs(lam - r.max_ratio) / max(1.0, r.max_ratio)
                for lam, r in zip(optima, results) if r.status == "solved")
    a, b = statistics.median(ours), statistics.median(theirs)
    ga, gb = statistics.median(ours_given), statistics.median(theirs_given)
    print(f"{len(states)} Shrimp states, medians; optima agree to {worst:.1e}")
    print(f"  end to end (reduction included): exact chain from Python {a * 1e6:.1f} us, "
          f"HiGHS Dinkelbach {b * 1e6:.1f} us: {b / a:.0f}x")
    print(f"  given M, R: exact chain less its reduction {ga * 1e6:.1f} us, "
          f"HiGHS Dinkelbach {gb * 1e6:.1f} us: {gb / ga:.0f}x")


if __name__ == "__main__":
    main()
