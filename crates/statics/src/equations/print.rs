//! Printing the equations for a person: one equation a line, grouped by part, the unknowns in
//! their fixed order under short names explained in a legend, equal coefficients taken out
//! (`0.1*(Fx_ar + Fx_am)`), and a LaTeX document of the same.

use super::{COMPONENTS, Display, DisplayEquation, Equations, MomentPoint, PartFrame, UnknownKind};
pub use quasistatic_model::expr::short_labels;
use quasistatic_model::{ExprId, ExprPool};
use std::fmt::Write as _;

/// Which names the printed equations use for the unknowns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Names {
    /// Short names (`N_cf`), explained in the legend.
    #[default]
    Short,
    /// The full names (`N_contact_front`).
    Full,
}

/// One printed term: its sign, the coefficient's text without the sign (`None` for 1) and the
/// unknown's name.
struct Term {
    negative: bool,
    coefficient: Option<String>,
    name: String,
}

impl Equations {
    /// The printed name of unknown `i`.
    pub fn unknown_label(&self, i: usize, names: Names) -> &str {
        match names {
            Names::Short => &self.unknowns[i].short,
            Names::Full => &self.unknowns[i].name,
        }
    }

    /// The legend of the unknowns, one line per joint: the printed names, what they are and
    /// which frame they are in.
    pub fn legend(&self, names: Names) -> Vec<String> {
        let mut lines = Vec::new();
        let mut i = 0;
        while i < self.unknowns.len() {
            let u = &self.unknowns[i];
            let mut j = i + 1;
            while j < self.unknowns.len()
                && self.unknowns[j].joint == u.joint
                && self.unknowns[j].of_interest == u.of_interest
                && same_group(self.unknowns[j].kind, u.kind)
            {
                j += 1;
            }
            let labels: Vec<&str> = (i..j).map(|k| self.unknown_label(k, names)).collect();
            let what = match u.kind {
                UnknownKind::Normal | UnknownKind::Tangential | UnknownKind::Lateral => format!(
                    "{} (contact of {}): {}, in the contact frame",
                    u.joint,
                    u.part,
                    (i..j)
                        .map(|k| kind_word(self.unknowns[k].kind))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                UnknownKind::Torque => format!(
                    "{}: motor torque about {}, in the frame of {}",
                    u.joint,
                    axis_name(u.dof),
                    u.frame
                ),
                UnknownKind::Force | UnknownKind::Moment => format!(
                    "{}: {} {}, in the frame of {}{}",
                    u.joint,
                    if u.kind == UnknownKind::Force {
                        "reaction force along"
                    } else {
                        "reaction moment about"
                    },
                    (i..j)
                        .map(|k| axis_name(self.unknowns[k].dof))
                        .collect::<Vec<_>>()
                        .join(", "),
                    u.frame,
                    if u.of_interest { " (ground)" } else { "" }
                ),
            };
            lines.push(format!("{:<22} {what}", labels.join(", ")));
            i = j;
        }
        lines
    }

    /// The equations as text: a header, the legend of the unknowns and of the named known
    /// quantities, then each part's equations, one a line (`  Fx: N_cf - g*m*sin(pitch) = 0`).
    pub fn to_text(&self, names: Names) -> String {
        let display = self.display();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} equations, {} unknowns ({} of interest, {} internal)",
            self.equations.len(),
            self.unknowns.len(),
            self.interest,
            self.internal()
        );
        out.push_str(
            "Each part: forces along the body frame's axes and moments about its centre of \
             mass, unless its heading says otherwise; a joint's unknowns act positively on its \
             second part.\n",
        );
        out.push_str(
            "Unknowns (the contact frame: rolling direction, wheel axis, normal; a joint's \
             frame: its axes, fixed to the part named):\n",
        );
        for line in self.legend(names) {
            let _ = writeln!(out, "  {line}");
        }
        let aliases = display.pool.aliases_in(&display.expressions());
        if !aliases.is_empty() {
            out.push_str(
                "Known quantities (s_: a spring's torque; beta_: the vertical in a wheel's \
                 plane, from the wheel's downward direction; q_: the angle of a joint's frame \
                 along the axes of the part printed):\n",
            );
            for a in aliases {
                let name = display.pool.alias(a).unwrap_or_default();
                let _ = writeln!(out, "  {name} = {}", display.pool.definition(a, false));
            }
        }
        let mut part = usize::MAX;
        for e in &display.equations {
            if e.part.0 != part {
                part = e.part.0;
                let _ = writeln!(
                    out,
                    "{}{}:",
                    self.part_names[part],
                    view_note(display.frames[part], &display.points[part])
                );
            }
            let _ = writeln!(
                out,
                "  {}: {} = 0",
                COMPONENTS[e.component],
                line(self, &display.pool, e, names)
            );
        }
        out
    }

    /// The equations as a LaTeX document (`amsmath`, one `aligned` block per part).
    pub fn to_latex(&self, names: Names) -> String {
        let display = self.display();
        let pool = &display.pool;
        let mut out = String::from(
            "\\documentclass{article}\n\\usepackage{amsmath}\n\
             \\usepackage[a4paper,landscape,margin=1cm]{geometry}\n\\begin{document}\n\\small\n",
        );
        let _ = writeln!(
            out,
            "\\noindent {} equations, {} unknowns ({} of interest, {} internal).",
            self.equations.len(),
            self.unknowns.len(),
            self.interest,
            self.internal()
        );
        out.push_str("\\begin{itemize}\n");
        for (i, u) in self.unknowns.iter().enumerate() {
            let _ = writeln!(
                out,
                "\\item ${}$: {} ({})",
                latex_unknown(self.unknown_label(i, names)),
                latex_text(&u.name),
                latex_text(&u.frame)
            );
        }
        out.push_str("\\end{itemize}\n");
        let aliases = pool.aliases_in(&display.expressions());
        if !aliases.is_empty() {
            out.push_str("where\n\\begin{align*}\n");
            for a in aliases {
                let _ = writeln!(
                    out,
                    "{} &= {} \\\\",
                    pool.to_latex(a),
                    pool.definition(a, true)
                );
            }
            out.push_str("\\end{align*}\n");
        }
        let mut part = usize::MAX;
        for e in &display.equations {
            if e.part.0 != part {
                if part != usize::MAX {
                    out.push_str("\\end{aligned}\n\\end{equation*}\n");
                }
                part = e.part.0;
                let _ = writeln!(
                    out,
                    "\\paragraph{{{}{}}}\n\\begin{{equation*}}\n\\begin{{aligned}}",
                    latex_text(&self.part_names[part]),
                    latex_text(&view_note(display.frames[part], &display.points[part]))
                );
            }
            let _ = writeln!(
                out,
                "{}&:\\quad & {} &= 0 \\\\",
                latex_component(COMPONENTS[e.component]),
                latex_line(self, pool, e, names)
            );
        }
        if part != usize::MAX {
            out.push_str("\\end{aligned}\n\\end{equation*}\n");
        }
        out.push_str("\\end{document}\n");
        out
    }
}

impl Display {
    /// Every coefficient and known term of the printed equations.
    pub fn expressions(&self) -> Vec<ExprId> {
        self.equations
            .iter()
            .flat_map(|e| e.terms.iter().map(|t| t.1).chain([e.constant]))
            .collect()
    }
}

/// The left-hand side of a printed equation, the unknowns in their fixed order; terms with
/// the same coefficient (up to sign) are written once: `0.1*(a - b)`.
pub fn line(eqs: &Equations, pool: &ExprPool, e: &DisplayEquation, names: Names) -> String {
    let terms: Vec<Term> = e
        .terms
        .iter()
        .map(|&(c, coef)| {
            let (negative, coefficient) = coefficient_text(pool, coef);
            Term {
                negative,
                coefficient,
                name: eqs.unknown_label(c, names).to_string(),
            }
        })
        .collect();
    let mut out = String::new();
    let mut used = vec![false; terms.len()];
    for i in 0..terms.len() {
        if used[i] {
            continue;
        }
        let group: Vec<usize> = match &terms[i].coefficient {
            Some(c) => (i..terms.len())
                .filter(|&k| !used[k] && terms[k].coefficient.as_deref() == Some(c))
                .collect(),
            None => vec![i],
        };
        for &k in &group {
            used[k] = true;
        }
        let lead = &terms[group[0]];
        let text = if group.len() == 1 {
            match &lead.coefficient {
                Some(c) => format!("{c}*{}", lead.name),
                None => lead.name.clone(),
            }
        } else {
            let mut inner = lead.name.clone();
            for &k in &group[1..] {
                let sign = if terms[k].negative == lead.negative {
                    " + "
                } else {
                    " - "
                };
                let _ = write!(inner, "{sign}{}", terms[k].name);
            }
            format!("{}*({inner})", lead.coefficient.as_deref().unwrap_or("1"))
        };
        push_term(&mut out, lead.negative, &text);
    }
    push_known(&mut out, pool, e.constant, false);
    if out.is_empty() {
        out.push('0');
    }
    out
}

/// Appends the known term's terms, each with its own sign.
fn push_known(out: &mut String, pool: &ExprPool, constant: ExprId, latex: bool) {
    if pool.as_const(constant) == Some(0.0) {
        return;
    }
    for t in pool.sum_terms(constant) {
        let text = if latex {
            pool.to_latex(t)
        } else {
            pool.to_text(t)
        };
        let (negative, text) = signed_text(&text, false);
        push_term(out, negative, &text);
    }
}

/// The sign and the unsigned text of a coefficient, `None` for 1, ready to multiply a name.
fn coefficient_text(pool: &ExprPool, coef: ExprId) -> (bool, Option<String>) {
    match pool.as_const(coef) {
        Some(1.0) => (false, None),
        Some(-1.0) => (true, None),
        _ => {
            let (negative, text) = signed_text(&pool.to_text(coef), true);
            (negative, Some(text))
        }
    }
}

fn latex_line(eqs: &Equations, pool: &ExprPool, e: &DisplayEquation, names: Names) -> String {
    let mut out = String::new();
    for &(c, coef) in &e.terms {
        let name = latex_unknown(eqs.unknown_label(c, names));
        let (negative, text) = match pool.as_const(coef) {
            Some(1.0) => (false, name),
            Some(-1.0) => (true, name),
            _ => {
                let (negative, t) = signed_text(&pool.to_latex(coef), true);
                (negative, format!("{t} \\, {name}"))
            }
        };
        push_term(&mut out, negative, &text);
    }
    push_known(&mut out, pool, e.constant, true);
    if out.is_empty() {
        out.push('0');
    }
    out
}

/// How a part's equations are written, when not as the solver writes them (body axes,
/// moments about the centre of mass).
fn view_note(frame: PartFrame, point: &MomentPoint) -> String {
    match (frame, point) {
        (PartFrame::Body, MomentPoint::CentreOfMass) => String::new(),
        (PartFrame::Own, MomentPoint::CentreOfMass) => " (along its own axes)".into(),
        (PartFrame::Body, MomentPoint::Pivot(p)) => format!(" (moments about {p})"),
        (PartFrame::Own, MomentPoint::Pivot(p)) => {
            format!(" (along its own axes, moments about {p})")
        }
    }
}

/// Unknowns in one legend line: the contact forces of a contact together, the reaction
/// components of a joint together, a motor torque alone.
fn same_group(a: UnknownKind, b: UnknownKind) -> bool {
    use UnknownKind::*;
    let group = |k| match k {
        Normal | Tangential | Lateral => 0,
        Torque => 1,
        Force | Moment => 2,
    };
    group(a) == group(b) && a != Torque
}

fn kind_word(k: UnknownKind) -> &'static str {
    match k {
        UnknownKind::Normal => "normal force",
        UnknownKind::Tangential => "traction",
        UnknownKind::Lateral => "lateral force",
        UnknownKind::Torque => "torque",
        UnknownKind::Force => "force",
        UnknownKind::Moment => "moment",
    }
}

fn axis_name(d: quasistatic_model::Dof) -> &'static str {
    ["x", "y", "z"][d.axis()]
}

/// Splits a leading minus off printed text when it applies to the whole of it: a product, a
/// negation or a number prints its sign first, a sum is wrapped in parentheses when `wrap`
/// (it is about to multiply a name).
fn signed_text(text: &str, wrap: bool) -> (bool, String) {
    if is_sum(text) {
        return (
            false,
            if wrap {
                format!("({text})")
            } else {
                text.into()
            },
        );
    }
    match text.strip_prefix('-') {
        Some(rest) => (true, unwrap_product(rest)),
        None => (false, text.to_string()),
    }
}

/// `(a*b)` as `a*b`: the parentheses a negation put around a product (a sum keeps them).
fn unwrap_product(text: &str) -> String {
    let inner = text
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .filter(|t| balanced(t));
    match inner {
        Some(t) if !is_sum(t) => t.to_string(),
        _ => text.to_string(),
    }
}

/// True when every parenthesis of `text` closes within it, in order.
fn balanced(text: &str) -> bool {
    let mut depth = 0i32;
    for b in text.bytes() {
        match b {
            b'(' => depth += 1,
            b')' => {
                depth -= 1;
                if depth < 0 {
                    return false;
                }
            }
            _ => {}
        }
    }
    depth == 0
}

/// True when printed text has a `+` or ` - ` outside all parentheses.
fn is_sum(text: &str) -> bool {
    let mut depth = 0i32;
    let bytes = text.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'(' | b'{' | b'[' => depth += 1,
            b')' | b'}' | b']' => depth -= 1,
            b'+' if depth == 0 => return true,
            b'-' if depth == 0 && i > 0 && bytes[i - 1] == b' ' => return true,
            _ => {}
        }
    }
    false
}

fn push_term(out: &mut String, negative: bool, text: &str) {
    match (out.is_empty(), negative) {
        (true, true) => {
            out.push('-');
            out.push_str(text);
        }
        (true, false) => out.push_str(text),
        (false, true) => {
            let _ = write!(out, " - {text}");
        }
        (false, false) => {
            let _ = write!(out, " + {text}");
        }
    }
}

/// `Fx_af` as `F_{x,\mathrm{af}}`, `N_cf` as `N_{\mathrm{cf}}`.
fn latex_unknown(name: &str) -> String {
    match name.split_once('_') {
        Some((head, tail)) => {
            let tail = latex_text(tail);
            let mut chars = head.chars();
            match (chars.next(), chars.as_str()) {
                (Some(h), axis) if !axis.is_empty() => format!("{h}_{{{axis},\\mathrm{{{tail}}}}}"),
                _ => format!("{head}_{{\\mathrm{{{tail}}}}}"),
            }
        }
        None => latex_text(name),
    }
}

fn latex_component(c: &str) -> String {
    latex_unknown(&format!("{c}_"))
        .replace(",\\mathrm{}", "")
        .replace("_{\\mathrm{}}", "")
}

/// Text with LaTeX's special characters escaped.
fn latex_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '_' | '&' | '%' | '$' | '#' | '{' | '}' => {
                out.push('\\');
                out.push(ch);
            }
            _ => out.push(ch),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leading_minus_is_split_off_products_only() {
        assert_eq!(signed_text("-0.25", true), (true, "0.25".into()));
        assert_eq!(signed_text("-r*g", true), (true, "r*g".into()));
        assert_eq!(signed_text("-a + b", true), (false, "(-a + b)".into()));
        assert_eq!(
            signed_text("sin(a - b)", true),
            (false, "sin(a - b)".into())
        );
        assert_eq!(
            signed_text("-sin(a - b)", true),
            (true, "sin(a - b)".into())
        );
        assert_eq!(signed_text("-(g*m)", false), (true, "g*m".into()));
        assert_eq!(signed_text("-(a + b)", true), (true, "(a + b)".into()));
        assert_eq!(signed_text("-(a + b)", false), (true, "(a + b)".into()));
        assert_eq!(signed_text("-(a)*(b)", true), (true, "(a)*(b)".into()));
    }
}
