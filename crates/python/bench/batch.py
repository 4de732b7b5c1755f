"""10,000 Shrimp states through ``Pipeline.optimize_batch`` from Python, against the same
batch from Rust (``cargo run --release --example optimize_batch``).

    python crates/python/bench/batch.py [N] [CHAIN] [--rust]

with ``--rust`` it also runs the Rust example (release build) and prints the ratio.
"""

import os
import pathlib
import subprocess
import sys
import time

import quasistatic as qs

ROOT = pathlib.Path(__file__).resolve().parents[3]


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    n = int(args[0]) if args else 10_000
    chain = args[1] if len(args) > 1 else "exact"
    p = qs.Pipeline.load(ROOT / "models" / "shrimp.ron")
    t = time.perf_counter()
    states = [p.state("step_front", set={"pitch": 0.1 * i / n}) for i in range(n)]
    build = time.perf_counter() - t
    best = float("inf")
    results = []
    for _ in range(10):
        # The previous results freed before the clock starts, as the Rust side drops them.
        results = None
        t = time.perf_counter()
        results = p.optimize_batch(states, chain=chain)
        best = min(best, time.perf_counter() - t)
    solved = sum(r.status == "solved" for r in results)
    print(f"python: {n} states, chain {chain}: {best:.3f} s ({best * 1e6 / n:.1f} us a state), "
          f"{solved} solved; building the states took {build:.3f} s")
    if "--rust" in sys.argv:
        out = subprocess.run(
            ["cargo", "run", "--release", "--locked", "--quiet", "--example", "optimize_batch", "--", str(n), chain],
            cwd=ROOT, check=True, capture_output=True, text=True,
        ).stdout
        print(out.strip())
        rust = float(out.split(": ")[2].split(" s")[0])
        print(f"python / rust = {best / rust:.3f}")


if __name__ == "__main__":
    main()
