//! The onboard contact-angle estimator (`quasistatic-onboard`'s odometry) against the truth of
//! the placement crate: each shipped model is placed along terrains (a slope, a step, a step
//! under one side) every millimetre, the sensors a rover has are read off each placement (the
//! attitude and joint angles of its state, and each wheel's encoder, which rolling without slip
//! turns by the wheel centre's path over its radius, less the turn of the part carrying it),
//! and the estimates are compared with the placed contact angles.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::{Rng, without_rolling};
use quasistatic::compile::{CompileSettings, compile};
use quasistatic::model::{Body, Model, PoseEvaluator};
use quasistatic::placement::Vector3;
use quasistatic::placement::{Placement, Rover, Station, place};
use quasistatic::terrain::Terrain;
use quasistatic_onboard::{Allocator, Estimate, WheelEstimate, required_f64s};

/// The placements of `p` along `terrain` from `from` to `to` every `step` metres.
fn drive(
    p: &quasistatic::Pipeline,
    terrain: &str,
    from: f64,
    to: f64,
    step: f64,
) -> Vec<Placement> {
    let model = p.model();
    let rover = Rover::new(model).unwrap();
    let ground = Terrain::parse_arg(terrain, std::path::Path::new(".")).unwrap();
    let mut out: Vec<Placement> = Vec::new();
    let n = ((to - from) / step).round() as usize;
    for k in 0..=n {
        let station = Station {
            x: from + step * k as f64,
            ..Station::default()
        };
        let start = out.last().map(|q| (&q.state, q.z));
        // A warm start can stall where a cold one (which approaches the station) does not.
        let placed = place(model, &rover, &ground, station, start)
            .or_else(|_| place(model, &rover, &ground, station, None))
            .unwrap_or_else(|e| panic!("{terrain} at {}: {e}", station.x));
        out.push(placed);
    }
    out
}

/// Per blob wheel: the placement's wheel index, the motor joint turning it and the sign of
/// that joint's angle about the axle (from the posed frames, not the compiled ones).
struct Encoder {
    wheel: usize,
    motor: usize,
    sign: f64,
    /// The motor frame's axis normal to the axle (a spoke of the carrying part).
    spoke: usize,
}

fn encoders(model: &Model, contacts: &[String], first: &Placement) -> Vec<Encoder> {
    let poses = PoseEvaluator::new(model, model.kinematics());
    let pose = poses.pose(model, &first.state).unwrap();
    contacts
        .iter()
        .map(|c| {
            let j = model.joints().iter().position(|j| &j.name == c).unwrap();
            let wheel_part = model.joints()[j].contact.as_ref().unwrap().wheel;
            let (m, joint) = model
                .joints()
                .iter()
                .enumerate()
                .find(|(_, jt)| {
                    jt.motor.is_some()
                        && jt.contact.is_none()
                        && (jt.child == Body::Part(wheel_part)
                            || jt.parent == Body::Part(wheel_part))
                })
                .unwrap();
            let axis = joint.motor.as_ref().unwrap().axis.axis();
            let u = Vector3::from(pose.joint_axes[m][axis]);
            let axle = Vector3::from(pose.joint_axes[j][1]);
            let side = if joint.child == Body::Part(wheel_part) {
                1.0
            } else {
                -1.0
            };
            let spoke = (0..3)
                .min_by(|&x, &y| {
                    let d = |k: usize| Vector3::from(pose.joint_axes[m][k]).dot(&axle).abs();
                    d(x).total_cmp(&d(y))
                })
                .unwrap();
            Encoder {
                wheel: first.wheels.iter().position(|w| &w.contact == c).unwrap(),
                motor: m,
                sign: side * u.dot(&axle).signum(),
                spoke,
            }
        })
        .collect()
}

/// The signed angle from `u` to `v` about the unit `axis`, both taken normal to it.
fn turn(u: Vector3<f64>, v: Vector3<f64>, axis: Vector3<f64>) -> f64 {
    let (u, v) = (u - axis * axis.dot(&u), v - axis * axis.dot(&v));
    axis.dot(&u.cross(&v)).atan2(u.dot(&v))
}

/// What the estimator found along a drive.
#[derive(Debug, Default)]
struct Run {
    estimates: usize,
    checked: usize,
    largest: f64,
    slipping: usize,
}

/// The blob wheels' encoder readings at every placement of `path` (`contacts` in the blob's
/// order): rolling without slip in the wheels' planes turns each by its centre's path over its
/// radius, less the turn of the part carrying it (or, for the blob wheel `slip`, twice that).
fn readings(
    model: &Model,
    contacts: &[String],
    path: &[Placement],
    slip: Option<usize>,
) -> Vec<Vec<f64>> {
    let enc = encoders(model, contacts, &path[0]);
    let poses = PoseEvaluator::new(model, model.kinematics());
    let spoke = |q: &Placement, e: &Encoder| -> Vector3<f64> {
        let pose = poses.pose(model, &q.state).unwrap();
        q.rotation * Vector3::from(pose.joint_axes[e.motor][e.spoke])
    };
    let mut now = vec![0.0; contacts.len()];
    let mut out = vec![now.clone()];
    for k in 1..path.len() {
        let (prev, q) = (&path[k - 1], &path[k]);
        for (i, e) in enc.iter().enumerate() {
            let (w0, w1) = (&prev.wheels[e.wheel], &q.wheels[e.wheel]);
            // The centre's motion in the wheel's plane: a wheel does not turn for the part
            // along its axle (the contact sliding sideways as the rover rolls).
            let dc = w1.centre - w0.centre;
            let axle = (w0.axle + w1.axle).normalize();
            let dc = dc - axle * axle.dot(&dc);
            let radial = ((w0.point - w0.centre) + (w1.point - w1.centre)) / (2.0 * w1.radius);
            let tangent = radial.cross(&w1.axle);
            let world = dc.dot(&tangent).signum() * dc.norm() / w1.radius;
            let carrier = turn(spoke(prev, e), spoke(q, e), w1.axle);
            let factor = if slip == Some(i) { 2.0 } else { 1.0 };
            now[i] += e.sign * (factor * world - carrier);
        }
        out.push(now.clone());
    }
    out
}

/// `p` compiled so that every millimetre's sample estimates (the default least travel is 1 %
/// of a radius).
fn compiled(p: &quasistatic::Pipeline) -> Vec<u8> {
    let settings = CompileSettings {
        min_travel: Some(2e-4),
        ..CompileSettings::default()
    };
    compile(p.model(), p.plan(), &settings).unwrap()
}

/// The blob's contacts, in its wheel order.
fn contacts(a: &Allocator) -> Vec<String> {
    String::from_utf8_lossy(a.names())
        .lines()
        .filter_map(|l| l.strip_prefix("contact:").map(str::to_string))
        .collect()
}

/// Drives the estimator along `path`: the encoders from [`readings`] (for the blob wheel
/// `slip`, twice its rolling), the estimates checked against the placed angles to `tol` plus
/// the angle's change over the sample (the estimate is the chord's direction).
fn run_estimator(
    p: &quasistatic::Pipeline,
    path: &[Placement],
    tol: f64,
    slip: Option<usize>,
) -> Run {
    let model = p.model();
    let blob = compiled(p);
    let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
    let mut a = Allocator::new(&blob, &mut memory).unwrap();
    let contacts = contacts(&a);
    let readings = readings(model, &contacts, path, slip);
    let mut run = Run::default();
    for (k, q) in path.iter().enumerate() {
        let mut state = q.state.values.clone();
        for i in 0..contacts.len() {
            if let Some(v) = a.contact_angle_variable(i) {
                state[v] = 0.0;
            }
        }
        let r = a.estimate(&mut state, &readings[k]);
        if k == 0 {
            assert_eq!(r.status, Estimate::Undetermined);
            continue;
        }
        assert!(
            matches!(r.status, Estimate::Estimated | Estimate::Partial),
            "station {}: {:?}",
            q.station.x,
            r
        );
        run.estimates += 1;
        for (i, c) in contacts.iter().enumerate() {
            let v = a.contact_angle_variable(i).unwrap();
            let w = q.wheels.iter().position(|w| &w.contact == c).unwrap();
            let (w0, w1) = (&path[k - 1].wheels[w], &q.wheels[w]);
            match a.wheel_estimate(i) {
                WheelEstimate::Estimated => {}
                WheelEstimate::Slipping => {
                    run.slipping += 1;
                    continue;
                }
                other => panic!("station {}: wheel {} {other:?}", q.station.x, contacts[i]),
            }
            assert_ne!(
                slip,
                Some(i),
                "the slipping wheel {} was not detected",
                contacts[i]
            );
            if w0.lifted || w1.lifted {
                continue;
            }
            // The placed angle as the model measures it (its state variable).
            let (placed, before) = (q.state.values[v], path[k - 1].state.values[v]);
            let err = (state[v] - placed).abs();
            let allowance = (placed - before).abs();
            assert!(
                err <= tol + allowance,
                "station {}: wheel {}: estimated {} placed {placed} (before {before})",
                q.station.x,
                contacts[i],
                state[v],
            );
            run.checked += 1;
            run.largest = run.largest.max(err - allowance);
        }
    }
    run
}

const SLOPE: &str = "ramp:at=-3,length=6,rise=1.0579";

#[test]
fn contact_angles_estimated_from_the_sensors_follow_the_placed_rover_over_steps_and_slopes() {
    for (name, terrain, from, to) in [
        ("three_wheels", "step:at=0.7,height=0.05", 0.0, 0.3),
        ("three_wheels", SLOPE, 0.0, 0.1),
        (
            "rocker_bogie",
            "step:at=0.55,height=0.05,y_min=0,y_max=1",
            0.0,
            0.3,
        ),
        ("shrimp", "step:at=0.35,height=0.03", 0.0, 0.25),
        (
            "shrimp",
            "step:at=0.2,height=0.03,y_min=0.08,y_max=1",
            0.0,
            0.25,
        ),
        ("shrimp", SLOPE, 0.0, 0.05),
    ] {
        let p = without_rolling(name);
        let path = drive(&p, terrain, from, to, 1e-3);
        let run = run_estimator(&p, &path, 2e-3, None);
        eprintln!("{name} on {terrain}: {run:?}");
        assert_eq!(run.estimates, path.len() - 1, "{name} on {terrain}");
        assert!(
            run.checked > 0 && run.slipping == 0,
            "{name} on {terrain}: {run:?}"
        );
    }
}

#[test]
fn a_wheel_whose_encoder_turns_twice_as_far_as_it_rolls_is_left_out_as_slipping() {
    let p = without_rolling("shrimp");
    let path = drive(&p, "step:at=0.35,height=0.03", 0.0, 0.05, 1e-3);
    let run = run_estimator(&p, &path, 2e-3, Some(0));
    assert_eq!(run.slipping, path.len() - 1, "{run:?}");
}

#[test]
fn a_standing_rover_holds_its_angles_and_bad_input_is_refused() {
    let p = without_rolling("shrimp");
    let blob = compile(p.model(), p.plan(), &CompileSettings::default()).unwrap();
    let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
    let mut a = Allocator::new(&blob, &mut memory).unwrap();
    let mut state = vec![0.0; a.sizes().states];
    a.default_state(&mut state);
    let held = state.clone();
    let encoders = vec![0.0; a.sizes().wheels];
    assert_eq!(
        a.estimate(&mut state, &encoders).status,
        Estimate::Undetermined
    );
    // Standing still: every angle held, as compiled.
    let r = a.estimate(&mut state, &encoders);
    assert_eq!(r.status, Estimate::Standing);
    assert_eq!(state, held);
    for i in 0..a.sizes().wheels {
        assert_eq!(a.wheel_estimate(i), WheelEstimate::Default);
    }
    // Wrong lengths and values that are not numbers.
    assert_eq!(
        a.estimate(&mut state, &encoders[1..]).status,
        Estimate::BadInput
    );
    let mut short = state[1..].to_vec();
    assert_eq!(a.estimate(&mut short, &encoders).status, Estimate::BadInput);
    let mut nan = encoders.clone();
    nan[0] = f64::NAN;
    assert_eq!(a.estimate(&mut state, &nan).status, Estimate::BadInput);
    // One wheel spinning while the rover stands (its encoder alone turns), or two creeping
    // (as wheels pressed against an obstacle do): the rover stands, those wheels are
    // slipping, the others did not roll, and every angle is held.
    let mut spun = encoders.clone();
    spun[2] = 1.0;
    spun[4] = -0.5;
    let r = a.estimate(&mut state, &spun);
    assert_eq!(r.status, Estimate::Standing, "{r:?}");
    assert_eq!(r.travel, 0.0, "{r:?}");
    for i in 0..a.sizes().wheels {
        let expected = if i == 2 || i == 4 {
            WheelEstimate::Slipping
        } else {
            WheelEstimate::Default
        };
        assert_eq!(a.wheel_estimate(i), expected, "wheel {i}");
    }
    assert_eq!(state, held);
}

/// Rolling bounds how fast a contact angle falls: by at most the wheel's turn (pivoting on an
/// edge). A sample whose sensed pitch jumps while the encoders roll on as before (an impact,
/// a lunge) has the wheels behind the pitch's axis dive along steep chords: they are not
/// rolling and are left out, and without them too few wheels remain to trust the body's
/// displacement that they pulled (the wheels ahead rose with it). So the jump and its undoing
/// leave every angle where it was, on flat ground, and the samples after them are estimated.
#[test]
fn a_contact_angle_that_falls_faster_than_its_wheel_turns_is_not_rolling() {
    let p = without_rolling("shrimp");
    let model = p.model();
    let path = drive(&p, "step:at=5,height=0.03", 0.0, 0.012, 1e-3);
    let blob = compiled(&p);
    let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
    let mut a = Allocator::new(&blob, &mut memory).unwrap();
    let contacts = contacts(&a);
    let readings = readings(model, &contacts, &path, None);
    let pitch = model
        .state_variables()
        .iter()
        .position(|v| v.name == "pitch")
        .unwrap();
    let (kick, delta) = (8, 1.5e-3);
    let wheel_x = |i: usize| {
        let w = path[0]
            .wheels
            .iter()
            .find(|w| w.contact == contacts[i])
            .unwrap();
        w.centre.x - path[0].translation().x
    };
    for (k, q) in path.iter().enumerate() {
        let mut state = q.state.values.clone();
        if k == kick {
            state[pitch] += delta;
        }
        let r = a.estimate(&mut state, &readings[k]);
        for i in 0..contacts.len() {
            let angle = state[a.contact_angle_variable(i).unwrap()];
            assert!(angle.abs() < 2e-3, "sample {k}: {} at {angle}", contacts[i]);
        }
        match k {
            0 => assert_eq!(r.status, Estimate::Undetermined),
            k if k == kick => {
                assert_ne!(r.status, Estimate::Estimated, "{r:?}");
                for i in (0..contacts.len()).filter(|&i| wheel_x(i) < -0.02) {
                    assert_ne!(a.wheel_estimate(i), WheelEstimate::Estimated);
                }
            }
            k if k == kick + 1 => assert_ne!(r.status, Estimate::Estimated, "{r:?}"),
            _ => assert_eq!(r.status, Estimate::Estimated, "sample {k}: {r:?}"),
        }
    }
    assert!(
        (0..contacts.len()).filter(|&i| wheel_x(i) < -0.02).count() >= 2,
        "wheels behind the pitch's axis"
    );
}

/// Lengths with noise (each encoder's increment off by up to 2 % of a sample's turn, as tyre
/// compliance and backlash make them) cannot tell directions of motion a degree apart. On flat
/// ground with a sensed pitch jittering by 0.1 mrad (whose changes alone tilt a wheel's
/// motion by up to 0.05 rad: the wheels move nearly, not exactly, alike), the direction the
/// lengths leave uncertain is the last angles', and the estimates stay within 0.06 rad of the
/// ground (without that, an angle wandered to 1.4 rad).
#[test]
fn noisy_encoders_on_flat_ground_keep_the_angles_on_the_ground() {
    let p = without_rolling("shrimp");
    let model = p.model();
    let path = drive(&p, "step:at=5,height=0.03", 0.0, 0.06, 1e-3);
    let blob = compiled(&p);
    let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
    let mut a = Allocator::new(&blob, &mut memory).unwrap();
    let contacts = contacts(&a);
    let mut readings = readings(model, &contacts, &path, None);
    let mut rng = Rng::new(0x2545_f491_4f6c_dd1d);
    let mut noise = move || rng.symmetric();
    let turn = 1e-3 / 0.05;
    let mut offset = vec![0.0; contacts.len()];
    for reading in readings.iter_mut().skip(1) {
        for (r, o) in reading.iter_mut().zip(offset.iter_mut()) {
            *o += 0.02 * turn * noise();
            *r += *o;
        }
    }
    let pitch = model
        .state_variables()
        .iter()
        .position(|v| v.name == "pitch")
        .unwrap();
    let mut worst = 0.0f64;
    for (k, q) in path.iter().enumerate() {
        let mut state = q.state.values.clone();
        state[pitch] += 1e-4 * noise();
        a.estimate(&mut state, &readings[k]);
        for i in 0..contacts.len() {
            worst = worst.max(state[a.contact_angle_variable(i).unwrap()].abs());
        }
    }
    assert!(
        worst < 0.06,
        "an angle wandered to {worst} rad on flat ground"
    );
}

/// A rover that turns: the Shrimp placed every millimetre along an arc of 1 m radius on flat
/// ground, its heading the arc's. Given the heading, every sample is estimated and every angle
/// is the placed one (0) to 2e-3 rad; without it the turn reads as wheels disagreeing (the
/// inner and outer wheels roll 15 % apart) and the samples are not estimated.
#[test]
fn a_turning_rover_is_estimated_with_its_heading() {
    let p = without_rolling("shrimp");
    let model = p.model();
    let rover = Rover::new(model).unwrap();
    let ground = Terrain::parse_arg("step:at=5,height=0.03", std::path::Path::new(".")).unwrap();
    let radius = 1.0;
    let mut path: Vec<Placement> = Vec::new();
    for k in 0..=40 {
        let phi = 1e-3 * k as f64 / radius;
        let station = Station {
            x: radius * phi.sin(),
            y: radius * (1.0 - phi.cos()),
            heading: phi,
        };
        let start = path.last().map(|q| (&q.state, q.z));
        path.push(place(model, &rover, &ground, station, start).unwrap());
    }
    let blob = compiled(&p);
    let contacts = {
        let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
        contacts(&Allocator::new(&blob, &mut memory).unwrap())
    };
    let readings = readings(model, &contacts, &path, None);
    for with_heading in [true, false] {
        let mut memory = vec![0.0; required_f64s(&blob).unwrap()];
        let mut a = Allocator::new(&blob, &mut memory).unwrap();
        let mut estimated = 0;
        for (k, q) in path.iter().enumerate() {
            let mut state = q.state.values.clone();
            let r = if with_heading {
                a.estimate_heading(&mut state, &readings[k], q.station.heading)
            } else {
                a.estimate(&mut state, &readings[k])
            };
            if k == 0 || r.status != Estimate::Estimated {
                continue;
            }
            estimated += 1;
            if with_heading {
                for i in 0..contacts.len() {
                    let angle = state[a.contact_angle_variable(i).unwrap()];
                    assert!(angle.abs() < 2e-3, "sample {k}: {} at {angle}", contacts[i]);
                }
            }
        }
        if with_heading {
            assert_eq!(estimated, path.len() - 1);
        } else {
            assert!(
                estimated < (path.len() - 1) / 2,
                "{estimated} estimated without the heading"
            );
        }
    }
}
