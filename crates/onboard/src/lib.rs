//! The onboard torque allocator: `#![no_std]`, no heap, bounded time. It loads a compiled rover
//! (a `.qsc` blob from `quasistatic compile`) into memory the caller provides, and at each
//! control step takes the state (the model's state variables: attitude, joint and contact
//! angles, the loops closed) and returns the wheel torques that minimise the largest slip
//! ratio `|T_i| / N_i` within the motor limits with every wheel loaded, the contact forces,
//! and a certificate: an interval `[lower, upper]` with the torques' ratio `upper` and a proof
//! that no torques do better than `lower`.
//!
//! The arithmetic is the desktop library's (`quasistatic-statics`' numeric reduction and
//! solution space, the same instructions on the same compiled tape); the optimiser is its own:
//! Dinkelbach iterations on small level LPs, solved by a dense two-phase simplex with a pivot
//! cap, so that every step's work is bounded by the blob's sizes (see [`allocate()`]).
//!
//! ```
//! # fn main() -> Result<(), quasistatic_onboard::LoadError> {
//! # let blob: &[u8] = &[];
//! # if blob.is_empty() { return Ok(()); }
//! use quasistatic_onboard::{Allocator, required_f64s};
//! let mut memory = [0.0f64; 65536];
//! assert!(required_f64s(blob)? <= memory.len());
//! let mut allocator = Allocator::new(blob, &mut memory)?;
//! let state = [0.0; 8];
//! let (mut torques, mut normals) = ([0.0; 6], [0.0; 6]);
//! let report = allocator.allocate(&state, &mut torques, &mut normals);
//! assert!(report.certified);
//! # Ok(()) }
//! ```

#![cfg_attr(not(test), no_std)]

pub mod allocate;
pub mod blob;
pub mod closure;
pub mod layout;
pub mod lp;
pub mod odometry;
pub mod reduce;
pub mod rolling;
pub mod space;
pub mod tape;

pub use blob::{Blob, LoadError};
pub use layout::Sizes;
pub use odometry::{Estimate, EstimateReport, WheelEstimate};
pub use rolling::{MAX_LINEARISATIONS, ROLLING_TOLERANCE};

/// What a step returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Status {
    /// Optimal torques, certified: no torques reach a ratio below `lower`.
    Optimal = 0,
    /// Valid torques (within the limits, every wheel loaded), the best found, not certified.
    Uncertified = 1,
    /// No torques of this step: the last certified torques, returned as they were (the
    /// contact forces are not this step's).
    LastCertified = 2,
    /// No torques within the limits keep every wheel loaded at `n_min` (a result: the rover
    /// cannot hold this state); no torques.
    Infeasible = 3,
    /// The state's loops are not closed (its dependent angles do not follow from the others).
    StateOpen = 4,
    /// The state's geometry is degenerate (a wheel axis vertical, a value not finite).
    Degenerate = 5,
    /// No torques balance the rover in this state: not a static equilibrium.
    NotEquilibrium = 6,
    /// The state has the wrong number of values or a value that is not finite.
    BadInput = 7,
    /// The optimiser stopped without valid torques and no certified torques are kept.
    Failed = 8,
}

/// The outcome of one step (the torques and forces are written into the caller's slices).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// What happened.
    pub status: Status,
    /// True when `lower` is proven.
    pub certified: bool,
    /// The proven lower bound on the least slip ratio (0 when none).
    pub lower: f64,
    /// The returned torques' slip ratio.
    pub upper: f64,
    /// LPs solved.
    pub lps: u32,
    /// Simplex pivots made, over the step's LPs (what bounds its time; see
    /// [`Allocator::set_pivot_budget`]).
    pub pivots: u32,
    /// Problems solved: 1, or with rolling resistance the linearisations of its torque (see
    /// [`MAX_LINEARISATIONS`]).
    pub linearisations: u32,
}

impl Report {
    fn failed(status: Status) -> Report {
        Report {
            status,
            certified: false,
            lower: 0.0,
            upper: f64::INFINITY,
            lps: 0,
            pivots: 0,
            linearisations: 0,
        }
    }
}

/// The working memory, carved from the caller's.
pub struct Work<'m> {
    regs: &'m mut [f64],
    out: &'m mut [f64],
    reduce: reduce::Buffers<'m>,
    space: space::Space<'m>,
    lp: lp::Lp<'m>,
    zbest: &'m mut [f64],
    last: &'m mut [f64],
    loop_regs: &'m mut [f64],
    loop_out: &'m mut [f64],
    /// The last answered state.
    previous: &'m mut [f64],
    /// The coefficient tape's inputs: the state, then the rolling-resistance coefficients.
    input: &'m mut [f64],
    /// The normal forces of the rolling contacts that the current linearisation of their
    /// torque is made at.
    linearised_at: &'m mut [f64],
    /// True when `linearised_at` holds the last step's converged normal forces (where the
    /// next step near it starts).
    rolling_warm: bool,
    /// The reduced system's dependence on the rolling coefficients, once per step.
    images: rolling::Images<'m>,
    /// The closure's Gauss-Newton buffers.
    closure: &'m mut [f64],
    /// The contact-angle estimator's memory.
    odometry: odometry::Odometry<'m>,
    /// The dimension of the last step's answer, whose free unknowns `zbest` and last LP basis
    /// the next step starts from when its state is within [`NEAR`] of the last one (a control
    /// loop's states are); `None` after a step without an answer.
    start: Option<usize>,
}

/// Carves the working memory for sizes `s` from `take`, which hands out each piece in turn:
/// the one place that lists the pieces and their lengths (counting them is carving from a
/// `take` that only adds up the lengths).
fn carve<'m>(s: &Sizes, take: &mut dyn FnMut(usize) -> &'m mut [f64]) -> Work<'m> {
    let nu = s.interest;
    let n = nu + 1;
    // Struct fields are evaluated in the order written: that is the carving order.
    Work {
        regs: take(s.regs),
        out: take(s.outputs),
        reduce: reduce::Buffers {
            acc: take(6 * s.slots),
            acc_const: take(6 * s.parts),
            m: take(s.reduced * nu),
            r: take(s.reduced),
            block: take(s.block),
            v: take(s.block_rows),
            perm: take(s.chords),
            row: take(s.total),
        },
        space: space::Space {
            a: take(s.reduced * (nu + 1)),
            order: take(nu),
            position: take(nu),
            skipped: take(nu),
            pivot: take(nu),
            affine: take(nu * (nu + 1)),
            free: take(nu),
        },
        lp: lp::Lp {
            a: take(s.lp_rows * n),
            b: take(s.lp_rows),
            t: take(s.tableau),
            basis: take(n),
            sign: take(n),
            x: take(n),
            y: take(s.lp_rows),
            pivots: usize::MAX,
        },
        zbest: take(nu),
        last: take(s.motors),
        loop_regs: take(s.loop_regs),
        loop_out: take(s.loop_outputs),
        previous: take(s.states),
        input: take(s.states + s.rolling),
        linearised_at: take(s.rolling),
        rolling_warm: false,
        images: rolling::Images {
            m: take(if s.rolling > 0 { s.reduced * nu } else { 0 }),
            r: take(if s.rolling > 0 { s.reduced } else { 0 }),
            at: take(s.rolling),
            slopes: take(s.reduced * s.rolling),
        },
        closure: take(s.loop_dependent * s.loop_dependent + 3 * s.loop_dependent),
        odometry: odometry::Odometry {
            regs: take(s.odo_regs),
            out: take(s.odo_outputs),
            reference: take(7 * s.wheels),
            angle: take(s.wheels),
            status: take(s.wheels),
            turned: take(s.wheels),
            scratch: take(8 * s.wheels),
            has_reference: false,
            heading: 0.0,
        },
        start: None,
    }
}

/// The number of `f64` values [`carve`] takes for sizes `s`.
fn needed(s: &Sizes) -> usize {
    let mut count = 0;
    let _ = carve(s, &mut |len| {
        count += len;
        &mut []
    });
    count
}

/// The blob's sizes, every section checked.
fn sizes(b: &Blob) -> Result<Sizes, LoadError> {
    let mut s = layout::validate(b)?;
    odometry::validate(b, &mut s)?;
    Ok(s)
}

/// The working memory a blob needs, in `f64` values (its bytes: 8 times as many).
pub fn required_f64s(blob: &[u8]) -> Result<usize, LoadError> {
    let b = Blob::parse(blob)?;
    Ok(needed(&sizes(&b)?))
}

/// A loaded allocator: the blob (borrowed, validated) and its working memory (the caller's).
pub struct Allocator<'a> {
    blob: Blob<'a>,
    sizes: Sizes,
    work: Work<'a>,
    /// True once `work.last` holds certified torques.
    has_last: bool,
    /// LPs a step may solve (see [`Allocator::set_lp_budget`]).
    budget: u32,
    /// Simplex pivots a step may make (see [`Allocator::set_pivot_budget`]).
    pivots: u32,
}

impl<'a> Allocator<'a> {
    /// Loads `blob` into `memory` (at least [`required_f64s`] values): checks its header,
    /// checksum and every index it holds.
    pub fn new(blob: &'a [u8], memory: &'a mut [f64]) -> Result<Allocator<'a>, LoadError> {
        let b = Blob::parse(blob)?;
        let sizes = sizes(&b)?;
        let needed = needed(&sizes);
        if memory.len() < needed {
            return Err(LoadError::Memory {
                needed,
                given: memory.len(),
            });
        }
        let mut rest = memory;
        let mut work = carve(&sizes, &mut |len| {
            let (head, tail) = core::mem::take(&mut rest).split_at_mut(len);
            rest = tail;
            head
        });
        allocate::init_registers(&b, work.regs, work.loop_regs);
        work.odometry.init(&b);
        Ok(Allocator {
            blob: b,
            sizes,
            work,
            has_last: false,
            budget: DEFAULT_LP_BUDGET,
            pivots: u32::MAX,
        })
    }

    /// Forgets the last answer: the next step starts from scratch (its first LP cold) rather
    /// than from the last step's torques, as after a mode change, or to time the worst case.
    pub fn cold_start(&mut self) {
        self.work.start = None;
        self.work.rolling_warm = false;
    }

    /// Limits the simplex pivots a step may make, over all its LPs (by default only each
    /// LP's own cap, 50 times its rows and columns, bounds them): with [`Allocator::set_lp_budget`]
    /// the bound on a step's time, a pivot of the Shrimp's LP being a few thousand
    /// instructions. A step whose first LP cannot finish within it has no torques of its own
    /// and returns [`Status::LastCertified`] (the last certified torques) or, before any,
    /// [`Status::Failed`] with zero torques; one whose later LPs run out returns the best valid
    /// torques found as [`Status::Uncertified`].
    pub fn set_pivot_budget(&mut self, pivots: u32) {
        self.pivots = pivots;
    }

    /// Limits the LPs a step may solve to `lps` (at least 2: a first point and a
    /// certificate; the default, [`DEFAULT_LP_BUDGET`], is the iteration cap): a step whose
    /// budget runs out returns the best valid torques found as [`Status::Uncertified`]. An LP
    /// of the Shrimp is about 60,000 instructions.
    pub fn set_lp_budget(&mut self, lps: u32) {
        self.budget = lps.max(2);
    }

    /// Closes the loops of `state` (the model's state variables, in its order): its dependent
    /// angles (the ones the model's loops determine) solved from the others, warm-started at
    /// their values in `state`; false where a loop does not close there (a dead point, angles
    /// out of reach), `state` then holding the best angles found. A step needs a closed state
    /// (and reports `StateOpen` otherwise): a caller whose sensors give the independent angles
    /// closes first.
    pub fn close(&mut self, state: &mut [f64]) -> bool {
        if state.len() != self.sizes.states || !state.iter().all(|x| x.is_finite()) {
            return false;
        }
        let w = &mut self.work;
        closure::close(&self.blob, state, w.loop_regs, w.loop_out, w.closure)
    }

    /// Estimates the contact angles from what the rover senses (see [`odometry`]): `state`
    /// holds the attitude and the joint angles (its loops closed, or closed first with
    /// [`Allocator::close`]; its contact angles are not read), `encoders` each wheel's encoder
    /// angle (rad, in the order of the blob's `contact:` names; any value for a wheel without
    /// one). Writes every contact angle into `state`: this sample's estimate, or the last one
    /// held, as the report and [`Allocator::wheel_estimate`] say. Call it once per control
    /// step, before [`Allocator::allocate`]. The heading is taken as constant (a rover driving
    /// straight): one that turns gives it to [`Allocator::estimate_heading`].
    pub fn estimate(&mut self, state: &mut [f64], encoders: &[f64]) -> EstimateReport {
        self.estimate_heading(state, encoders, 0.0)
    }

    /// [`Allocator::estimate`] for a rover that may turn: `heading` is the body's yaw about the
    /// world's vertical (rad, from any origin, as an IMU or a compass gives it; the state's
    /// pitch and roll are in the heading's frame), whose change between samples turns the
    /// last sample's wheel centres into this one's frame. Without it (a constant heading) a
    /// turn reads as wheels disagreeing.
    pub fn estimate_heading(
        &mut self,
        state: &mut [f64],
        encoders: &[f64],
        heading: f64,
    ) -> EstimateReport {
        self.work
            .odometry
            .estimate(&self.blob, &self.sizes, state, encoders, heading)
    }

    /// Wheel `i`'s part in the last estimate.
    pub fn wheel_estimate(&self, i: usize) -> WheelEstimate {
        self.work.odometry.wheel(i)
    }

    /// The state variable of wheel `i`'s contact angle, if it is one of its own (the ones
    /// [`Allocator::estimate`] writes).
    pub fn contact_angle_variable(&self, i: usize) -> Option<usize> {
        (i < self.sizes.wheels)
            .then(|| self.blob.u(blob::Tag::OdoWheels, odometry::WHEEL_WORDS * i))
            .filter(|&k| k != blob::NONE)
            .map(|k| k as usize)
    }

    /// Forgets the estimator's reference sample: the next [`Allocator::estimate`] starts
    /// afresh (after a pause, or a jump in the sensed state); the angles are kept.
    pub fn reset_estimate(&mut self) {
        self.work.odometry.reset();
    }

    /// The state variables' default values (a closed state), as compiled.
    pub fn default_state(&self, out: &mut [f64]) {
        for (k, v) in out.iter_mut().enumerate().take(self.sizes.states) {
            *v = self.blob.f(blob::Tag::Defaults, k);
        }
    }

    /// The unknowns of interest (contact forces and motor torques, in the model's column
    /// order; [`Sizes::interest`] of them) of the last step's answer; meaningful after a step
    /// whose status is [`Status::Optimal`] or [`Status::Uncertified`].
    pub fn unknowns(&self, out: &mut [f64]) {
        let nu = self.sizes.interest;
        let w = &self.work;
        for (c, u) in out.iter_mut().enumerate().take(nu) {
            let form = &w.space.affine[c * (nu + 1)..(c + 1) * (nu + 1)];
            *u = form[0]
                + form[1..]
                    .iter()
                    .zip(&*w.zbest)
                    .map(|(a, b)| a * b)
                    .sum::<f64>();
        }
    }

    /// The rolling-resistance coefficients `rho` (one per contact with rolling data, in the
    /// plan's order; [`Sizes::rolling`] of them) that the last step's answer balances: its
    /// contacts' rolling torques are `rho N`.
    pub fn rolling_coefficients(&self, out: &mut [f64]) {
        let s = &self.sizes;
        for (o, r) in out.iter_mut().zip(&self.work.input[s.states..]) {
            *o = *r;
        }
    }

    /// The blob's sizes (state variables, motors, wheels).
    pub fn sizes(&self) -> &Sizes {
        &self.sizes
    }

    /// The blob's names, newline-separated: the model, then `state:` each state variable,
    /// `motor:` each motor, `contact:` each contact.
    pub fn names(&self) -> &'a [u8] {
        self.blob.bytes_of(blob::Tag::Names)
    }

    /// One control step at `state` (the model's state variables, in its order): the torques
    /// into `torques` (one per motor) and the normal forces into `normals` (one per wheel).
    /// On every status but [`Status::Optimal`], [`Status::Uncertified`] and
    /// [`Status::LastCertified`] the torques are zero.
    pub fn allocate(&mut self, state: &[f64], torques: &mut [f64], normals: &mut [f64]) -> Report {
        self.work.lp.pivots = self.pivots as usize;
        let mut report = allocate(&self.blob, &self.sizes, &mut self.work, state, self.budget);
        report.pivots = (self.pivots as usize - self.work.lp.pivots) as u32;
        let s = &self.sizes;
        let w = &mut self.work;
        torques.iter_mut().for_each(|t| *t = 0.0);
        normals.iter_mut().for_each(|n| *n = 0.0);
        match report.status {
            Status::Optimal | Status::Uncertified => {
                allocate::write_out(&self.blob, s, w.space.affine, w.zbest, torques, normals);
                if report.certified {
                    let n = s.motors.min(torques.len());
                    w.last[..n].copy_from_slice(&torques[..n]);
                    self.has_last = true;
                }
                report
            }
            Status::Failed if self.has_last => {
                let n = s.motors.min(torques.len());
                torques[..n].copy_from_slice(&w.last[..n]);
                Report {
                    status: Status::LastCertified,
                    ..report
                }
            }
            _ => report,
        }
    }
}

/// The LPs a step may solve unless [`Allocator::set_lp_budget`] says otherwise: a first
/// point and every Dinkelbach step the iteration cap allows.
pub const DEFAULT_LP_BUDGET: u32 = 1 + allocate::MAX_ITERATIONS as u32;

/// How far (in every state variable, rad or m) a state may be from the last answered one for
/// the step to start from the last answer: a control loop's consecutive states are much
/// nearer; unrelated states start afresh, which bounds their LP count as a first step's.
pub const NEAR: f64 = 0.05;

/// One step (see [`Allocator::allocate`]); the answer's free unknowns in `w.zbest`.
///
/// Bounded work: one closure tape per loop group, one coefficient tape, the reduction, one
/// Gauss-Jordan elimination, at most `1 + MAX_ITERATIONS` LPs of `lp_rows` rows, each
/// capped at `50 (lp_rows + interest + 1)` pivots; with rolling resistance (see [`rolling`])
/// the tape and the reduction at most twice, the elimination once per linearisation, at most
/// [`MAX_LINEARISATIONS`], and the LPs of all of them within the step's budget; no recursion,
/// no allocation.
pub fn allocate(blob: &Blob, s: &Sizes, w: &mut Work, state: &[f64], budget: u32) -> Report {
    if state.len() != s.states || !state.iter().all(|x| x.is_finite()) {
        return Report::failed(Status::BadInput);
    }
    // A refused state keeps the last answer as the next start; a reduced one replaces it.
    if !closure::closed(blob, state, w.loop_regs, w.loop_out) {
        return Report::failed(Status::StateOpen);
    }
    let near = state
        .iter()
        .zip(&*w.previous)
        .all(|(a, b)| libm::fabs(a - b) <= NEAR);
    let kept = (w.start, w.rolling_warm);
    if !near {
        w.start = None;
        w.rolling_warm = false;
    }
    w.input[..s.states].copy_from_slice(state);
    let report = if s.rolling == 0 {
        match reduced(blob, s, w) {
            Ok(rows) => Report {
                linearisations: 1,
                ..solved(blob, s, w, rows, budget, None)
            },
            Err(status) => Report::failed(status),
        }
    } else {
        rolling::rolling(blob, s, w, budget)
    };
    if matches!(report.status, Status::Degenerate | Status::NotEquilibrium) {
        // Refused like an open state: the last answer stays the next start.
        (w.start, w.rolling_warm) = kept;
    } else {
        w.previous[..state.len()].copy_from_slice(state);
    }
    report
}

/// The coefficients at `w.input` and `M U = R` reduced into `w.reduce`: its row count, or
/// the status that refuses the state.
fn reduced(blob: &Blob, s: &Sizes, w: &mut Work) -> Result<usize, Status> {
    if !allocate::coefficients(blob, s, w.input, w.regs, w.out) {
        return Err(Status::Degenerate);
    }
    Ok(reduce::reduce(blob, s, w.out, &mut w.reduce))
}

/// The solution space of the `rows` reduced rows in `w.reduce`, and the least slip ratio
/// over it (the last check of validity included).
fn solved(
    blob: &Blob,
    s: &Sizes,
    w: &mut Work,
    rows: usize,
    budget: u32,
    hint: Option<f64>,
) -> Report {
    let nu = s.interest;
    let found = space::solve(
        w.reduce.m,
        w.reduce.r,
        rows,
        nu,
        |c| allocate::is_torque(blob, c),
        &mut w.space,
    );
    if !found.consistent {
        return Report::failed(Status::NotEquilibrium);
    }
    let d = found.dimension;
    let mut report = allocate::optimise(blob, s, w, d, budget, hint);
    w.start = None;
    if matches!(report.status, Status::Optimal | Status::Uncertified) {
        // The point's unused coordinates are zero; then the last check before torques leave.
        w.zbest[d..].fill(0.0);
        if allocate::valid(blob, s, w.space.affine, &w.zbest[..d]) {
            w.start = Some(d);
        } else {
            report.status = Status::Failed;
            report.certified = false;
        }
    }
    report
}
