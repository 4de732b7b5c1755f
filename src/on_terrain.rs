//! The questions asked on a terrain, one entry point each: where the rover stands
//! ([`Pipeline::place`]) and what it needs along a path ([`Pipeline::traverse`]). The command
//! line, the Python module and the exporters call these; none of them assembles a traversal.

use crate::{Error, Pipeline};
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
            .ok_or_else(|| Error::Position(PlaceFailure::Terrain("no position was placed".into())))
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
            return Err(PlacementError::Model(format!(
                "model `{}` is planar, so it cannot turn: the path's heading is {} (a planar model moves along x)",
                self.model.name(),
                path.heading()
            ))
            .into());
        }
        let chains: Vec<(String, quasistatic_optimize::Chain)> = chains
            .iter()
            .map(|c| (c.name.clone(), c.chain.clone()))
            .collect();
        let traversal = Traversal {
            model: &self.model,
            plan: &self.plan,
            rover,
            terrain,
            chains: &chains,
            lifts: &self.lifts,
            settings: settings.clone(),
        };
        let stations = path.stations();
        let report = if settings.events {
            quasistatic_capability::sweep_with_events(&traversal, &stations, progress)
        } else {
            traversal.run(&stations, progress)
        };
        Ok(report?)
    }
}
