//! The `quasistatic` command: mobility, equations, reduction, optimal torques and pictures of
//! the solution space, for a robot given as a RON model file.

mod plot;

use clap::{Args, Parser, Subcommand};
use miette::{IntoDiagnostic, Result};
use quasistatic::optimize::{Chain, ChainReport, ChainStatus};
use quasistatic::statics::{ReducedSystem, SolutionSpace, UnknownKind};
use quasistatic::{Error, Pipeline};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(
    name = "quasistatic",
    version,
    about = "Quasi-static force models and optimal wheel torques for passively suspended rovers"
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
    /// Machine-readable JSON output.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Grübler's count and the rank-based mobility and hyperstatism analysis.
    Mobility(Common),
    /// The per-part equilibrium equations, symbolically.
    Equations {
        #[command(flatten)]
        common: Common,
        /// LaTeX instead of plain text.
        #[arg(long)]
        latex: bool,
    },
    /// The reduced system M U = R at a state and its solution space.
    Reduce(Common),
    /// Optimal wheel torques.
    Optimize {
        #[command(flatten)]
        common: Common,
        /// `paper`, `exact` or a chain file (RON).
        #[arg(long, default_value = "paper")]
        chain: String,
        /// Also recover and print every internal joint force and the per-part residual.
        #[arg(long)]
        internal: bool,
    },
    /// Pictures of the slip measure over a 2-dimensional solution space (the paper's Fig. 6).
    Space {
        #[command(flatten)]
        common: Common,
        /// Output prefix: writes PREFIX.svg, PREFIX.png, PREFIX_section.svg, PREFIX_section.png.
        #[arg(long, default_value = "space")]
        output: PathBuf,
        /// Grid points per axis.
        #[arg(long, default_value_t = 161)]
        resolution: usize,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Mobility(c) => mobility(&c),
        Command::Equations { common, latex } => equations(&common, latex),
        Command::Reduce(c) => reduce(&c),
        Command::Optimize {
            common,
            chain,
            internal,
        } => optimize(&common, &chain, internal),
        Command::Space {
            common,
            output,
            resolution,
        } => space(&common, &output, resolution),
    }
}

fn load(c: &Common) -> Result<(Pipeline, quasistatic::model::State)> {
    let pipeline = Pipeline::load(&c.model)?;
    let sets: Vec<&str> = c.set.iter().map(String::as_str).collect();
    let state = pipeline.state(c.state.as_deref(), &sets)?;
    Ok((pipeline, state))
}

fn print_json(v: &Value) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(v).into_diagnostic()?);
    Ok(())
}

fn mobility(c: &Common) -> Result<()> {
    let (p, state) = load(c)?;
    let report = p.mobility(&state)?;
    if c.json {
        return print_json(&serde_json::to_value(&report).into_diagnostic()?);
    }
    println!("model {}", report.model);
    println!("Grübler: {}", report.grubler.formula);
    let by_dof: Vec<String> = report
        .grubler
        .joints_by_dof
        .iter()
        .map(|(f, n)| format!("f{f} = {n}"))
        .collect();
    println!(
        "  parts n = {}, joints: {}",
        report.grubler.parts,
        by_dof.join(", ")
    );
    let r = &report.rank;
    println!(
        "rank analysis: {} equations, {} constraint components, rank {}",
        r.equations, r.constraints, r.rank
    );
    println!("  mobility     {} (equations - rank)", r.mobility);
    println!("  hyperstatism {} (constraints - rank)", r.hyperstatism);
    println!(
        "  MO = mobility - hyperstatism = {} - {} = {}",
        r.mobility,
        r.hyperstatism,
        r.mobility as i64 - r.hyperstatism as i64
    );
    println!(
        "  internal forces determinate: {}",
        if r.internal_forces_determinate {
            "yes"
        } else {
            "no"
        }
    );
    if !r.redundant_joints.is_empty() {
        println!(
            "  joints in a redundancy: {}",
            r.redundant_joints.join(", ")
        );
    }
    println!(
        "unknowns: {} external, {} actuators, {} internal ({} in all)",
        report.unknowns.external,
        report.unknowns.actuators,
        report.unknowns.internal,
        report.unknowns.external + report.unknowns.actuators + report.unknowns.internal
    );
    for f in &report.findings {
        println!("- {f}");
    }
    Ok(())
}

fn equations(c: &Common, latex: bool) -> Result<()> {
    let (p, state) = load(c)?;
    let eqs = p.plan.equations();
    // The equations are symbolic; a state is still checked so that --set typos are reported.
    let _ = state;
    if c.json {
        let list: Vec<Value> = eqs
            .equations
            .iter()
            .map(|e| {
                json!({
                    "name": eqs.equation_name(e),
                    "terms": e.terms.iter().map(|(col, coef)| json!({"unknown": eqs.unknowns[*col].name, "coefficient": eqs.pool.to_text(*coef)})).collect::<Vec<_>>(),
                    "constant": eqs.pool.to_text(e.constant),
                })
            })
            .collect();
        return print_json(&json!({
            "model": p.model.name,
            "equations": list,
            "unknowns": eqs.unknowns,
            "interest": eqs.interest,
        }));
    }
    if latex {
        print!("{}", eqs.to_latex());
    } else {
        println!(
            "{} equations, {} unknowns ({} of interest, {} internal); moments about each part's centre of mass, in the body frame",
            eqs.equations.len(),
            eqs.unknowns.len(),
            eqs.interest,
            eqs.internal()
        );
        print!("{}", eqs.to_text());
    }
    Ok(())
}

fn kind_name(k: UnknownKind) -> &'static str {
    match k {
        UnknownKind::Normal => "normal",
        UnknownKind::Tangential => "tangential",
        UnknownKind::Lateral => "lateral",
        UnknownKind::Torque => "torque",
        UnknownKind::Force => "force",
        UnknownKind::Moment => "moment",
    }
}

fn reduced_and_space(
    p: &Pipeline,
    state: &quasistatic::model::State,
) -> Result<(ReducedSystem, SolutionSpace)> {
    let reduced = p.reduce(state)?;
    let unknowns = &p.plan.equations().unknowns[..p.plan.interest()];
    let space = reduced.solution_space(unknowns).map_err(Error::from)?;
    Ok((reduced, space))
}

fn reduce(c: &Common) -> Result<()> {
    let (p, state) = load(c)?;
    let (reduced, space) = reduced_and_space(&p, &state)?;
    let unknowns = &p.plan.equations().unknowns[..p.plan.interest()];
    let names: Vec<&str> = unknowns.iter().map(|u| u.name.as_str()).collect();
    let dense = reduced.m();
    let m_rows: Vec<Vec<f64>> = (0..reduced.rows)
        .map(|i| dense[i * reduced.cols..(i + 1) * reduced.cols].to_vec())
        .collect();
    if c.json {
        let affine: serde_json::Map<String, Value> = unknowns
            .iter()
            .zip(&space.affine)
            .map(|(u, a)| {
                let coefs: serde_json::Map<String, Value> = space
                    .free
                    .iter()
                    .zip(&a.coefficients)
                    .map(|(&f, &v)| (names[f].to_string(), json!(v)))
                    .collect();
                (
                    u.name.clone(),
                    json!({"offset": a.offset, "coefficients": coefs}),
                )
            })
            .collect();
        return print_json(&json!({
            "model": p.model.name,
            "rows": reduced.rows,
            "cols": reduced.cols,
            "rank": space.rank,
            "solution_dim": space.dimension,
            "consistent": space.consistent,
            "unknowns": unknowns.iter().map(|u| json!({"name": u.name, "part": u.part, "joint": u.joint, "kind": kind_name(u.kind)})).collect::<Vec<_>>(),
            "M": m_rows,
            "R": reduced.r,
            "free": space.free.iter().map(|&f| names[f]).collect::<Vec<_>>(),
            "affine": affine,
        }));
    }
    println!(
        "model {}: M is {}x{} of rank {}; the solution space has dimension {}",
        p.model.name, reduced.rows, reduced.cols, space.rank, space.dimension
    );
    if !space.consistent {
        println!(
            "warning: M U = R has no exact solution here (residual {:.3e})",
            space.residual
        );
    }
    println!("columns:");
    for (k, u) in unknowns.iter().enumerate() {
        println!(
            "  {k:>3} {:<28} {:<10} part {}",
            u.name,
            kind_name(u.kind),
            u.part
        );
    }
    println!("M | R:");
    for (row, r) in m_rows.iter().zip(&reduced.r) {
        let cells: Vec<String> = row.iter().map(|x| format!("{x:>9.4}")).collect();
        println!("  {} | {r:>10.4}", cells.join(" "));
    }
    let free: Vec<&str> = space.free.iter().map(|&f| names[f]).collect();
    println!(
        "U in terms of the free unknowns {} (the paper's eqs. 12-13):",
        free.join(", ")
    );
    for (k, (u, a)) in unknowns.iter().zip(&space.affine).enumerate() {
        if space.free.contains(&k) {
            continue;
        }
        let offset = if a.offset.abs() < 5e-7 { 0.0 } else { a.offset };
        let mut s = format!("{offset:.6}");
        for (f, coef) in free.iter().zip(&a.coefficients) {
            if coef.abs() > 1e-12 {
                s.push_str(&format!(
                    " {} {:.6}*{f}",
                    if *coef < 0.0 { "-" } else { "+" },
                    coef.abs()
                ));
            }
        }
        println!("  {} = {s}", u.name);
    }
    Ok(())
}

fn load_chain(spec: &str) -> Result<Chain> {
    match spec {
        "paper" => Ok(Chain::paper()),
        "exact" => Ok(Chain::exact()),
        file => {
            let text = std::fs::read_to_string(file).map_err(|e| {
                miette::miette!(
                    help = "give `paper`, `exact` or the path of a chain file",
                    "cannot read chain file {file}: {e}"
                )
            })?;
            Ok(Chain::from_ron(&text, file).map_err(Error::from)?)
        }
    }
}

fn optimize(c: &Common, chain: &str, internal: bool) -> Result<()> {
    let (p, state) = load(c)?;
    let chain = load_chain(chain)?;
    let report = p.optimize(&state, &chain)?;
    let internal_forces = if internal {
        Some(internal_table(&p, &state, &report)?)
    } else {
        None
    };
    if c.json {
        let torques: serde_json::Map<String, Value> = report
            .torques
            .iter()
            .map(|(k, v)| (k.clone(), json!(v)))
            .collect();
        let contacts: serde_json::Map<String, Value> = report
            .contacts
            .iter()
            .map(|w| {
                let mut o = json!({"contact": w.contact, "normal": w.normal, "tangential": w.tangential, "ratio": w.ratio});
                if let Some(l) = w.lateral {
                    o["lateral"] = json!(l);
                }
                if let Some(r) = w.rolling_coefficient {
                    o["rolling_coefficient"] = json!(r);
                }
                (w.wheel.clone(), o)
            })
            .collect();
        let mut v = json!({
            "model": p.model.name,
            "status": report.status,
            "max_ratio": report.max_ratio,
            "torques": torques,
            "contacts": contacts,
            "stages": report.stages,
            "reference": report.reference,
            "infeasibility": report.infeasibility,
            "rolling": report.rolling,
        });
        if let Some((forces, worst)) = &internal_forces {
            v["internal"] = json!(
                forces
                    .iter()
                    .map(|(n, x)| json!({"name": n, "value": x}))
                    .collect::<Vec<_>>()
            );
            v["max_relative_residual"] = json!(worst);
        }
        return print_json(&v);
    }
    println!(
        "model {}: {}",
        p.model.name,
        match report.status {
            ChainStatus::Solved => "solved",
            ChainStatus::Infeasible => "infeasible",
            ChainStatus::NotConverged => "not converged",
            _ => "failed",
        }
    );
    println!("max |T|/N = {:.6}", report.max_ratio);
    if let Some(c) = &report.reference {
        println!(
            "{} optimum in [{:.6}, {:.6}]{}",
            if c.certified {
                "certified"
            } else {
                "uncertified bounds on the"
            },
            c.lower,
            c.upper,
            if c.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", c.note)
            }
        );
    }
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>9}",
        "wheel", "N", "T", "L", "|T|/N"
    );
    for w in &report.contacts {
        let l = w
            .lateral
            .map(|l| format!("{l:>10.4}"))
            .unwrap_or_else(|| format!("{:>10}", "-"));
        println!(
            "{:<20} {:>10.4} {:>10.4} {l} {:>9.5}",
            w.wheel, w.normal, w.tangential, w.ratio
        );
    }
    println!("{:<20} {:>10}", "motor", "torque");
    for (j, t) in &report.torques {
        println!("{j:<20} {t:>10.5}");
    }
    println!(
        "{:<20} {:<16} {:>12} {:>6} {:>10}  note",
        "stage", "status", "f", "iter", "µs"
    );
    for s in &report.stages {
        let f = s
            .objective
            .map(|f| format!("{f:>12.6}"))
            .unwrap_or_else(|| format!("{:>12}", "-"));
        println!(
            "{:<20} {:<16} {f} {:>6} {:>10.1}  {}",
            s.name,
            format!("{:?}", s.status).to_lowercase(),
            s.iterations,
            s.micros,
            s.note
        );
    }
    if let Some(inf) = &report.infeasibility {
        println!(
            "infeasible: least relative violation {:.6}; binding: {}",
            inf.least_violation,
            inf.binding.join(", ")
        );
    }
    if let Some(r) = &report.rolling {
        println!(
            "rolling resistance: {} linearisation(s), last change {:.2e}",
            r.iterations, r.change
        );
    }
    if let Some((forces, worst)) = internal_forces {
        println!("internal joint forces (largest relative per-part residual {worst:.2e}):");
        for (n, x) in forces {
            println!("  {n:<32} {x:>12.5}");
        }
    }
    Ok(())
}

type InternalTable = (Vec<(String, f64)>, f64);

fn internal_table(
    p: &Pipeline,
    state: &quasistatic::model::State,
    report: &ChainReport,
) -> Result<InternalTable> {
    let (all, worst) = p.internal_forces(state, report)?;
    let interest = p.plan.interest();
    Ok((all.into_iter().skip(interest).collect(), worst))
}

fn space(c: &Common, output: &Path, resolution: usize) -> Result<()> {
    let (p, state) = load(c)?;
    if resolution < 3 {
        return Err(miette::miette!("--resolution must be at least 3"));
    }
    let settings = quasistatic::optimize::ChainSettings::default();
    let problem = quasistatic::optimize::problem_at(&p.model, &p.plan, &state, &[], &settings)
        .map_err(Error::from)?;
    let space = &problem.space;
    if space.dimension != 2 {
        return Err(miette::miette!(
            help = "`space` draws a plane: use a model whose torques have two degrees of freedom, such as models/three_wheels.ron",
            "the solution space of {} has dimension {}, not 2",
            p.model.name,
            space.dimension
        ));
    }
    let unknowns = &p.plan.equations().unknowns[..p.plan.interest()];
    let (fx, fy) = (space.free[0], space.free[1]);
    let limits: Vec<f64> = p.plan.motor_limits().to_vec();
    let motor_cols: Vec<usize> = (0..unknowns.len())
        .filter(|&k| unknowns[k].kind == UnknownKind::Torque)
        .collect();
    let limit_of = |col: usize| motor_cols.iter().position(|&c| c == col).map(|k| limits[k]);
    let report = p.optimize(&state, &Chain::exact())?;
    let opt = (report.status == ChainStatus::Solved)
        .then(|| (report.unknowns[fx], report.unknowns[fy], report.max_ratio));
    let span = |col: usize, centre: f64| {
        limit_of(col)
            .map(|l| (-1.5 * l, 1.5 * l))
            .unwrap_or((centre - 2.0, centre + 2.0))
    };
    let (x0, x1) = span(fx, opt.map(|o| o.0).unwrap_or(0.0));
    let (y0, y1) = span(fy, opt.map(|o| o.1).unwrap_or(0.0));
    let n = resolution;
    let xs: Vec<f64> = (0..n)
        .map(|i| x0 + (x1 - x0) * i as f64 / (n - 1) as f64)
        .collect();
    let ys: Vec<f64> = (0..n)
        .map(|i| y0 + (y1 - y0) * i as f64 / (n - 1) as f64)
        .collect();
    let mut values = Vec::with_capacity(n * n);
    let mut over = Vec::with_capacity(n * n);
    let eval = |x: f64, y: f64| -> (f64, bool, Vec<(String, f64)>) {
        let u = space.at(&[x, y]);
        // The solution-space coordinates are the free unknowns themselves.
        let z = [x, y];
        let ratios: Vec<(String, f64)> = (0..problem.wheels.len())
            .map(|i| {
                (
                    format!("{} ({})", problem.wheels[i].part, problem.wheels[i].contact),
                    problem.ratio(i, &z),
                )
            })
            .collect();
        let f = ratios.iter().map(|r| r.1).fold(0.0, f64::max);
        let over = motor_cols
            .iter()
            .zip(&limits)
            .any(|(&c, &l)| u[c].abs() > l);
        (f, over, ratios)
    };
    for &y in &ys {
        for &x in &xs {
            let (f, o, _) = eval(x, y);
            values.push(f);
            over.push(o);
        }
    }
    let section_y = opt.map(|o| o.1).unwrap_or(0.5 * (y0 + y1));
    let section: Vec<(f64, Vec<(String, f64)>)> =
        xs.iter().map(|&x| (x, eval(x, section_y).2)).collect();
    let label = |col: usize| format!("{} [N m]", unknowns[col].name);
    let sample = plot::SpaceSample {
        title: format!(
            "{}: max |T_i|/N_i over the solution space{}",
            p.model.name,
            c.state
                .as_ref()
                .map(|s| format!(" (state {s})"))
                .unwrap_or_default()
        ),
        x_label: label(fx),
        y_label: label(fy),
        xs,
        ys,
        values,
        over_limit: over,
        optimum: opt,
        section_y,
        section,
    };
    let with_suffix = |suffix: &str, ext: &str| {
        let mut s = output.as_os_str().to_os_string();
        s.push(suffix);
        s.push(ext);
        PathBuf::from(s)
    };
    let mut written = Vec::new();
    for ext in [".svg", ".png"] {
        let a = with_suffix("", ext);
        plot::render_space(&sample, &a)
            .map_err(|e| miette::miette!("cannot write {}: {e}", a.display()))?;
        let b = with_suffix("_section", ext);
        plot::render_section(&sample, &b)
            .map_err(|e| miette::miette!("cannot write {}: {e}", b.display()))?;
        written.push(a);
        written.push(b);
    }
    if c.json {
        return print_json(&json!({
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "optimum": opt.map(|(x, y, f)| json!({"x": x, "y": y, "max_ratio": f})),
            "x": unknowns[fx].name,
            "y": unknowns[fy].name,
        }));
    }
    for w in &written {
        println!("wrote {}", w.display());
    }
    if let Some((x, y, f)) = opt {
        println!(
            "optimum: {} = {x:.5}, {} = {y:.5}, max |T|/N = {f:.6}",
            unknowns[fx].name, unknowns[fy].name
        );
    }
    Ok(())
}
