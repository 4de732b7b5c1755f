//! Contact angles from what a rover senses: the attitude, the joint angles and the wheel
//! encoders over consecutive steps (wheel odometry in the manner of Lamon and Siegwart's 3D
//! odometry, on the compiled kinematics).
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
//! apart and so show in the lengths). A direction that puts a contact above its axle is not
//! rolling: that wheel is left out.
//!
//! A wheel whose conditions disagree with the others' (slipping, lifted and spinning) is left
//! out and keeps its last angle, as does one that did not move; so does every wheel while the
//! rover stands (less travel than the least one compiled), until it has moved enough.

use crate::blob::{Blob, LoadError, NONE, Tag};
use crate::layout::{Sizes, check_tape, within};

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
/// Wheels an estimate keeps at least: four, one more than the body's displacement has
/// components, so that the wheels kept still check each other (three would fit any
/// lengths).
const MIN_KEPT: usize = 4;

/// What an estimate found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Estimate {
    /// Every wheel's contact angle follows from the motion since the last estimate.
    Estimated = 0,
    /// Some wheels' angles follow from the motion; the others (slipping, lifted, not
    /// rolling, or without an angle variable) keep their last values.
    Partial = 1,
    /// The rover moved less than the least travel since the last estimate: angles held.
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
    /// spinning): its last angle is held.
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
    /// The largest wheel travel since the reference sample, m.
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
    /// Per wheel: `b` (3), world axle (3), rotation `psi`, 1 when it takes part.
    pub(crate) scratch: &'m mut [f64],
    pub(crate) has_reference: bool,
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
    }

    /// One sample: `state` (the model's state variables; its contact angles are not read)
    /// and `encoders` (each wheel's encoder angle, rad, in the blob's wheel order; any value
    /// for a wheel without one). Writes every wheel's angle (estimated or held) into the
    /// contact-angle variables of `state`.
    pub fn estimate(
        &mut self,
        blob: &Blob,
        s: &Sizes,
        state: &mut [f64],
        encoders: &[f64],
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
        let radius = |o: &[f64], i: usize| o[ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * i + 9];
        if !self.has_reference {
            self.guess_unknown(n);
            self.write_angles(blob, n, state);
            self.set_reference(n, encoders);
            self.has_reference = true;
            return report(Estimate::Undetermined, 0, 0.0);
        }
        // Per wheel: b, the world axle, the rotation psi and the travel r |psi|.
        let mut travel = 0.0f64;
        for i in 0..n {
            let (c, a, e) = (self.world(i, 0), self.world(i, 1), self.world(i, 2));
            let rf = &self.reference[7 * i..7 * i + 7];
            let b = sub(c, [rf[0], rf[1], rf[2]]);
            // The carrying part's turn about the axle: the spoke's, in the plane normal to it.
            let (u, v) = (reject([rf[3], rf[4], rf[5]], a), e);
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
            if psi.is_finite() {
                travel = travel.max(libm::fabs(psi) * radius(self.out, i));
            }
        }
        let min_travel = blob.f(Tag::OdoReals, 0);
        if travel < min_travel {
            self.hold();
            return report(Estimate::Standing, 0, travel);
        }
        let Some(x) = self.solve(blob, n, travel) else {
            // The next sample starts from this one: the motion since the reference told
            // nothing, and a longer baseline would only add to it.
            self.hold();
            self.set_reference(n, encoders);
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
                all = false;
                continue;
            }
            let a = [sc[3], sc[4], sc[5]];
            let p = reject([x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]], a);
            let (Some((down, fwd)), true) = (plane(a), norm(p) >= 0.5 * min_travel) else {
                self.status[i] = WheelEstimate::Held as u32 as f64;
                all = false;
                continue;
            };
            let (ps, pf) = (dot(p, down), dot(p, fwd));
            // The centre moves along +tangent when the wheel turns positively about its axle;
            // a wheel without an encoder takes the direction nearer its last angle.
            let mut theta = libm::atan2(-ps, pf);
            let psi = sc[6];
            let flip = if psi.is_finite() {
                psi < 0.0
            } else {
                libm::fabs(wrap(theta - self.angle[i])) > core::f64::consts::FRAC_PI_2
            };
            if flip {
                theta = wrap(theta + core::f64::consts::PI);
            }
            // A wheel rests on what is below its axle: a direction of motion that puts the
            // contact above it (the centre moving backwards, or steeper than vertical) is not
            // rolling.
            if libm::fabs(theta) >= core::f64::consts::FRAC_PI_2 {
                self.status[i] = WheelEstimate::Slipping as u32 as f64;
                all = false;
                continue;
            }
            self.angle[i] = theta;
            self.status[i] = WheelEstimate::Estimated as u32 as f64;
            estimated += 1;
        }
        self.set_reference(n, encoders);
        self.write_angles(blob, n, state);
        let status = if all {
            Estimate::Estimated
        } else {
            Estimate::Partial
        };
        report(status, estimated, travel)
    }

    /// The body's displacement from the wheels' conditions (Gauss-Newton on three unknowns),
    /// leaving out up to [`MAX_EXCLUDED`] wheels whose conditions miss (their scratch flag set
    /// to 0) while at least [`MIN_KEPT`] remain (a rover of fewer wheels leaves none out);
    /// `None` when the wheels taking part do not determine it, or still disagree.
    fn solve(&mut self, blob: &Blob, n: usize, travel: f64) -> Option<V3> {
        // Misses are measured against the largest travel: a wheel that stands while the others
        // roll misses as much as one that rolls while they stand.
        let tolerance = blob.f(Tag::OdoReals, 1) * travel;
        let mut excluded = 0;
        loop {
            let x = self.gauss_newton(n)?;
            let mut worst = (0.0, n);
            for i in 0..n {
                if self.scratch[8 * i + 7] == 0.0 {
                    continue;
                }
                let (_, roll, _) = self.residuals(i, x);
                let miss = roll.map_or(0.0, libm::fabs);
                if miss > worst.0 {
                    worst = (miss, i);
                }
            }
            if worst.0 <= tolerance {
                return Some(x);
            }
            // Wheels that disagree this much (an impact, every wheel slipping) tell nothing.
            if excluded == MAX_EXCLUDED.min(n.saturating_sub(MIN_KEPT)) {
                return None;
            }
            self.scratch[8 * worst.1 + 7] = 0.0;
            excluded += 1;
        }
    }

    /// Wheel `i`'s conditions at the displacement `x`: along its axle, its in-plane length
    /// against `r |psi|` (`None` without an encoder), and its travel `r |psi|` (0 without).
    fn residuals(&self, i: usize, x: V3) -> (f64, Option<f64>, f64) {
        let sc = &self.scratch[8 * i..8 * i + 8];
        let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
        let a = [sc[3], sc[4], sc[5]];
        let r = self.out[ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * i + 9];
        let t = libm::fabs(sc[6]) * r;
        let roll = sc[6].is_finite().then(|| norm(reject(d, a)) - t);
        (dot(d, a), roll, if t.is_finite() { t } else { 0.0 })
    }

    /// The sum of the rolling misses at `x` (the start's merit).
    fn misses(&self, n: usize, x: V3) -> f64 {
        (0..n)
            .filter(|&i| self.scratch[8 * i + 7] != 0.0)
            .filter_map(|i| self.residuals(i, x).1)
            .map(libm::fabs)
            .sum()
    }

    fn gauss_newton(&self, n: usize) -> Option<V3> {
        // Start: of the displacements that move one wheel's centre along its last angle's
        // tangent by its travel, the one the others agree with best (a wheel that jumped onto
        // an edge does not pull the start away, as it would an average).
        let mut best: Option<(f64, V3)> = None;
        for j in 0..n {
            let sc = &self.scratch[8 * j..8 * j + 8];
            if sc[7] == 0.0 || !sc[6].is_finite() {
                continue;
            }
            let a = [sc[3], sc[4], sc[5]];
            let Some((down, fwd)) = plane(a) else {
                continue;
            };
            let th = self.angle[j];
            let tangent = sub(scale(libm::cos(th), fwd), scale(libm::sin(th), down));
            let r = self.out[ATTITUDE_OUTPUTS + WHEEL_OUTPUTS * j + 9];
            let x = sub(scale(r * sc[6], tangent), [sc[0], sc[1], sc[2]]);
            let merit = self.misses(n, x);
            if best.is_none_or(|(m, _)| merit < m) {
                best = Some((merit, x));
            }
        }
        let (_, mut x) = best?;
        for _ in 0..ITERATIONS {
            // `h`, `g`: the normal equations; `info`: their part that carries information
            // on the motion (the lengths' rows, not the variable projection's across rows,
            // which a misfit alone makes).
            let (mut h, mut g) = ([[0.0; 3]; 3], [0.0; 3]);
            let mut info = [[0.0; 3]; 3];
            let (mut hp, mut gp) = ([[0.0; 3]; 3], [0.0; 3]);
            let mut scale_sq = 0.0f64;
            for i in 0..n {
                let sc = &self.scratch[8 * i..8 * i + 8];
                if sc[7] == 0.0 {
                    continue;
                }
                let a = [sc[3], sc[4], sc[5]];
                let (side, roll, t) = self.residuals(i, x);
                scale_sq = scale_sq.max(t * t);
                let mut row = |j: V3, res: f64, informs: bool| {
                    for p in 0..3 {
                        g[p] += j[p] * res;
                        for q in 0..3 {
                            h[p][q] += j[p] * j[q];
                            if informs {
                                info[p][q] += j[p] * j[q];
                            }
                        }
                    }
                };
                row(scale(SIDE, a), SIDE * side, true);
                let d = [x[0] + sc[0], x[1] + sc[1], x[2] + sc[2]];
                // The prior: the centre keeps moving along its last angle's tangent (nothing
                // along the last radial); used only where the wheels leave the motion open.
                if let Some(radial) = self.last_radial(i, a) {
                    let res = dot(d, radial);
                    for p in 0..3 {
                        gp[p] += PRIOR * PRIOR * radial[p] * res;
                        for q in 0..3 {
                            hp[p][q] += PRIOR * PRIOR * radial[p] * radial[q];
                        }
                    }
                }
                let Some(roll) = roll else {
                    continue;
                };
                // The in-plane miss `(|p| - t) p/|p|` with the wheel's direction at its best
                // (variable projection): along `p` its length's miss, across it a row weighted
                // by `(|p| - t)/|p|`, so that a wheel that stands (`t = 0`) holds its centre in
                // both directions and the rows stay smooth where `p` vanishes.
                let p = reject(d, a);
                let np = norm(p);
                if np > 1e-300 {
                    let u = scale(1.0 / np, p);
                    row(u, roll, true);
                    row(scale(roll / np, cross(a, u)), 0.0, false);
                } else {
                    let (down, fwd) = plane(a).unwrap_or(([0.0; 3], [0.0; 3]));
                    row(down, 0.0, true);
                    row(fwd, 0.0, true);
                }
            }
            if solve3(info, [0.0; 3], DETERMINED).is_none() {
                for p in 0..3 {
                    g[p] += gp[p];
                    for q in 0..3 {
                        h[p][q] += hp[p][q];
                    }
                }
            }
            let step = solve3(h, [-g[0], -g[1], -g[2]], SINGULAR)?;
            x = [x[0] + step[0], x[1] + step[1], x[2] + step[2]];
            if norm(step) <= 1e-12 * libm::sqrt(scale_sq).max(1e-9) {
                break;
            }
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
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

    fn set_reference(&mut self, n: usize, encoders: &[f64]) {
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

/// `h x = g` for a symmetric positive semi-definite 3x3 `h` by Cholesky; `None` when a pivot
/// is below `floor` times the largest diagonal.
fn solve3(h: [[f64; 3]; 3], g: V3, floor: f64) -> Option<V3> {
    let big = h[0][0].max(h[1][1]).max(h[2][2]);
    if !(big > 0.0) {
        return None;
    }
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = h[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > floor * big) {
                    return None;
                }
                l[i][i] = libm::sqrt(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 3];
    for i in 0..3 {
        y[i] = (g[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        x[i] = (y[i] - (i + 1..3).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cholesky_solve_recovers_its_right_hand_side_and_refuses_a_singular_matrix() {
        let h = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [0.3, -1.2, 2.0];
        let g = [0, 1, 2].map(|i| (0..3).map(|j| h[i][j] * x[j]).sum::<f64>());
        let Some(got) = solve3(h, g, SINGULAR) else {
            panic!("a regular matrix refused");
        };
        for k in 0..3 {
            assert!((got[k] - x[k]).abs() < 1e-12);
        }
        assert!(
            solve3(
                [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                g,
                SINGULAR
            )
            .is_none()
        );
    }

    #[test]
    fn angles_wrap_into_the_half_open_circle() {
        use core::f64::consts::PI;
        for (x, want) in [(0.5, 0.5), (PI, PI), (-PI, PI), (3.0 * PI / 2.0, -PI / 2.0)] {
            assert!((wrap(x) - want).abs() < 1e-12, "{x}");
        }
    }
}
