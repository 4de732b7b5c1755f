//! The command line's arguments, one clap `Args` struct per command, each converting itself
//! into its module's request and running it: `main` only dispatches. The options several
//! commands share are groups of [`shared`], documented there once; the typed values and the
//! parsers of numbers are in [`values`].

pub mod onboard;
pub mod shared;
pub mod values;

pub use onboard::{CompileArgs, ServeArgs};

use crate::out::Out;
use crate::{
    Exit, bench, climb, compare, export, grade, inspect, optimize, parse_param, relax, space,
    sweep, traverse,
};
use clap::Args;
use miette::Result;
use shared::{
    Chain, Chains, Common, Format, Ground, Overwrite, Plot, Stations, Table, default_to, drawing,
    rows,
};
use std::path::PathBuf;
use values::{ClimbObstacle, CompareObstacle, Measure, SweepMetric, number, numbers};

/// The arguments of `quasistatic equations`.
#[derive(Args, Debug)]
pub struct EquationsArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// A LaTeX document instead of plain text.
    #[arg(long)]
    pub latex: bool,
    /// Print the unknowns' full names (`N_contact_front`) instead of the short ones
    /// (`N_cf`) explained in the legend.
    #[arg(long)]
    pub full_names: bool,
}

impl EquationsArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let EquationsArgs {
            common,
            latex,
            full_names,
        } = self;
        inspect::equations(&common, latex, full_names, out).map(|()| Exit::Success)
    }
}

/// The arguments of `quasistatic optimize`.
#[derive(Args, Debug)]
#[command(mut_arg("chain", default_to("paper")))]
pub struct OptimizeArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// `--chain`.
    #[command(flatten)]
    pub chain: Chain,
    /// The slip measure to minimise [default: paper, or the chain file's `measure`].
    #[arg(long, value_enum)]
    pub measure: Option<Measure>,
    /// Also recover and print every internal joint force and the per-part residual.
    #[arg(long)]
    pub internal: bool,
}

impl OptimizeArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let OptimizeArgs {
            common,
            chain: Chain { chain },
            measure,
            internal,
        } = self;
        optimize::optimize(&common, &chain, measure, internal, out)
    }
}

/// The arguments of `quasistatic climb`.
#[derive(Args, Debug)]
#[command(
    mut_arg("csv", rows("height and strategy")),
    mut_arg("plot", drawing("the envelope (required friction against height)"))
)]
pub struct ClimbArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// The obstacle of each height.
    #[arg(long, value_enum, default_value_t = ClimbObstacle::Step)]
    pub obstacle: ClimbObstacle,
    /// Stairs: tread length, m.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub run: f64,
    /// Stairs: number of steps.
    #[arg(long, default_value_t = 3, allow_hyphen_values = true, value_parser = number::<u64>)]
    pub count: u64,
    /// Heights H0:H1:DH (both ends included), in metres or wheel radii (`0.5r:4r:0.5r`).
    #[arg(long, default_value = "0.5r:4r:0.5r", allow_hyphen_values = true, value_parser = numbers)]
    pub heights: String,
    /// Friction coefficients for the largest height climbed.
    #[arg(long, default_value = "0.5,0.8,1.0", allow_hyphen_values = true, value_parser = numbers)]
    pub mu: String,
    /// `--chains`.
    #[command(flatten)]
    pub chains: Chains,
    /// Distance between stations, m [default: a tenth of the wheel radius].
    #[arg(long, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub spacing: Option<f64>,
    /// Bisection steps of the search for the largest height.
    #[arg(long, default_value_t = 6, allow_hyphen_values = true, value_parser = number::<usize>)]
    pub refine: usize,
    /// `--csv`.
    #[command(flatten)]
    pub table: Table,
    /// `--plot`.
    #[command(flatten)]
    pub plot: Plot,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

impl ClimbArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let ClimbArgs {
            common,
            obstacle,
            run,
            count,
            heights,
            mu,
            chains: Chains { chains },
            spacing,
            refine,
            table: Table { csv },
            plot: Plot { plot },
            overwrite: Overwrite { force },
        } = self;
        climb::run(
            &common,
            &climb::Request {
                obstacle: obstacle.with(run, count)?,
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
        )
    }
}

/// The arguments of `quasistatic bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// `--chain`.
    #[command(flatten)]
    pub chain: Chain,
    /// Timed runs.
    #[arg(long, default_value_t = 200, allow_hyphen_values = true, value_parser = number::<usize>)]
    pub repeat: usize,
}

impl BenchArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let BenchArgs {
            common,
            chain: Chain { chain },
            repeat,
        } = self;
        bench::run(&common, &chain, repeat, out)
    }
}

/// The arguments of `quasistatic grade`.
#[derive(Args, Debug)]
pub struct GradeArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// Friction coefficients.
    #[arg(long, default_value = "0.5,0.8,1.0", allow_hyphen_values = true, value_parser = numbers)]
    pub mu: String,
    /// `--chain`.
    #[command(flatten)]
    pub chain: Chain,
}

impl GradeArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let GradeArgs {
            common,
            mu,
            chain: Chain { chain },
        } = self;
        grade::run(&common, &mu, &chain, out)
    }
}

/// The arguments of `quasistatic compare`.
#[derive(Args, Debug)]
#[command(
    mut_arg("from", default_to("0")),
    mut_arg("to", default_to("1")),
    mut_arg("step", default_to("0.01")),
    mut_arg("chains", default_to("equal_torques,exact")),
    mut_arg("csv", rows("model")),
    mut_arg(
        "plot",
        drawing(
            "one curve per model (required friction along the path, or the climbing envelope)"
        )
    )
)]
pub struct CompareArgs {
    /// The model files (two or more).
    #[arg(required = true, num_args = 2..)]
    pub models: Vec<PathBuf>,
    /// Overrides a parameter in every model, NAME=VALUE (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
    /// A terrain to traverse from --from to --to every --step (else the climb over
    /// `--obstacle`).
    #[arg(long)]
    pub terrain: Option<String>,
    /// `--from`, `--to`, `--step`.
    #[command(flatten)]
    pub stations: Stations,
    /// Climb: the obstacle.
    #[arg(long, value_enum, default_value_t = CompareObstacle::Step)]
    pub obstacle: CompareObstacle,
    /// Climb: heights H0:H1:DH, in metres or wheel radii.
    #[arg(long, default_value = "0.5r:4r:0.5r", allow_hyphen_values = true, value_parser = numbers)]
    pub heights: String,
    /// Climb: friction coefficients.
    #[arg(long, default_value = "0.5,0.8,1.0", allow_hyphen_values = true, value_parser = numbers)]
    pub mu: String,
    /// `--chains`.
    #[command(flatten)]
    pub chains: Chains,
    /// `--csv`.
    #[command(flatten)]
    pub table: Table,
    /// `--plot`.
    #[command(flatten)]
    pub plot: Plot,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// `--json`.
    #[command(flatten)]
    pub format: Format,
}

impl CompareArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let CompareArgs {
            models,
            param,
            terrain,
            stations,
            obstacle,
            heights,
            mu,
            chains: Chains { chains },
            table: Table { csv },
            plot: Plot { plot },
            overwrite: Overwrite { force },
            format: Format { json },
        } = self;
        compare::run(
            &compare::Request {
                models: &models,
                params: &param
                    .iter()
                    .map(|a| parse_param(a))
                    .collect::<Result<Vec<_>>>()?,
                terrain: terrain.as_deref(),
                range: stations.range(),
                obstacle: obstacle.into(),
                heights: &heights,
                mus: &mu,
                chains: &chains,
                csv: csv.as_deref(),
                plot: plot.as_deref(),
                force,
                json,
            },
            out,
        )
    }
}

/// The arguments of `quasistatic sweep`.
#[derive(Args, Debug)]
#[command(
    mut_arg("chains", default_to("equal_torques,exact")),
    mut_arg("from", default_to("0")),
    mut_arg("to", default_to("1")),
    mut_arg("step", default_to("0.01")),
    mut_arg("csv", rows("design"))
)]
pub struct SweepArgs {
    /// The model file (RON).
    pub model: PathBuf,
    /// A parameter's values, NAME=A:B:STEP (both ends included) or NAME=VALUE (repeatable).
    #[arg(long = "param", value_name = "NAME=A:B:STEP", required = true)]
    pub param: Vec<String>,
    /// What to compute for each design.
    #[arg(long, value_enum)]
    pub metric: SweepMetric,
    /// climb: heights H0:H1:DH, in metres or wheel radii.
    #[arg(long, default_value = "0.5r:4r:0.5r", allow_hyphen_values = true, value_parser = numbers)]
    pub heights: String,
    /// climb, gradeability: friction coefficients.
    #[arg(long, default_value = "0.5,0.8,1.0", allow_hyphen_values = true, value_parser = numbers)]
    pub mu: String,
    /// `--chains`.
    #[command(flatten)]
    pub chains: Chains,
    /// traverse: the terrain, from --from to --to every --step.
    #[arg(long)]
    pub terrain: Option<String>,
    /// `--from`, `--to`, `--step`.
    #[command(flatten)]
    pub stations: Stations,
    /// `--csv`.
    #[command(flatten)]
    pub table: Table,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// Run a grid larger than 1,000 designs.
    #[arg(long)]
    pub yes: bool,
    /// `--json`.
    #[command(flatten)]
    pub format: Format,
}

impl SweepArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let SweepArgs {
            model,
            param,
            metric,
            heights,
            mu,
            chains: Chains { chains },
            terrain,
            stations,
            table: Table { csv },
            overwrite: Overwrite { force },
            yes,
            format: Format { json },
        } = self;
        sweep::run(
            &sweep::Request {
                model: &model,
                params: &param,
                metric,
                heights: &heights,
                mus: &mu,
                chains: &chains,
                terrain: terrain.as_deref(),
                range: stations.range(),
                csv: csv.as_ref(),
                force,
                yes,
                json,
            },
            out,
        )
    }
}

/// The arguments of `quasistatic export`.
#[derive(Args, Debug)]
#[command(
    mut_arg("y", |a| a.requires("terrain")),
    mut_arg("heading", |a| a.requires("terrain"))
)]
pub struct ExportArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// The MJCF file to write.
    #[arg(long, value_name = "OUT.xml")]
    pub mjcf: PathBuf,
    /// The terrain: a shorthand (`step:at=0.5,height=0.1`) or a terrain file; without it,
    /// the state stands on the plane through its contact points.
    #[arg(long)]
    pub terrain: Option<String>,
    /// World x of the root frame's origin on the terrain, m.
    #[arg(
        long,
        default_value_t = 0.0,
        allow_hyphen_values = true,
        value_parser = number::<f64>,
        requires = "terrain"
    )]
    pub at: f64,
    /// `--y`, `--heading` (with `--terrain`).
    #[command(flatten)]
    pub offset: shared::Offset,
    /// `--chain`.
    #[command(flatten)]
    pub chain: Chain,
    /// Friction coefficient of the wheels.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub mu: f64,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// Where a wheel is in a step's corner, export the torques that climb it (the ground
    /// contact released) instead of those that hold the rover still on both points.
    #[arg(long, requires = "terrain")]
    pub climbing: bool,
}

impl ExportArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let ExportArgs {
            common,
            mjcf,
            terrain,
            at,
            offset: shared::Offset { y, heading },
            chain: Chain { chain },
            mu,
            overwrite: Overwrite { force },
            climbing,
        } = self;
        export::run(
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
        )
    }
}

/// The arguments of `quasistatic place`.
#[derive(Args, Debug)]
pub struct PlaceArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// `--terrain`, `--y`, `--heading`, `--chains`.
    #[command(flatten)]
    pub ground: Ground,
    /// World x of the root frame's origin, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub at: f64,
}

impl PlaceArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let PlaceArgs { common, ground, at } = self;
        traverse::place(
            &common,
            &traverse::Path {
                terrain: &ground.terrain,
                y: ground.offset.y,
                heading: ground.offset.heading,
            },
            at,
            &ground.chains.chains,
            out,
        )
    }
}

/// The arguments of `quasistatic traverse`.
#[derive(Args, Debug)]
#[command(
    mut_arg("csv", rows("position")),
    mut_arg("plot", drawing("the required friction along the path"))
)]
pub struct TraverseArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// `--terrain`, `--y`, `--heading`, `--chains`.
    #[command(flatten)]
    pub ground: Ground,
    /// `--from`, `--to`, `--step`.
    #[command(flatten)]
    pub stations: Stations,
    /// `--csv`.
    #[command(flatten)]
    pub table: Table,
    /// `--plot`.
    #[command(flatten)]
    pub plot: Plot,
    /// With --plot: side views of the rover at these stations (comma list, m):
    /// PREFIX_view_<S>.svg and .png.
    #[arg(
        long,
        value_name = "S,S,...",
        requires = "plot",
        allow_hyphen_values = true,
        value_parser = numbers
    )]
    pub view: Option<String>,
    /// Also write an animated GIF of the whole traversal (side views, at most 200 frames).
    #[arg(long, value_name = "FILE.gif")]
    pub animate: Option<PathBuf>,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

impl TraverseArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let TraverseArgs {
            common,
            ground,
            stations,
            table: Table { csv },
            plot: Plot { plot },
            view,
            animate,
            overwrite: Overwrite { force },
        } = self;
        traverse::traverse(
            &common,
            &traverse::Path {
                terrain: &ground.terrain,
                y: ground.offset.y,
                heading: ground.offset.heading,
            },
            stations.range(),
            &ground.chains.chains,
            traverse::Outputs {
                csv: csv.as_deref(),
                plot: plot.as_deref(),
                view: view.as_deref(),
                animate: animate.as_deref(),
                force,
            },
            out,
        )
    }
}

/// The arguments of `quasistatic relax`.
#[derive(Args, Debug)]
pub struct RelaxArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// Largest number of suggestions (1 to 50).
    #[arg(long, default_value_t = 3, allow_hyphen_values = true, value_parser = number::<usize>)]
    pub max: usize,
    /// Write suggestion --pick into the model file itself (its comments and layout kept, each
    /// change marked with a comment), or, with a FILE, into a new file (or over one with
    /// --force).
    #[arg(long, num_args = 0..=1, value_name = "FILE")]
    pub write: Option<Option<PathBuf>>,
    /// Which suggestion --write writes, from 1.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = number::<usize>)]
    pub pick: usize,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// Check that the model is isostatic with mobility --mobility (and so minimal) instead.
    #[arg(long)]
    pub check: bool,
    /// The intended mobility for --check.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = number::<usize>)]
    pub mobility: usize,
}

impl RelaxArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let RelaxArgs {
            common,
            max,
            write,
            pick,
            overwrite: Overwrite { force },
            check,
            mobility,
        } = self;
        relax::relax(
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
        )
    }
}

/// The arguments of `quasistatic space`.
#[derive(Args, Debug)]
pub struct SpaceArgs {
    /// The model file, its state and `--json`.
    #[command(flatten)]
    pub common: Common,
    /// Output prefix: writes PREFIX.svg, PREFIX.png, PREFIX_section.svg, PREFIX_section.png.
    #[arg(long, default_value = "space")]
    pub output: PathBuf,
    /// Grid points per axis, 3 to 2000.
    #[arg(
        long,
        default_value_t = 161,
        allow_hyphen_values = true,
        value_parser = clap::value_parser!(u16).range(3..=2000)
    )]
    pub resolution: u16,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
}

impl SpaceArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<Exit> {
        let SpaceArgs {
            common,
            output,
            resolution,
            overwrite: Overwrite { force },
        } = self;
        space::space(&common, &output, usize::from(resolution), force, out).map(|()| Exit::Success)
    }
}

/// The formats `import --format` takes.
#[derive(clap::ValueEnum, Debug, Clone, Copy)]
pub enum ImportFormat {
    /// ROS URDF.
    Urdf,
    /// ROS xacro (expanded to URDF).
    Xacro,
    /// Gazebo SDFormat.
    Sdf,
    /// MuJoCo MJCF.
    Mjcf,
}

/// `import`.
#[derive(Args, Debug)]
pub struct ImportArgs {
    /// The description file (URDF, xacro, SDF or MJCF).
    pub file: PathBuf,
    /// Its format (default: from the file name and its root element).
    #[arg(long, value_enum)]
    pub format: Option<ImportFormat>,
    /// The body link (default: the root of the link tree).
    #[arg(long, value_name = "LINK")]
    pub root: Option<String>,
    /// The wheel links, comma-separated globs (default: links with cylinder collision
    /// geometry on a hinge, else links named *wheel*).
    #[arg(long, value_name = "LINK,...", value_delimiter = ',')]
    pub wheels: Vec<String>,
    /// Joints to make passive, comma-separated globs (a fixed or actuated joint freed).
    #[arg(long, value_name = "JOINT,...", value_delimiter = ',')]
    pub passive: Vec<String>,
    /// Joints to lock, comma-separated globs.
    #[arg(long, value_name = "JOINT,...", value_delimiter = ',')]
    pub lock: Vec<String>,
    /// Two rocker joints to couple by a differential (the right turns opposite the left),
    /// for a description that does not close its differential (repeatable).
    #[arg(long, value_name = "LEFT,RIGHT")]
    pub differential: Vec<String>,
    /// A xacro argument, NAME=VALUE (repeatable).
    #[arg(long = "arg", value_name = "NAME=VALUE")]
    pub arg: Vec<String>,
    /// A ROS package's directory for `$(find NAME)`, NAME=DIR (repeatable).
    #[arg(long, value_name = "NAME=DIR")]
    pub package: Vec<String>,
    /// A link's mass in kg, overriding the file's, LINK=KG (repeatable).
    #[arg(long, value_name = "LINK=KG")]
    pub mass: Vec<String>,
    /// The wheels' radius, m, when their geometry does not give it.
    #[arg(long, value_parser = number::<f64>)]
    pub radius: Option<f64>,
    /// The model file to write (default: the model on standard output).
    #[arg(short = 'o', long = "output", value_name = "OUT.ron")]
    pub output: Option<PathBuf>,
    /// `--force`.
    #[command(flatten)]
    pub overwrite: Overwrite,
    /// The model text (unless `-o`) and the diagnosis as JSON.
    #[arg(long)]
    pub json: bool,
}

impl ImportArgs {
    /// Runs the command.
    pub(crate) fn run(self, out: &mut Out) -> Result<crate::Exit> {
        use quasistatic::import::Format;
        let format = self.format.map(|f| match f {
            ImportFormat::Urdf => Format::Urdf,
            ImportFormat::Xacro => Format::Xacro,
            ImportFormat::Sdf => Format::Sdf,
            ImportFormat::Mjcf => Format::Mjcf,
        });
        let settings = crate::import::settings(
            format,
            self.root,
            self.wheels,
            self.passive,
            self.lock,
            &self.differential,
            &self.arg,
            &self.package,
            &self.mass,
            self.radius,
        )?;
        crate::import::run(
            &crate::import::Request {
                file: self.file,
                settings,
                output: self.output,
                force: self.overwrite.force,
                json: self.json,
            },
            out,
        )
    }
}
