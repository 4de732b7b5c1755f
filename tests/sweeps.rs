//! `Pipeline::sweep` and `Pipeline::compare` as a downstream crate calls them: each design's
//! row is the one its own pipeline gives, a design the model refuses is a row with its error,
//! the grid is bounded, and a comparison names the rover whose analysis failed.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use quasistatic::capability::sweep::{Metric, Value, grid};
use quasistatic::capability::{ClimbSettings, Heights, Length, Obstacle};
use quasistatic::{Answer, Error, NamedChain, Path, Pipeline, Terrain};

fn pipeline(name: &str) -> Pipeline {
    Pipeline::load(format!("{}/models/{name}.ron", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn number(v: Option<&Value>) -> f64 {
    match v {
        Some(Value::Number(x)) => *x,
        other => panic!("not a number: {other:?}"),
    }
}

/// Every design's row of a traversal sweep is the row of the design's own pipeline (so the
/// heavier body's normal forces are its own, not the first design's), and the friction the
/// exact chain needs on flat ground does not depend on the mass.
#[test]
fn a_sweep_row_is_the_row_of_the_design_on_its_own() {
    let p = pipeline("three_wheels");
    let metric = Metric::Traverse {
        terrain: Terrain::step(0.3, 0.02).unwrap(),
        path: Path::new(0.0, 0.4, 0.1).unwrap(),
        settings: Default::default(),
    };
    let chains = [NamedChain::exact(), NamedChain::paper()];
    let designs = grid(&[("m_body".to_string(), vec![10.0, 30.0])]).unwrap();
    let report = p
        .sweep(&designs, &metric, &chains, &Default::default())
        .unwrap();
    assert_eq!(report.designs.len(), 2);
    for d in &report.designs {
        let own = p.with_parameters(&d.parameters).unwrap();
        assert_eq!(d.rows, own.rows(&metric, &chains), "{:?}", d.parameters);
        assert!(number(d.rows[0].values.get("required_mu_exact")) > 0.0);
    }
}

/// A design whose parameters the model refuses (a negative mass) is a row with the reason;
/// the other designs still run, and a grid past the bound is refused before anything runs.
#[test]
fn a_refused_design_is_a_row_with_its_error_and_the_grid_is_bounded() {
    let p = pipeline("three_wheels");
    let metric = Metric::Gradeability { mus: vec![0.5] };
    let designs = grid(&[("m_body".to_string(), vec![-1.0, 20.0])]).unwrap();
    let report = p
        .sweep(&designs, &metric, &[], &Default::default())
        .unwrap();
    let bad = report.designs[0].rows[0]
        .error_message()
        .expect("an error row");
    assert!(bad.contains("m_body") || bad.contains("mass"), "{bad}");
    assert!(report.designs[1].rows[0].error_message().is_none());
    let slope = number(report.designs[1].rows[0].values.get("uphill_mu0.5"));
    assert!(slope > 0.0 && slope <= 26.57 + 0.01, "{slope}");
    let huge = vec![("m_body".to_string(), vec![1.0; 2_000]); 2];
    assert!(grid(&huge).is_err());
}

/// A comparison keeps each rover's full report beside its rows, follows the reference chain,
/// and an error names the model that failed.
#[test]
fn a_comparison_keeps_every_report_and_names_the_rover_that_failed() {
    let rovers = [pipeline("three_wheels"), pipeline("rocker_bogie")];
    let heights = Heights::range(Length::Radii(0.1), Length::Radii(0.2), Length::Radii(0.1));
    let metric = Metric::Climb(ClimbSettings {
        obstacle: Obstacle::Step,
        heights,
        mus: vec![1.0],
        spacing: None,
        refine: 0,
    });
    let chains = [NamedChain::paper(), NamedChain::exact()];
    let report = Pipeline::compare(&rovers, &metric, &chains).unwrap();
    assert_eq!(report.followed.as_deref(), Some("exact"));
    for rover in &report.rovers {
        let Answer::Climb(climb) = &rover.answer else {
            panic!("{}: not a climb", rover.model)
        };
        // Heights in wheel radii are each rover's own.
        let r = rover.radius.expect("placeable");
        assert!(
            (climb.heights[0].height - 0.1 * r).abs() < 1e-12,
            "{}",
            rover.model
        );
        let h = number(rover.rows[0].values.get("h_max_exact_mu1"));
        let over_r = number(rover.rows[0].values.get("h_max_over_r_exact_mu1"));
        assert!((h / r - over_r).abs() < 1e-12);
    }
    let flat = Metric::Traverse {
        terrain: Terrain::flat(),
        path: Path::new(0.0, 0.1, 0.1).unwrap(),
        settings: Default::default(),
    };
    let three = pipeline("three_wheels");
    // A planar rover cannot turn: asked at a heading, the comparison names it.
    let turned = Metric::Traverse {
        terrain: Terrain::flat(),
        path: Path::new(0.0, 0.1, 0.1).unwrap().with_heading(0.3).unwrap(),
        settings: Default::default(),
    };
    assert!(Pipeline::compare(&[three.clone(), three.clone()], &flat, &chains).is_ok());
    match Pipeline::compare(&[three.clone(), three], &turned, &chains) {
        Err(Error::Compared { model, .. }) => assert_eq!(model, "ThreeWheels"),
        other => panic!("{other:?}"),
    }
}
