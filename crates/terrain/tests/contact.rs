//! Wheel-terrain contact against closed-form answers: flat ground, steps low and high, ramps,
//! stairs, profiles and height maps that copy the analytic kinds, tilted and yawed wheels.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use quasistatic_terrain::{Terrain, TerrainError, Wheel, WheelContact};

/// Closed-form answers hold to this, m or rad.
const EXACT: f64 = 1e-12;

fn terrain(arg: &str) -> Terrain {
    Terrain::parse_arg(arg, Path::new(".")).unwrap()
}

/// A wheel in the x-z plane (axle along y).
fn upright(x: f64, z: f64, r: f64) -> Wheel {
    Wheel::new([x, 0.0, z], [0.0, 1.0, 0.0], r)
}

fn contact(t: &Terrain, w: Wheel) -> WheelContact {
    t.contact(&w).unwrap()
}

fn close(a: &[f64; 3], b: &[f64; 3], tolerance: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance)
}

/// The axle of a wheel yawed by `yaw` about z and tilted (cambered) by `tilt` about its
/// rolling direction.
fn axle(yaw: f64, tilt: f64) -> [f64; 3] {
    let (sy, cy) = yaw.sin_cos();
    let (st, ct) = tilt.sin_cos();
    // Start from +y, tilt about x, then yaw about z.
    let a = [0.0, ct, st];
    [cy * a[0] - sy * a[1], sy * a[0] + cy * a[1], a[2]]
}

#[test]
fn flat_ground_gap_angle_and_point() {
    let flat = Terrain::flat();
    let r = 0.15;
    let c = contact(&flat, upright(0.3, r, r));
    assert!(c.gap.abs() <= EXACT && c.angle.abs() <= EXACT);
    assert!(close(&c.point, &[0.3, 0.0, 0.0], EXACT));
    assert!(close(&c.normal, &[0.0, 0.0, 1.0], EXACT));
    assert!(close(&c.gradient, &[0.0, 0.0, 1.0], EXACT));
    assert_eq!(c.touching().len(), 1);
    let lifted = contact(&flat, upright(0.3, r + 0.02, r));
    assert!((lifted.gap - 0.02).abs() <= EXACT);
    assert!(lifted.touching().is_empty());
    let sunk = contact(&flat, upright(0.3, r - 0.01, r));
    assert!((sunk.gap + 0.01).abs() <= EXACT);
    // Centre below the ground: the distance counts negative, the normal still points up.
    let buried = contact(&flat, upright(0.3, -0.05, r));
    assert!((buried.gap - (-0.05 - r)).abs() <= EXACT);
    assert!(close(&buried.normal, &[0.0, 0.0, 1.0], EXACT));
}

#[test]
fn flat_ground_under_a_tilted_wheel() {
    // A cambered wheel's plane meets level ground along a horizontal line at in-plane
    // distance z / cos(tilt) from the centre; a raised flat shifts it; yaw changes nothing.
    let tilt: f64 = 0.3;
    for arg in [
        "flat",
        "flat:height=0.05",
        "flat:height=0.05,y_min=-5,y_max=5",
    ] {
        let t = terrain(arg);
        let h = t.height(0.0, 0.0).unwrap();
        let w = Wheel::new([0.2, 0.1, 0.4], axle(0.2, tilt), 0.1);
        let c = contact(&t, w);
        assert!(
            (c.gap - ((0.4 - h) / tilt.cos() - 0.1)).abs() <= EXACT,
            "{arg}"
        );
        assert!(
            close(&c.gradient, &[0.0, 0.0, 1.0 / tilt.cos()], 1e-12),
            "{arg}"
        );
        assert!(
            c.angle.abs() <= EXACT && (c.point[2] - h).abs() <= EXACT,
            "{arg}"
        );
    }
}

#[test]
fn low_step_edge_contact() {
    let (xe, h, r): (f64, f64, f64) = (0.5, 0.1, 0.2);
    let t = terrain("step:at=0.5,height=0.1");
    // Centres ahead of the foot position: the wheel rests on the edge alone.
    let foot = (r * r - (r - h) * (r - h)).sqrt();
    for d in [0.3 * foot, 0.6 * foot, 0.95 * foot] {
        let xc = xe - d;
        let zc = h + (r * r - d * d).sqrt();
        let c = contact(&t, upright(xc, zc, r));
        assert!(c.gap.abs() <= EXACT, "gap {}", c.gap);
        assert!(close(&c.point, &[xe, 0.0, h], EXACT));
        assert!((c.angle - (d / r).asin()).abs() <= EXACT);
        assert!(c.angle > 0.0);
        let n = [(xc - xe) / r, 0.0, (zc - h) / r];
        assert!(close(&c.normal, &n, EXACT) && close(&c.gradient, &n, EXACT));
        assert_eq!(c.touching().len(), 1);
        // Raising the wheel opens the gap by the distance to the edge.
        let up = contact(&t, upright(xc, zc + 0.01, r));
        let expected = (d * d + (zc + 0.01 - h).powi(2)).sqrt() - r;
        assert!((up.gap - expected).abs() <= EXACT);
    }
}

#[test]
fn wheel_at_the_foot_of_a_low_step_touches_twice() {
    let (xe, h, r): (f64, f64, f64) = (0.5, 0.1, 0.2);
    let t = terrain("step:at=0.5,height=0.1");
    let d = (r * r - (r - h) * (r - h)).sqrt();
    let c = contact(&t, upright(xe - d, r, r));
    assert!(c.gap.abs() <= EXACT);
    let touching = c.touching();
    assert_eq!(touching.len(), 2, "{touching:?}");
    assert!(
        close(&touching[0].point, &[xe - d, 0.0, 0.0], EXACT) && touching[0].angle.abs() <= EXACT
    );
    assert!(close(&touching[1].point, &[xe, 0.0, h], EXACT));
    assert!((touching[1].angle - (d / r).asin()).abs() <= EXACT);
    // A little further back the edge is clear: one point.
    let back = contact(&t, upright(xe - d - 1e-4, r, r));
    assert_eq!(back.touching().len(), 1);
}

#[test]
fn wheel_against_a_high_step_touches_the_ground_and_the_face() {
    let (xe, r) = (0.5, 0.1);
    for h in [0.1, 0.15, 0.3] {
        let t = terrain(&format!("step:at={xe},height={h}"));
        let c = contact(&t, upright(xe - r, r, r));
        assert!(c.gap.abs() <= EXACT, "h = {h}: gap {}", c.gap);
        let touching = c.touching();
        assert_eq!(touching.len(), 2, "h = {h}: {touching:?}");
        assert!(close(&touching[1].point, &[xe, 0.0, r], EXACT));
        assert!((touching[1].angle - std::f64::consts::FRAC_PI_2).abs() <= EXACT);
        // Pushed into the face by 1 mm, the gap is minus the depth, measured to the face.
        let pushed = contact(&t, upright(xe - r + 1e-3, r, r));
        assert!(
            (pushed.gap + 1e-3).abs() <= EXACT,
            "h = {h}: {}",
            pushed.gap
        );
        assert!(close(&pushed.normal, &[-1.0, 0.0, 0.0], EXACT));
    }
}

#[test]
fn drop_is_a_step_seen_backwards() {
    // A wheel rolling towards -x over a drop sees a step up ahead.
    let up = terrain("step:at=0.5,height=0.1");
    let down = terrain("step:at=0.5,height=-0.1");
    let w = Wheel {
        forward: [-1.0, 0.0, 0.0],
        ..upright(0.5 + 0.07, 0.18, 0.2)
    };
    let mirrored = upright(0.5 - 0.07, 0.28, 0.2);
    let (a, b) = (contact(&down, w), contact(&up, mirrored));
    assert!((a.gap - b.gap).abs() <= EXACT && (a.angle - b.angle).abs() <= EXACT);
    assert!(a.angle > 0.0);
}

#[test]
fn ramp_contact_angle_and_gradient_are_the_slope() {
    let alpha: f64 = 20f64.to_radians();
    let t = terrain(&format!("ramp:at=0.5,length=1,rise={}", alpha.tan()));
    let r = 0.1;
    let n = [-alpha.sin(), 0.0, alpha.cos()];
    for x in [0.7, 1.0, 1.3] {
        let ground = [x, 0.0, (x - 0.5) * alpha.tan()];
        let centre: [f64; 3] = std::array::from_fn(|k| ground[k] + r * n[k]);
        let c = contact(&t, Wheel::new(centre, [0.0, 1.0, 0.0], r));
        assert!(c.gap.abs() <= EXACT);
        assert!((c.angle - alpha).abs() <= EXACT);
        assert!(close(&c.point, &ground, EXACT));
        assert!(close(&c.gradient, &n, EXACT) && close(&c.normal, &n, EXACT));
    }
    // Descending the same ramp backwards the angle is negative (the contact is behind).
    let ground = [1.0, 0.0, 0.5 * alpha.tan()];
    let centre: [f64; 3] = std::array::from_fn(|k| ground[k] + r * n[k]);
    let w = Wheel {
        forward: [-1.0, 0.0, 0.0],
        ..Wheel::new(centre, [0.0, 1.0, 0.0], r)
    };
    assert!((contact(&t, w).angle + alpha).abs() <= EXACT);
}

#[test]
fn stairs_repeat_the_step() {
    // On tread 1, at the foot of the second face, a wheel sees the first step shifted by one
    // run and one rise.
    let stairs = terrain("stairs:at=0.6,rise=0.12,run=0.3,count=3");
    let step = terrain("step:at=0.9,height=0.12");
    for (dx, dz) in [(-0.05, 0.2), (-0.12, 0.19), (0.05, 0.25), (-0.2, 0.1)] {
        let a = contact(&stairs, upright(0.9 + dx, 0.12 + dz, 0.2));
        let b = contact(&step, upright(0.9 + dx, dz, 0.2));
        assert!(
            (a.gap - b.gap).abs() <= EXACT,
            "{dx} {dz}: {} {}",
            a.gap,
            b.gap
        );
        assert!((a.angle - b.angle).abs() <= EXACT);
        assert!((a.point[2] - 0.12 - b.point[2]).abs() <= EXACT);
        assert_eq!(a.touching().len(), b.touching().len());
    }
    // Above the top, flat.
    let top = contact(&stairs, upright(2.0, 0.36 + 0.2, 0.2));
    assert!(top.gap.abs() <= EXACT);
}

#[test]
fn wheel_bridging_two_nosings_touches_both() {
    // Steps of 0.1 m rise and run under a wheel of radius 0.2 m: resting on the nosings of
    // steps 2 and 3, at (0.7, 0.2) and (0.8, 0.3), it clears the treads between them.
    let t = terrain("stairs:at=0.6,rise=0.1,run=0.1,count=5");
    let (p, q) = ([0.7, 0.2], [0.8, 0.3]);
    let r: f64 = 0.2;
    let half = 0.5 * 0.02f64.sqrt();
    let offset = (r * r - half * half).sqrt();
    let n = [-0.5f64.sqrt(), 0.5f64.sqrt()];
    let centre = [0.75 + offset * n[0], 0.25 + offset * n[1]];
    let c = contact(&t, upright(centre[0], centre[1], r));
    assert!(c.gap.abs() <= EXACT, "{}", c.gap);
    let touching = c.touching();
    assert_eq!(touching.len(), 2, "{touching:?}");
    assert!(close(&touching[0].point, &[p[0], 0.0, p[1]], EXACT));
    assert!(close(&touching[1].point, &[q[0], 0.0, q[1]], EXACT));
    assert!(touching[0].angle > 0.0 && touching[1].angle > touching[0].angle);
}

#[test]
fn profile_equal_to_a_step_gives_the_step() {
    let step = terrain("step:at=0.5,height=0.08");
    let profile = Terrain::load_str(
        "Terrain(kind: Profile(points: [(-5, 0), (0.5, 0), (0.5, 0.08), (5, 0.08)]))",
        "p.ron",
        Path::new("."),
    )
    .unwrap();
    let mut seed = 7u64;
    for _ in 0..200 {
        let x = 0.2 + 0.6 * unit(&mut seed);
        let z = 0.05 + 0.2 * unit(&mut seed);
        let w = Wheel::new(
            [x, 0.3, z],
            axle(0.4 * unit(&mut seed) - 0.2, 0.3 * unit(&mut seed)),
            0.12,
        );
        let (a, b) = (contact(&step, w), contact(&profile, w));
        assert!((a.gap - b.gap).abs() <= EXACT && close(&a.point, &b.point, EXACT));
        assert!(close(&a.gradient, &b.gradient, 1e-10));
    }
}

#[test]
fn tilted_wheel_on_a_step_touches_the_edge_line() {
    // A cambered, yawed wheel resting on the edge: the contact point lies on the edge line
    // (x = 0.5, z = 0.1) at distance r from the centre, in the wheel plane.
    let t = terrain("step:at=0.5,height=0.1");
    let a = axle(0.25, 0.2);
    let r = 0.2;
    let mut w = Wheel::new([0.44, 0.0, 0.3], a, r);
    // Lower the wheel until it touches: the gap is linear in z along the gradient.
    for _ in 0..20 {
        let c = contact(&t, w);
        w.centre[2] -= c.gap / c.gradient[2];
    }
    let c = contact(&t, w);
    assert!(c.gap.abs() <= EXACT);
    assert!((c.point[0] - 0.5).abs() <= EXACT && (c.point[2] - 0.1).abs() <= EXACT);
    let rel: [f64; 3] = std::array::from_fn(|k| c.point[k] - w.centre[k]);
    let dot = rel[0] * a[0] + rel[1] * a[1] + rel[2] * a[2];
    assert!(dot.abs() <= EXACT);
    assert!(
        c.gradient[1].abs() <= EXACT,
        "no y component on an extruded terrain"
    );
}

#[test]
fn one_side_step_lies_under_one_side_only() {
    let t = Terrain::load_file("../../models/terrain/one_side_step.ron").unwrap();
    let (r, d) = (0.2, 0.05);
    let left = contact(
        &t,
        Wheel::new(
            [0.5 - d, 0.5, 0.1 + (r * r - d * d).sqrt()],
            [0.0, 1.0, 0.0],
            r,
        ),
    );
    assert!(left.gap.abs() <= EXACT && (left.point[0] - 0.5).abs() <= EXACT);
    let right = contact(&t, Wheel::new([0.5 - d, -0.5, r], [0.0, 1.0, 0.0], r));
    assert!(right.gap.abs() <= EXACT && right.angle.abs() <= EXACT);
    // A wheel yawed so that its plane crosses the step's side edge (y = 0.075) under it still
    // finds the z = 0 ground on the right and the step on the left, never the step's missing
    // part.
    let yawed = contact(&t, Wheel::new([0.6, 0.075, r + 0.1], axle(0.6, 0.0), r));
    assert!(yawed.gap.abs() <= 1e-9, "{}", yawed.gap);
}

#[test]
fn height_map_of_a_ramp_gives_the_ramp() {
    // Nodes every 0.05 m put the ramp's kinks on grid lines, so the bilinear surface is the
    // ramp exactly; the sampled search must then agree with the exact one.
    let alpha: f64 = 15f64.to_radians();
    let rise = alpha.tan();
    let ramp = terrain(&format!("ramp:at=0.5,length=1,rise={rise}"));
    let (nx, ny) = (61, 9);
    let rows: Vec<String> = (0..ny)
        .map(|_| {
            let row: Vec<String> = (0..nx)
                .map(|i| {
                    let x = i as f64 * 0.05;
                    format!("{}", ((x - 0.5).clamp(0.0, 1.0)) * rise)
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let text = format!(
        "Terrain(kind: HeightMap(heights: [{}], spacing: [0.05, 0.1], origin: [0, -0.4]))",
        rows.join(", ")
    );
    let map = Terrain::load_str(&text, "map.ron", Path::new(".")).unwrap();
    let mut seed = 11u64;
    for k in 0..200 {
        let x = 0.3 + 1.4 * unit(&mut seed);
        let z = (x - 0.5).clamp(0.0, 1.0) * rise + 0.08 + 0.1 * unit(&mut seed);
        let tilt = if k % 2 == 0 {
            0.0
        } else {
            0.2 * unit(&mut seed)
        };
        let w = Wheel::new([x, 0.1, z], axle(0.3 * unit(&mut seed) - 0.15, tilt), 0.1);
        let (a, b) = (contact(&ramp, w), contact(&map, w));
        assert!((a.gap - b.gap).abs() <= 1e-10, "{k}: {} {}", a.gap, b.gap);
        assert!(
            close(&a.point, &b.point, 1e-6),
            "{k}: {:?} {:?}",
            a.point,
            b.point
        );
        assert!(
            close(&a.gradient, &b.gradient, 1e-5),
            "{k}: {:?} {:?}",
            a.gradient,
            b.gradient
        );
    }
}

#[test]
fn sine_bump_contact_is_tangent() {
    // At the contact the normal is the bump's normal there, and the gap vanishes for a centre
    // placed at r along that normal.
    let t = terrain("sine:at=0.5,length=0.4,amplitude=0.06");
    let r = 0.1;
    for x in [0.55, 0.62, 0.7, 0.78, 0.85] {
        let s = (x - 0.5) / 0.4 * std::f64::consts::TAU;
        let z = 0.03 * (1.0 - s.cos());
        let slope = 0.03 * s.sin() * std::f64::consts::TAU / 0.4;
        let norm = slope.hypot(1.0);
        let n = [-slope / norm, 0.0, 1.0 / norm];
        let centre = [x + r * n[0], 0.0, z + r * n[2]];
        let c = contact(&t, Wheel::new(centre, [0.0, 1.0, 0.0], r));
        // The bump's curvature radius (>= 0.135 m) exceeds r, so this is the nearest point.
        assert!(c.gap.abs() <= 1e-10, "x = {x}: {}", c.gap);
        assert!(
            close(&c.point, &[x, 0.0, z], 1e-7),
            "x = {x}: {:?}",
            c.point
        );
        assert!(close(&c.gradient, &n, 1e-7));
    }
}

#[test]
fn gap_is_continuous_where_the_wheel_touches_or_sinks() {
    // Swept along x (in its plane: not yawed) at a height where it touches or sinks into each
    // terrain, a wheel's gap changes by at most the distance moved (a signed distance in a
    // fixed plane is 1-Lipschitz): no jumps at faces, kinks or between samples.
    let models = Path::new("../../models/terrain");
    let terrains = [
        terrain("step:at=0.5,height=0.1"),
        terrain("stairs:at=0.6,rise=0.12,run=0.3,count=3"),
        terrain("ramp:at=0.5,length=1,rise=0.36"),
        terrain("sine:at=0.5,length=0.4,amplitude=0.06"),
        Terrain::load_file(models.join("profile.ron")).unwrap(),
        Terrain::load_file(models.join("mound.ron")).unwrap(),
    ];
    let (r, h) = (0.1, 1e-3);
    for t in &terrains {
        for tilt in [0.0, 0.15] {
            let mut previous: Option<f64> = None;
            for k in 0..2000 {
                let x = 0.3 + k as f64 * h;
                let z = t.height(x, 0.1).unwrap() + r - 0.005;
                let c = contact(t, Wheel::new([x, 0.1, z], axle(0.0, tilt), r));
                // The height moved too: allow for its change, at most the terrain's slope.
                if let Some(g) = previous {
                    let dz = (z - (t.height(x - h, 0.1).unwrap() + r - 0.005)).abs();
                    assert!(
                        (c.gap - g).abs() <= (h + dz) * (1.0 + 1e-9),
                        "{t}: jump at x = {x}: {g} -> {}",
                        c.gap
                    );
                }
                previous = Some(c.gap);
            }
        }
    }
}

#[test]
fn off_terrain_and_bad_wheels_are_errors() {
    let profile = Terrain::load_file("../../models/terrain/profile.ron").unwrap();
    let e = profile.contact(&upright(3.95, 0.1, 0.1)).unwrap_err();
    assert!(matches!(e, TerrainError::OffTerrain { .. }), "{e}");
    assert!(e.to_string().contains("x in [0, 4] m"), "{e}");
    assert!(profile.contact(&upright(3.9, 0.1, 0.1)).is_ok());
    let mound = Terrain::load_file("../../models/terrain/mound.ron").unwrap();
    let e = mound
        .contact(&Wheel::new([2.0, 1.2, 0.2], [0.0, 1.0, 0.0], 0.1))
        .unwrap_err();
    assert!(e.to_string().contains("y in [-1, 1] m"), "{e}");
    let flat = Terrain::flat();
    let vertical = flat.contact(&Wheel::new([0.0, 0.0, 0.1], [0.0, 0.0, 1.0], 0.1));
    assert!(vertical.unwrap_err().to_string().contains("vertical"));
    let nan = flat.contact(&Wheel::new([f64::NAN, 0.0, 0.1], [0.0, 1.0, 0.0], 0.1));
    assert!(nan.unwrap_err().to_string().contains("not finite"));
    assert!(
        flat.contact(&Wheel::new([0.0; 3], [0.0, 1.0, 0.0], 0.0))
            .is_err()
    );
    assert!(flat.contact(&Wheel::new([0.0; 3], [0.0; 3], 0.1)).is_err());
    // A wheel rolling along y over a step: refused rather than answered wrongly.
    let step = terrain("step:at=0.5,height=0.1");
    assert!(
        step.contact(&Wheel::new([0.5, 0.0, 0.2], [1.0, 0.0, 0.0], 0.1))
            .is_err()
    );
}

/// A uniform number in [0, 1) from a 64-bit linear congruential generator.
fn unit(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// Whether two contacts agree to `tolerance` (points, angles, gaps and touching points).
fn same_contact(a: &WheelContact, b: &WheelContact, tolerance: f64) -> bool {
    let touching = a.touching().len() == b.touching().len()
        && a.touching().iter().zip(b.touching()).all(|(p, q)| {
            close(&p.point, &q.point, tolerance) && (p.angle - q.angle).abs() <= tolerance
        });
    (a.gap - b.gap).abs() <= tolerance
        && close(&a.point, &b.point, tolerance)
        && close(&a.normal, &b.normal, tolerance)
        && close(&a.gradient, &b.gradient, tolerance)
        && (a.angle - b.angle).abs() <= tolerance
        && touching
}

/// A flight of 10,000 stairs gives, over its first steps, the contacts of a flight of ten
/// (whose walk visits every segment under the wheel): the large terrain's query visits only
/// the segments near the wheel, and misses none of them. Upright, yawed and tilted wheels,
/// resting on a tread, in a corner and against a nosing, and above the stairs.
#[test]
fn large_stairs_give_the_contacts_of_small_ones() {
    let small = terrain("stairs:at=0.5,rise=0.1,run=0.3,count=10");
    let large = terrain("stairs:at=0.5,rise=0.1,run=0.3,count=10000");
    let r = 0.15;
    let mut compared = 0;
    for i in 0..400 {
        let x = 0.2 + 2.0 * f64::from(i) / 400.0;
        let ground = small.height(x, 0.0).unwrap();
        for lift in [0.0, 0.01, 0.3] {
            for (yaw, tilt) in [(0.0, 0.0), (0.3, 0.0), (0.2, 0.15)] {
                let mut wheel = Wheel::new([x, 0.0, ground + r + lift], axle(yaw, tilt), r);
                wheel.forward = [yaw.cos(), yaw.sin(), 0.0];
                let (a, b) = (contact(&small, wheel), contact(&large, wheel));
                // Upright or yawed, the two walks are the same to the last bit; tilted, the
                // window reaches over the whole height of the flight, whose ends differ.
                let tolerance = if tilt == 0.0 { 0.0 } else { EXACT };
                assert!(
                    same_contact(&a, &b, tolerance),
                    "x = {x}, lift {lift}, yaw {yaw}, tilt {tilt}: {a:?} against {b:?}"
                );
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 3600);
}

/// Stairs of 10,000 steps with a run of 1e-12 m are a wall 1,000 m high: their vertices,
/// closer than the touching tolerance, are merged into faces, and the contacts are a step's.
#[test]
fn stairs_with_a_degenerate_run_are_a_step() {
    let stairs = terrain("stairs:at=0.5,rise=0.1,run=1e-12,count=10000");
    let step = terrain("step:at=0.5,height=1000");
    let r = 0.1;
    for (x, z) in [
        (0.3, r),
        (0.5 - r, r),
        (0.5 - r, 0.5),
        (0.45, r),
        (0.6, 1000.0 + r),
    ] {
        let wheel = upright(x, z, r);
        let (a, b) = (contact(&stairs, wheel), contact(&step, wheel));
        assert!(
            same_contact(&a, &b, 1e-8),
            "({x}, {z}): {a:?} against {b:?}"
        );
    }
}
