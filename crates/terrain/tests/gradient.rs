//! The gap's gradient against central finite differences, over random wheels (tilted and
//! yawed) on every kind of terrain, away from the kinks of the gap.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use proptest::prelude::*;
use quasistatic_terrain::{Terrain, Wheel};

/// The terrains, with the range of x where their features are (built once).
fn terrains() -> &'static [(Terrain, (f64, f64))] {
    static TERRAINS: std::sync::OnceLock<Vec<(Terrain, (f64, f64))>> = std::sync::OnceLock::new();
    TERRAINS.get_or_init(build)
}

fn build() -> Vec<(Terrain, (f64, f64))> {
    let here = Path::new(".");
    let models = Path::new("../../models/terrain");
    let arg = |a: &str| Terrain::parse_arg(a, here).unwrap();
    let file = |f: &str| Terrain::load_file(models.join(f)).unwrap();
    vec![
        (arg("flat:height=0.05"), (0.0, 1.0)),
        (arg("step:at=0.5,height=0.1"), (0.3, 0.7)),
        (arg("step:at=0.5,height=-0.1"), (0.3, 0.7)),
        (arg("ramp:at=0.5,length=0.6,rise=0.3"), (0.3, 1.3)),
        (arg("stairs:at=0.6,rise=0.12,run=0.3,count=3"), (0.4, 1.6)),
        (arg("sine:at=0.5,length=0.4,amplitude=0.06"), (0.3, 1.1)),
        (
            arg("sine:at=0.5,length=0.4,amplitude=0.06,y_min=-0.1,y_max=2"),
            (0.3, 1.1),
        ),
        (file("one_side_step.ron"), (0.3, 0.7)),
        (file("profile.ron"), (0.5, 3.0)),
        (file("mound.ron"), (1.0, 3.0)),
    ]
}

/// The axle of a wheel yawed about z and tilted about its rolling direction.
fn axle(yaw: f64, tilt: f64) -> [f64; 3] {
    let (sy, cy) = yaw.sin_cos();
    let (st, ct) = tilt.sin_cos();
    [-sy * ct, cy * ct, st]
}

/// Central differences of the gap with step h, or none if a contact fails.
fn finite_difference(t: &Terrain, w: &Wheel, h: f64) -> Option<[f64; 3]> {
    let mut g = [0.0; 3];
    for k in 0..3 {
        let (mut plus, mut minus) = (*w, *w);
        plus.centre[k] += h;
        minus.centre[k] -= h;
        g[k] = (t.contact(&plus).ok()?.gap - t.contact(&minus).ok()?.gap) / (2.0 * h);
    }
    Some(g)
}

proptest! {
    // A fixed seed unless PROPTEST_RNG_SEED is set: CI runs the same cases every time.
    #![proptest_config(ProptestConfig {
        cases: 1000,
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
            proptest::test_runner::RngSeed::Fixed(0x5eed_2026)
        } else {
            ProptestConfig::default().rng_seed
        },
        ..ProptestConfig::default()
    })]

    #[test]
    fn gradient_matches_finite_differences(
        which in 0usize..10,
        s in 0.0f64..1.0,
        y in -0.3f64..0.3,
        lift in 0.7f64..1.3,
        yaw in -0.3f64..0.3,
        tilt in -0.25f64..0.25,
        r in 0.08f64..0.2,
    ) {
        let terrains = terrains();
        let (terrain, (x0, x1)) = &terrains[which];
        let x = x0 + s * (x1 - x0);
        let z = terrain.height(x, y).unwrap() + lift * r;
        let wheel = Wheel::new([x, y, z], axle(yaw, tilt), r);
        let contact = terrain.contact(&wheel);
        prop_assume!(contact.is_ok());
        let contact = contact.unwrap();
        let fine = finite_difference(terrain, &wheel, 1e-6);
        let coarse = finite_difference(terrain, &wheel, 1e-5);
        prop_assume!(fine.is_some() && coarse.is_some());
        let (fine, coarse) = (fine.unwrap(), coarse.unwrap());
        // A kink of the gap (two contacts equally near, the side of a lateral range) within
        // the coarse step shows as disagreeing differences: skip those.
        prop_assume!((0..3).all(|k| (fine[k] - coarse[k]).abs() < 1e-6));
        for k in 0..3 {
            prop_assert!(
                (contact.gradient[k] - fine[k]).abs() < 1e-5,
                "{}: gradient {:?}, finite differences {:?}", terrain, contact.gradient, fine
            );
        }
    }
}
