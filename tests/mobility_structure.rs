//! The structured rank analysis (`mobility::analyse`) against the dense SVD
//! (`mobility::analyse_dense`): the same report, finding for finding, on every shipped model at
//! its default, named and random states, on small generated rovers, on overconstrained loops
//! where Grübler is wrong, and on random mechanisms with closed loops.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use proptest::prelude::*;
use quasistatic::families::{bogie_train, wheeled_chain};
use quasistatic::mobility::relax::random_states;
use quasistatic::mobility::{MobilitySettings, analyse, analyse_dense};
use quasistatic::model::schema::{Axis, DofSpec, ExprSrc};
use quasistatic::model::{Dof, Model, ModelBuilder, Space, State};

/// Below this smallest relative singular value the dense rank decision itself is fragile, so a
/// disagreement would say nothing about the structured analysis.
const MARGIN: f64 = 1e-7;

/// Asserts that both analyses give the same report (the smallest singular value aside, which
/// each computes of its own matrices); returns false when the dense decision is too close to
/// its threshold to compare.
fn same_report(model: &Model, state: &State) -> bool {
    let settings = MobilitySettings::default();
    let dense = analyse_dense(model, state, &settings).expect("dense analysis");
    if dense.rank.smallest_relative_singular_value < MARGIN {
        return false;
    }
    let mut structured = analyse(model, state, &settings).expect("structured analysis");
    assert!(
        structured.rank.smallest_relative_singular_value > 1e-9,
        "{}: structured margin {}",
        model.name(),
        structured.rank.smallest_relative_singular_value
    );
    structured.rank.smallest_relative_singular_value = dense.rank.smallest_relative_singular_value;
    assert_eq!(structured, dense, "{}", model.name());
    true
}

#[test]
fn shipped_models_agree_at_every_named_and_random_state() {
    let dir = format!("{}/models", env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        let model = quasistatic::model::load_file(&path).unwrap();
        let mut states = vec![model.default_state()];
        for s in model.scenarios() {
            states.push(model.state(Some(&s.name)).unwrap());
        }
        states.extend(random_states(&model, 6, 0xfeed));
        for state in &states {
            assert!(
                same_report(&model, state),
                "{}: fragile rank",
                path.display()
            );
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} states checked");
}

#[test]
fn generated_rovers_agree() {
    for k in 1..=6 {
        for model in [bogie_train(k).unwrap(), wheeled_chain(k).unwrap()] {
            for state in std::iter::once(model.default_state()).chain(random_states(&model, 2, 7)) {
                assert!(same_report(&model, &state), "{}", model.name());
            }
        }
    }
}

fn p2(x: f64, z: f64) -> Vec<ExprSrc> {
    vec![x.into(), z.into()]
}

fn p3(x: f64, y: f64, z: f64) -> Vec<ExprSrc> {
    vec![x.into(), y.into(), z.into()]
}

/// `cranks` parallel cranks pinned to the ground and to one coupler, planar or in space.
fn parallelogram(cranks: usize, space: Space) -> Model {
    let pt = |x: f64, z: f64| match space {
        Space::Planar => p2(x, z),
        Space::Spatial => p3(x, 0.0, z),
    };
    let mut b = ModelBuilder::new("parallelogram", space).part("coupler", 1.0, &pt(0.5, 1.0));
    for i in 0..cranks {
        let x = i as f64;
        let crank = format!("crank_{i}");
        b = b
            .part(&crank, 1.0, &pt(x, 0.5))
            .joint(
                &format!("ground_{i}"),
                "ground",
                &crank,
                &pt(x, 0.0),
                DofSpec::Revolute(Axis::Y),
            )
            .joint(
                &format!("top_{i}"),
                &crank,
                "coupler",
                &pt(x, 1.0),
                DofSpec::Revolute(Axis::Y),
            );
    }
    b.build().unwrap()
}

#[test]
fn overconstrained_loops_where_grubler_is_wrong_agree() {
    // Two cranks make a parallelogram that is isostatic in the plane, hyperstatic in space.
    for (space, least) in [(Space::Planar, 3), (Space::Spatial, 2)] {
        for cranks in least..=4 {
            let model = parallelogram(cranks, space);
            assert!(same_report(&model, &model.default_state()));
            let report = analyse(&model, &model.default_state(), &Default::default()).unwrap();
            assert_eq!(report.rank.mobility, 1, "{space:?} {cranks}");
            assert!(report.rank.hyperstatism > 0, "{space:?} {cranks}");
            assert_ne!(
                report.grubler.mobility, 1,
                "Grübler should be fooled: {space:?} {cranks}"
            );
        }
    }
}

/// A random mechanism: a tree of structural parts (a chain or branching), extra joints that
/// close loops between parts or to the ground, and wheels with contacts.
#[derive(Debug, Clone)]
struct Mechanism {
    spatial: bool,
    parents: Vec<f64>,
    tree_dofs: Vec<u8>,
    origins: Vec<[f64; 3]>,
    chords: Vec<(f64, f64, u8, [f64; 3])>,
    wheels: Vec<(f64, [f64; 3], bool)>,
}

fn dofs(bits: u8, spatial: bool) -> DofSpec {
    let all: &[Dof] = if spatial { &Dof::ALL } else { &Dof::PLANAR };
    match bits % 4 {
        // Pins are the common case, and they make planar loops in space overconstrained.
        0 | 1 => DofSpec::Revolute(Axis::Y),
        _ => DofSpec::Dofs(
            all.iter()
                .enumerate()
                .filter(|(i, _)| (bits >> 2) & (1 << i) != 0)
                .map(|(_, d)| *d)
                .collect(),
        ),
    }
}

fn mechanism() -> impl Strategy<Value = Mechanism> {
    let v3 = || [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0];
    (any::<bool>(), 2usize..=7, 0usize..=3, 0usize..=3).prop_flat_map(move |(spatial, s, k, w)| {
        (
            Just(spatial),
            prop::collection::vec(0.0f64..1.0, s - 1),
            prop::collection::vec(any::<u8>(), s - 1),
            prop::collection::vec(v3(), s - 1),
            prop::collection::vec((0.0f64..1.0, -0.2f64..1.0, any::<u8>(), v3()), k),
            prop::collection::vec((0.0f64..1.0, v3(), any::<bool>()), w),
        )
            .prop_map(
                |(spatial, parents, tree_dofs, origins, chords, wheels)| Mechanism {
                    spatial,
                    parents,
                    tree_dofs,
                    origins,
                    chords,
                    wheels,
                },
            )
    })
}

/// A point in the mechanism's space.
type Point = fn([f64; 3]) -> Vec<ExprSrc>;

fn build(g: &Mechanism) -> Option<Model> {
    let (space, pt): (Space, Point) = if g.spatial {
        (Space::Spatial, |v| p3(v[0], v[1], v[2]))
    } else {
        (Space::Planar, |v| p2(v[0], v[2]))
    };
    let s = g.parents.len() + 1;
    let name = |i: usize| format!("part_{i}");
    let mut b = ModelBuilder::new("random", space);
    for i in 0..s {
        b = b.part(&name(i), 1.0, &pt([0.1 * i as f64, 0.0, 0.5]));
    }
    for i in 1..s {
        let parent = ((g.parents[i - 1] * i as f64) as usize).min(i - 1);
        b = b.joint(
            &format!("tree_{i}"),
            &name(parent),
            &name(i),
            &pt(g.origins[i - 1]),
            dofs(g.tree_dofs[i - 1], g.spatial),
        );
    }
    for (c, (a, other, bits, o)) in g.chords.iter().enumerate() {
        let a = ((a * s as f64) as usize).min(s - 1);
        // A negative pick closes the loop through the ground.
        let other = if *other < 0.0 {
            "ground".to_string()
        } else {
            let k = ((other * s as f64) as usize).min(s - 1);
            if k == a {
                continue;
            }
            name(k)
        };
        b = b.joint(
            &format!("chord_{c}"),
            &other,
            &name(a),
            &pt(*o),
            dofs(*bits, g.spatial),
        );
    }
    for (k, (carrier, centre, lateral)) in g.wheels.iter().enumerate() {
        let carrier = ((carrier * s as f64) as usize).min(s - 1);
        let wheel = format!("wheel_{k}");
        let axle = format!("axle_{k}");
        let delta = format!("delta_{k}");
        b = b
            .state(&delta, 0.1 * k as f64)
            .part(&wheel, 0.5, &pt(*centre))
            .joint(
                &axle,
                &name(carrier),
                &wheel,
                &pt(*centre),
                DofSpec::Revolute(Axis::Y),
            )
            .contact(
                &format!("contact_{k}"),
                &wheel,
                0.1,
                delta.as_str(),
                g.spatial && *lateral,
            );
    }
    b.build().ok()
}

proptest! {
    #![proptest_config(common::proptest_config(256))]

    #[test]
    fn random_mechanisms_with_loops_agree(g in mechanism()) {
        let model = build(&g);
        prop_assume!(model.is_some());
        let model = model.unwrap();
        prop_assume!(same_report(&model, &model.default_state()));
    }
}

/// Found by the property test above with a random seed: a planar mechanism whose only motion
/// is `part_0` spinning on its pin, the rest rigid though close to a second motion (smallest
/// relative singular value 1.6e-6). Rounding of about 1e-10 in the structured motion basis was
/// taken for a motion and normalised, so every part was named moving; only `part_0` moves.
#[test]
fn a_near_singular_rest_does_not_move_with_a_spinning_part() {
    let g = Mechanism {
        spatial: false,
        parents: vec![0.0, 0.6695393232334246, 0.4268934163721347],
        tree_dofs: vec![4, 2, 134],
        origins: vec![[0.0; 3]; 3],
        chords: vec![(
            0.8021632635017238,
            -0.14169619853867904,
            104,
            [-0.32851614025026565, 0.0, 0.0],
        )],
        wheels: vec![
            (0.444683240550794, [-0.32657726028903394, 0.0, 0.0], false),
            (0.5145036099553649, [0.0, 0.0, 0.25565872548253815], false),
        ],
    };
    let model = build(&g).expect("the mechanism builds");
    assert!(same_report(&model, &model.default_state()));
}
