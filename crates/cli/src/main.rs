//! The `quasistatic` command: mobility, equations, reduction, optimal torques and pictures of
//! the solution space, for a robot given as a RON model file.

mod args;
mod bench;
mod climb;
mod compare;
mod export;
mod files;
mod grade;
mod import;
mod inspect;
mod optimize;
mod out;
mod plot;
mod relax;
mod serve;
mod serve_compiled;
mod space;
mod sweep;
mod table;
mod traverse;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use miette::Result;
use quasistatic::Pipeline;
use quasistatic::model::State;

use crate::args::shared::Common;
use crate::args::values::Measure;
use crate::out::Out;

/// The exit statuses, as shown by `--help`.
const EXIT_STATUS: &str = "\
Exit status:
  0  success (for `optimize`: the torques are solved)
  1  error: the model, state, chain file or an argument is wrong, or a file or the output cannot be written
  2  usage error (unknown option, missing or malformed argument)
  3  `optimize`: infeasible (no torques satisfy the motor limits and positive normal forces)
  4  `optimize`: no valid torques found otherwise (failed, not converged, ...)";

#[derive(Parser, Debug)]
#[command(
    name = "quasistatic",
    version,
    about = "Quasi-static force models and optimal wheel torques for passively suspended rovers",
    after_help = EXIT_STATUS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Grübler's count and the rank-based mobility and hyperstatism analysis.
    Mobility(Common),
    /// The per-part equilibrium equations, symbolically.
    Equations(args::EquationsArgs),
    /// The reduced system M U = R at a state and its solution space.
    Reduce(Common),
    /// Optimal wheel torques.
    #[command(after_help = EXIT_STATUS)]
    Optimize(args::OptimizeArgs),
    /// The climbing envelope: the friction each strategy needs over a step or stairs of each
    /// height, and the largest height climbed for each friction coefficient.
    Climb(args::ClimbArgs),
    /// Median microseconds per state of the reduction and of a chain, on one core (the plan
    /// built once outside the timed loop): for sizing a rover's controller.
    Bench(args::BenchArgs),
    /// Gradeability: the steepest uphill, downhill and cross slopes held with each friction
    /// coefficient and the motor limits, and the tip-over angles.
    Grade(args::GradeArgs),
    /// Several models side by side: the required friction over a terrain (`--terrain`), or
    /// the largest step climbed per friction coefficient (`--obstacle step`).
    Compare(args::CompareArgs),
    /// A grid of designs over model parameters, one row of metrics per design, on all cores.
    Sweep(args::SweepArgs),
    /// The rover in its pose as a MuJoCo model (MJCF), with the optimal torques as the
    /// actuators' controls (keyframe `qs_pose`): placed on a terrain (`--terrain`, `--at`) or
    /// a state on the plane of its contact points.
    Export(args::ExportArgs),
    /// A rover description (URDF, xacro, SDF or MJCF) as a model file, with the diagnosis of
    /// its mechanism: what every joint became, the mobility, masses, what was not imported.
    Import(args::ImportArgs),
    /// The rover placed on a terrain at one station: pose, contacts and optimal torques.
    Place(args::PlaceArgs),
    /// The rover swept over a terrain: placement, lift-off and optimal torques per position.
    Traverse(args::TraverseArgs),
    /// The joint freedoms to add so that a hyperstatic model becomes isostatic (mobility kept),
    /// or with `--check` whether a model is isostatic with the intended mobility.
    #[command(
        after_help = "Exit status: 0 done (with --check: valid), 1 error, 2 usage, 4 --check: not valid"
    )]
    Relax(args::RelaxArgs),
    /// Pictures of the slip measure over a 2-dimensional solution space (the paper's Fig. 6).
    Space(args::SpaceArgs),
    /// The torque allocator as a process: one JSON state per line of standard input, one
    /// line of torques, status, certificate and time per state on standard output, latency
    /// statistics on standard error at the end.
    Serve(args::ServeArgs),
    /// A model compiled for the onboard allocator: one versioned, checksummed `.qsc` blob
    /// (the compiled tapes, the reduction's maps, the torque problem, the limits) that
    /// `quasistatic-onboard` loads into caller-provided memory and `serve ROVER.qsc` answers.
    Compile(args::CompileArgs),
}

/// How a command ended: the process exit status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Done; for `optimize`, the torques are solved.
    Success = 0,
    /// An error: bad model, state, chain or argument, or input/output.
    Error = 1,
    /// `optimize`: no torques satisfy the limits and positive normal forces.
    Infeasible = 3,
    /// `optimize`: no valid torques for another reason (failed, not converged, ...).
    Failed = 4,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e as u8)
    }
}

fn main() -> ExitCode {
    // Before any thread starts, so that every thread leaves SIGINT and SIGTERM to the one
    // that removes the temporary output files.
    files::interrupt::install();
    // Usage errors end here with status 2, `--help` and `--version` with 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return args::values::usage_error(e, std::env::args().skip(1)),
    };
    unwrapped_errors_unless_terminal();
    if files::stdio::stdout_closed() {
        out::error_line(format_args!(
            "Error: standard output is closed, so the report would be lost\n  help: redirect it to a file or to /dev/null"
        ));
        return Exit::Error.into();
    }
    let mut out = Out::for_stdout();
    match run(cli.command, &mut out) {
        Ok(code) => out::finish(&out, code),
        Err(report) => {
            // The rich diagnostic (file, line, column, excerpt, help), as `main -> Result` shows it.
            out::error_line(format_args!("Error: {report:?}"));
            Exit::Error.into()
        }
    }
}

/// Diagnostics wrap at the terminal's width; written to a file or a pipe, each message stays on
/// one line so that it can be searched.
fn unwrapped_errors_unless_terminal() {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        // Fails only if a hook is already installed, which then stays.
        let _ = miette::set_hook(Box::new(|_| {
            Box::new(miette::MietteHandlerOpts::new().wrap_lines(false).build())
        }));
    }
}

fn run(command: Command, out: &mut Out) -> Result<Exit> {
    match command {
        Command::Mobility(c) => inspect::mobility(&c, out).map(|()| Exit::Success),
        Command::Equations(a) => a.run(out),
        Command::Reduce(c) => inspect::reduce(&c, out).map(|()| Exit::Success),
        Command::Optimize(a) => a.run(out),
        Command::Climb(a) => a.run(out),
        Command::Bench(a) => a.run(out),
        Command::Grade(a) => a.run(out),
        Command::Compare(a) => a.run(out),
        Command::Sweep(a) => a.run(out),
        Command::Export(a) => a.run(out),
        Command::Import(a) => a.run(out),
        Command::Place(a) => a.run(out),
        Command::Traverse(a) => a.run(out),
        Command::Relax(a) => a.run(out),
        Command::Space(a) => a.run(out),
        Command::Serve(a) => a.run(),
        Command::Compile(a) => a.run(out),
    }
}

/// `NAME=VALUE` of `--param`.
fn parse_param(assignment: &str) -> Result<(String, f64)> {
    let parsed = assignment
        .split_once('=')
        .and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
    parsed.ok_or_else(|| {
        miette::miette!(
            help = "write NAME=VALUE with a number, for example --param max_trq=1.5",
            "`--param {assignment}` is not a parameter assignment"
        )
    })
}

/// The model file `model` with the `--param` assignments `param`.
fn load_pipeline(model: &std::path::Path, param: &[String]) -> Result<Pipeline> {
    let parameters = param
        .iter()
        .map(|a| parse_param(a))
        .collect::<Result<Vec<_>>>()?;
    // A repeated parameter is a mistake to report, not a value to drop silently.
    for (k, (name, value)) in parameters.iter().enumerate() {
        if let Some((_, first)) = parameters[..k].iter().find(|(n, _)| n == name) {
            return Err(miette::miette!(
                help = "give each parameter once",
                "`--param {name}` is given twice ({first} and {value})"
            ));
        }
    }
    Ok(Pipeline::load_with(model, &parameters)?)
}

/// The model of `c` and its state.
fn load(c: &Common) -> Result<(Pipeline, State)> {
    let pipeline = load_pipeline(&c.model, &c.param)?;
    // `--set VAR=VALUE` is the command line's syntax; the library takes numbers.
    let model = pipeline.model();
    for (part, joint) in model.wheels_without_contact() {
        out::error_line(format_args!(
            "warning: part `{}` is driven by `{}` but has no contact: a wheel that touches nothing spins freely and the rover loses that support; add a contact for it under `contacts`",
            model.part(part).name,
            model.joint(joint).name
        ));
    }
    let mut state = model.state(c.state.as_deref())?;
    for assignment in &c.set {
        model.assign(&mut state, assignment)?;
    }
    // A loop's dependent angle follows from the loop: the value set only picks the assembly
    // branch the closure starts from. Say so where the closure moved it, rather than ignore
    // the value silently.
    let dependent: Vec<usize> = model.closure().dependent().collect();
    let set_dependent: Vec<(usize, f64)> = c
        .set
        .iter()
        .filter_map(|a| a.split_once('=').map(|(n, _)| n.trim()))
        .filter_map(|n| model.state_variables().iter().position(|v| v.name == n))
        .filter(|i| dependent.contains(i))
        .map(|i| (i, state.values[i]))
        .collect();
    model.close(&mut state)?;
    for (i, given) in set_dependent {
        let closed = state.values[i] + 0.0;
        if (closed - given).abs() > 1e-9 * given.abs().max(1.0) {
            out::error_line(format_args!(
                "warning: `{}` follows from its kinematic loop: it was set to {given} and the loop closes at {closed:.6} (a dependent angle's value only picks the loop's assembly branch; set an independent angle instead)",
                model.state_variables()[i].name
            ));
        }
    }
    Ok((pipeline, state))
}

#[cfg(test)]
mod tests {
    use super::Cli;

    /// clap's own checks of the command line: every `mut_arg` names an argument that exists,
    /// `requires` names one too, and no two arguments clash.
    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
