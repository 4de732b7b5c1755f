//! The commands that show the model's structure: `mobility` (Grübler's count and the rank
//! analysis), `equations` (the per-part equilibrium, symbolically) and `reduce` (`M U = R` at a
//! state and its solution space).

use miette::{IntoDiagnostic, Result};
use quasistatic::statics::equations::{self, COMPONENTS, Names, PartFrame};
use quasistatic::statics::{ReducedSystem, SolutionSpace, UnknownKind};
use quasistatic::{Error, Pipeline};
use serde_json::{Value, json};

use crate::out::{Out, outln};
use crate::{Common, load};

pub fn mobility(c: &Common, out: &mut Out) -> Result<()> {
    let (p, state) = load(c)?;
    let report = p.mobility(&state)?;
    if c.format.json {
        return out.json(&serde_json::to_value(&report).into_diagnostic()?);
    }
    outln!(out, "model {}", report.model);
    outln!(out, "Grübler: {}", report.grubler.formula);
    let by_dof: Vec<String> = report
        .grubler
        .joints_by_dof
        .iter()
        .map(|(f, n)| format!("f{f} = {n}"))
        .collect();
    outln!(
        out,
        "  parts n = {}, joints: {}",
        report.grubler.parts,
        by_dof.join(", ")
    );
    let r = &report.rank;
    outln!(
        out,
        "rank analysis: {} equations, {} constraint components, rank {}",
        r.equations,
        r.constraints,
        r.rank
    );
    outln!(out, "  mobility     {} (equations - rank)", r.mobility);
    outln!(
        out,
        "  hyperstatism {} (constraints - rank)",
        r.hyperstatism
    );
    outln!(
        out,
        "  MO = mobility - hyperstatism = {} - {} = {}",
        r.mobility,
        r.hyperstatism,
        r.mobility as i64 - r.hyperstatism as i64
    );
    // "Determinate" is said of every reaction: internal forces that follow from ground forces
    // which themselves cannot be found are not determinate either.
    let determinate = r.all_reactions_determinate && r.internal_forces_determinate;
    outln!(
        out,
        "  reactions determinate: {}",
        if determinate {
            "yes (every joint force follows from equilibrium)".to_string()
        } else if r.redundant_joints.is_empty() {
            "no: the internal joint forces are not determined by the ground forces and torques"
                .to_string()
        } else {
            format!(
                "no: the reactions of {} cannot be found from equilibrium",
                r.redundant_joints.join(", ")
            )
        }
    );
    outln!(
        out,
        "unknowns: {} external, {} actuators, {} internal ({} in all)",
        report.unknowns.external,
        report.unknowns.actuators,
        report.unknowns.internal,
        report.unknowns.external + report.unknowns.actuators + report.unknowns.internal
    );
    for f in &report.findings {
        outln!(out, "- {f}");
    }
    for l in &report.loops {
        outln!(
            out,
            "loop {}: independent {}; follow from the closure: {} ({})",
            l.name,
            l.independent.join(", "),
            l.dependent.join(", "),
            if l.chosen {
                "chosen by the framework: declare them under `loops` to choose"
            } else {
                "declared"
            }
        );
    }
    Ok(())
}

pub fn equations(c: &Common, latex: bool, full_names: bool, out: &mut Out) -> Result<()> {
    let (p, state) = load(c)?;
    let eqs = p.plan().equations();
    let names = if full_names {
        Names::Full
    } else {
        Names::Short
    };
    if c.format.json {
        // The printed equations, each coefficient as text and as its value at the state (no
        // rolling resistance).
        let display = eqs.display();
        let values = eqs.symbol_values(p.model(), &state.values);
        let value = |id| display.pool.eval(id, &values);
        let list: Vec<Value> = display
            .equations
            .iter()
            .map(|e| {
                let terms: Vec<Value> = e
                    .terms
                    .iter()
                    .map(|&(col, coef)| {
                        json!({
                            "unknown": eqs.unknowns()[col].name,
                            "short": eqs.unknowns()[col].short,
                            "coefficient": display.pool.to_text(coef),
                            "value": value(coef),
                        })
                    })
                    .collect();
                json!({
                    "name": format!("{}.{}", eqs.part_names()[e.part.0], COMPONENTS[e.component]),
                    "part": eqs.part_names()[e.part.0],
                    "component": COMPONENTS[e.component],
                    "axes": match display.frames[e.part.0] {
                        PartFrame::Body => "body",
                        PartFrame::Own => "own",
                    },
                    "text": format!("{} = 0", equations::line(eqs, &display.pool, e, names)),
                    "terms": terms,
                    "constant": display.pool.to_text(e.constant),
                    "constant_value": value(e.constant),
                })
            })
            .collect();
        let known: Vec<Value> = display
            .pool
            .aliases_in(&display.expressions())
            .into_iter()
            .map(|a| {
                json!({
                    "name": display.pool.alias(a),
                    "definition": display.pool.definition(a, false),
                    "value": value(a),
                })
            })
            .collect();
        return out.json(&json!({
            "model": p.model().name(),
            "state": state.values,
            "equations": list,
            "known": known,
            "unknowns": eqs.unknowns(),
            "interest": eqs.interest(),
        }));
    }
    if latex {
        out.raw(&eqs.to_latex(names));
    } else {
        outln!(out, "model {}", p.model().name());
        out.raw(&eqs.to_text(names));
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
    let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
    let space = reduced.solution_space(unknowns).map_err(Error::from)?;
    Ok((reduced, space))
}

pub fn reduce(c: &Common, out: &mut Out) -> Result<()> {
    let (p, state) = load(c)?;
    let (reduced, space) = reduced_and_space(&p, &state)?;
    let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
    let names: Vec<&str> = unknowns.iter().map(|u| u.name.as_str()).collect();
    let dense = reduced.m();
    if c.format.json {
        // Streamed to standard output as it is serialised: the dense `M` of a 10,000-part
        // model is never copied into rows nor held as a JSON tree (which took 6.8 GB).
        let report = ReduceJson {
            model: p.model().name(),
            rows: reduced.rows(),
            cols: reduced.cols(),
            rank: space.rank,
            solution_dim: space.dimension,
            consistent: space.consistent,
            unknowns: unknowns
                .iter()
                .map(|u| UnknownJson {
                    name: &u.name,
                    part: &u.part,
                    joint: &u.joint,
                    kind: kind_name(u.kind),
                })
                .collect(),
            m: Rows {
                values: &dense,
                cols: reduced.cols(),
            },
            r: reduced.r(),
            free: space.free.iter().map(|&f| names[f]).collect(),
            affine: Affine {
                names: &names,
                space: &space,
            },
        };
        return out.stream_json(&report);
    }
    outln!(
        out,
        "model {}: M is {}x{} of rank {}; the solution space has dimension {}",
        p.model().name(),
        reduced.rows(),
        reduced.cols(),
        space.rank,
        space.dimension
    );
    if !space.consistent {
        outln!(
            out,
            "warning: M U = R has no exact solution here (residual {:.3e})",
            space.residual
        );
    }
    outln!(out, "columns:");
    for (k, u) in unknowns.iter().enumerate() {
        outln!(
            out,
            "  {k:>3} {:<28} {:<10} part {}",
            u.name,
            kind_name(u.kind),
            u.part
        );
    }
    outln!(out, "M | R:");
    for (row, r) in dense.chunks(reduced.cols().max(1)).zip(reduced.r()) {
        let cells: Vec<String> = row.iter().map(|x| format!("{x:>9.4}")).collect();
        outln!(out, "  {} | {r:>10.4}", cells.join(" "));
    }
    let free: Vec<&str> = space.free.iter().map(|&f| names[f]).collect();
    outln!(
        out,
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
        outln!(out, "  {} = {s}", u.name);
    }
    Ok(())
}

/// `reduce --json`, serialised as it is written (see [`Out::stream_json`]).
#[derive(serde::Serialize)]
struct ReduceJson<'a> {
    model: &'a str,
    rows: usize,
    cols: usize,
    rank: usize,
    solution_dim: usize,
    consistent: bool,
    unknowns: Vec<UnknownJson<'a>>,
    #[serde(rename = "M")]
    m: Rows<'a>,
    #[serde(rename = "R")]
    r: &'a [f64],
    free: Vec<&'a str>,
    affine: Affine<'a>,
}

/// One column of `M`.
#[derive(serde::Serialize)]
struct UnknownJson<'a> {
    name: &'a str,
    part: &'a str,
    joint: &'a str,
    kind: &'static str,
}

/// A dense row-major matrix as a list of rows, each serialised from the matrix itself.
struct Rows<'a> {
    values: &'a [f64],
    cols: usize,
}

impl serde::Serialize for Rows<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let rows = self.values.len().checked_div(self.cols).unwrap_or(0);
        let mut seq = s.serialize_seq(Some(rows))?;
        for row in self.values.chunks(self.cols.max(1)).take(rows) {
            seq.serialize_element(row)?;
        }
        seq.end()
    }
}

/// Every unknown as `offset + sum coefficients * free`, by name.
struct Affine<'a> {
    names: &'a [&'a str],
    space: &'a SolutionSpace,
}

impl serde::Serialize for Affine<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        /// One unknown's form.
        struct Form<'b>(&'b Affine<'b>, &'b quasistatic::statics::AffineForm);
        impl serde::Serialize for Form<'_> {
            fn serialize<S: serde::Serializer>(
                &self,
                s: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("offset", &self.1.offset)?;
                m.serialize_entry("coefficients", &Coefficients(self.0, self.1))?;
                m.end()
            }
        }
        /// One unknown's coefficients by free torque.
        struct Coefficients<'b>(&'b Affine<'b>, &'b quasistatic::statics::AffineForm);
        impl serde::Serialize for Coefficients<'_> {
            fn serialize<S: serde::Serializer>(
                &self,
                s: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                let mut m = s.serialize_map(Some(self.1.coefficients.len()))?;
                for (&f, v) in self.0.space.free.iter().zip(&self.1.coefficients) {
                    m.serialize_entry(self.0.names[f], v)?;
                }
                m.end()
            }
        }
        let mut m = s.serialize_map(Some(self.space.affine.len()))?;
        for (name, a) in self.names.iter().zip(&self.space.affine) {
            m.serialize_entry(name, &Form(self, a))?;
        }
        m.end()
    }
}
