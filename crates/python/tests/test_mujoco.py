"""The statics checked against a simulator: the shipped models exported to MuJoCo (MJCF) in the
tool's pose with the exact chain's torques (`Pipeline.to_mjcf`), simulated, and compared.

Each case is settled for 0.1 s with ample friction and the root's x held by a stiff spring (whose
force is the residual of the tool's equilibrium in MuJoCo, checked to be below 1e-3 of the
weight); then

(a) the contact forces per wheel agree with the tool's normal, traction and lateral forces to
    0.1 % (forces below 1 % of the weight: to 1e-4 of the weight). MuJoCo's contact forces are
    rotated into the world and projected, contact by contact, on the frame the tool uses:
    the normal in the wheel plane, the traction along axle x normal and the lateral force along
    the axle (the axle is the y axis of the contact's site). The normals are MuJoCo's own,
    which the soft contact turns by its penetration (about 1e-4 rad on an edge); they are
    checked to lie within 2e-3 rad of the tool's;
(b) released, with the friction coefficient 1.05 times the friction the tool's forces need,
    max sqrt(T^2 + L^2) / N, the rover moves less than 1 mm in 0.5 s;
(c) released with 0.9 times that friction, it slips: it moves more than 1 mm in 0.5 s (where the
    tool needs friction at all; on flat ground it needs none).

Quasi-static equilibria under constant torques can be unstable (the torque needed falls as the
rover climbs); the stations are chosen where the drift stays below 1 mm in 0.5 s.
"""

import math

import numpy as np
import pytest

import quasistatic as qs

from conftest import model

mujoco = pytest.importorskip("mujoco", reason="the simulator check needs `pip install mujoco`")

SLOPE = "ramp:at=-3,length=6,rise=1.0579"  # 10 degrees over the rover's whole extent
PLACED = [  # (model, terrain, station): placed by the tool
    ("three_wheels", "flat", 0.0),
    ("three_wheels", SLOPE, 0.0),
    ("three_wheels", "step:at=0.7,height=0.05", 0.05),
    ("rocker_bogie", "flat", 0.0),
    ("rocker_bogie", SLOPE, 0.0),
    ("rocker_bogie", "step:at=0.55,height=0.05", 0.1),
    ("rocker_bogie", "step:at=0.55,height=0.05,y_min=0,y_max=1", 0.1),
    # The station of issue 20: the paper measure says 0.159, the cone optimum 0.2354.
    ("rocker_bogie", "step:at=0.55,height=0.05,y_min=0,y_max=1", 0.08),
    ("shrimp", "flat", 0.0),
    ("shrimp", SLOPE, 0.0),
    ("shrimp", "step:at=0.35,height=0.03", 0.06),
    # At 0.07 the cone optimum leaves a wheel so near its cone that MuJoCo's soft friction creeps
    # 1.002 mm in 0.5 s at 1.05x (0.07 mm with ample friction); at 0.08 it holds to 0.006 mm.
    ("shrimp", "step:at=0.2,height=0.03,y_min=0.08,y_max=1", 0.08),
]
# The rigid Shrimp has 6 wheels and no suspension angle, so it cannot be placed on a terrain:
# it is exported from its named states, on the plane of its contacts or on a pad per wheel.
STATES = [("shrimp_rigid", "flat"), ("shrimp_rigid", "slope10"), ("shrimp", "step_front")]
SETTLE = 0.1      # s, held, ample friction
RUN = 0.5         # s, released
RELATIVE = 1e-3   # force agreement
FLOOR = 1e-4      # of the weight, for forces below 1 % of it
NORMAL_ANGLE = 2e-3  # rad


def wheel_forces(m, d, contacts):
    """Per contact: (N, T, L) as the tool defines them, summed over the wheel's MuJoCo
    contacts, and the largest angle between a MuJoCo normal (in the wheel plane) and the
    tool's. The sum of the forces on the wheels (world) is `out["resultant"]`."""
    out = {c: np.zeros(3) for c in contacts}
    out["resultant"] = np.zeros(3)
    angle = {c: 0.0 for c in contacts}
    geoms = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c): c for c in contacts}
    sites = {c: d.site_xmat[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, c)].reshape(3, 3) for c in contacts}
    f6 = np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        for g, sign in ((con.geom2, 1.0), (con.geom1, -1.0)):
            if g not in geoms:
                continue
            c = geoms[g]
            mujoco.mj_contactForce(m, d, i, f6)
            frame = con.frame.reshape(3, 3)
            force = sign * frame.T @ f6[:3]  # on the wheel, world
            axle = sites[c][:, 1]
            normal = sign * frame[0] - (sign * frame[0] @ axle) * axle
            normal /= np.linalg.norm(normal)
            out[c] += (force @ normal, force @ np.cross(axle, normal), force @ axle)
            out["resultant"] += force
            angle[c] = max(angle[c], math.acos(min(1.0, normal @ sites[c][:, 2])))
    return out, angle


def set_friction(m, contacts, mu):
    for c in contacts:
        m.geom_friction[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, c), 0] = mu


def simulate(xml, contacts, mu, ample):
    """Settles the rover held with friction `ample`, then releases it with friction `mu` for
    RUN seconds (when `mu` is given): the forces and normal angles after settling, the holding
    force and the root's displacement after the release."""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("qs_pose").id)
    set_friction(m, contacts, ample)
    mass = float(m.body_subtreemass[1])
    k, c = mass * 200.0**2, mass * 400.0  # critically damped at 200 rad/s
    mujoco.mj_forward(m, d)
    x0 = d.xpos[1][0]
    for _ in range(round(SETTLE / m.opt.timestep)):
        d.xfrc_applied[1, 0] = -k * (d.xpos[1][0] - x0) - c * d.cvel[1][3]
        mujoco.mj_step(m, d)
    forces, angles = wheel_forces(m, d, contacts)
    held = float(d.xfrc_applied[1, 0])
    # The tool's forces in the world, along the axes of the contact sites.
    axes = {c: d.site_xmat[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, c)].reshape(3, 3) for c in contacts}
    forces["axes"] = axes
    moved = None
    if mu is not None:
        d.xfrc_applied[1, 0] = 0.0
        set_friction(m, contacts, mu)
        start = d.xpos[1].copy()
        for _ in range(round(RUN / m.opt.timestep)):
            mujoco.mj_step(m, d)
        moved = float(np.linalg.norm(d.xpos[1] - start))
    return forces, angles, held, moved


def required(tool):
    return max(math.hypot(t, l) / n for n, t, l in tool.values())


def placed_case(name, terrain, at):
    p = qs.Pipeline.load(model(name))
    report = p.place(terrain, at=at, chains=["exact"])
    assert report["status"] == "placed", report
    exact = report["strategies"]["exact"]
    assert exact["status"] == "solved", exact
    lateral = exact["laterals"]
    tool = {c: (n, exact["tractions"][c], lateral.get(c, 0.0)) for c, n in exact["normals"].items()}
    return tool, p.to_mjcf(terrain=terrain, at=at, chain="exact")


def state_case(name, state):
    p = qs.Pipeline.load(model(name))
    s = p.state(state)
    r = p.optimize(s, chain="exact")
    assert r.status == "solved", r.status
    tool = {w["contact"]: (w["normal"], w["tangential"], w.get("lateral", 0.0)) for w in r.contacts.values()}
    return tool, p.to_mjcf(state=s, chain="exact")


def check(case, tool, xml):
    contacts = sorted(tool)
    weight = sum(n for n, _, _ in tool.values())
    need = required(tool)
    ample = max(1.0, 3.0 * need)
    forces, angles, held, moved = simulate(xml, contacts, 1.05 * need if need > 1e-9 else 1.0, ample)
    worst, where = 0.0, None
    for c in contacts:
        for k, (sim, ref) in enumerate(zip(forces[c], tool[c])):
            err = abs(sim - ref)
            score = err / abs(ref) / RELATIVE if abs(ref) > 0.01 * weight else err / weight / FLOOR
            if score > worst:
                worst, where = score, f"{'NTL'[k]} of {c}: {sim:.6g} against {ref:.6g}"
    print(f"\n{case}: force error {worst:.2f} of the tolerance ({where}); normals within "
          f"{max(angles.values()):.1e} rad; holding force {abs(held) / weight:.1e} of the weight; "
          f"friction needed {need:.4f}; moved {moved * 1e3:.3f} mm at 1.05x", end="")
    assert worst <= 1.0, (forces, tool)
    assert max(angles.values()) <= NORMAL_ANGLE, angles
    assert abs(held) <= 1e-3 * weight, held
    assert moved < 1e-3, moved
    if need > 1e-6:
        slipped = simulate(xml, contacts, 0.9 * need, ample)[3]
        print(f", {slipped * 1e3:.1f} mm at 0.9x", end="")
        assert slipped > 1e-3, slipped


def label(name, where):
    kind = where.split(":")[0]
    return f"{name}-{kind}{'-one-side' if 'y_min' in where else ''}"


@pytest.mark.parametrize("case", PLACED, ids=[label(n, t) for n, t, _ in PLACED])
def test_placed_rover_in_mujoco(case):
    check(case, *placed_case(*case))


@pytest.mark.parametrize("case", STATES, ids=[f"{n}-{s}" for n, s in STATES])
def test_state_in_mujoco(case):
    check(case, *state_case(*case))


def test_hyperstatic_rover_on_a_step_agrees_where_the_statics_is_determinate():
    """The rigid Shrimp is hyperstatic (MO = -20): on uneven ground its lateral forces and the
    split of its normal forces are not determined by equilibrium, and the exact chain returns
    one point of that set (laterals of hundreds of newtons that cancel), so neither they nor
    the friction it needs can be compared with a simulator's. What equilibrium does determine
    is compared: each wheel's traction (its torque over its radius) and the resultant of the
    ground forces (the weight)."""
    tool, xml = state_case("shrimp_rigid", "step_bogies")
    contacts = sorted(tool)
    forces, _, held, _ = simulate(xml, contacts, None, 1.0)
    weight = sum(n for n, _, _ in tool.values())
    for c in contacts:
        t_sim, t_ref = forces[c][1], tool[c][1]
        assert abs(t_sim - t_ref) <= max(RELATIVE * abs(t_ref), FLOOR * weight), (c, t_sim, t_ref)
    axes = forces["axes"]
    resultant = sum(axes[c] @ np.array([tool[c][1], tool[c][2], tool[c][0]]) for c in contacts)
    assert np.linalg.norm(forces["resultant"] - resultant) <= RELATIVE * np.linalg.norm(resultant), (
        forces["resultant"], resultant)
    assert abs(held) <= 1e-3 * weight, held


def face_slip(xml, contacts, mu, contact, arm, run):
    """Settles the rover as `simulate` does, then releases it with friction `mu` for `run`
    seconds: how far the rim slides along the obstacle at the point `arm` (world, from the
    wheel's centre) of contact `contact`'s wheel, and how far the wheel's centre rises."""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("qs_pose").id)
    set_friction(m, contacts, 1.0)
    mass = float(m.body_subtreemass[1])
    k, c = mass * 200.0**2, mass * 400.0
    mujoco.mj_forward(m, d)
    x0 = d.xpos[1][0]
    for _ in range(round(SETTLE / m.opt.timestep)):
        d.xfrc_applied[1, 0] = -k * (d.xpos[1][0] - x0) - c * d.cvel[1][3]
        mujoco.mj_step(m, d)
    d.xfrc_applied[1, 0] = 0.0
    set_friction(m, contacts, mu)
    wheel = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, contact)
    height = float(d.geom_xpos[wheel][2])
    tangent = np.cross(d.geom_xmat[wheel].reshape(3, 3)[:, 1], arm)
    tangent /= np.linalg.norm(tangent)
    v6 = np.zeros(6)
    slip = 0.0
    for _ in range(round(run / m.opt.timestep)):
        mujoco.mj_step(m, d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, wheel, v6, 0)
        point = v6[3:] + np.cross(v6[:3], arm)
        slip += abs(point @ tangent) * m.opt.timestep
    return slip, float(d.geom_xpos[wheel][2]) - height


def test_wheel_in_a_corner_holds_still_and_climbs_in_mujoco():
    """Issue 20, part 3: the Shrimp's front wheel at the foot of a 0.1 m step touches the ground
    and the face. With both points in the statics, the torques that hold the rover still do
    so in the simulator at 1.05 times the friction they need. With the ground contact
    released (its normal force at zero, the lift-off condition) the climbing torques need
    the friction to climb: at 1.05 times it the wheel rolls up the face without sliding on it,
    at 0.9 times it spins against the face. (Before, the tool had only these torques, and
    reported them as holding the rover still.)"""
    name, terrain, at = "shrimp", "step:at=0.5,height=0.1", 0.2
    p = qs.Pipeline.load(model(name))
    report = p.place(terrain, at=at, chains=["exact"])
    assert report["climb"]["corners"] == ["contact_front"], report.get("climb")
    hold = report["strategies"]["exact"]
    climb = hold["climb"]
    assert hold["status"] == climb["status"] == "solved"
    assert "contact_front_behind" in hold["normals"]
    contacts = sorted(c for c in hold["normals"] if not c.endswith("_behind"))
    # Holding still: the hold torques, friction just above what they need.
    xml = p.to_mjcf(terrain=terrain, at=at, chain="exact")
    need = hold["required_mu"]
    moved = simulate(xml, contacts, 1.05 * need, 1.0)[3]
    print(f"\nhold: friction {need:.4g}, moved {moved * 1e3:.4f} mm at 1.05x", end="")
    assert moved < 1e-3, moved
    # Climbing: the climbing torques, the rim against the face.
    xml = p.to_mjcf(terrain=terrain, at=at, chain="exact", climbing=True)
    need = climb["required_mu"]
    assert need > 10 * hold["required_mu"], (need, hold["required_mu"])
    front = report["contacts"]["contact_front"]
    arm = np.array(front["point"]) - np.array(front["centre"])
    above = face_slip(xml, contacts, 1.05 * need, "contact_front", arm, 0.2)
    below = face_slip(xml, contacts, 0.9 * need, "contact_front", arm, 0.2)
    print(f"; climb: friction {need:.4f}; at 1.05x the rim slides {above[0] * 1e3:.4f} mm on the "
          f"face and the wheel rises {above[1] * 1e3:.2f} mm, at 0.9x it slides "
          f"{below[0] * 1e3:.1f} mm", end="")
    assert above[0] < 1e-5 and above[1] > 1e-3, above
    assert below[0] > 1e-2, below


def test_a_rover_steered_by_held_joints_agrees_in_mujoco():
    """The zoo's OSR with its front corners steered 0.3 rad (held joints, the angle its
    servos hold) over a step's edge: the exported pose is welded at the held angles, and the
    contact forces and the friction that holds it agree with MuJoCo as for any placed rover."""
    with open(model("zoo/osr"), encoding="utf-8") as f:
        text = f.read()
    for joint in ("front_wheel_joint_L", "front_wheel_joint_R"):
        unsteered = f'"q_{joint}": (default: 0.0'
        assert unsteered in text
        text = text.replace(unsteered, f'"q_{joint}": (default: 0.3')
    p = qs.Pipeline.from_str(text, file="osr_steered.ron")
    terrain, at = "step:at=0.5,height=0.05", 0.2
    report = p.place(terrain, at=at, chains=["exact"])
    assert report["status"] == "placed", report
    exact = report["strategies"]["exact"]
    assert exact["status"] == "solved", exact
    tool = {c: (n, exact["tractions"][c], exact["laterals"].get(c, 0.0))
            for c, n in exact["normals"].items()}
    check(("osr-steered", terrain, at), tool, p.to_mjcf(terrain=terrain, at=at, chain="exact"))
