"""A closed-loop MuJoCo drive of an exported rover over a step, with the compiled onboard
allocator (`quasistatic serve ROVER.qsc`) in the loop or with equal torques; used by
bench/test_closed_loop.py.

The rover is exported placed on its terrain (`quasistatic export`) and compiled for the
allocator (`quasistatic compile`) from the same model text, without rolling resistance (MuJoCo
has no Hertz-Foeppl rolling torque: the export would apply the statics' as fixed actuators).
Every CONTROL seconds of simulated time (50 Hz) the controller samples what a rover senses and
sets the wheel torques, held until the next sample:

- sensed: the body's pitch and roll (the root's rotation with the yaw removed, in the models'
  convention: body-to-world R = Rot([0,-1,0], pitch) Rot([1,0,0], roll)); the suspension's
  independent joint angles (each from its two bodies' relative rotation about the joint's axis;
  the allocator closes the loops for the dependent ones); the wheel encoders (the axle hinges'
  positions); the forward speed, the root's displacement along x over the last period (what a
  visual odometry would give);
- speed loop: a PI on the forward speed towards SPEED, U = KP e + KI int(e), the same gains for
  both controllers (a 10 rad/s loop scaled by the rover's mass and mean wheel radius, the
  integral's corner at 1 rad/s; U bounded by the sum of the motor limits and the integral
  frozen while a torque saturates); U is a total wheel torque, N m;
- equal torques: every wheel U / n;
- allocator: the sensed line goes to the allocator, which estimates the contact angles from the
  motion (its odometry; the simulator's contacts never feed it) and answers the quasi-static
  optimal torques tau* and normal forces N; wheel i gets tau*_i + U N_i r_i / sum_j N_j r_j (the
  speed loop's extra traction in proportion to the normal forces, so that it keeps T/N
  uniform). A period whose answer is not `optimal` or `uncertified` falls back to equal
  torques (counted).

Metrics, from the simulator every METRIC_EVERY physics steps (2 ms) of the drive:

- friction used: per MuJoCo contact point, sqrt(T^2 + L^2) / N (its contact frame's forces),
  per wheel over each control period (the sums of |tangential| and normal force over the
  period's samples: an impact's single-sample spike is `instant`). Points with N below
  LOAD_FLOOR (2 %) of their wheel's static load are left out (their ratio is division noise),
  and so are the points of a wheel touching at two points at once (in a step's corner the wheel
  is wedged, and the split of friction between its two points is the wedge's internal squeeze,
  which the torques do not set; their largest ratio is `wedged`); a wheel counts in a period
  when it touched at one point for at least half of it. The peak is the largest over the drive
  (after SETTLE); the 99th percentile of the periods' ratios is reported too;
- slip: per wheel, the speed along the ground (the normal component removed) of the wheel's
  material point at its contact (the fastest of its points), integrated over time and summed
  over the wheels;
- climbed: the root passes `finish` (every wheel over the step) within the time limit without
  the rover tipping over (|pitch| or |roll| above UPSET, `UPSET` in the line) or the simulation
  diverging; a drive that advances less than STALL_DISTANCE in STALL seconds has stalled and
  stops. The largest forward speed over a period is reported (`top speed`: lunges, throws);
- for diagnosis only: each wheel's true contact angle (the direction of its single contact
  point from its centre in the wheel plane, from the downward vertical, positive ahead: the
  model's convention) against the allocator's estimate, after 1 s; and the controller
  `oracle`: the allocator's controller fed the simulator's contact angles (on a `state` line,
  with the sensed attitude and joint angles; a wedged wheel gets its foremost point's angle,
  the climbing configuration's) instead of its estimate.
"""

import json
import math
import pathlib
import re
import subprocess
from dataclasses import dataclass, field

import mujoco
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[3]

CONTROL = 0.02        # s, the controller's period (50 Hz)
TIMESTEP = 5e-4       # s, MuJoCo's (the export's 1e-4 is for statics; 5e-4 keeps its 1 ms
                      # contact time constant at two steps)
METRIC_EVERY = 4      # physics steps between metric samples (2 ms)
SETTLE = 0.2          # s with zero torque before the drive
SPEED = 0.05          # m/s, the speed loop's target
GAINS = (10.0, 1.0)   # rad/s: the speed loop's bandwidth and its integral's corner
LOAD_FLOOR = 0.02     # of a wheel's static load: points below it are left out of the ratio
STALL = 12.0          # s: a drive that advances less than STALL_DISTANCE in it has stalled
STALL_DISTANCE = 0.005
VALID = ("optimal", "uncertified")
UPSET = 0.6           # rad of pitch or roll: the rover has tipped over


@dataclass
class Rover:
    """A model, its terrain and station, and what its allocator is sent."""

    name: str
    terrain: str
    at: float
    finish: float  # root x past which every wheel is over the step, m
    # state variable -> (parent body, child body, joint axis in the parent's nominal frame)
    sensed: dict
    compile_args: tuple = ()  # `quasistatic compile` options (the estimator's settings)
    files: dict = field(default_factory=dict)


ROCKER_BOGIE = Rover(
    name="rocker_bogie",  # wheels r = 0.10 m at x = 0.40, 0, -0.35 m
    terrain="step:at=0.5,height=0.05,y_min=0,y_max=1",  # under the left wheels
    at=-0.04,  # the left front rim 4 cm before the step
    finish=0.5 + 0.10 + 0.35 + 0.05,
    sensed={
        "rocker_left": ("body", "rocker_left", (0, -1, 0)),
        "bogie_left": ("rocker_left", "bogie_left", (0, -1, 0)),
        "bogie_right": ("rocker_right", "bogie_right", (0, -1, 0)),
    },
)

SHRIMP = Rover(
    name="shrimp",  # wheels r = 0.05 m; the left bogie's at x = +-0.10 m, y = 0.15 m
    terrain="step:at=0.5,height=0.03,y_min=0.08,y_max=1",  # under the left bogie only
    at=0.31,  # the left bogie's front rim 4 cm before the step
    finish=0.5 + 0.05 + 0.10 + 0.03,
    sensed={
        "fork": ("body", "fork_link_upper", (0, -1, 0)),
        "bogie_left": ("body", "bogie_left_upper", (0, -1, 0)),
        "bogie_right": ("body", "bogie_right_upper", (0, -1, 0)),
    },
)


def without_rolling(text: str) -> str:
    """The model text without its contacts' rolling-resistance data (see the module's doc)."""
    return re.sub(r",\s*rolling:\s*\([^()]*\)", "", text)


def prepare(cli: str, rover: Rover, tmp: pathlib.Path) -> Rover:
    """Writes the rover's model copy, its MJCF (placed at its station) and its `.qsc`."""
    text = without_rolling((ROOT / "models" / f"{rover.name}.ron").read_text(encoding="utf-8"))
    ron = tmp / f"{rover.name}.ron"
    ron.write_text(text, encoding="utf-8")
    xml, qsc = tmp / f"{rover.name}.xml", tmp / f"{rover.name}.qsc"
    for args in (
        ["export", str(ron), "--mjcf", str(xml), "--terrain", rover.terrain, "--at", str(rover.at),
         "--chain", "exact", "--mu", "1.0", "--force"],
        ["compile", str(ron), "-o", str(qsc), "--force", *rover.compile_args],
    ):
        p = subprocess.run([cli, *args], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == 0, (args, p.stderr)
    rover.files = {"ron": ron, "xml": xml, "qsc": qsc}
    return rover


def attitude(r: np.ndarray) -> tuple:
    """(pitch, roll) of a body-to-world rotation R = Rz(yaw) Rot(-y, pitch) Rot(x, roll)."""
    return math.asin(max(-1.0, min(1.0, r[2, 0]))), math.atan2(r[2, 1], r[2, 2])


def relative_angle(rp: np.ndarray, rc: np.ndarray, axis) -> float:
    """The child's rotation relative to the parent about the unit `axis` (parent frame)."""
    rel = rp.T @ rc
    s = 0.5 * np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]]) @ axis
    return math.atan2(s, 0.5 * (np.trace(rel) - 1.0))


class Allocator:
    """`quasistatic serve ROVER.qsc` as a process: one JSON line in, one line out."""

    def __init__(self, cli: str, qsc: pathlib.Path):
        self.p = subprocess.Popen([cli, "serve", str(qsc)], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.sent = self.answered = 0

    def ask(self, line: dict) -> dict:
        self.p.stdin.write(json.dumps(line) + "\n")
        self.p.stdin.flush()
        self.sent += 1
        out = self.p.stdout.readline()
        if not out:
            return {"error": "no answer"}
        self.answered += 1
        return json.loads(out)

    def close(self) -> str:
        """Ends the process; its summary line (stderr)."""
        self.p.stdin.close()
        err = self.p.stderr.read()
        self.p.wait(timeout=10)
        self.p.stdout.close()
        self.p.stderr.close()
        return err.strip()


@dataclass
class Result:
    controller: str
    mu: float
    climbed: bool = False
    time: float = 0.0           # s of drive
    distance: float = 0.0       # root x travelled, m
    peak: float = 0.0           # largest friction used (single-point wheels)
    peak_at: tuple = ()         # (t, contact, N) of the peak
    p99: float = 0.0            # its 99th percentile over the samples
    corner: float = 0.0         # largest ratio at a point of a wedged wheel
    instant: float = 0.0        # largest ratio at a point at one sample (impacts included)
    upset: bool = False         # tipped over, or the simulation diverged
    top_speed: float = 0.0      # m/s, the largest forward speed over a period
    slip: float = 0.0           # m, summed over the wheels
    saturated: float = 0.0      # fraction of periods with a torque at its limit
    sent: int = 0
    answered: int = 0
    statuses: dict = field(default_factory=dict)
    estimates: dict = field(default_factory=dict)  # of the lines after a period at >= SPEED / 2
    fallbacks: int = 0
    errors: list = field(default_factory=list)
    angle_errors: list = field(default_factory=list)  # |estimated - true|, rad, after 1 s
    summary: str = ""

    def fraction(self, counts: dict, key: str) -> float:
        return counts.get(key, 0) / max(1, sum(counts.values()))

    def line(self) -> str:
        s = (f"{self.controller:>9} mu {self.mu:.2f}: {'climbed' if self.climbed else 'FAILED '} "
             f"in {self.time:5.2f} s ({self.distance:.3f} m){' UPSET' if self.upset else ''}, friction "
             f"used {self.peak:.3f} (p99 {self.p99:.3f}, instant {self.instant:.3f}, wedged "
             f"{self.corner:.3f}), slip {self.slip * 1e3:7.1f} mm, top speed {self.top_speed:.2f} m/s, "
             f"saturated {self.saturated:.0%}")
        if self.controller != "equal":
            err = np.array(self.angle_errors) if self.angle_errors else np.zeros(1)
            s += (f"; {self.answered}/{self.sent} answered, optimal "
                  f"{self.fraction(self.statuses, 'optimal'):.0%} {self.statuses}, estimated "
                  f"{self.fraction(self.estimates, 'estimated'):.0%} {self.estimates}, "
                  f"{self.fallbacks} fallbacks; angle error mean {err.mean():.3f} p95 "
                  f"{np.percentile(err, 95):.3f} max {err.max():.3f} rad")
        return s


class Sim:
    """The exported rover in MuJoCo, with the names the controller and the metrics use."""

    def __init__(self, rover: Rover, mu: float):
        m = mujoco.MjModel.from_xml_path(str(rover.files["xml"]))
        m.opt.timestep = TIMESTEP
        self.m, self.d, self.rover = m, mujoco.MjData(m), rover
        mujoco.mj_resetDataKeyframe(m, self.d, m.key("qs_pose").id)
        self.d.ctrl[:] = 0.0
        self.motors = [m.actuator(i).name for i in range(m.nu)]
        assert not any(n.startswith("rolling:") for n in self.motors), "export without rolling"
        self.limit = m.actuator_ctrlrange[:, 1].copy()
        self.encoder = [m.jnt_qposadr[m.joint(n).id] for n in self.motors]
        # Each motor's wheel and contact (the wheel body carries the axle hinge).
        self.contacts = []
        for n in self.motors:
            wheel = m.body(m.jnt_bodyid[m.joint(n).id]).name
            assert wheel.startswith("wheel_"), wheel
            self.contacts.append("contact_" + wheel[len("wheel_"):])
        geoms = np.array([m.geom(c).id for c in self.contacts])
        self.geom_wheel = np.full(m.ngeom, -1)
        self.geom_wheel[geoms] = np.arange(len(geoms))
        m.geom_friction[geoms, 0] = mu
        self.radius = m.geom_size[geoms, 0].copy()
        self.sites = np.array([m.site(c).id for c in self.contacts])
        self.root = m.body("body").id
        self.bodies = {b: m.body(b).id for spec in rover.sensed.values() for b in spec[:2]}
        self.mass = float(m.body_subtreemass[self.root])
        mujoco.mj_forward(m, self.d)

    def step(self, n: int):
        mujoco.mj_step(self.m, self.d, nstep=n)

    def x(self) -> float:
        return float(self.d.xpos[self.root][0])

    def sensed(self, k: int) -> dict:
        """The sensed line: attitude, independent joint angles and encoders."""
        d = self.d
        pitch, roll = attitude(d.xmat[self.root].reshape(3, 3))
        joints = {var: relative_angle(d.xmat[self.bodies[p]].reshape(3, 3),
                                      d.xmat[self.bodies[c]].reshape(3, 3), np.array(axis, float))
                  for var, (p, c, axis) in self.rover.sensed.items()}
        joints.update({n: float(d.qpos[a]) for n, a in zip(self.motors, self.encoder)})
        return {"joints": joints, "attitude": {"pitch": pitch, "roll": roll}, "id": k}

    def points(self):
        """The wheels' contact points: wheel index, N, |tangential force|, world position,
        world normal on the wheel, and the slip speed of the wheel's material point there."""
        m, d = self.m, self.d
        n = d.ncon
        empty = np.zeros(0)
        if n == 0:
            return np.zeros(0, int), empty, empty, np.zeros((0, 3)), np.zeros((0, 3)), empty
        con = d.contact
        g1, g2 = con.geom1[:n], con.geom2[:n]
        w2, w1 = self.geom_wheel[g2], self.geom_wheel[g1]
        sign = np.where(w2 >= 0, 1.0, -1.0)
        wheel = np.where(w2 >= 0, w2, w1)
        keep = wheel >= 0
        adr = con.efc_address[:n]
        f = np.stack([d.efc_force[adr], d.efc_force[adr + 1], d.efc_force[adr + 2]], axis=1)
        frame = con.frame[:n].reshape(n, 3, 3)
        normal = sign[:, None] * frame[:, 0]
        pos = con.pos[:n]
        geom = np.where(w2 >= 0, g2, g1)
        body = m.geom_bodyid[geom]
        w, v = d.cvel[body, :3], d.cvel[body, 3:]
        vel = v + np.cross(w, pos - d.subtree_com[m.body_rootid[body]])
        vel -= np.sum(vel * normal, axis=1)[:, None] * normal
        slip = np.linalg.norm(vel, axis=1)
        return (wheel[keep], f[keep, 0], np.hypot(f[keep, 1], f[keep, 2]), pos[keep],
                normal[keep], slip[keep])

    def true_angles(self, wheel, normal, wedged: bool = False) -> dict:
        """Per wheel touching at one point: its contact angle as the model measures it (with
        `wedged`, a wheel touching at two points gets its foremost one's: the climbing
        configuration's)."""
        out = {}
        counts = np.bincount(wheel, minlength=len(self.contacts))
        for i, nrm in zip(wheel, normal):
            if counts[i] != 1 and not wedged:
                continue
            axle = self.d.site_xmat[self.sites[i]].reshape(3, 3)[:, 1]
            down = np.array([0.0, 0.0, -1.0]) - (-axle[2]) * axle
            down /= np.linalg.norm(down)
            fwd = np.cross(down, axle)
            angle = math.atan2(-nrm @ fwd, -nrm @ down)
            c = self.contacts[i]
            out[c] = max(angle, out.get(c, -math.inf))
        return out


def drive(cli: str, rover: Rover, mu: float, controller: str, time_limit: float,
          trace=None) -> Result:
    """Drives the rover over its terrain with `controller` ("equal" or "allocator") at
    friction `mu`; stops when it passes `rover.finish`, stalls, or at `time_limit`. With a
    list `trace`, appends each period's values to it."""
    sim = Sim(rover, mu)
    d = sim.d
    n = len(sim.motors)
    steps = round(CONTROL / TIMESTEP)
    sim.step(round(SETTLE / TIMESTEP))
    wheel, normal_force, *_ = sim.points()
    load = np.bincount(wheel, weights=normal_force, minlength=n)
    assert np.all(load > 0), ("a wheel does not touch after settling", load)
    floor = LOAD_FLOOR * load
    kp = GAINS[0] * float(sim.radius.mean()) * sim.mass  # N m per m/s
    ki = GAINS[1] * kp                                   # N m per m
    u_max = float(sim.limit.sum())
    alloc = Allocator(cli, rover.files["qsc"]) if controller in ("allocator", "oracle") else None
    oracle = {}
    text = rover.files["ron"].read_text(encoding="utf-8")
    angle_var = dict(re.findall(r'\(name: "(contact_\w+)", wheel: "\w+", radius: "\w+", angle: "(\w+)"', text))
    res = Result(controller, mu)
    ratios = []
    integral = 0.0
    x0 = x_prev = sim.x()
    history = [(0.0, x0)]
    saturated = 0
    t, k = 0.0, 0
    for k in range(round(time_limit / CONTROL)):
        x = sim.x()
        speed = (x - x_prev) / CONTROL if k else 0.0
        x_prev = x
        e = SPEED - speed
        u = float(np.clip(kp * e + ki * integral, -u_max, u_max))
        tau = np.full(n, u / n)
        answer = truth = None
        if alloc is not None:
            line = sim.sensed(k)
            if controller == "oracle":
                # Diagnosis: the allocator fed the simulator's contact angles (a state line).
                w, nf, _, _, nrm, _ = sim.points()
                up = nf > floor[w]
                oracle.update(sim.true_angles(w[up], nrm[up], wedged=True))
                state = {k_: v for k_, v in line["joints"].items() if k_ in rover.sensed}
                state.update(line["attitude"])
                state.update({angle_var[c]: a for c, a in oracle.items()})
                line = {"state": state, "id": k}
            answer = alloc.ask(line)
            if "error" in answer:
                res.errors.append(answer)
                res.fallbacks += 1
            else:
                st = answer["status"]
                res.statuses[st] = res.statuses.get(st, 0) + 1
                if speed >= 0.5 * SPEED and "estimate" in answer:  # moving
                    res.estimates[answer["estimate"]] = res.estimates.get(answer["estimate"], 0) + 1
                if st in VALID and answer["torques"] and answer["normals"]:
                    nr = np.array([answer["normals"][c] for c in sim.contacts]) * sim.radius
                    tau = np.array([answer["torques"][mn] for mn in sim.motors]) + u * nr / nr.sum()
                else:
                    res.fallbacks += 1
                w, nf, _, _, nrm, _ = sim.points()
                up = nf > floor[w]
                truth = sim.true_angles(w[up], nrm[up])
                if t >= 1.0:
                    for c, angle in truth.items():
                        est = (answer.get("angles") or {}).get(c)
                        if est is not None:
                            res.angle_errors.append(abs(est - angle))
        sat = bool(np.any(np.abs(tau) >= sim.limit))
        saturated += sat
        if not (sat and e * u > 0):  # anti-windup
            integral = float(np.clip(integral + e * CONTROL, -u_max / ki, u_max / ki))
        d.ctrl[:] = np.clip(tau, -sim.limit, sim.limit)
        if trace is not None:
            trace.append({"t": t, "x": x, "speed": speed, "u": u, "tau": d.ctrl.copy(),
                          "answer": answer, "truth": truth})
        samples = steps // METRIC_EVERY
        sum_t, sum_n, count = np.zeros(n), np.zeros(n), np.zeros(n)
        for _ in range(samples):
            sim.step(METRIC_EVERY)
            w, nf, tf, _, _, slip = sim.points()
            up = nf > floor[w]
            w, nf, tf, slip = w[up], nf[up], tf[up], slip[up]
            if len(w) == 0:
                continue
            counts = np.bincount(w, minlength=n)
            single = counts[w] == 1
            if np.any(~single):
                res.corner = max(res.corner, float(np.max(tf[~single] / nf[~single])))
            ws = w[single]
            res.instant = max(res.instant, float(np.max(tf[single] / nf[single], initial=0.0)))
            np.add.at(sum_t, ws, tf[single])
            np.add.at(sum_n, ws, nf[single])
            np.add.at(count, ws, 1.0)
            fastest = np.zeros(n)
            np.maximum.at(fastest, w, slip)
            res.slip += float(fastest.sum()) * METRIC_EVERY * TIMESTEP
        # Friction used over the period, per wheel touching at one point for most of it.
        whole = count >= 0.5 * samples
        if np.any(whole):
            r = sum_t[whole] / sum_n[whole]
            ratios.extend(r.tolist())
            j = int(np.argmax(r))
            if r[j] > res.peak:
                res.peak = float(r[j])
                res.peak_at = (round(t, 2), sim.contacts[np.flatnonzero(whole)[j]])
        t += CONTROL
        x = sim.x()
        history.append((t, x))
        pitch, roll = attitude(d.xmat[sim.root].reshape(3, 3))
        res.top_speed = max(res.top_speed, abs(x - history[-2][1]) / CONTROL)
        if not np.all(np.isfinite(d.qpos)) or abs(pitch) > UPSET or abs(roll) > UPSET:
            res.upset = True
            break
        if x >= rover.finish:
            res.climbed = True
            break
        back = len(history) - 1 - round(STALL / CONTROL)
        if back >= 0 and x - history[back][1] < STALL_DISTANCE:
            break
    res.time = t
    res.distance = sim.x() - x0
    res.p99 = float(np.percentile(ratios, 99)) if ratios else 0.0
    res.saturated = saturated / (k + 1)
    if alloc is not None:
        res.sent, res.answered = alloc.sent, alloc.answered
        res.summary = alloc.close()
    return res
