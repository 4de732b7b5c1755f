"""Errors are Python exceptions with the located message."""

import pytest

import quasistatic as qs
from conftest import model


def test_a_typo_in_a_model_is_located():
    text = open(model("three_wheels")).read().replace("mass:", "mas:", 1)
    with pytest.raises(qs.ModelError) as e:
        qs.Pipeline.from_str(text, file="typo.ron")
    err = e.value
    assert err.file == "typo.ron" and err.line > 1 and err.column > 1
    assert str(err).startswith(f"typo.ron:{err.line}:{err.column}: ")
    assert err.hint and err.hint in str(err)


def test_an_unknown_state_says_what_exists():
    p = qs.Pipeline.load(model("shrimp"))
    with pytest.raises(qs.ModelError) as e:
        p.state("slope11")
    assert "slope10" in e.value.hint
    with pytest.raises(qs.ModelError, match="pich"):
        p.state(set={"pich": 0.1})


def test_an_unknown_parameter_is_an_error():
    with pytest.raises(qs.ModelError, match="max_tq"):
        qs.Pipeline.load(model("shrimp"), params={"max_tq": 1.0})
    with pytest.raises(qs.QuasistaticError):
        qs.Pipeline.load("no/such/model.ron")


def test_bad_chains_and_terrains():
    p = qs.Pipeline.load(model("three_wheels"))
    s = p.state()
    with pytest.raises(qs.ChainError, match="no_such_chain.ron"):
        p.optimize(s, chain="no_such_chain.ron")
    with pytest.raises(qs.TerrainError):
        p.place("stepp:at=0.5")
    with pytest.raises(qs.ModelError):
        qs.sweep(model("three_wheels"), params={"no_such": [1.0]})
    with pytest.raises(ValueError, match="metric"):
        qs.sweep(model("three_wheels"), params={"max_trq": [1.0]}, metric="speed")



def test_capability_errors_are_raised_by_kind():
    p = qs.Pipeline.load(model("three_wheels"))
    # A spacing that would step over the contact events is a bad argument, not a placement.
    with pytest.raises(ValueError, match="coarser than half the smallest wheel radius"):
        p.climb(heights="0.1r:0.2r:0.1r", mus=[1.0], chains=["exact"], spacing=1.0)


def test_a_driven_wheel_without_a_contact_is_named_in_a_warning():
    """As the command line does: a part whose only joint is a motor's and that touches
    nothing is a wheel without a contact, named with its motor; shipped models warn nothing."""
    import warnings

    with open(model("three_wheels"), encoding="utf-8") as f:
        lines = f.read().splitlines()
    kept = [
        l.replace(', "delta_front": 0.9', "").replace('"delta_front": 0.1745, ', "")
        for l in lines
        if '(name: "contact_front"' not in l and '"delta_front": (default' not in l
    ]
    with pytest.warns(UserWarning, match="part `wheel_front` is driven by `axle_front` but has no contact"):
        qs.Pipeline.from_str("\n".join(kept), file="no_front_contact.ron")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        qs.Pipeline.load(model("three_wheels"))
