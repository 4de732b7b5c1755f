//! The questions asked on a terrain, one entry point each: where the rover stands
//! ([`Pipeline::place`]), what it needs along a path ([`Pipeline::traverse`]), which
//! obstacles it climbs ([`Pipeline::climb`]) and which slopes it holds ([`Pipeline::grade`]).
//! The command line, the Python module and the exporters call these; none of them assembles a
//! traversal.

use crate::{Error, Pipeline};
use quasistatic_capability::{Climb, ClimbReport, ClimbSettings, GradeReport};
use quasistatic_optimize::Chain;
use quasistatic_placement::{
    NamedChain, Path, PlaceFailure, PlacementError, PositionReport, Rover, Station, Traversal,
    TraverseReport, TraverseSettings,
};
use quasistatic_terrain::Terrain;

impl Pipeline {
    /// The model's placement structure (its unknowns on a terrain, the compiled wheel and mass
    /// positions), built on first use and kept; an error for a model that cannot be placed (an
    /// attitude or contact angle that is an expression).
    pub fn rover(&self) -> Result<&Rover, Error> {
        if let Some(r) = self.rover.get() {
            return Ok(r);
        }
        let r = Rover::new(&self.model)?;
        Ok(self.rover.get_or_init(|| r))
    }

    /// The rover placed on `terrain` at `station`, with every chain's result: the report of
    /// `quasistatic place --json`. An error where the station is off the terrain.
    ///
    /// ```
    /// use quasistatic::placement::PositionStatus;
    /// use quasistatic::{NamedChain, Pipeline, Station, Terrain};
    /// let p = Pipeline::load("models/three_wheels.ron")?;
    /// let at = Station { x: 0.2, ..Default::default() };
    /// let position = p.place(&Terrain::flat(), at, &[NamedChain::exact()], &Default::default())?;
    /// assert_eq!(position.status, PositionStatus::Placed);
    /// let exact = position.strategy("exact").expect("a result per chain");
    /// // On flat ground with every wheel driven the rover holds still with no friction.
    /// assert!(exact.required_mu.is_some_and(|mu| mu < 1e-9));
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn place(
        &self,
        terrain: &Terrain,
        station: Station,
        chains: &[NamedChain],
        settings: &TraverseSettings,
    ) -> Result<PositionReport, Error> {
        let path = Path::at(station.x)?
            .with_y(station.y)?
            .with_heading(station.heading)?;
        let report = self.traverse(terrain, &path, chains, settings)?;
        report
            .positions
            .into_iter()
            .next()
            .ok_or(Error::Position(PlaceFailure::NoPosition))
    }

    /// The rover placed at every station of `path` on `terrain` with every chain's result at
    /// every position (lift-off, settling, the corners' climbing figures), the positions just
    /// after every contact event added unless `settings` says otherwise: the report of
    /// `quasistatic traverse --json`. Placements run in path order, each warm-started from the
    /// last; positions are optimised on the rayon pool.
    ///
    /// ```
    /// use quasistatic::placement::{NamedChain, Path};
    /// use quasistatic::terrain::Terrain;
    /// let p = quasistatic::Pipeline::load("models/three_wheels.ron")?;
    /// let terrain = Terrain::parse_arg("step:at=0.8,height=0.02", std::path::Path::new("."))?;
    /// let path = Path::new(0.0, 0.2, 0.1)?;
    /// let report = p.traverse(&terrain, &path, &[NamedChain::exact()], &Default::default())?;
    /// for position in &report.positions {
    ///     let exact = position.strategy("exact").expect("a result per chain");
    ///     if let Some(c) = exact.certificate() {
    ///         assert!(c.lower <= c.upper);
    ///     }
    /// }
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn traverse(
        &self,
        terrain: &Terrain,
        path: &Path,
        chains: &[NamedChain],
        settings: &TraverseSettings,
    ) -> Result<TraverseReport, Error> {
        self.traverse_with_progress(terrain, path, chains, settings, &|| {})
    }

    /// [`Pipeline::traverse`], calling `progress` twice a position (once placed, once
    /// optimised).
    pub fn traverse_with_progress(
        &self,
        terrain: &Terrain,
        path: &Path,
        chains: &[NamedChain],
        settings: &TraverseSettings,
        progress: &(dyn Fn() + Sync),
    ) -> Result<TraverseReport, Error> {
        let rover = self.rover()?;
        if rover.planar() && path.heading() != 0.0 {
            return Err(PlacementError::PlanarHeading {
                model: self.model.name().to_string(),
                heading: path.heading(),
            }
            .into());
        }
        let traversal = Traversal::new(
            &self.model,
            &self.plan,
            rover,
            terrain,
            chains,
            &self.lifts,
            settings.clone(),
        );
        let stations = path.stations();
        let report = if settings.events {
            quasistatic_capability::sweep_with_events(&traversal, &stations, progress)
        } else {
            traversal.run(&stations, progress)
        };
        Ok(report?)
    }

    /// The climbing envelope of the rover over an obstacle, per chain: the friction each
    /// needs to climb each height, and the largest height each climbs for each friction
    /// coefficient of `settings` (what `quasistatic climb` prints). Every height is a traversal
    /// with events, sharing this pipeline's caches.
    ///
    /// ```
    /// use quasistatic::capability::{ClimbSettings, Heights, Length, Obstacle};
    /// use quasistatic::NamedChain;
    /// let p = quasistatic::Pipeline::load("models/three_wheels.ron")?;
    /// let r = p.rover()?.max_wheel_radius();
    /// let settings = ClimbSettings {
    ///     obstacle: Obstacle::Step,
    ///     // 0.05 and 0.1 wheel radii (the text form "0.05r:0.1r:0.05r" parses to this).
    ///     heights: Heights::range(Length::Radii(0.05), Length::Radii(0.1), Length::Radii(0.05)),
    ///     mus: vec![1.0],
    ///     spacing: Some(0.25 * r),
    ///     refine: 0,
    /// };
    /// let report = p.climb(&[NamedChain::exact()], &settings)?;
    /// assert_eq!(report.heights.len(), 2);
    /// for row in &report.heights {
    ///     let mu = row.required_mu["exact"].expect("the exact chain climbs a low step");
    ///     assert!(mu > 0.0 && mu.is_finite());
    /// }
    /// // A spacing that would step over the contact events is refused, not answered.
    /// let coarse = ClimbSettings { spacing: Some(2.0 * r), ..settings };
    /// assert!(p.climb(&[NamedChain::exact()], &coarse).is_err());
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn climb(
        &self,
        chains: &[NamedChain],
        settings: &ClimbSettings,
    ) -> Result<ClimbReport, Error> {
        let job = Climb::new(&self.model, &self.plan, self.rover()?, chains, &self.lifts);
        Ok(quasistatic_capability::climb(&job, settings)?)
    }

    /// The rover's tip-over angles and the steepest slopes it holds with `chain`'s torques for
    /// each friction coefficient of `mus`, uphill, downhill and across, each with what stops
    /// it (what `quasistatic grade` prints).
    ///
    /// ```
    /// let p = quasistatic::Pipeline::load("models/three_wheels.ron")?;
    /// let report = p.grade(&quasistatic::optimize::Chain::exact(), &[0.5])?;
    /// let held = &report.gradeability[0];
    /// assert_eq!(held.mu, 0.5);
    /// for slope in held.slopes.values() {
    ///     // Friction alone would hold atan(0.5) = 26.57 degrees.
    ///     assert!(slope.degrees > 0.0 && slope.degrees <= 26.57 + 0.01, "{slope:?}");
    /// }
    /// assert!(p.grade(&quasistatic::optimize::Chain::exact(), &[-1.0]).is_err());
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn grade(&self, chain: &Chain, mus: &[f64]) -> Result<GradeReport, Error> {
        Ok(quasistatic_capability::gradeability(
            &self.model,
            &self.plan,
            chain,
            mus,
        )?)
    }
}
