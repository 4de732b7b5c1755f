//! `export`: the rover in its pose as a MuJoCo model (MJCF), with the optimal torques as the
//! actuators' controls; the text comes from `Pipeline::to_mjcf`, this module only converts the
//! arguments and writes the file.

use crate::out::{Out, outln};
use crate::{Common, Exit, files, load};
use miette::{Result, miette};
use quasistatic::MjcfExport;
use quasistatic::placement::Station;
use quasistatic::terrain::Terrain;
use std::path::PathBuf;

/// What `export` was asked.
pub struct Request<'a> {
    /// `--mjcf`: the file to write.
    pub mjcf: PathBuf,
    /// `--terrain`.
    pub terrain: Option<&'a str>,
    /// `--at`, `--y`, `--heading`.
    pub station: (f64, f64, f64),
    /// `--chain`.
    pub chain: &'a str,
    /// `--mu`.
    pub mu: f64,
    /// `--force`.
    pub force: bool,
    /// `--climbing`.
    pub climbing: bool,
}

/// `quasistatic export`.
pub fn run(c: &Common, r: &Request, out: &mut Out) -> Result<Exit> {
    // Refused before any computation when the file cannot be written.
    files::check(std::slice::from_ref(&r.mjcf), r.force).map_err(crate::files::output_error)?;
    let (at, y, heading) = r.station;
    if let Some(v) = [at, y, heading, r.mu].iter().find(|v| !v.is_finite()) {
        return Err(miette!(
            help = "give finite numbers",
            "a station coordinate or --mu is {v}"
        ));
    }
    let (pipeline, state) = load(c)?;
    // On a terrain the chain runs as `place` runs it (the built-in exact chain as the
    // reference, minimising the friction cone); without one as `optimize` runs it, as given.
    let chain = match r.terrain {
        Some(_) => crate::traverse::chains_of(r.chain)?,
        None => vec![quasistatic::NamedChain::new(
            r.chain,
            crate::optimize::load_chain(r.chain)?,
        )],
    };
    let [chain] = chain.as_slice() else {
        return Err(miette::miette!(
            help = "give one of `equal_torques`, `paper`, `exact` or a chain file",
            "`--chain` names {} chains",
            chain.len()
        ));
    };
    let terrain = match r.terrain {
        Some(t) => Some(Terrain::parse_arg(t, std::path::Path::new("."))?),
        None => None,
    };
    let station = Station { x: at, y, heading };
    let xml = pipeline.to_mjcf(&MjcfExport {
        state: &state,
        terrain: terrain.as_ref().map(|t| (t, station)),
        chain,
        mu: r.mu,
        climbing: r.climbing,
    })?;
    files::write_all(std::slice::from_ref(&r.mjcf), r.force, |_, tmp| {
        std::fs::write(tmp, &xml).map_err(|e| e.to_string())
    })
    .map_err(crate::files::output_error)?;
    if c.format.json {
        out.json(&serde_json::json!({ "mjcf": r.mjcf.display().to_string(), "bytes": xml.len() }))?;
    } else {
        outln!(out, "wrote {} ({} bytes)", r.mjcf.display(), xml.len());
    }
    Ok(Exit::Success)
}
