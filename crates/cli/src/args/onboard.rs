//! The arguments of the allocator-as-a-process commands: `serve` (a model file or a compiled
//! rover) and `compile` (a model file into a `.qsc` blob for the onboard allocator).

use std::path::PathBuf;

use clap::Args;
use miette::Result;

use super::shared::{Chain, Overwrite};
use super::values::number;
use crate::out::{Out, outln};
use crate::{Exit, Measure};

/// The arguments of `quasistatic serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The model file (RON), or a compiled rover (`.qsc`, from `quasistatic compile`): then
    /// the onboard allocator answers, and `--param`, `--chain` and `--measure` do not apply.
    pub model: PathBuf,
    /// Overrides a model parameter, NAME=VALUE (repeatable): a design variant without editing
    /// the file.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
    /// `--chain` (default `exact`: a certified optimum at every step).
    #[command(flatten)]
    pub chain: Chain,
    /// The slip measure to minimise [default: paper, or the chain file's `measure`].
    #[arg(long, value_enum)]
    pub measure: Option<Measure>,
}

impl ServeArgs {
    /// Runs the command.
    pub(crate) fn run(self) -> Result<Exit> {
        if let Some(blob) = crate::serve_compiled::read_compiled(&self.model)? {
            if !self.param.is_empty() || self.measure.is_some() || self.chain.chain != "exact" {
                return Err(miette::miette!(
                    help = "compile the model with the parameters wanted (`quasistatic compile --param`), or serve the model file",
                    "`--param`, `--chain` and `--measure` do not apply to a compiled rover ({})",
                    self.model.display()
                ));
            }
            return crate::serve_compiled::serve_compiled(&self.model, &blob);
        }
        let p = crate::load_pipeline(&self.model, &self.param)?;
        let chain = crate::optimize::load_chain(&self.chain.chain)?;
        crate::serve::serve(&p, chain, self.measure)
    }
}

/// The arguments of `quasistatic compile`.
#[derive(Args, Debug)]
pub struct CompileArgs {
    /// The model file (RON).
    pub model: PathBuf,
    /// Overrides a model parameter, NAME=VALUE (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
    /// The compiled rover to write.
    #[arg(short = 'o', long, value_name = "ROVER.qsc")]
    pub output: PathBuf,
    /// Least normal force of a valid solution, N.
    #[arg(long, default_value_t = 0.01, value_parser = number::<f64>)]
    pub n_min: f64,
    /// The contact-angle estimator's least travel, m: it estimates once a wheel has rolled
    /// this far [default: 1 % of the smallest wheel radius].
    #[arg(long, value_parser = number::<f64>)]
    pub min_travel: Option<f64>,
    /// The estimator's slip tolerance: a wheel whose rolling misses by more than this
    /// fraction of the largest wheel travel keeps its last angle.
    #[arg(long, default_value_t = 0.05, value_parser = number::<f64>)]
    pub slip_tolerance: f64,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

impl CompileArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let p = crate::load_pipeline(&self.model, &self.param)?;
        let settings = quasistatic::compile::CompileSettings {
            n_min: self.n_min,
            min_travel: self.min_travel,
            slip_tolerance: self.slip_tolerance,
            ..Default::default()
        };
        let blob = quasistatic::compile::compile(p.model(), p.plan(), &settings)?;
        let memory = quasistatic::onboard::required_f64s(&blob)
            .map_err(|e| miette::miette!("the compiled rover does not load: {e}"))?;
        crate::files::write_all(
            std::slice::from_ref(&self.output),
            self.overwrite.force,
            |_, tmp| std::fs::write(tmp, &blob).map_err(|e| e.to_string()),
        )
        .map_err(crate::files::output_error)?;
        outln!(
            out,
            "wrote {} ({} bytes; the allocator needs {} bytes of memory)",
            self.output.display(),
            blob.len(),
            8 * memory
        );
        Ok(Exit::Success)
    }
}
