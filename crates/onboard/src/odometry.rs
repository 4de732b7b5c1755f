//! Contact angles from what a rover senses: the attitude, the joint angles and the wheel
//! encoders over consecutive steps (wheel odometry in the manner of Lamon and Siegwart's 3D
//! odometry, on the compiled kinematics). The body's heading, where the caller gives it,
//! turns the last sample's frame into this one's: a rover may turn between samples.
//!
//! Rolling without slip on any profile (a slope, a step's edge) moves a wheel's centre at `r`
//! times the wheel's rotation rate in the world, along the terrain's tangent at the contact,
//! in the wheel's plane. Between two samples each wheel centre's displacement is the body's
//! unknown displacement `X` plus what the sensed angles and attitude explain, `b_i`; each
//! wheel gives two conditions on `X`: no motion along its axle, and a length in its plane of
//! `r_i` times its rotation `psi_i` (the encoder's increment plus the turn of the part that
//! carries it). A small Gauss-Newton solve finds `X` from the `2n` conditions; each wheel's
//! contact angle is then the direction of its displacement in its plane, measured as the
//! model measures it (from the downward vertical, about the axle). The displacement's chord is
//! the tangent half a sample back: the estimate lags by half a sample's travel.
//!
//! When every wheel centre moves alike (rolling straight on flat ground or a uniform slope),
//! their lengths say nothing, to first order, about the motion's component normal to them:
//! then a weak prior decides it, and only it, each centre moving along its last angle's
//! tangent (contact angles change continuously but at contact events, which move the wheels
//! apart and so show in the lengths). With noisy encoders the same holds where they move
//! nearly alike: a direction the lengths decide no better than a sample can change an angle
//! (their misfit over the root of its eigenvalue of their information, against the typical
//! travel times the typical turn) takes the last angles' component (`fit::settle_weak`). A
//! direction that puts a contact above its axle is not rolling: that wheel is left out.
//!
//! A wheel whose conditions disagree with the others' (slipping, lifted and spinning) is left
//! out and keeps its last angle, as does one that did not move; so does every wheel while the
//! rover stands (most of its wheels turned less than the least travel compiled), until it has
//! moved enough.
//!
//! Rolling bounds how fast a contact angle can fall. Rolling forwards, the angle rises where
//! the terrain is concave (a dip, a step's foot, where a contact can also jump ahead) and falls
//! where it is convex, by `r k / (1 + r k)` of the wheel's turn on a curvature `k`: at most by
//! the turn itself, pivoting on an edge (backwards, the other way round). An estimate whose
//! angle falls by more than twice the wheel's turn since its angle was last estimated (the
//! estimate is a chord, half a sample behind), plus a milliradian, is not rolling: the wheel
//! is left out and the displacement solved again without it, since it pulled it (an impact's
//! sample, encoders creeping while the rover is held against an obstacle, a lunge with wheels
//! spinning, all of which once fitted angles of -1.5 rad on flat ground). An angle that rose by more than that bound (a contact event) is a chord across the
//! event: the next estimate may fall back by the rise as well.

use crate::blob::{Blob, LoadError, NONE, Tag};
use crate::layout::{Sizes, check_tape, within};

mod fit;

/// The attitude's values at the start of the odometry tape's outputs.
pub const ATTITUDE_OUTPUTS: usize = 9;
/// Values per wheel after them: centre (3), unit axle (3), spoke (3), radius.
pub const WHEEL_OUTPUTS: usize = 10;
/// Words per wheel in [`Tag::OdoWheels`]: the state index of its contact angle (or `NONE`),
/// its encoder's sign (0 none, 1 along the axle, 2 against it).
pub const WHEEL_WORDS: usize = 2;
/// Values of [`Tag::OdoReals`]: the least travel of an estimate (m) and the slip tolerance
/// (a wheel whose conditions miss by more than this fraction of the largest wheel travel is
/// left out).
pub const ODO_REALS: usize = 2;

/// Checks the blob's odometry sections (the tape, the wheels' angle variables and encoder
/// signs, the settings) and sets their sizes in `s`.
pub fn validate(blob: &Blob, s: &mut Sizes) -> Result<(), LoadError> {
    for t in [
        Tag::OdoInit,
        Tag::OdoCode,
        Tag::OdoOut,
        Tag::OdoWheels,
        Tag::OdoReals,
    ] {
        within(blob.has(t), t)?;
    }
    s.odo_regs = blob.len(Tag::OdoInit);
    s.odo_outputs = blob.len(Tag::OdoOut);
    within(
        s.odo_outputs == ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * s.wheels,
        Tag::OdoOut,
    )?;
    within(blob.len(Tag::OdoCode).is_multiple_of(4), Tag::OdoCode)?;
    check_tape(
        blob,
        (Tag::OdoCode, 0, blob.len(Tag::OdoCode) / 4),
        (Tag::OdoOut, 0, s.odo_outputs),
        s.odo_regs,
    )?;
    within(
        blob.len(Tag::OdoWheels) == WHEEL_WORDS * s.wheels,
        Tag::OdoWheels,
    )?;
    for i in 0..s.wheels {
        let k = blob.u(Tag::OdoWheels, WHEEL_WORDS * i);
        let sign = blob.u(Tag::OdoWheels, WHEEL_WORDS * i + 1);
        within(
            (k == NONE || (k as usize) < s.states) && sign <= 2,
            Tag::OdoWheels,
        )?;
    }
    within(blob.len(Tag::Defaults) == s.states, Tag::Defaults)?;
    within(blob.len(Tag::OdoReals) == ODO_REALS, Tag::OdoReals)?;
    let (travel, tolerance) = (blob.f(Tag::OdoReals, 0), blob.f(Tag::OdoReals, 1));
    within(
        travel > 0.0 && travel.is_finite() && tolerance > 0.0 && tolerance.is_finite(),
        Tag::OdoReals,
    )?;
    Ok(())
}

/// Gauss-Newton iterations of one estimate (it converges in 3-5 from the last angles).
const ITERATIONS: usize = 30;
/// The weight of the prior that each wheel centre keeps moving along its last angle's tangent,
/// against the wheels' rolling conditions (weight 1 per metre of miss). It enters only where
/// the lengths leave the motion open (their normal matrix, without the variable projection's
/// across rows, has a pivot below [`DETERMINED`] of its largest): elsewhere it would pull the
/// angles of a wheel that has just jumped onto an edge.
const PRIOR: f64 = 0.01;
/// The least relative pivot of the wheels' conditions alone for the motion to be theirs
/// (1e-6: wheel motions more than about a twentieth of a degree apart).
const DETERMINED: f64 = 1e-6;
/// The least relative pivot with the prior (below it the motion is undetermined).
const SINGULAR: f64 = 1e-10;
/// The weight of a wheel's no-motion-along-its-axle condition. A wheel centre does move along
/// its axle when the rover rolls about its length (the contact slides sideways, or the tyre
/// shears), and that motion says nothing about the contact angle in the wheel's plane: so the
/// condition only decides the body's lateral motion, which the rolling conditions leave open.
const SIDE: f64 = 0.01;
/// Wheels an estimate may leave out as slipping, at most.
const MAX_EXCLUDED: usize = 3;
/// The absolute allowance of the rolling bound on a falling angle (rad): the estimate's noise.
const ANGLE_SLACK: f64 = 1e-3;
/// Wheels an estimate keeps at least: five, two more than the body's displacement has
/// components, so that the wheels kept still check each other twice over (three fit any
/// lengths; with four, two wheels spinning at once in a simulated lunge left a fit that gave
/// the others angles of 1.5 rad on flat ground).
const MIN_KEPT: usize = 5;

/// What an estimate found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Estimate {
    /// Every wheel's contact angle follows from the motion since the last estimate.
    Estimated = 0,
    /// Some wheels' angles follow from the motion; the others (slipping, lifted, not
    /// rolling, or without an angle variable) keep their last values.
    Partial = 1,
    /// Most of the rover's wheels turned less than the least travel since the last
    /// estimate: angles held.
    Standing = 2,
    /// The first sample (the reference of the next), or a motion that does not determine the
    /// body's displacement (too few wheels rolling, or more wheels disagreeing than an
    /// estimate may leave out, as at an impact): angles held.
    Undetermined = 3,
    /// The state or the encoders have the wrong length or a value that is not finite.
    BadInput = 4,
}

/// One wheel's part in the last estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum WheelEstimate {
    /// Its angle is this estimate's.
    Estimated = 0,
    /// It did not roll far enough to tell: its last angle is held.
    Held = 1,
    /// Its motion disagrees with its encoder and the other wheels (slipping, or lifted and
    /// spinning), or its angle would fall faster than rolling on any terrain allows, or it
    /// turned while the rover stood: its last angle is held.
    Slipping = 2,
    /// Never estimated: the compiled default angle, then (from the first sample) the angle
    /// whose tangent is the body's forward axis (right on flat ground and uniform slopes).
    Default = 3,
    /// Its contact angle is not a state variable of its own: not estimated.
    NoAngle = 4,
}

impl WheelEstimate {
    fn from_f64(x: f64) -> WheelEstimate {
        match x as u32 {
            0 => WheelEstimate::Estimated,
            1 => WheelEstimate::Held,
            2 => WheelEstimate::Slipping,
            4 => WheelEstimate::NoAngle,
            _ => WheelEstimate::Default,
        }
    }
}

/// The outcome of [`Odometry::estimate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateReport {
    /// What happened.
    pub status: Estimate,
    /// Wheels whose angle is this estimate's.
    pub estimated: u32,
    /// The travel since the reference sample that decides whether the rover moved, m: the
    /// wheels' `r |psi|` taken in decreasing order, the one at half of them (the third of six,
    /// the second of three), so that one wheel spinning or creeping does not make a motion.
    pub travel: f64,
}

/// The estimator's memory, carved from the allocator's.
pub struct Odometry<'m> {
    pub(crate) regs: &'m mut [f64],
    pub(crate) out: &'m mut [f64],
    /// The reference sample per wheel: world centre (3), world spoke (3), encoder.
    pub(crate) reference: &'m mut [f64],
    /// The angles (estimated, held or compiled).
    pub(crate) angle: &'m mut [f64],
    /// Each wheel's [`WheelEstimate`].
    pub(crate) status: &'m mut [f64],
    /// Each wheel's world rotation (rad, absolute) since its angle was last estimated;
    /// infinite while its angle is not an estimate (nothing bounds its change then).
    pub(crate) turned: &'m mut [f64],
    /// Per wheel: `b` (3), world axle (3), rotation `psi`, 1 when it takes part.
    pub(crate) scratch: &'m mut [f64],
    pub(crate) has_reference: bool,
    /// The reference sample's heading.
    pub(crate) heading: f64,
}

type V3 = [f64; 3];

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(s: f64, a: V3) -> V3 {
    [s * a[0], s * a[1], s * a[2]]
}
fn norm(a: V3) -> f64 {
    libm::sqrt(dot(a, a))
}
/// `a` without its component along the unit `u`.
fn reject(a: V3, u: V3) -> V3 {
    sub(a, scale(dot(a, u), u))
}

/// The world-frame plane of a wheel with unit axle `a`: the vertical projected into it and
/// `fwd = down × a`, the model's contact-frame basis (`None` for a vertical axle).
fn plane(a: V3) -> Option<(V3, V3)> {
    let d = reject([0.0, 0.0, -1.0], a);
    let n = norm(d);
    if !(n > 1e-6) {
        return None;
    }
    let d = scale(1.0 / n, d);
    Some((d, cross(d, a)))
}

impl Odometry<'_> {
    /// Sets the registers and the angles to the blob's (at load).
    pub(crate) fn init(&mut self, blob: &Blob) {
        crate::tape::init(blob, Tag::OdoInit, 0, self.regs);
        self.turned.fill(f64::INFINITY);
        for (i, (a, st)) in self
            .angle
            .iter_mut()
            .zip(self.status.iter_mut())
            .enumerate()
        {
            let k = blob.u(Tag::OdoWheels, WHEEL_WORDS * i);
            if k == NONE {
                *a = 0.0;
                *st = WheelEstimate::NoAngle as u32 as f64;
            } else {
                *a = blob.f(Tag::Defaults, k as usize);
                *st = WheelEstimate::Default as u32 as f64;
            }
        }
        self.has_reference = false;
    }

    /// Wheel `i`'s part in the last estimate.
    pub fn wheel(&self, i: usize) -> WheelEstimate {
        self.status
            .get(i)
            .map_or(WheelEstimate::NoAngle, |&x| WheelEstimate::from_f64(x))
    }

    /// Forgets the reference sample (the next estimate starts afresh; the angles are kept).
    pub fn reset(&mut self) {
        self.has_reference = false;
        // The motion until the next reference is unknown: nothing bounds the angles' change.
        self.turned.fill(f64::INFINITY);
    }

    /// One sample: `state` (the model's state variables; its contact angles are not read),
    /// `encoders` (each wheel's encoder angle, rad, in the blob's wheel order; any value for a
    /// wheel without one) and `heading` (the body's yaw about the world's vertical, rad, from
    /// any origin: only its change between samples counts; the attitude's pitch and roll are
    /// taken in the heading's frame). Writes every wheel's angle (estimated or held) into the
    /// contact-angle variables of `state`.
    pub fn estimate(
        &mut self,
        blob: &Blob,
        s: &Sizes,
        state: &mut [f64],
        encoders: &[f64],
        heading: f64,
    ) -> EstimateReport {
        let n = s.wheels;
        let report = |status, estimated, travel| EstimateReport {
            status,
            estimated,
            travel,
        };
        let attitude_finite = state.iter().enumerate().all(|(k, x)| {
            x.is_finite() || (0..n).any(|i| blob.ix(Tag::OdoWheels, WHEEL_WORDS * i) == k)
        });
        if state.len() != s.states
            || encoders.len() < n
            || !attitude_finite
            || !heading.is_finite()
            || !encoders[..n].iter().all(|x| x.is_finite())
        {
            return report(Estimate::BadInput, 0, 0.0);
        }
        // The kinematics never reads the contact angles; fill them so that nothing is NaN.
        self.write_angles(blob, n, state);
        crate::tape::run(
            blob,
            Tag::OdoCode,
            0,
            blob.len(Tag::OdoCode) / 4,
            self.regs,
            state,
        );
        crate::tape::outputs(blob, Tag::OdoOut, 0, self.regs, self.out);
        if !self.out.iter().all(|x| x.is_finite()) {
            return report(Estimate::BadInput, 0, 0.0);
        }
        if !self.has_reference {
            self.guess_unknown(n);
            self.write_angles(blob, n, state);
            self.set_reference(n, encoders, heading);
            self.has_reference = true;
            return report(Estimate::Undetermined, 0, 0.0);
        }
        // Per wheel: b, the world axle and the rotation psi.
        // The reference sample's frame turned into this one's: by the heading's change.
        let turn = self.heading - heading;
        let (cz, sz) = (libm::cos(turn), libm::sin(turn));
        let yaw = |v: V3| [cz * v[0] - sz * v[1], sz * v[0] + cz * v[1], v[2]];
        for i in 0..n {
            let (c, a, e) = (self.world(i, 0), self.world(i, 1), self.world(i, 2));
            let rf = &self.reference[7 * i..7 * i + 7];
            let b = sub(c, yaw([rf[0], rf[1], rf[2]]));
            // The carrying part's turn about the axle: the spoke's, in the plane normal to it.
            let (u, v) = (reject(yaw([rf[3], rf[4], rf[5]]), a), e);
            let v = reject(v, a);
            let carrier = libm::atan2(dot(a, cross(u, v)), dot(u, v));
            let sign = match blob.u(Tag::OdoWheels, WHEEL_WORDS * i + 1) {
                1 => 1.0,
                2 => -1.0,
                _ => f64::NAN,
            };
            let psi = sign * (encoders[i] - rf[6]) + carrier;
            let sc = &mut self.scratch[8 * i..8 * i + 8];
            sc[..3].copy_from_slice(&b);
            sc[3..6].copy_from_slice(&a);
            sc[6] = psi;
            sc[7] = 1.0;
        }
        let travel = self.median_travel(n);
        let min_travel = blob.f(Tag::OdoReals, 0);
        if !(travel >= min_travel) {
            // Most wheels did not turn: the rover stands, and a wheel that did turn far
            // enough (spinning, or creeping against an obstacle) is not rolling.
            self.hold();
            for i in 0..n {
                if self.travel(i).is_some_and(|t| t >= min_travel) {
                    self.status[i] = WheelEstimate::Slipping as u32 as f64;
                }
            }
            return report(Estimate::Standing, 0, travel);
        }
        let largest = (0..n).filter_map(|i| self.travel(i)).fold(0.0, f64::max);
        let Some(x) = self.solve(blob, n, largest, min_travel) else {
            // The next sample starts from this one: the motion since the reference told
            // nothing, and a longer baseline would only add to it.
            self.hold();
            self.add_turns(n);
            self.set_reference(n, encoders, heading);
            return report(Estimate::Undetermined, 0, travel);
        };
        // Each wheel's angle: the direction of its displacement in its plane.
        let mut estimated = 0;
        let mut all = true;
        for i in 0..n {
            let sc = &self.scratch[8 * i..8 * i + 8];
            let k = blob.u(Tag::OdoWheels, WHEEL_WORDS * i);
            if k == NONE {
                all = false;
                continue;
            }
            if sc[7] == 0.0 {
                self.status[i] = WheelEstimate::Slipping as u32 as f64;
                add_turn(&mut self.turned[i], sc[6]);
                all = false;
                continue;
            }
            let psi = sc[6];
            let Some(theta) = self.direction(i, x, min_travel) else {
                self.status[i] = WheelEstimate::Held as u32 as f64;
                add_turn(&mut self.turned[i], psi);
                all = false;
                continue;
            };
            // The solve left out the wheels whose angles break rolling's bounds.
            let fall = self.fall(i, theta);
            let bound = self.bound(i);
            self.angle[i] = theta;
            // An angle that rose by more (a contact event: a face or an edge met) is the chord
            // across the event, off the angle after it by up to the jump: the next estimate
            // may fall back by the jump as well.
            self.turned[i] = if -fall > bound { -0.5 * fall } else { 0.0 };
            self.status[i] = WheelEstimate::Estimated as u32 as f64;
            estimated += 1;
        }
        self.set_reference(n, encoders, heading);
        self.write_angles(blob, n, state);
        let status = if all {
            Estimate::Estimated
        } else {
            Estimate::Partial
        };
        report(status, estimated, travel)
    }

    /// Wheel `i`'s contact angle at the body displacement `x`: the direction of its centre's
    /// motion in its plane, as the model measures it (`None` when it moved less than half the
    /// least travel, or its axle is vertical).
    fn direction(&self, i: usize, x: V3, min_travel: f64) -> Option<f64> {
        let sc = &self.scratch[8 * i..8 * i + 8];
        let a = [sc[3], sc[4], sc[5]];
        let p = reject([x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]], a);
        let (down, fwd) = plane(a)?;
        if !(norm(p) >= 0.5 * min_travel) {
            return None;
        }
        // The centre moves along +tangent when the wheel turns positively about its axle;
        // a wheel without an encoder takes the direction nearer its last angle.
        let theta = libm::atan2(-dot(p, down), dot(p, fwd));
        let psi = sc[6];
        let flip = if psi.is_finite() {
            psi < 0.0
        } else {
            libm::fabs(wrap(theta - self.angle[i])) > core::f64::consts::FRAC_PI_2
        };
        Some(if flip {
            wrap(theta + core::f64::consts::PI)
        } else {
            theta
        })
    }

    /// How far wheel `i`'s angle would fall to `theta` in its direction of rolling (rolling
    /// backwards, how far it would rise).
    fn fall(&self, i: usize, theta: f64) -> f64 {
        if self.scratch[8 * i + 6] < 0.0 {
            theta - self.angle[i]
        } else {
            self.angle[i] - theta
        }
    }

    /// How far rolling lets wheel `i`'s angle fall this sample: twice its turn since its angle
    /// was last estimated (NaN without an encoder: no bound).
    fn bound(&self, i: usize) -> f64 {
        2.0 * (self.turned[i] + libm::fabs(self.scratch[8 * i + 6])) + ANGLE_SLACK
    }

    /// Wheel `i`'s travel this sample, `r |psi|` (`None` without an encoder).
    fn travel(&self, i: usize) -> Option<f64> {
        let t = libm::fabs(self.scratch[8 * i + 6])
            * self.out[ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * i + 9];
        t.is_finite().then_some(t)
    }

    /// The travel that decides a motion: of the wheels' `r |psi|` (those with an encoder) in
    /// decreasing order, the one at half of them (0 without encoders).
    fn median_travel(&self, n: usize) -> f64 {
        let travel = |i: usize| self.travel(i);
        let with = (0..n).filter(|&i| travel(i).is_some()).count();
        // The rank from the top: ceil(with / 2); the travel at it is the largest `t` with at
        // least that many wheels at or above it (no sorting: the caller's memory is fixed).
        let rank = with.div_ceil(2);
        (0..n)
            .filter_map(travel)
            .filter(|&t| (0..n).filter_map(travel).filter(|&u| u >= t).count() >= rank)
            .fold(0.0, f64::max)
    }

    /// Adds each wheel's rotation of this sample to its turn since its last estimate (the
    /// reference moves on without an estimate).
    fn add_turns(&mut self, n: usize) {
        for i in 0..n {
            add_turn(&mut self.turned[i], self.scratch[8 * i + 6]);
        }
    }

    /// Marks every estimated wheel held (no estimate this sample).
    fn hold(&mut self) {
        for st in self.status.iter_mut() {
            if WheelEstimate::from_f64(*st) == WheelEstimate::Estimated {
                *st = WheelEstimate::Held as u32 as f64;
            }
        }
    }

    /// The angle of every wheel never estimated: the one whose tangent is the body's forward
    /// axis in the wheel's plane (the rover on a uniform slope or flat ground).
    fn guess_unknown(&mut self, n: usize) {
        let o = &*self.out;
        let forward = [o[0], o[3], o[6]];
        for i in 0..n {
            if WheelEstimate::from_f64(self.status[i]) != WheelEstimate::Default {
                continue;
            }
            let a = self.world(i, 1);
            if let Some((down, fwd)) = plane(a) {
                let t = reject(forward, a);
                if norm(t) > 1e-6 {
                    self.angle[i] = libm::atan2(-dot(t, down), dot(t, fwd));
                }
            }
        }
    }

    /// Wheel `i`'s vector `k` (0 centre, 1 axle, 2 spoke) in the world, this sample.
    fn world(&self, i: usize, k: usize) -> V3 {
        let o = &*self.out;
        let b = ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * i + 3 * k;
        let v = [o[b], o[b + 1], o[b + 2]];
        [0, 1, 2].map(|r| o[3 * r] * v[0] + o[3 * r + 1] * v[1] + o[3 * r + 2] * v[2])
    }

    /// Wheel `i`'s radial (centre to contact) at its last angle, in the world, for the axle
    /// `a`.
    fn last_radial(&self, i: usize, a: V3) -> Option<V3> {
        let (down, fwd) = plane(a)?;
        let th = self.angle[i];
        Some([0, 1, 2].map(|k| libm::sin(th) * fwd[k] + libm::cos(th) * down[k]))
    }

    fn set_reference(&mut self, n: usize, encoders: &[f64], heading: f64) {
        self.heading = heading;
        for i in 0..n {
            let (c, e) = (self.world(i, 0), self.world(i, 2));
            let rf = &mut self.reference[7 * i..7 * i + 7];
            rf[..3].copy_from_slice(&c);
            rf[3..6].copy_from_slice(&e);
            rf[6] = encoders[i];
        }
    }

    fn write_angles(&self, blob: &Blob, n: usize, state: &mut [f64]) {
        for i in 0..n {
            let k = blob.u(Tag::OdoWheels, WHEEL_WORDS * i);
            if k != NONE {
                state[k as usize] = self.angle[i];
            }
        }
    }
}

/// Adds a wheel's rotation `psi` to its turn since its last estimate (unknown without an
/// encoder: then nothing bounds its angle).
fn add_turn(turned: &mut f64, psi: f64) {
    *turned = if psi.is_finite() {
        *turned + libm::fabs(psi)
    } else {
        f64::INFINITY
    };
}

/// `x` wrapped into `(-pi, pi]`.
fn wrap(x: f64) -> f64 {
    let tau = 2.0 * core::f64::consts::PI;
    let y = x - tau * libm::floor((x + core::f64::consts::PI) / tau);
    if y <= -core::f64::consts::PI {
        y + tau
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_the_half_open_circle() {
        use core::f64::consts::PI;
        for (x, want) in [(0.5, 0.5), (PI, PI), (-PI, PI), (3.0 * PI / 2.0, -PI / 2.0)] {
            assert!((wrap(x) - want).abs() < 1e-12, "{x}");
        }
    }
}
