//! Simplification to a canonical trigonometric-polynomial form.
//!
//! [`Simplifier::simplify`] writes an expression as a sum of terms `c * atoms * trig`, where
//! `atoms` is a product of powers of symbols and of opaque subexpressions (a square root, a
//! quotient by a vouched-for non-zero quantity, an `atan2`, ...), and `trig` is at most one
//! `sin(L)` or `cos(L)` of a linear combination `L` of symbols and opaque angles. Products of
//! sines and cosines are turned into sums (`sin a cos b = (sin(a+b) + sin(a-b))/2`), so the
//! form is canonical for trigonometric polynomials: the angle-addition formulas, the
//! Pythagorean identity and rotations composed before they are expanded all come out by
//! themselves (`sin(a)cos(b) - cos(a)sin(b)` is `sin(a - b)`, `sin(a)^2 + cos(a)^2` is `1`).
//! The result is then rebuilt for reading: terms grouped by their sine or cosine, pairs such
//! as `sin(p + r)/2 + sin(p - r)/2` written back as the product `sin(p)cos(r)`, common factors
//! taken out, and kept only when it prints no larger than the original.
//!
//! Soundness: the rewriting is exact for every real value of the symbols, so only expressions
//! that [stay finite](ExprPool::stays_finite) are simplified (a term that cancels might
//! otherwise have carried a NaN); a quotient is split only when its divisor is vouched for
//! as non-zero, and no division is ever introduced. Coefficients are floating-point sums;
//! one that is within a few rounding errors of the magnitudes that made it (`0.1*3 - 0.3`) is
//! taken as zero, so a simplified expression evaluates to the original to rounding.
//! Expansion can grow as the product of the numbers of terms; past [`MAX_TERMS`] terms the
//! subexpression is kept as it is (an opaque atom), so simplification stays linear in the
//! size of the graph.

use super::{ExprId, ExprPool, Func, Node};
use std::collections::HashMap;

/// Largest number of terms a canonical form may have; a larger subexpression is kept whole.
pub const MAX_TERMS: usize = 96;

/// Relative size, in units of rounding, under which a summed coefficient counts as zero.
const ROUNDING: f64 = 64.0 * f64::EPSILON;

/// A number that compares and hashes by its bit pattern (`-0.0` as `0.0`).
#[derive(Debug, Clone, Copy)]
struct Num(f64);

impl Num {
    fn bits(self) -> u64 {
        if self.0 == 0.0 { 0 } else { self.0.to_bits() }
    }
}

impl PartialEq for Num {
    fn eq(&self, other: &Num) -> bool {
        self.bits() == other.bits()
    }
}
impl Eq for Num {}
impl std::hash::Hash for Num {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.bits().hash(state)
    }
}
impl PartialOrd for Num {
    fn partial_cmp(&self, other: &Num) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Num {
    fn cmp(&self, other: &Num) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// A linear combination of angles: `sum(c_i * base_i) + constant`, bases in id order.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Angle {
    terms: Vec<(ExprId, Num)>,
    constant: Num,
}

impl Angle {
    fn combine(&self, other: &Angle, sign: f64) -> Angle {
        let mut terms: Vec<(ExprId, Num)> =
            Vec::with_capacity(self.terms.len() + other.terms.len());
        let (mut i, mut j) = (0, 0);
        while i < self.terms.len() || j < other.terms.len() {
            let a = self.terms.get(i);
            let b = other.terms.get(j);
            let (id, c) = match (a, b) {
                (Some(&(x, cx)), Some(&(y, cy))) if x == y => {
                    i += 1;
                    j += 1;
                    (x, cx.0 + sign * cy.0)
                }
                (Some(&(x, cx)), Some(&(y, _))) if x < y => {
                    i += 1;
                    (x, cx.0)
                }
                (Some(&(x, cx)), None) => {
                    i += 1;
                    (x, cx.0)
                }
                (_, Some(&(y, cy))) => {
                    j += 1;
                    (y, sign * cy.0)
                }
                (None, None) => break,
            };
            if c != 0.0 {
                terms.push((id, Num(c)));
            }
        }
        Angle {
            terms,
            constant: Num(self.constant.0 + sign * other.constant.0),
        }
    }

    fn halved(&self) -> Angle {
        Angle {
            terms: self
                .terms
                .iter()
                .map(|&(b, c)| (b, Num(0.5 * c.0)))
                .collect(),
            constant: Num(0.5 * self.constant.0),
        }
    }

    fn negated(&self) -> Angle {
        Angle {
            terms: self.terms.iter().map(|&(b, c)| (b, Num(-c.0))).collect(),
            constant: Num(-self.constant.0),
        }
    }

    /// The sign-canonical form (first coefficient positive) and whether it was negated.
    fn canonical(self) -> (Angle, bool) {
        match self.terms.first() {
            Some(&(_, c)) if c.0 < 0.0 => (self.negated(), true),
            _ => (self, false),
        }
    }
}

/// `sin` or `cos` of an angle.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Trig {
    sine: bool,
    angle: Angle,
}

/// A product of atoms (id, power; negative powers only for vouched non-zero atoms) and at most
/// one sine or cosine.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Mono {
    atoms: Vec<(ExprId, i32)>,
    trig: Option<Trig>,
}

impl Mono {
    fn one() -> Mono {
        Mono {
            atoms: Vec::new(),
            trig: None,
        }
    }
}

/// A coefficient with the sum of the magnitudes that made it, to tell rounding noise from zero.
#[derive(Debug, Clone, Copy)]
struct Coef {
    value: f64,
    magnitude: f64,
}

impl Coef {
    fn new(v: f64) -> Coef {
        Coef {
            value: v,
            magnitude: v.abs(),
        }
    }

    fn is_noise(self) -> bool {
        self.value == 0.0 || self.value.abs() <= ROUNDING * self.magnitude
    }
}

/// A canonical form: terms sorted by monomial, merged, none zero.
type Poly = Vec<(Mono, Coef)>;

/// A product of atoms and its number, the cofactor of a sine or cosine.
type Cofactor = (Vec<(ExprId, i32)>, f64);

/// Merges like monomials of `terms` and drops zero coefficients.
fn normalise(mut terms: Vec<(Mono, Coef)>) -> Poly {
    terms.sort_by(|a, b| a.0.cmp(&b.0));
    let mut out: Poly = Vec::with_capacity(terms.len());
    for (m, c) in terms {
        match out.last_mut() {
            Some((lm, lc)) if *lm == m => {
                lc.value += c.value;
                lc.magnitude += c.magnitude;
            }
            _ => out.push((m, c)),
        }
    }
    out.retain(|(_, c)| !c.is_noise());
    out
}

/// The value of `sin` or `cos` of a constant angle, exact at zero.
fn trig_value(sine: bool, x: f64) -> f64 {
    match (sine, x == 0.0) {
        (true, true) => 0.0,
        (false, true) => 1.0,
        (true, false) => x.sin(),
        (false, false) => x.cos(),
    }
}

/// `coefficient * (sin or cos)(angle)` as terms, with the angle made sign-canonical and a
/// constant angle evaluated.
fn trig_term(atoms: Vec<(ExprId, i32)>, sine: bool, angle: Angle, c: Coef) -> (Mono, Coef) {
    if angle.terms.is_empty() {
        let v = trig_value(sine, angle.constant.0);
        let coef = Coef {
            value: c.value * v,
            magnitude: c.magnitude * v.abs(),
        };
        return (Mono { atoms, trig: None }, coef);
    }
    let (angle, negated) = angle.canonical();
    let flip = if negated && sine { -1.0 } else { 1.0 };
    let coef = Coef {
        value: flip * c.value,
        magnitude: c.magnitude,
    };
    let trig = Some(Trig { sine, angle });
    (Mono { atoms, trig }, coef)
}

/// Multiplies two atom lists (sorted by id), dropping zero powers.
fn mul_atoms(a: &[(ExprId, i32)], b: &[(ExprId, i32)]) -> Vec<(ExprId, i32)> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(&(x, p)), Some(&(y, q))) if x == y => {
                if p + q != 0 {
                    out.push((x, p + q));
                }
                i += 1;
                j += 1;
            }
            (Some(&(x, p)), Some(&(y, _))) if x < y => {
                out.push((x, p));
                i += 1;
            }
            (Some(&x), None) => {
                out.push(x);
                i += 1;
            }
            (_, Some(&y)) => {
                out.push(y);
                j += 1;
            }
            (None, None) => break,
        }
    }
    out
}

/// The product of two monomials, as one or two terms (product-to-sum for two trig factors).
fn mul_mono(a: &Mono, ca: Coef, b: &Mono, cb: Coef, out: &mut Vec<(Mono, Coef)>) {
    let atoms = mul_atoms(&a.atoms, &b.atoms);
    let c = Coef {
        value: ca.value * cb.value,
        magnitude: ca.magnitude * cb.magnitude,
    };
    match (&a.trig, &b.trig) {
        (None, None) => out.push((Mono { atoms, trig: None }, c)),
        (Some(t), None) | (None, Some(t)) => out.push((
            Mono {
                atoms,
                trig: Some(t.clone()),
            },
            c,
        )),
        (Some(x), Some(y)) => {
            let half = Coef {
                value: 0.5 * c.value,
                magnitude: 0.5 * c.magnitude,
            };
            let minus = x.angle.combine(&y.angle, -1.0);
            let plus = x.angle.combine(&y.angle, 1.0);
            let neg = Coef {
                value: -half.value,
                magnitude: half.magnitude,
            };
            // sin x sin y = (cos(x-y) - cos(x+y))/2; cos x cos y = (cos(x-y) + cos(x+y))/2;
            // sin x cos y = (sin(x+y) + sin(x-y))/2; cos x sin y = (sin(x+y) - sin(x-y))/2.
            let terms = match (x.sine, y.sine) {
                (true, true) => [(false, minus, half), (false, plus, neg)],
                (false, false) => [(false, minus, half), (false, plus, half)],
                (true, false) => [(true, plus, half), (true, minus, half)],
                (false, true) => [(true, plus, half), (true, minus, neg)],
            };
            for (sine, angle, c) in terms {
                out.push(trig_term(atoms.clone(), sine, angle, c));
            }
        }
    }
}

/// Simplifies expressions of one pool, remembering the canonical form of every node it has
/// seen, so that shared subexpressions are expanded once.
#[derive(Debug, Default)]
pub struct Simplifier {
    /// Canonical form of a node, or `None` when it is kept whole.
    forms: HashMap<ExprId, Option<Poly>>,
    /// The rebuilt form of nodes kept whole (their operands simplified).
    opaque: HashMap<ExprId, ExprId>,
    /// The simplified result of each root.
    done: HashMap<ExprId, ExprId>,
    /// The printed size of nodes measured so far.
    sizes: HashMap<ExprId, u64>,
}

impl Simplifier {
    /// A simplifier with nothing remembered.
    pub fn new() -> Simplifier {
        Simplifier::default()
    }

    /// The simplified form of `id`: equal to it for every value of its symbols (to rounding),
    /// and never larger when printed (counted in printed nodes). Expressions that may not stay finite are returned as
    /// they are.
    pub fn simplify(&mut self, pool: &mut ExprPool, id: ExprId) -> ExprId {
        if let Some(&done) = self.done.get(&id) {
            return done;
        }
        let out = if pool.stays_finite(id) && pool.as_const(id).is_none() {
            self.simplify_finite(pool, id)
        } else {
            id
        };
        self.done.insert(id, out);
        out
    }

    fn simplify_finite(&mut self, pool: &mut ExprPool, id: ExprId) -> ExprId {
        self.forms_upto(pool, id);
        let built = match self.forms.get(&id).cloned().flatten() {
            Some(poly) => rebuild(pool, &poly),
            None => self.atom(pool, id),
        };
        let keep = built != id
            && pool.stays_finite(built)
            && self.printed_size(pool, built) <= self.printed_size(pool, id);
        if keep { built } else { id }
    }

    /// The number of nodes `id` prints, shared subexpressions counted each time they print
    /// (a named node as one), saturating: a measure of its printed length that costs one
    /// step a node, remembered across calls.
    pub(super) fn printed_size(&mut self, pool: &ExprPool, id: ExprId) -> u64 {
        let mut stack = vec![(id, false)];
        while let Some((e, expanded)) = stack.pop() {
            if self.sizes.contains_key(&e) {
                continue;
            }
            let node = pool.node(e);
            if pool.is_named(e) || matches!(node, Node::Const(_) | Node::Symbol(_)) {
                self.sizes.insert(e, 1);
                continue;
            }
            if !expanded {
                stack.push((e, true));
                stack.extend(node.children().map(|c| (c, false)));
                continue;
            }
            let size = node.children().fold(1u64, |s, c| {
                s.saturating_add(self.sizes.get(&c).copied().unwrap_or(1))
            });
            self.sizes.insert(e, size);
        }
        self.sizes.get(&id).copied().unwrap_or(1)
    }

    /// Computes the canonical forms of `root` and of every node it depends on, children first
    /// (explicit stack, no recursion on the depth of the graph).
    fn forms_upto(&mut self, pool: &mut ExprPool, root: ExprId) {
        let mut stack = vec![(root, false)];
        while let Some((id, expanded)) = stack.pop() {
            if self.forms.contains_key(&id) {
                continue;
            }
            if !expanded {
                stack.push((id, true));
                for c in pool.node(id).children() {
                    if !self.forms.contains_key(&c) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let form = self.form_of(pool, id);
            let form = form.filter(|p| p.len() <= MAX_TERMS);
            self.forms.insert(id, form);
        }
    }

    /// The canonical form of `id`, its operands' forms being known.
    fn form_of(&mut self, pool: &mut ExprPool, id: ExprId) -> Option<Poly> {
        let node = pool.node(id);
        let child = |s: &Simplifier, c: ExprId| s.forms.get(&c).cloned().flatten();
        match node {
            Node::Const(v) if v.is_finite() => Some(if v == 0.0 {
                Vec::new()
            } else {
                vec![(Mono::one(), Coef::new(v))]
            }),
            Node::Symbol(_) => Some(atom_poly(id, 1)),
            // A named quantity stays whole, so that it prints as its name.
            _ if pool.is_named(id) => Some(atom_poly(self.atom(pool, id), 1)),
            Node::Neg(a) => child(self, a).map(|p| scale(&p, -1.0)),
            Node::Add(a, b) => {
                let (pa, pb) = (child(self, a)?, child(self, b)?);
                let mut all = pa;
                all.extend(pb);
                Some(normalise(all))
            }
            Node::Mul(a, b) => {
                let (pa, pb) = (child(self, a)?, child(self, b)?);
                mul(&pa, &pb)
            }
            Node::Div(a, b) => {
                let pa = child(self, a)?;
                if let Some(c) = pool.as_const(b).filter(|c| *c != 0.0 && c.is_finite()) {
                    return Some(scale(&pa, 1.0 / c));
                }
                if !pool.nonzero[b.index()] {
                    return Some(atom_poly(self.atom(pool, id), 1));
                }
                let denominator = self.atom(pool, b);
                pool.assume_nonzero(denominator);
                mul(&pa, &atom_poly(denominator, -1))
            }
            Node::Pow(a, b) => match (child(self, a), pool.as_const(b)) {
                (Some(pa), Some(k)) if k == k.trunc() && (2.0..=4.0).contains(&k) => {
                    let mut out = pa.clone();
                    for _ in 1..(k as i32) {
                        out = mul(&out, &pa)?;
                    }
                    Some(out)
                }
                _ => Some(atom_poly(self.atom(pool, id), 1)),
            },
            Node::Call(f @ (Func::Sin | Func::Cos), a) => {
                match child(self, a).and_then(|p| linear(&p)) {
                    Some(angle) => {
                        let (m, c) = trig_term(Vec::new(), f == Func::Sin, angle, Coef::new(1.0));
                        Some(normalise(vec![(m, c)]))
                    }
                    None => Some(atom_poly(self.atom(pool, id), 1)),
                }
            }
            _ => Some(atom_poly(self.atom(pool, id), 1)),
        }
    }

    /// `id` kept whole as an atom, with its operands simplified.
    fn atom(&mut self, pool: &mut ExprPool, id: ExprId) -> ExprId {
        if let Some(&a) = self.opaque.get(&id) {
            return a;
        }
        let node = pool.node(id);
        let out = match node {
            Node::Const(_) | Node::Symbol(_) => id,
            _ => {
                let kids: Vec<ExprId> = node.children().collect();
                let new: Vec<ExprId> = kids.iter().map(|&c| self.operand(pool, c)).collect();
                if new == kids {
                    id
                } else {
                    let rebuilt = match node {
                        Node::Neg(_) => pool.neg(new[0]),
                        Node::Add(..) => pool.add(new[0], new[1]),
                        Node::Mul(..) => pool.mul(new[0], new[1]),
                        Node::Div(..) => pool.div(new[0], new[1]),
                        Node::Pow(..) => pool.pow(new[0], new[1]),
                        Node::Call(f, _) => pool.call(f, new[0]),
                        Node::Atan2(..) => pool.atan2(new[0], new[1]),
                        Node::Const(_) | Node::Symbol(_) => id,
                    };
                    if pool.nonzero[id.index()] {
                        pool.assume_nonzero(rebuilt);
                    }
                    if let Some(name) = pool.alias(id).map(str::to_string) {
                        pool.set_alias(rebuilt, &name);
                    }
                    // The negation of a named node keeps printing as `-name`.
                    if let Some(name) = pool.negated_aliases.get(&id).cloned() {
                        pool.negated_aliases.insert(rebuilt, name);
                    }
                    rebuilt
                }
            }
        };
        self.opaque.insert(id, out);
        out
    }

    /// The simplified form of an operand of an opaque node.
    fn operand(&mut self, pool: &mut ExprPool, c: ExprId) -> ExprId {
        match self.forms.get(&c).cloned().flatten() {
            Some(poly) => {
                let built = rebuild(pool, &poly);
                if pool.nonzero[c.index()] {
                    pool.assume_nonzero(built);
                }
                if pool.stays_finite(c) && !pool.stays_finite(built) {
                    c
                } else {
                    built
                }
            }
            None => self.atom(pool, c),
        }
    }
}

fn atom_poly(id: ExprId, power: i32) -> Poly {
    vec![(
        Mono {
            atoms: vec![(id, power)],
            trig: None,
        },
        Coef::new(1.0),
    )]
}

fn scale(p: &Poly, s: f64) -> Poly {
    let out: Poly = p
        .iter()
        .map(|(m, c)| {
            (
                m.clone(),
                Coef {
                    value: s * c.value,
                    magnitude: s.abs() * c.magnitude,
                },
            )
        })
        .collect();
    if s == 0.0 { Vec::new() } else { out }
}

fn mul(a: &Poly, b: &Poly) -> Option<Poly> {
    if a.len().saturating_mul(b.len()) > 4 * MAX_TERMS * MAX_TERMS {
        return None;
    }
    let mut out = Vec::with_capacity(a.len() * b.len());
    for (ma, ca) in a {
        for (mb, cb) in b {
            mul_mono(ma, *ca, mb, *cb, &mut out);
        }
    }
    let out = normalise(out);
    (out.len() <= MAX_TERMS).then_some(out)
}

/// The linear combination a canonical form stands for, if it is one: each term a constant or
/// a single atom to the first power (an angle may be a symbol or an opaque expression).
fn linear(p: &Poly) -> Option<Angle> {
    let mut terms = Vec::new();
    let mut constant = 0.0;
    for (m, c) in p {
        if m.trig.is_some() {
            return None;
        }
        match m.atoms.as_slice() {
            [] => constant += c.value,
            [(id, 1)] => terms.push((*id, Num(c.value))),
            _ => return None,
        }
    }
    terms.sort_by_key(|t| t.0);
    Some(Angle {
        terms,
        constant: Num(constant),
    })
}

/// Rebuilds a canonical form as an expression that reads well.
fn rebuild(pool: &mut ExprPool, poly: &Poly) -> ExprId {
    let (products, rest) = pair_products(pool, poly);
    // Group by the trigonometric factor, keeping the first-seen order.
    let mut groups: Vec<(Option<Trig>, Vec<Cofactor>)> = Vec::new();
    for (m, c) in &rest {
        let cofactor = (m.atoms.clone(), c.value);
        match groups.iter_mut().find(|(t, _)| *t == m.trig) {
            Some((_, list)) => list.push(cofactor),
            None => groups.push((m.trig.clone(), vec![cofactor])),
        }
    }
    let mut items = Vec::new();
    for (trig, cofactors) in groups {
        let sum = factored_sum(pool, &cofactors);
        let item = match trig {
            None => sum,
            Some(t) => {
                let f = trig_expr(pool, &t);
                pool.mul(sum, f)
            }
        };
        items.push(item);
    }
    items.extend(products);
    pool.sum(&items)
}

/// `sin` or `cos` of `angle` made sign-canonical: the trig factor and the sign it carries.
fn signed_trig(sine: bool, angle: Angle) -> (Trig, f64) {
    let (angle, negated) = angle.canonical();
    (
        Trig { sine, angle },
        if negated && sine { -1.0 } else { 1.0 },
    )
}

/// Writes pairs of terms back as products of sines and cosines where that separates their
/// angles: `cos(p - r)/2 + cos(p + r)/2` is `cos(p)*cos(r)`. Two terms pair when they have the
/// same atoms, the same kind of trigonometric factor, coefficients of equal size, and angles
/// `A + B` and `A - B` whose half-sum `A` and half-difference `B` use no more angles between
/// them than the pair did. Returns the products, as expressions, and the terms left.
fn pair_products(pool: &mut ExprPool, poly: &Poly) -> (Vec<ExprId>, Vec<(Mono, Coef)>) {
    let mut used = vec![false; poly.len()];
    let mut products = Vec::new();
    for i in 0..poly.len() {
        let (mi, ci) = &poly[i];
        let Some(ti) = &mi.trig else { continue };
        if used[i] {
            continue;
        }
        for j in i + 1..poly.len() {
            let (mj, cj) = &poly[j];
            let Some(tj) = &mj.trig else { continue };
            if used[j] || tj.sine != ti.sine || mj.atoms != mi.atoms {
                continue;
            }
            let same = (ci.value - cj.value).abs() <= ROUNDING * ci.value.abs();
            let opposite = (ci.value + cj.value).abs() <= ROUNDING * ci.value.abs();
            if !same && !opposite {
                continue;
            }
            let a = ti.angle.combine(&tj.angle, 1.0).halved();
            let b = ti.angle.combine(&tj.angle, -1.0).halved();
            let before = ti.angle.terms.len().max(tj.angle.terms.len());
            if a.terms.is_empty() || b.terms.is_empty() || a.terms.len() + b.terms.len() > before {
                continue;
            }
            // c cos(A+B) + c cos(A-B) = 2c cos A cos B; c cos(A+B) - c cos(A-B) = -2c sin A sin B;
            // c sin(A+B) + c sin(A-B) = 2c sin A cos B; c sin(A+B) - c sin(A-B) = 2c cos A sin B.
            let (sa, sb, k) = match (ti.sine, same) {
                (false, true) => (false, false, 2.0),
                (false, false) => (true, true, -2.0),
                (true, true) => (true, false, 2.0),
                (true, false) => (false, true, 2.0),
            };
            let (fa, ka) = signed_trig(sa, a);
            let (fb, kb) = signed_trig(sb, b);
            let scale = product(pool, &mi.atoms, k * ka * kb * ci.value);
            let ea = trig_expr(pool, &fa);
            let eb = trig_expr(pool, &fb);
            let ab = pool.mul(ea, eb);
            products.push(pool.mul(scale, ab));
            used[i] = true;
            used[j] = true;
            break;
        }
    }
    let rest = poly
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(t, _)| t.clone())
        .collect();
    (products, rest)
}

/// `sin` or `cos` of an angle, as an expression.
fn trig_expr(pool: &mut ExprPool, t: &Trig) -> ExprId {
    let mut parts = Vec::new();
    for &(b, c) in &t.angle.terms {
        let k = pool.constant(c.0);
        parts.push(pool.mul(k, b));
    }
    if t.angle.constant.0 != 0.0 {
        parts.push(pool.constant(t.angle.constant.0));
    }
    let arg = pool.sum(&parts);
    pool.call(if t.sine { Func::Sin } else { Func::Cos }, arg)
}

/// A product of atoms times a number.
fn product(pool: &mut ExprPool, atoms: &[(ExprId, i32)], c: f64) -> ExprId {
    let mut num = pool.constant(c);
    let mut den: Option<ExprId> = None;
    for &(a, p) in atoms {
        for _ in 0..p.unsigned_abs() {
            if p > 0 {
                num = pool.mul(num, a);
            } else {
                den = Some(match den {
                    None => a,
                    Some(d) => {
                        let d2 = pool.mul(d, a);
                        pool.assume_nonzero(d2);
                        d2
                    }
                });
            }
        }
    }
    match den {
        Some(d) => pool.div(num, d),
        None => num,
    }
}

/// `sum(c_i * atoms_i)` with the atoms common to every term, and a common number, taken out.
fn factored_sum(pool: &mut ExprPool, terms: &[Cofactor]) -> ExprId {
    if terms.len() == 1 {
        return product(pool, &terms[0].0, terms[0].1);
    }
    // Atoms common to all terms, with the smallest power of the same sign.
    let mut common: Vec<(ExprId, i32)> = terms[0].0.clone();
    for (atoms, _) in &terms[1..] {
        common.retain_mut(|(id, p)| match atoms.iter().find(|(a, _)| a == id) {
            Some(&(_, q)) if q.signum() == p.signum() => {
                *p = if *p > 0 { (*p).min(q) } else { (*p).max(q) };
                true
            }
            _ => false,
        });
    }
    let first = terms[0].1.abs();
    let same = terms.iter().all(|(_, c)| c.abs() == first);
    let negative = terms.iter().all(|(_, c)| *c < 0.0);
    let k = match (same, negative) {
        (true, _) => terms[0].1,
        (false, true) => -1.0,
        (false, false) => 1.0,
    };
    let inverse: Vec<(ExprId, i32)> = common.iter().map(|&(a, p)| (a, -p)).collect();
    let mut items = Vec::with_capacity(terms.len());
    for (atoms, c) in terms {
        let rest = mul_atoms(atoms, &inverse);
        items.push(product(pool, &rest, c / k));
    }
    let inner = pool.sum(&items);
    let outer = product(pool, &common, k);
    pool.mul(outer, inner)
}
