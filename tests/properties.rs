//! Guards the structural identities of the model, mobility and statics stages on generated
//! mechanisms (planar and spatial chains and trees built with `ModelBuilder`): Grübler's count
//! equals the rank mobility minus the hyperstatism, every part gives 6 (3) equations, and the
//! internal forces recovered from any point of a consistent solution space balance every part.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use proptest::prelude::*;
use quasistatic::mobility::{MobilitySettings, analyse};
use quasistatic::model::schema::{Axis, DofSpec, ExprSrc};
use quasistatic::model::{Dof, Model, ModelBuilder, ModelError, Space};
use quasistatic::statics::{Equations, ReductionPlan};

/// A joint between a structural part and its parent.
#[derive(Debug, Clone)]
struct JointGen {
    /// Index into the joint kinds of the space.
    kind: usize,
    /// First and second axis (0..3).
    axes: (usize, usize),
    /// Free axes of a `Dofs` joint, as bits over `Tx Ty Tz Rx Ry Rz` (planar: `Tx Tz Ry`).
    bits: u8,
    /// Origin in the nominal frame.
    origin: [f64; 3],
    /// A joint coordinate (on joints with a unique free axis), when `Some`.
    angle: Option<f64>,
    /// A rotated joint frame (spatial only): its x and y axes.
    frame: Option<([f64; 3], [f64; 3])>,
}

/// A part: its mass (0 for a massless link) and centre of mass.
#[derive(Debug, Clone)]
struct PartGen {
    mass: f64,
    com: [f64; 3],
}

/// A driven wheel: its carrier (a fraction picking a structural part), centre, radius,
/// contact angle and whether the contact carries a lateral force (spatial only).
#[derive(Debug, Clone)]
struct WheelGen {
    carrier: f64,
    center: [f64; 3],
    radius: f64,
    angle: f64,
    lateral: bool,
}

#[derive(Debug, Clone)]
struct MechGen {
    spatial: bool,
    /// A chain (each part hangs from the previous) or a tree (from a random earlier part).
    chain: bool,
    /// For structural part `i + 1`, a fraction picking its parent among parts `0..=i`.
    parents: Vec<f64>,
    joints: Vec<JointGen>,
    parts: Vec<PartGen>,
    wheels: Vec<WheelGen>,
    pitch: f64,
    roll: f64,
    /// Coordinates of the random point of the solution space.
    z: Vec<f64>,
}

fn vec3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

fn joint_gen() -> impl Strategy<Value = JointGen> {
    (
        0usize..16,
        (0usize..3, 0usize..3),
        any::<u8>(),
        vec3(1.0),
        prop::option::weighted(0.4, -0.5f64..0.5),
        prop::option::weighted(0.3, (vec3(1.0), vec3(1.0))),
    )
        .prop_map(|(kind, axes, bits, origin, angle, frame)| JointGen {
            kind,
            axes,
            bits,
            origin,
            angle,
            frame,
        })
}

fn part_gen() -> impl Strategy<Value = PartGen> {
    (prop_oneof![Just(0.0), 0.1f64..5.0], vec3(1.0)).prop_map(|(mass, com)| PartGen { mass, com })
}

fn wheel_gen() -> impl Strategy<Value = WheelGen> {
    (
        0.0f64..1.0,
        vec3(1.0),
        0.05f64..0.3,
        -0.5f64..0.5,
        any::<bool>(),
    )
        .prop_map(|(carrier, center, radius, angle, lateral)| WheelGen {
            carrier,
            center,
            radius,
            angle,
            lateral,
        })
}

/// 2 to 8 parts in all, of which 1 to 4 are wheels (at least the body is structural).
fn mechanism() -> impl Strategy<Value = MechGen> {
    (any::<bool>(), any::<bool>(), 2usize..=8)
        .prop_flat_map(|(spatial, chain, n)| {
            let k = 1usize..=(n - 1).min(4);
            (Just(spatial), Just(chain), Just(n), k)
        })
        .prop_flat_map(|(spatial, chain, n, k)| {
            let s = n - k;
            (
                Just(spatial),
                Just(chain),
                prop::collection::vec(0.0f64..1.0, s - 1),
                prop::collection::vec(joint_gen(), s - 1),
                prop::collection::vec(part_gen(), s),
                prop::collection::vec(wheel_gen(), k),
                -0.3f64..0.3,
                -0.3f64..0.3,
                prop::collection::vec(-1.0f64..1.0, 24),
            )
        })
        .prop_map(
            |(spatial, chain, parents, joints, parts, wheels, pitch, roll, z)| MechGen {
                spatial,
                chain,
                parents,
                joints,
                parts,
                wheels,
                pitch,
                roll,
                z,
            },
        )
}

fn axis(i: usize) -> Axis {
    [Axis::X, Axis::Y, Axis::Z][i % 3]
}

/// The free axes a generated joint gives, in the model's space.
fn dof_spec(j: &JointGen, spatial: bool) -> DofSpec {
    let (a, b) = (axis(j.axes.0), axis(j.axes.1));
    let b = if b == a { axis(j.axes.0 + 1) } else { b };
    if spatial {
        let subset: Vec<Dof> = Dof::ALL
            .iter()
            .enumerate()
            .filter(|(i, _)| j.bits & (1 << i) != 0)
            .map(|(_, d)| *d)
            .collect();
        match j.kind % 8 {
            0 | 1 => DofSpec::Revolute(a),
            2 => DofSpec::Spherical,
            3 => DofSpec::Universal(a, b),
            4 => DofSpec::Cylindrical(a),
            5 => DofSpec::Fixed,
            6 => DofSpec::Dofs(subset),
            _ => DofSpec::SphericalSlider(a),
        }
    } else {
        let subset: Vec<Dof> = Dof::PLANAR
            .iter()
            .enumerate()
            .filter(|(i, _)| j.bits & (1 << i) != 0)
            .map(|(_, d)| *d)
            .collect();
        match j.kind % 5 {
            0 | 1 => DofSpec::Revolute(Axis::Y),
            2 => DofSpec::Prismatic(if j.axes.0.is_multiple_of(2) {
                Axis::X
            } else {
                Axis::Z
            }),
            3 => DofSpec::Fixed,
            _ => DofSpec::Dofs(subset),
        }
    }
}

fn point(v: [f64; 3], spatial: bool) -> Vec<ExprSrc> {
    if spatial {
        v.iter().map(|&x| x.into()).collect()
    } else {
        vec![v[0].into(), v[2].into()]
    }
}

/// Builds the generated mechanism: structural parts `body`, `link_1`, ..., then the wheels,
/// each on a motorised axle `axle_i` (a pin about y) with a contact `contact_i`.
fn build(g: &MechGen) -> Result<Model, ModelError> {
    let space = if g.spatial {
        Space::Spatial
    } else {
        Space::Planar
    };
    let mut b = ModelBuilder::new("generated", space).state("pitch", g.pitch);
    b = b.attitude([0.0, -1.0, 0.0], "pitch");
    if g.spatial {
        b = b.state("roll", g.roll).attitude([1.0, 0.0, 0.0], "roll");
    }
    let names: Vec<String> = (0..g.parts.len())
        .map(|i| {
            if i == 0 {
                "body".into()
            } else {
                format!("link_{i}")
            }
        })
        .collect();
    for (name, p) in names.iter().zip(&g.parts) {
        b = b.part(name, p.mass, &point(p.com, g.spatial));
    }
    for (i, (j, f)) in g.joints.iter().zip(&g.parents).enumerate() {
        let child = i + 1;
        let parent = if g.chain {
            i
        } else {
            ((f * child as f64) as usize).min(i)
        };
        let name = format!("joint_{child}");
        let dofs = dof_spec(j, g.spatial);
        let unique = matches!(dofs, DofSpec::Revolute(_) | DofSpec::Prismatic(_));
        b = b.joint(
            &name,
            &names[parent],
            &names[child],
            &point(j.origin, g.spatial),
            dofs,
        );
        if let (true, Some((x, y))) = (g.spatial, j.frame) {
            b = b.frame(&name, x, y);
        }
        if let (true, Some(q)) = (unique, j.angle) {
            let var = format!("q_{child}");
            b = b.state(&var, q).angle(&name, var.as_str());
        }
    }
    for (k, w) in g.wheels.iter().enumerate() {
        let wheel = format!("wheel_{k}");
        let carrier = ((w.carrier * g.parts.len() as f64) as usize).min(g.parts.len() - 1);
        let axle = format!("axle_{k}");
        let delta = format!("delta_{k}");
        b = b
            .part(&wheel, 0.5, &point(w.center, g.spatial))
            .joint(
                &axle,
                &names[carrier],
                &wheel,
                &point(w.center, g.spatial),
                DofSpec::Revolute(Axis::Y),
            )
            .motor(&axle, 2.0)
            .state(&delta, w.angle)
            .contact(
                &format!("contact_{k}"),
                &wheel,
                w.radius,
                delta.as_str(),
                g.spatial && w.lateral,
            );
    }
    b.build()
}

/// A legitimate rejection: a model error with a message, never a panic.
fn legitimate(e: &ModelError) -> bool {
    !e.to_string().is_empty() && matches!(e, ModelError::Invalid { .. } | ModelError::State { .. })
}

proptest! {
    #![proptest_config(common::proptest_config(48))]

    #[test]
    fn grubler_equations_and_recovered_forces_on_generated_mechanisms(g in mechanism()) {
        let model = match build(&g) {
            Ok(m) => m,
            Err(e) => {
                prop_assert!(legitimate(&e), "unexpected error kind: {e:?}");
                return Err(TestCaseError::reject(format!("rejected by validation: {e}")));
            }
        };
        let n = model.parts().len();
        prop_assert_eq!(n, g.parts.len() + g.wheels.len());
        let state = model.default_state();
        let report = match analyse(&model, &state, &MobilitySettings::default()) {
            Ok(r) => r,
            Err(quasistatic::mobility::MobilityError::Model(e)) => {
                prop_assert!(legitimate(&e), "unexpected error kind: {e:?}");
                return Err(TestCaseError::reject(format!("degenerate state: {e}")));
            }
            Err(e) => return Err(TestCaseError::fail(format!("mobility failed: {e}"))),
        };
        // Grübler's count is the rank mobility minus the hyperstatism (exact integers).
        prop_assert_eq!(
            report.grubler.mobility,
            report.rank.mobility as i64 - report.rank.hyperstatism as i64,
            "{} / {:?}", report.grubler.formula, report.findings
        );
        prop_assert_eq!(report.grubler.parts, n);

        let plan = ReductionPlan::new(&model);
        let per_part = if g.spatial { 6 } else { 3 };
        prop_assert_eq!(plan.equations().equations().len(), per_part * n);
        prop_assert_eq!(report.equations, per_part * n);
        prop_assert_eq!(
            plan.equations().interest(),
            report.unknowns.external + report.unknowns.actuators
        );
        prop_assert_eq!(plan.equations().internal(), report.unknowns.internal);

        let reduced = match plan.reduce(&model, &state) {
            Ok(r) => r,
            Err(quasistatic::statics::StaticsError::Model(e)) => {
                prop_assert!(legitimate(&e), "unexpected error kind: {e:?}");
                return Err(TestCaseError::reject(format!("degenerate state: {e}")));
            }
            Err(e) => return Err(TestCaseError::fail(format!("reduce failed: {e}"))),
        };
        prop_assert_eq!(reduced.cols(), plan.interest());
        let space = reduced
            .solution_space(&plan.equations().unknowns()[..plan.interest()])
            .map_err(|e| TestCaseError::fail(format!("solution space: {e}")))?;
        prop_assert_eq!(space.dimension, reduced.cols() - space.rank);
        prop_assert_eq!(space.basis.len(), space.dimension);
        if space.consistent {
            let spread = space.particular.iter().map(|x| x * x).sum::<f64>().sqrt().max(1.0);
            let z: Vec<f64> = (0..space.dimension).map(|k| spread * g.z[k % g.z.len()]).collect();
            let u = space.point(&z);
            let x = plan
                .recover(&reduced, &u)
                .map_err(|e| TestCaseError::fail(format!("recover: {e}")))?;
            prop_assert_eq!(x.len(), plan.equations().unknowns().len());
            let eqs = plan.equations();
            for (k, (r, s)) in plan.residuals(&reduced, &x).unwrap().iter().enumerate() {
                prop_assert!(
                    r.abs() <= 1e-8 * s.max(1.0),
                    "equation {}: residual {:e}, scale {:e} (tolerance 1e-8 relative)",
                    eqs.equation_name(&eqs.equations()[k]), r, s
                );
            }
            // The printed views of the equations hold for the same forces.
            let display = eqs.display();
            let values = eqs.symbol_values(&model, &state.values);
            for (sum, scale) in common::printed_residuals(&display, &values, &x) {
                prop_assert!(sum.abs() <= 1e-8 * scale.max(1.0), "printed row residual {:e}", sum);
            }
        }
        // Simplification changes no number of the reduced system.
        let plain = ReductionPlan::with_equations(&model, Equations::unsimplified(&model));
        let other = plain
            .reduce(&model, &state)
            .map_err(|e| TestCaseError::fail(format!("unsimplified reduce: {e}")))?;
        prop_assert_eq!((other.rows(), other.cols()), (reduced.rows(), reduced.cols()));
        let (a, b) = (common::dense_system(&reduced), common::dense_system(&other));
        let scale = b.iter().fold(1.0f64, |s, v| s.max(v.abs()));
        for (x, y) in a.iter().zip(&b) {
            prop_assert!((x - y).abs() <= 1e-10 * scale, "simplified {} vs {}", x, y);
        }
    }
}
