"""The Python API: states, mobility, batches, placement and climbing, tables."""

import json
import math

import pytest

import quasistatic as qs
from conftest import model


def test_state_sets_and_closes():
    p = qs.Pipeline.load(model("shrimp"))
    s = p.state("step_front", set={"pitch": 0.07})
    assert s["pitch"] == 0.07
    assert s.name == "step_front"
    assert set(s.values) == set(p.variables)


def test_mobility_is_the_papers_count():
    p = qs.Pipeline.load(model("shrimp"))
    m = p.mobility(p.state("slope10"))
    assert m["grubler"]["formula"] == "MO = 6*18 - 5*14 - 4*1 - 3*7 - 2*6 = 1"
    assert m["rank"]["mobility"] == 1


def test_reduce_gives_numpy_arrays():
    p = qs.Pipeline.load(model("shrimp"))
    r = p.reduce(p.state("slope10"))
    assert r["M"].shape == (15, 20) and r["R"].shape == (15,)
    assert len(r["unknowns"]) == 20 and set(r["unknowns"][0]) == {"name", "part", "joint", "kind"}


def test_a_batch_equals_the_states_one_by_one():
    p = qs.Pipeline.load(model("shrimp"))
    states = [p.state("step_front", set={"pitch": 0.02 + 0.01 * i}) for i in range(12)]
    batch = p.optimize_batch(states, chain="exact")
    one = [p.optimize(s, chain="exact") for s in states]
    assert [(b.status, b.max_ratio, b.torques) for b in batch] == [(o.status, o.max_ratio, o.torques) for o in one]
    assert all(b.status == "solved" for b in batch)
    # The same results on the threads asked for; no thread at all is refused.
    for threads in (1, 2):
        on = p.optimize_batch(states, chain="exact", threads=threads)
        assert [(b.status, b.max_ratio, b.torques) for b in on] == [(o.status, o.max_ratio, o.torques) for o in one]
    with pytest.raises(ValueError, match="threads is 0"):
        p.optimize_batch(states, chain="exact", threads=0)


def test_bench_times_the_reduction_and_the_chain():
    p = qs.Pipeline.load(model("shrimp"))
    s = p.state("step_front")
    b = p.bench(s, chain="exact", repeat=20)
    assert set(b) == {"reduce_us", "optimize_us", "repeat", "status", "max_ratio"}
    assert b["repeat"] == 20 and b["status"] == "solved"
    # The chain reduces the state itself, then optimises and verifies.
    assert 0 < b["reduce_us"] < b["optimize_us"]
    assert b["max_ratio"] == p.optimize(s, chain="exact").max_ratio
    with pytest.raises(qs.QuasistaticError, match="timed runs"):
        p.bench(s, repeat=0)


def test_the_cone_measure_is_at_least_the_papers():
    p = qs.Pipeline.load(model("shrimp"))
    s = p.state("side_slope10")
    paper = p.optimize(s, chain="exact", measure="paper")
    cone = p.optimize(s, chain="exact", measure="cone")
    assert cone.max_ratio >= paper.max_ratio - 1e-9
    with pytest.raises(ValueError, match="slip measure"):
        p.optimize(s, measure="fast")


def test_place_and_climb_equal_the_cli(cli):
    p = qs.Pipeline.load(model("three_wheels"), params={"max_trq": 10.0})
    pos = p.place("flat", at=0.0)
    _, want = cli("place", model("three_wheels"), "--param", "max_trq=10", "--terrain", "flat")
    # Rotation matrices are tuples in Python and lists in JSON.
    assert json.loads(json.dumps(pos)) == want and pos["status"] == "placed"
    df = p.climb(heights="0.5r:1r:0.5r", mus=[0.8], chains=["paper", "exact"])
    _, want = cli("climb", model("three_wheels"), "--param", "max_trq=10", "--heights",
                  "0.5r:1r:0.5r", "--mu", "0.8", "--chains", "paper,exact")
    assert list(df.columns) == ["height", "h_over_r", "strategy", "required_mu", "failure"]
    assert list(df["strategy"]) == ["paper", "exact"] * 2
    rows = [(h["height"], c, h["required_mu"][c], h["failure"][c]) for h in want["heights"] for c in ["paper", "exact"]]
    got = [(h, c, None if math.isnan(m) else m, f) for h, c, m, f in
           zip(df["height"], df["strategy"], df["required_mu"], df["failure"])]
    assert got == rows
    assert any(r[2] is not None for r in rows), "no height was climbed: the comparison is empty"
    assert df.attrs["h_max"] == want["h_max"]
