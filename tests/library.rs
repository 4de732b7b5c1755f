//! The library above the optimiser as a downstream crate uses it (issue 21): one entry point
//! per question on a terrain, typed inputs that check themselves, and every position's full
//! result kept, the certificate included.

#![allow(clippy::unwrap_used, clippy::expect_used)]

/// A downstream program: one import, `?` throughout, the certificate of every position read
/// from the report without optimising again.
#[test]
fn a_traversal_and_its_certificates_read_in_a_few_lines() -> Result<(), Box<dyn std::error::Error>>
{
    use quasistatic::prelude::*;
    let pipeline = Pipeline::load("models/shrimp.ron")?;
    let terrain = Terrain::step(0.5, 0.1)?;
    let path = Path::new(0.0, 0.6, 0.1)?;
    let chains = [NamedChain::exact(), NamedChain::paper()];
    let report = pipeline.traverse(&terrain, &path, &chains, &TraverseSettings::default())?;
    let mut certified = 0;
    for position in &report.positions {
        let exact = position.strategy("exact").ok_or("no exact result")?;
        if let Some(c) = exact.certificate() {
            assert!(c.lower <= c.upper * (1.0 + 1e-9), "{c:?}");
            certified += usize::from(c.certified);
        }
        let paper = position.strategy("paper").ok_or("no paper result")?;
        assert!(
            paper.certificate().is_none(),
            "the sweeps run the reference once"
        );
    }
    assert!(certified >= path.stations().len(), "{certified} certified");
    Ok(())
}

/// The place question has its own entry point, with the same numbers as the traversal.
#[test]
fn place_is_one_position_of_the_traversal() -> Result<(), quasistatic::Error> {
    use quasistatic::prelude::*;
    let pipeline = Pipeline::load("models/three_wheels.ron")?;
    let terrain = Terrain::ramp(0.2, 0.5, 0.1)?;
    let chains = [NamedChain::exact()];
    let settings = TraverseSettings::default().with_events(false);
    let station = Station {
        x: 0.5,
        ..Default::default()
    };
    let one = pipeline.place(&terrain, station, &chains, &settings)?;
    let path = Path::new(0.0, 0.5, 0.25)?;
    let all = pipeline.traverse(&terrain, &path, &chains, &settings)?;
    let last = all.positions.last().expect("three positions");
    assert_eq!(one.s, last.s);
    let ratio = |p: &quasistatic::placement::PositionReport| {
        p.strategy("exact")
            .and_then(|s| s.required_mu)
            .unwrap_or(f64::NAN)
    };
    // The traversal's placement starts from the last one, so it converges to within the
    // placement's tolerance of the cold start.
    assert!(
        (ratio(&one) - ratio(last)).abs() <= 1e-8 * ratio(last),
        "{} {}",
        ratio(&one),
        ratio(last)
    );
    Ok(())
}

/// The lift-off threshold is a setting, or the smallest `n_min` of the chains: the order in
/// which the chains are given changes nothing (it took the first chain's).
#[test]
fn the_lift_off_threshold_does_not_depend_on_the_order_of_the_chains()
-> Result<(), quasistatic::Error> {
    use quasistatic::prelude::*;
    let pipeline = Pipeline::load("models/three_wheels.ron")?;
    let terrain = Terrain::step(0.8, 0.05)?;
    let path = Path::new(0.0, 0.9, 0.05)?;
    let mut strict = NamedChain::exact();
    strict.name = "strict".into();
    strict.chain.settings.n_min = 30.0;
    let chains = [NamedChain::exact(), strict.clone()];
    let reversed = [strict, NamedChain::exact()];
    let settings = TraverseSettings::default();
    let a = pipeline.traverse(&terrain, &path, &chains, &settings)?;
    let b = pipeline.traverse(&terrain, &path, &reversed, &settings)?;
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert_eq!((p.s, &p.status, &p.lifted), (q.s, &q.status, &q.lifted));
        assert_eq!(
            p.strategy("exact").and_then(|s| s.required_mu),
            q.strategy("exact").and_then(|s| s.required_mu)
        );
    }
    // An explicit threshold is what lift-off uses, and here it matters: with 30 N some
    // position changes status (so the order of the chains would have shown).
    let high = pipeline.traverse(&terrain, &path, &chains, &settings.with_lift_n_min(30.0))?;
    let differs = high
        .positions
        .iter()
        .zip(&a.positions)
        .any(|(p, q)| (&p.status, &p.lifted) != (&q.status, &q.lifted));
    assert!(differs, "a lift-off threshold of 30 N changes nothing here");
    Ok(())
}

/// A path checks and bounds its range once, for every front end: a reversed, empty,
/// non-finite or too long range is an error that says what to give.
#[test]
fn a_path_refuses_a_range_it_cannot_sweep() {
    use quasistatic::Path;
    for (from, to, step) in [
        (1.0, 0.0, 0.1),
        (0.0, 1.0, 0.0),
        (0.0, 1.0, -0.1),
        (f64::NAN, 1.0, 0.1),
        (0.0, f64::INFINITY, 0.1),
        (0.0, 1e12, 1e-6),
    ] {
        let e = Path::new(from, to, step).expect_err("refused");
        assert!(!e.to_string().is_empty() && !e.help().is_empty(), "{e:?}");
    }
    assert!(Path::new(0.0, 1.0, 0.5).is_ok_and(|p| p.stations().len() == 3));
    assert!(Path::at(0.2).is_ok_and(|p| p.with_y(f64::NAN).is_err()));
    assert!(quasistatic::Terrain::step(f64::NAN, 0.1).is_err());
}

/// A planar model cannot turn: the library says so instead of placing it sideways.
#[test]
fn a_planar_model_on_a_turned_path_is_an_error() -> Result<(), quasistatic::Error> {
    use quasistatic::prelude::*;
    let pipeline = Pipeline::load("models/three_wheels.ron")?;
    let path = Path::new(0.0, 0.1, 0.1)?.with_heading(0.3)?;
    let e = pipeline
        .traverse(
            &Terrain::flat(),
            &path,
            &[NamedChain::exact()],
            &Default::default(),
        )
        .expect_err("refused");
    assert!(e.to_string().contains("planar"), "{e}");
    Ok(())
}

/// The threads are the caller's choice, and they change no number: a traversal on one thread
/// and on a pool of two gives the same report, and a batch the same results as one state at a
/// time.
#[test]
fn the_threads_asked_for_change_no_result() -> Result<(), Box<dyn std::error::Error>> {
    use quasistatic::prelude::*;
    let pipeline = Pipeline::load("models/three_wheels.ron")?;
    let terrain = Terrain::step(0.4, 0.05)?;
    let path = Path::new(0.0, 0.5, 0.05)?;
    let chains = [NamedChain::exact(), NamedChain::paper()];
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build()?;
    let on = |parallelism: Parallelism| {
        let settings = TraverseSettings::default().with_parallelism(parallelism);
        pipeline.traverse(&terrain, &path, &chains, &settings)
    };
    let one = serde_json::to_string(&on(Parallelism::Sequential)?)?;
    let two = serde_json::to_string(&on(Parallelism::Pool(std::sync::Arc::new(pool)))?)?;
    assert_eq!(one, two);
    let states: Vec<_> = (0..6)
        .map(|k| pipeline.state(None, &[("pitch", 0.02 * k as f64)]))
        .collect::<Result<_, _>>()?;
    let chain = Chain::exact();
    let batch = pipeline.optimize_batch(&states, &chain, &Parallelism::Sequential);
    for (state, b) in states.iter().zip(batch) {
        let single = pipeline.optimize(state, &chain)?;
        assert_eq!(b?.torques, single.torques);
    }
    Ok(())
}
