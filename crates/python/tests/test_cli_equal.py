"""The Python results equal the command line's on every shipped model, to the last digit:
the reduced system (M, R, the unknowns, the solution space) and the optimum."""

import numpy as np
import pytest

import quasistatic as qs
from conftest import model

MODELS = ["shrimp", "shrimp_rigid", "three_wheels", "rocker_bogie"]


def cases():
    for name in MODELS:
        p = qs.Pipeline.load(model(name))
        for state in [None] + p.states[:4]:
            yield name, state


@pytest.mark.parametrize("name,state", list(cases()))
def test_reduce_equals_the_cli(cli, name, state):
    args = ["reduce", model(name)] + (["--state", state] if state else [])
    _, want = cli(*args)
    p = qs.Pipeline.load(model(name))
    got = p.reduce(p.state(state))
    assert got["M"].shape == (want["rows"], want["cols"])
    # Exact equality: the same doubles, not a tolerance.
    assert np.array_equal(got["M"], np.array(want["M"]))
    assert np.array_equal(got["R"], np.array(want["R"]))
    for key in ["rows", "cols", "rank", "solution_dim", "consistent", "unknowns", "free", "affine"]:
        assert got[key] == want[key], key


@pytest.mark.parametrize("name,state", list(cases()))
@pytest.mark.parametrize("chain", ["paper", "exact"])
def test_optimize_equals_the_cli(cli, name, state, chain):
    args = ["optimize", model(name), "--chain", chain] + (["--state", state] if state else [])
    _, want = cli(*args)
    p = qs.Pipeline.load(model(name))
    got = p.optimize(p.state(state), chain=chain)
    assert got.status == want["status"]
    assert got.max_ratio == want["max_ratio"]
    assert got.torques == want["torques"]
    assert got.contacts == want["contacts"]
    assert got.reference == want["reference"]
    assert [s["name"] for s in got.stages] == [s["name"] for s in want["stages"]]
    assert [s["objective"] for s in got.stages] == [s["objective"] for s in want["stages"]]


def test_set_and_params_equal_the_cli(cli):
    _, want = cli("optimize", model("shrimp"), "--state", "step_front", "--set", "pitch=0.07",
                  "--param", "max_trq=1.5", "--chain", "exact")
    p = qs.Pipeline.load(model("shrimp"), params={"max_trq": 1.5})
    got = p.optimize(p.state("step_front", set={"pitch": 0.07}), chain="exact")
    assert (got.status, got.max_ratio, got.torques) == (want["status"], want["max_ratio"], want["torques"])


def test_traverse_summary_equals_the_cli(cli):
    terrain = "step:at=0.5,height=0.08"
    _, want = cli("traverse", model("three_wheels"), "--terrain", terrain, "--from", "0",
                  "--to", "0.6", "--step", "0.05", "--chains", "paper,exact")
    p = qs.Pipeline.load(model("three_wheels"))
    df = p.traverse(terrain, 0.0, 0.6, 0.05, chains=["paper", "exact"])
    assert df.attrs["summary"] == want["summary"]
    assert list(df["s"]) == [pos["s"] for pos in want["positions"]]
    assert list(df["status"]) == [pos["status"] for pos in want["positions"]]
    ratios = [pos["strategies"]["exact"]["max_ratio"] for pos in want["positions"]]
    assert [None if np.isnan(x) else x for x in df["exact_max_ratio"]] == ratios


SWEEPS = {
    "gradeability": (["--param", "max_trq=1:3:1", "--param", "m_body=8:10:2", "--mu", "0.5,1"],
                     {"max_trq": [1, 2, 3], "m_body": [8, 10]}, {"mus": [0.5, 1.0]}),
    "traverse": (["--param", "max_trq=1:2:1", "--terrain", "step:at=0.5,height=0.05", "--from", "0",
                  "--to", "0.3", "--step", "0.05", "--chains", "paper,exact"],
                 {"max_trq": [1, 2]},
                 {"terrain": "step:at=0.5,height=0.05", "path": (0, 0.3, 0.05), "chains": "paper,exact"}),
    "climb": (["--param", "max_trq=10:12:2", "--heights", "0.5r:1r:0.5r", "--mu", "0.8"],
              {"max_trq": [10, 12]}, {"heights": "0.5r:1r:0.5r", "mus": [0.8]}),
}


@pytest.mark.parametrize("metric", list(SWEEPS))
def test_sweep_equals_the_cli(cli, metric):
    args, params, options = SWEEPS[metric]
    _, want = cli("sweep", model("three_wheels"), "--metric", metric, *args)
    df = qs.sweep(model("three_wheels"), params=params, metric=metric, **options)
    assert len(df) == len(want["designs"]) > 1
    for (_, row), d in zip(df.iterrows(), want["designs"]):
        assert {k: row[k] for k in d["parameters"]} == d["parameters"]
        got = {k: (None if isinstance(row[k], float) and np.isnan(row[k]) else row[k])
               for k in df.columns if k not in d["parameters"]}
        assert got == d["metrics"]
        assert "error" not in got, got
