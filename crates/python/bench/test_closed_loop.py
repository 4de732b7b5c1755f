"""The onboard allocator in a closed loop: the exported Shrimp and rocker-bogie drive over a
step under one side in MuJoCo with the compiled allocator (`quasistatic serve ROVER.qsc`) in
the loop at 50 Hz, against equal torques on the same path (issue 25's acceptance bar).

Not part of the test suite yet: its bars are not met (see the CHANGELOG and the README).
Run it by hand, with mujoco and numpy installed:

    cd crates/python && python -m pytest -q -s bench/test_closed_loop.py

The allocator gets what a rover senses (attitude, suspension angles, wheel encoders) and
estimates the contact angles itself; the simulator's contacts never feed it. The controller,
the speed loop and the metrics are described in closed_loop.py. In short: a PI speed loop
(0.05 m/s) gives a total wheel torque U; equal torques give every wheel U / n; the allocator's
controller gives wheel i its quasi-static optimum tau*_i plus U N_i r_i / sum N_j r_j (its
normal forces), and equal torques for a period whose answer is not optimal or uncertified.

Cases: each controller at the frictions FRICTIONS (ample first), the rover placed on flat
ground with the stepped side's front rim 4 cm before the step; a drive climbs when the root
passes the point where every wheel is over the step within twice the time the path takes at
the target speed, without tipping over. The bars:

(a) at the ample friction both climb, and the allocator lowers the peak friction used (the
    largest sqrt(T^2 + L^2) / N of a wheel over a control period) and the wheels' slip distance
    by at least REDUCTION;
(b) at some friction of FRICTIONS equal torques fail to climb and the allocator climbs;
(c) every line sent to the allocator is answered, its statuses are mostly `optimal` (at least
    OPTIMAL of the lines), and its estimate is mostly `estimated` once moving (at least
    ESTIMATED of the lines after a period at half the target speed or more).

For diagnosis (printed, not asserted) each model also drives once at the ample friction with the
allocator fed the simulator's contact angles instead of its estimate (`oracle`): what the
allocator's optimum does when its angles are right. The drives run in two processes; with -s
each prints one line.
"""

import concurrent.futures
import copy
import os

import pytest

mujoco = pytest.importorskip("mujoco", reason="the closed-loop check needs `pip install mujoco`")

import closed_loop as cl  # noqa: E402  (needs mujoco)

ROVERS = {"rocker_bogie": cl.ROCKER_BOGIE, "shrimp": cl.SHRIMP}
FRICTIONS = (1.0, 0.5, 0.25, 0.15)
REDUCTION = 0.2
OPTIMAL = 0.9
ESTIMATED = 0.5


def time_limit(rover):
    return 2.0 * (rover.finish - rover.at) / cl.SPEED


def _drive(args):
    return cl.drive(*args)


@pytest.fixture(scope="module")
def drives(cli_binary, tmp_path_factory):
    """Every drive's result by (model, controller, friction)."""
    jobs = {}
    for name, rover in ROVERS.items():
        rover = cl.prepare(cli_binary, copy.deepcopy(rover), tmp_path_factory.mktemp(name))
        for mu in FRICTIONS:
            for controller in ("equal", "allocator"):
                jobs[(name, controller, mu)] = (cli_binary, rover, mu, controller, time_limit(rover))
        jobs[(name, "oracle", FRICTIONS[0])] = (cli_binary, rover, FRICTIONS[0], "oracle", time_limit(rover))
    # The longest first, two at a time.
    order = sorted(jobs, key=lambda k: (k[0] != "rocker_bogie", k[1] == "allocator"))
    workers = max(1, min(2, os.cpu_count() or 1))
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers) as pool:
        results = dict(zip(order, pool.map(_drive, [jobs[k] for k in order])))
    print()
    for key in sorted(results, key=lambda k: (k[0], -k[2], k[1])):
        note = "  (diagnosis: true contact angles, not asserted)" if key[1] == "oracle" else ""
        print(f"{key[0]}: {results[key].line()}{note}")
    return results


def reduction(equal, allocator):
    return 1.0 - allocator / equal if equal > 0 else 0.0


@pytest.mark.parametrize("name", list(ROVERS))
def test_allocator_lowers_friction_and_slip_at_ample_friction(drives, name):
    mu = FRICTIONS[0]
    equal, alloc = drives[(name, "equal", mu)], drives[(name, "allocator", mu)]
    friction, slip = reduction(equal.peak, alloc.peak), reduction(equal.slip, alloc.slip)
    print(f"\n{name} at mu {mu}: friction used {equal.peak:.3f} -> {alloc.peak:.3f} "
          f"({friction:+.0%} less), slip {equal.slip * 1e3:.1f} -> {alloc.slip * 1e3:.1f} mm "
          f"({slip:+.0%} less)", end="")
    assert equal.climbed, equal.line()
    assert alloc.climbed, alloc.line()
    assert friction >= REDUCTION, (equal.line(), alloc.line())
    assert slip >= REDUCTION, (equal.line(), alloc.line())


@pytest.mark.parametrize("name", list(ROVERS))
def test_allocator_climbs_where_equal_torques_fail(drives, name):
    outcome = {mu: (drives[(name, "equal", mu)].climbed, drives[(name, "allocator", mu)].climbed)
               for mu in FRICTIONS}
    print(f"\n{name}: climbed (equal, allocator) by friction {outcome}", end="")
    assert any(not e and a for e, a in outcome.values()), outcome


@pytest.mark.parametrize("name", list(ROVERS))
def test_allocator_answers_every_line_mostly_optimal_and_estimated(drives, name):
    runs = [drives[(name, "allocator", mu)] for mu in FRICTIONS]
    statuses, estimates = {}, {}
    for r in runs:
        assert r.sent == r.answered and not r.errors, (r.sent, r.answered, r.errors[:3])
        for s, n in r.statuses.items():
            statuses[s] = statuses.get(s, 0) + n
        for s, n in r.estimates.items():
            estimates[s] = estimates.get(s, 0) + n
    optimal = runs[0].fraction(statuses, "optimal")
    estimated = runs[0].fraction(estimates, "estimated")
    print(f"\n{name}: {sum(r.answered for r in runs)} lines answered, optimal {optimal:.0%} "
          f"{statuses}, estimated once moving {estimated:.0%} {estimates}", end="")
    assert optimal >= OPTIMAL, statuses
    assert estimated >= ESTIMATED, estimates
