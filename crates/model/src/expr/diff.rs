//! Symbolic differentiation of expressions with respect to a state variable.
//!
//! The derivative is built in the same pool, so it is folded and shared like any expression,
//! and compiles into a [`Tape`](super::Tape) with the expressions it differentiates. This gives
//! the exact Jacobians of the loop-closure constraints and of the wheel positions.

use super::{ExprId, ExprPool, Func, Node, SymbolKind};
use std::collections::HashMap;

impl ExprPool {
    /// The derivatives of `outputs` with respect to state variable `variable`, in the order
    /// of `outputs`.
    ///
    /// Every node reachable from the outputs is differentiated once, in increasing id order
    /// (children before parents), so there is no recursion and shared subexpressions are
    /// differentiated once. Nodes that do not depend on the state have derivative zero.
    /// Derivatives keep the domain of what they differentiate: `d/dx sqrt(u)` divides by
    /// `sqrt(u)`, which the finiteness flags mark as possibly infinite.
    pub fn derivatives(&mut self, outputs: &[ExprId], variable: usize) -> Vec<ExprId> {
        let needed = self.reachable(outputs);
        let mut d: HashMap<ExprId, ExprId> = HashMap::new();
        let zero = self.zero();
        for (i, _) in needed.iter().enumerate().filter(|(_, n)| **n) {
            let id = ExprId(i as u32);
            if !self.depends_on_state(id) {
                continue;
            }
            let get = |d: &HashMap<ExprId, ExprId>, e: ExprId| d.get(&e).copied().unwrap_or(zero);
            let node = self.node(id);
            let value = match node {
                Node::Const(_) => zero,
                Node::Symbol(s) => match self.symbols[s as usize].kind {
                    SymbolKind::State(k) if k == variable => self.one(),
                    _ => zero,
                },
                Node::Neg(a) => {
                    let da = get(&d, a);
                    self.neg(da)
                }
                Node::Add(a, b) => {
                    let (da, db) = (get(&d, a), get(&d, b));
                    self.add(da, db)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (get(&d, a), get(&d, b));
                    let x = self.mul(da, b);
                    let y = self.mul(a, db);
                    self.add(x, y)
                }
                Node::Div(a, b) => {
                    // (a/b)' = a'/b - (a/b) b'/b.
                    let (da, db) = (get(&d, a), get(&d, b));
                    let x = self.div(da, b);
                    let q = self.mul(id, db);
                    let y = self.div(q, b);
                    self.sub(x, y)
                }
                Node::Pow(a, b) => self.pow_derivative(id, a, b, get(&d, a), get(&d, b)),
                Node::Call(f, a) => {
                    let da = get(&d, a);
                    let outer = self.call_derivative(f, id, a);
                    self.mul(outer, da)
                }
                Node::Atan2(y, x) => {
                    // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
                    let (dy, dx) = (get(&d, y), get(&d, x));
                    let p = self.mul(x, dy);
                    let q = self.mul(y, dx);
                    let num = self.sub(p, q);
                    let xx = self.mul(x, x);
                    let yy = self.mul(y, y);
                    let den = self.add(xx, yy);
                    self.div(num, den)
                }
            };
            d.insert(id, value);
        }
        outputs
            .iter()
            .map(|o| d.get(o).copied().unwrap_or(zero))
            .collect()
    }

    /// `d(a^b)` given `da` and `db`; `id` is the node `a^b`.
    fn pow_derivative(
        &mut self,
        id: ExprId,
        a: ExprId,
        b: ExprId,
        da: ExprId,
        db: ExprId,
    ) -> ExprId {
        if let Some(n) = self.as_const(b) {
            // b a^(b-1) a'.
            let nm1 = self.constant(n - 1.0);
            let p = self.pow(a, nm1);
            let c = self.constant(n);
            let cp = self.mul(c, p);
            return self.mul(cp, da);
        }
        // a^b (b' ln a + b a'/a).
        let ln = self.call(Func::Ln, a);
        let x = self.mul(db, ln);
        let ba = self.mul(b, da);
        let y = self.div(ba, a);
        let s = self.add(x, y);
        self.mul(id, s)
    }

    /// `f'(a)`; `id` is the node `f(a)`.
    fn call_derivative(&mut self, f: Func, id: ExprId, a: ExprId) -> ExprId {
        let one = self.one();
        match f {
            Func::Sin => self.call(Func::Cos, a),
            Func::Cos => {
                let s = self.call(Func::Sin, a);
                self.neg(s)
            }
            Func::Tan => {
                let tt = self.mul(id, id);
                self.add(one, tt)
            }
            Func::Asin | Func::Acos => {
                let aa = self.mul(a, a);
                let r = self.sub(one, aa);
                let s = self.call(Func::Sqrt, r);
                let inv = self.div(one, s);
                if f == Func::Asin { inv } else { self.neg(inv) }
            }
            Func::Atan => {
                let aa = self.mul(a, a);
                let den = self.add(one, aa);
                self.div(one, den)
            }
            Func::Sqrt => {
                let two = self.constant(2.0);
                let den = self.mul(two, id);
                self.div(one, den)
            }
            Func::Abs => self.div(a, id),
            Func::Exp => id,
            Func::Ln => self.div(one, a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of random compositions agree with the symbolic derivative.
    #[test]
    fn derivatives_match_central_differences() {
        let mut pool = ExprPool::new();
        let x = pool.symbol("x", SymbolKind::State(0));
        let y = pool.symbol("y", SymbolKind::State(1));
        let sx = pool.call(Func::Sin, x);
        let cy = pool.call(Func::Cos, y);
        let p = pool.mul(sx, cy);
        let q = pool.atan2(p, x);
        let two = pool.constant(2.0);
        let x2 = pool.pow(x, two);
        let r = pool.add(x2, q);
        let s = pool.call(Func::Sqrt, r);
        let t = pool.div(s, y);
        let u = pool.call(Func::Atan, t);
        let e = pool.call(Func::Exp, u);
        let outputs = [e, q, t];
        let dx = pool.derivatives(&outputs, 0);
        let dy = pool.derivatives(&outputs, 1);
        let at = [0.7, 1.3];
        let h = 1e-6;
        for (k, &o) in outputs.iter().enumerate() {
            for (var, ds) in [(0, &dx), (1, &dy)] {
                let mut plus = at;
                let mut minus = at;
                plus[var] += h;
                minus[var] -= h;
                let fd = (pool.eval(o, &plus) - pool.eval(o, &minus)) / (2.0 * h);
                let exact = pool.eval(ds[k], &at);
                assert!(
                    (fd - exact).abs() < 1e-7 * (1.0 + exact.abs()),
                    "output {k}, variable {var}: {fd} vs {exact}"
                );
            }
        }
    }

    /// Parameter-only and unrelated expressions have derivative zero.
    #[test]
    fn constants_and_other_variables_differentiate_to_zero() {
        let mut pool = ExprPool::new();
        let a = pool.symbol("a", SymbolKind::Parameter(0));
        let x = pool.symbol("x", SymbolKind::State(0));
        let y = pool.symbol("y", SymbolKind::State(1));
        let ay = pool.mul(a, y);
        let d = pool.derivatives(&[a, ay, x], 0);
        assert_eq!(pool.as_const(d[0]), Some(0.0));
        assert_eq!(pool.as_const(d[1]), Some(0.0));
        assert_eq!(pool.as_const(d[2]), Some(1.0));
    }
}
