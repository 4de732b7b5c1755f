//! The `quasistatic` command: mobility, equations, reduction, optimal torques and pictures of
//! the solution space, for a robot given as a RON model file.

mod bench;
mod climb;
mod compare;
mod export;
mod files;
mod grade;
mod inspect;
mod optimize;
mod out;
mod plot;
mod relax;
mod space;
mod sweep;
mod table;
mod traverse;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use miette::Result;
use quasistatic::Pipeline;
use quasistatic::model::State;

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

#[derive(Args, Debug, Clone)]
struct Common {
    /// The model file (RON).
    model: PathBuf,
    /// A named state of the model file (default: every state variable at its default).
    #[arg(long)]
    state: Option<String>,
    /// Sets a state variable, VAR=VALUE (repeatable).
    #[arg(long = "set", value_name = "VAR=VALUE")]
    set: Vec<String>,
    /// Overrides a model parameter, NAME=VALUE (repeatable): a design variant without editing
    /// the file.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    param: Vec<String>,
    /// Machine-readable JSON output.
    #[arg(long)]
    json: bool,
}

/// The terrain and the path's lateral offset, heading and chains.
#[derive(Args, Debug, Clone)]
struct Ground {
    /// The terrain: `flat`, `step:at=X,height=H`, `ramp:at=X,length=L,rise=H`,
    /// `sine:at=X,length=L,amplitude=A`, `stairs:at=X,rise=H,run=D,count=N`,
    /// `profile:FILE.csv`, `heightmap:FILE.csv,...` or a terrain file (RON).
    #[arg(long)]
    terrain: String,
    /// World y of the root frame's origin, m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    y: f64,
    /// Heading about the world vertical, rad.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    heading: f64,
    /// Comma list of `equal_torques`, `paper`, `exact` or chain files.
    #[arg(long, default_value = "equal_torques,paper,exact")]
    chains: String,
}

/// The slip measure `optimize` minimises.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Measure {
    /// The paper's `|T|/N` at every wheel.
    Paper,
    /// The friction cone `sqrt(T^2 + L^2)/N` where a contact carries a lateral force `L`.
    Cone,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Grübler's count and the rank-based mobility and hyperstatism analysis.
    Mobility(Common),
    /// The per-part equilibrium equations, symbolically.
    Equations {
        #[command(flatten)]
        common: Common,
        /// A LaTeX document instead of plain text.
        #[arg(long)]
        latex: bool,
        /// Print the unknowns' full names (`N_contact_front`) instead of the short ones
        /// (`N_cf`) explained in the legend.
        #[arg(long)]
        full_names: bool,
    },
    /// The reduced system M U = R at a state and its solution space.
    Reduce(Common),
    /// Optimal wheel torques.
    #[command(after_help = EXIT_STATUS)]
    Optimize {
        #[command(flatten)]
        common: Common,
        /// `paper`, `exact`, `equal_torques` or a chain file (RON).
        #[arg(long, default_value = "paper")]
        chain: String,
        /// The slip measure to minimise [default: paper, or the chain file's `measure`].
        #[arg(long, value_enum)]
        measure: Option<Measure>,
        /// Also recover and print every internal joint force and the per-part residual.
        #[arg(long)]
        internal: bool,
    },
    /// The climbing envelope: the friction each strategy needs over a step or stairs of each
    /// height, and the largest height climbed for each friction coefficient.
    Climb {
        #[command(flatten)]
        common: Common,
        /// `step` or `stairs`.
        #[arg(long, default_value = "step")]
        obstacle: String,
        /// Stairs: tread length, m.
        #[arg(long, default_value_t = 0.3)]
        run: f64,
        /// Stairs: number of steps.
        #[arg(long, default_value_t = 3)]
        count: u64,
        /// Heights H0:H1:DH (both ends included), in metres or wheel radii (`0.5r:4r:0.5r`).
        #[arg(long, default_value = "0.5r:4r:0.5r")]
        heights: String,
        /// Friction coefficients for the largest height climbed.
        #[arg(long, default_value = "0.5,0.8,1.0")]
        mu: String,
        /// Comma list of `equal_torques`, `paper`, `exact` or chain files.
        #[arg(long, default_value = "equal_torques,paper,exact")]
        chains: String,
        /// Distance between stations, m [default: a tenth of the wheel radius].
        #[arg(long)]
        spacing: Option<f64>,
        /// Bisection steps of the search for the largest height.
        #[arg(long, default_value_t = 6)]
        refine: usize,
        /// Also write a tidy table, one row per height and strategy, to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also draw the envelope (required friction against height): PREFIX.svg, PREFIX.png.
        #[arg(long, value_name = "PREFIX")]
        plot: Option<PathBuf>,
        /// Replace an existing CSV file.
        #[arg(long)]
        force: bool,
    },
    /// Median microseconds per state of the reduction and of a chain, on one core (the plan
    /// built once outside the timed loop): for sizing a rover's controller.
    Bench {
        #[command(flatten)]
        common: Common,
        /// `paper`, `exact`, `equal_torques` or a chain file (RON).
        #[arg(long, default_value = "exact")]
        chain: String,
        /// Timed runs.
        #[arg(long, default_value_t = 200)]
        repeat: usize,
    },
    /// Gradeability: the steepest uphill, downhill and cross slopes held with each friction
    /// coefficient and the motor limits, and the tip-over angles.
    Grade {
        #[command(flatten)]
        common: Common,
        /// Friction coefficients.
        #[arg(long, default_value = "0.5,0.8,1.0")]
        mu: String,
        /// `paper`, `exact`, `equal_torques` or a chain file (RON).
        #[arg(long, default_value = "exact")]
        chain: String,
    },
    /// Several models side by side: the required friction over a terrain (`--terrain`), or
    /// the largest step climbed per friction coefficient (`--obstacle step`).
    Compare {
        /// The model files (two or more).
        #[arg(required = true, num_args = 2..)]
        models: Vec<PathBuf>,
        /// Overrides a parameter in every model, NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE")]
        param: Vec<String>,
        /// A terrain to traverse (else the climb over `--obstacle`).
        #[arg(long)]
        terrain: Option<String>,
        /// Traverse: first station, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        from: f64,
        /// Traverse: last station, m.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        to: f64,
        /// Traverse: distance between stations, m.
        #[arg(long, default_value_t = 0.01)]
        step: f64,
        /// Climb: the obstacle (`step`).
        #[arg(long, default_value = "step")]
        obstacle: String,
        /// Climb: heights H0:H1:DH, in metres or wheel radii.
        #[arg(long, default_value = "0.5r:4r:0.5r")]
        heights: String,
        /// Climb: friction coefficients.
        #[arg(long, default_value = "0.5,0.8,1.0")]
        mu: String,
        /// Comma list of `equal_torques`, `paper`, `exact` or chain files.
        #[arg(long, default_value = "equal_torques,exact")]
        chains: String,
        /// Also write a tidy table, one row per model, to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also draw one curve per model (required friction along the path, or the climbing
        /// envelope): PREFIX.svg, PREFIX.png.
        #[arg(long, value_name = "PREFIX")]
        plot: Option<PathBuf>,
        /// Replace an existing CSV file.
        #[arg(long)]
        force: bool,
        /// Machine-readable JSON output.
        #[arg(long)]
        json: bool,
    },
    /// A grid of designs over model parameters, one row of metrics per design, on all cores.
    Sweep {
        /// The model file (RON).
        model: PathBuf,
        /// A parameter's values, NAME=A:B:STEP (both ends included) or NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=A:B:STEP", required = true)]
        param: Vec<String>,
        /// `climb`, `gradeability` or `traverse`.
        #[arg(long)]
        metric: String,
        /// climb: heights H0:H1:DH, in metres or wheel radii.
        #[arg(long, default_value = "0.5r:4r:0.5r")]
        heights: String,
        /// climb, gradeability: friction coefficients.
        #[arg(long, default_value = "0.5,0.8,1.0")]
        mu: String,
        /// Comma list of `equal_torques`, `paper`, `exact` or chain files.
        #[arg(long, default_value = "equal_torques,exact")]
        chains: String,
        /// traverse: the terrain.
        #[arg(long)]
        terrain: Option<String>,
        /// traverse: first station, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        from: f64,
        /// traverse: last station, m.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        to: f64,
        /// traverse: distance between stations, m.
        #[arg(long, default_value_t = 0.01)]
        step: f64,
        /// Also write a tidy table, one row per design, to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Replace an existing CSV file.
        #[arg(long)]
        force: bool,
        /// Run a grid larger than 1,000 designs.
        #[arg(long)]
        yes: bool,
        /// Machine-readable JSON output.
        #[arg(long)]
        json: bool,
    },
    /// The rover in its pose as a MuJoCo model (MJCF), with the optimal torques as the
    /// actuators' controls (keyframe `qs_pose`): placed on a terrain (`--terrain`, `--at`) or
    /// a state on the plane of its contact points.
    Export {
        #[command(flatten)]
        common: Common,
        /// The MJCF file to write.
        #[arg(long, value_name = "OUT.xml")]
        mjcf: PathBuf,
        /// The terrain: a shorthand (`step:at=0.5,height=0.1`) or a terrain file; without it,
        /// the state stands on the plane through its contact points.
        #[arg(long)]
        terrain: Option<String>,
        /// World x of the root frame's origin on the terrain, m.
        #[arg(
            long,
            default_value_t = 0.0,
            allow_negative_numbers = true,
            requires = "terrain"
        )]
        at: f64,
        /// World y of the root frame's origin, m.
        #[arg(
            long,
            default_value_t = 0.0,
            allow_negative_numbers = true,
            requires = "terrain"
        )]
        y: f64,
        /// Heading about the world vertical, rad.
        #[arg(
            long,
            default_value_t = 0.0,
            allow_negative_numbers = true,
            requires = "terrain"
        )]
        heading: f64,
        /// `paper`, `exact`, `equal_torques` or a chain file (RON): the torques exported.
        #[arg(long, default_value = "exact")]
        chain: String,
        /// Friction coefficient of the wheels.
        #[arg(long, default_value_t = 1.0)]
        mu: f64,
        /// Replace an existing file (a symbolic link is never written through).
        #[arg(long)]
        force: bool,
        /// Where a wheel is in a step's corner, export the torques that climb it (the ground
        /// contact released) instead of those that hold the rover still on both points.
        #[arg(long, requires = "terrain")]
        climbing: bool,
    },
    /// The rover placed on a terrain at one station: pose, contacts and optimal torques.
    Place {
        #[command(flatten)]
        common: Common,
        #[command(flatten)]
        ground: Ground,
        /// World x of the root frame's origin, m.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        at: f64,
    },
    /// The rover swept over a terrain: placement, lift-off and optimal torques per position.
    Traverse {
        #[command(flatten)]
        common: Common,
        #[command(flatten)]
        ground: Ground,
        /// First station (world x of the root frame's origin), m.
        #[arg(long, allow_negative_numbers = true)]
        from: f64,
        /// Last station, m.
        #[arg(long, allow_negative_numbers = true)]
        to: f64,
        /// Distance between stations, m.
        #[arg(long)]
        step: f64,
        /// Also write a tidy table, one row per position, to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also draw the required friction along the path: PREFIX.svg and PREFIX.png.
        #[arg(long, value_name = "PREFIX")]
        plot: Option<PathBuf>,
        /// With --plot: side views of the rover at these stations (comma list, m):
        /// PREFIX_view_<S>.svg and .png.
        #[arg(long, value_name = "S,S,...", requires = "plot")]
        view: Option<String>,
        /// Also write an animated GIF of the whole traversal (side views, at most 200 frames).
        #[arg(long, value_name = "FILE.gif")]
        animate: Option<PathBuf>,
        /// Replace existing CSV or picture files.
        #[arg(long)]
        force: bool,
    },
    /// The joint freedoms to add so that a hyperstatic model becomes isostatic (mobility kept),
    /// or with `--check` whether a model is isostatic with the intended mobility.
    #[command(
        after_help = "Exit status: 0 done (with --check: valid), 1 error, 2 usage, 4 --check: not valid"
    )]
    Relax {
        #[command(flatten)]
        common: Common,
        /// Largest number of suggestions (1 to 50).
        #[arg(long, default_value_t = 3)]
        max: usize,
        /// Write the relaxed model (suggestion --pick) to this file.
        #[arg(long)]
        write: Option<PathBuf>,
        /// Which suggestion --write writes, from 1.
        #[arg(long, default_value_t = 1)]
        pick: usize,
        /// Replace an existing --write file (a symbolic link is never written through).
        #[arg(long)]
        force: bool,
        /// Check that the model is isostatic with mobility --mobility (and so minimal) instead.
        #[arg(long)]
        check: bool,
        /// The intended mobility for --check.
        #[arg(long, default_value_t = 1)]
        mobility: usize,
    },
    /// Pictures of the slip measure over a 2-dimensional solution space (the paper's Fig. 6).
    Space {
        #[command(flatten)]
        common: Common,
        /// Output prefix: writes PREFIX.svg, PREFIX.png, PREFIX_section.svg, PREFIX_section.png.
        #[arg(long, default_value = "space")]
        output: PathBuf,
        /// Grid points per axis, 3 to 2000.
        #[arg(long, default_value_t = 161, value_parser = clap::value_parser!(u16).range(3..=2000))]
        resolution: u16,
        /// Replace existing picture files (a symbolic link is never written through).
        #[arg(long)]
        force: bool,
    },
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
    // Usage errors end here with status 2, `--help` and `--version` with 0.
    let cli = Cli::parse();
    unwrapped_errors_unless_terminal();
    let mut out = Out::default();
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
        Command::Equations {
            common,
            latex,
            full_names,
        } => inspect::equations(&common, latex, full_names, out).map(|()| Exit::Success),
        Command::Reduce(c) => inspect::reduce(&c, out).map(|()| Exit::Success),
        Command::Optimize {
            common,
            chain,
            measure,
            internal,
        } => optimize::optimize(&common, &chain, measure, internal, out),
        Command::Climb {
            common,
            obstacle,
            run,
            count,
            heights,
            mu,
            chains,
            spacing,
            refine,
            csv,
            plot,
            force,
        } => climb::run(
            &common,
            &climb::Request {
                obstacle: &obstacle,
                run,
                count,
                heights: &heights,
                mus: &mu,
                chains: &chains,
                spacing,
                refine,
                csv: csv.as_deref(),
                plot: plot.as_deref(),
                force,
            },
            out,
        ),
        Command::Bench {
            common,
            chain,
            repeat,
        } => bench::run(&common, &chain, repeat, out),
        Command::Grade { common, mu, chain } => grade::run(&common, &mu, &chain, out),
        Command::Compare {
            models,
            param,
            terrain,
            from,
            to,
            step,
            obstacle,
            heights,
            mu,
            chains,
            csv,
            plot,
            force,
            json,
        } => compare::run(
            &compare::Request {
                models: &models,
                params: &param
                    .iter()
                    .map(|a| parse_param(a))
                    .collect::<Result<Vec<_>>>()?,
                terrain: terrain.as_deref(),
                range: (from, to, step),
                obstacle: &obstacle,
                heights: &heights,
                mus: &mu,
                chains: &chains,
                csv: csv.as_deref(),
                plot: plot.as_deref(),
                force,
                json,
            },
            out,
        ),
        Command::Sweep {
            model,
            param,
            metric,
            heights,
            mu,
            chains,
            terrain,
            from,
            to,
            step,
            csv,
            force,
            yes,
            json,
        } => sweep::run(
            &sweep::Request {
                model: &model,
                params: &param,
                metric: &metric,
                heights: &heights,
                mus: &mu,
                chains: &chains,
                terrain: terrain.as_deref(),
                range: (from, to, step),
                csv: csv.as_ref(),
                force,
                yes,
                json,
            },
            out,
        ),
        Command::Export {
            common,
            mjcf,
            terrain,
            at,
            y,
            heading,
            chain,
            mu,
            force,
            climbing,
        } => export::run(
            &common,
            &export::Request {
                mjcf,
                terrain: terrain.as_deref(),
                station: (at, y, heading),
                chain: &chain,
                mu,
                force,
                climbing,
            },
            out,
        ),
        Command::Place { common, ground, at } => traverse::place(
            &common,
            &traverse::Path {
                terrain: &ground.terrain,
                y: ground.y,
                heading: ground.heading,
            },
            at,
            &ground.chains,
            out,
        ),
        Command::Traverse {
            common,
            ground,
            from,
            to,
            step,
            csv,
            plot,
            view,
            animate,
            force,
        } => traverse::traverse(
            &common,
            &traverse::Path {
                terrain: &ground.terrain,
                y: ground.y,
                heading: ground.heading,
            },
            (from, to, step),
            &ground.chains,
            traverse::Outputs {
                csv: csv.as_deref(),
                plot: plot.as_deref(),
                view: view.as_deref(),
                animate: animate.as_deref(),
                force,
            },
            out,
        ),
        Command::Relax {
            common,
            max,
            write,
            pick,
            force,
            check,
            mobility,
        } => relax::relax(
            &common,
            &relax::Request {
                max,
                write,
                pick,
                force,
                check,
                mobility,
            },
            out,
        ),
        Command::Space {
            common,
            output,
            resolution,
            force,
        } => space::space(&common, &output, usize::from(resolution), force, out)
            .map(|()| Exit::Success),
    }
}

/// The model of `c` and its state.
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

fn load(c: &Common) -> Result<(Pipeline, State)> {
    let parameters = c
        .param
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
    let pipeline = Pipeline::load_with(&c.model, &parameters)?;
    let sets: Vec<&str> = c.set.iter().map(String::as_str).collect();
    let state = pipeline.state(c.state.as_deref(), &sets)?;
    Ok((pipeline, state))
}
