//! Compiled expressions: the parameter-only part folded once, the rest a flat instruction list.

use super::{ExprId, ExprPool, Func, Node, SymbolKind};

/// One tape instruction: the destination register first, then the operands' registers (or,
/// for `State`, the index of the state variable).
#[derive(Debug, Clone, Copy)]
enum Instr {
    State(u32, u32),
    Neg(u32, u32),
    Add(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    Pow(u32, u32, u32),
    Call(Func, u32, u32),
    Atan2(u32, u32, u32),
}

/// A compiled set of expressions: the parameter-only part is folded at compile time, the
/// state-dependent part is a flat instruction list.
///
/// Evaluation is allocation-free given a scratch buffer from [`Tape::scratch`], and costs one
/// arithmetic operation per state-dependent node.
#[derive(Debug, Clone)]
pub struct Tape {
    init: Vec<f64>,
    instrs: Vec<Instr>,
    outputs: Vec<u32>,
}

impl Tape {
    /// Compiles `outputs` of `pool`. `parameters[i]` is the value of parameter `i`.
    pub fn compile(pool: &ExprPool, outputs: &[ExprId], parameters: &[f64]) -> Tape {
        let needed = pool.reachable(outputs);
        let mut reg = vec![u32::MAX; pool.len()];
        let mut init = Vec::new();
        let mut instrs = Vec::new();
        let mut values = vec![0.0; pool.len()];
        for (i, _) in needed.iter().enumerate().filter(|(_, n)| **n) {
            let id = ExprId(i as u32);
            let r = init.len() as u32;
            reg[i] = r;
            let node = pool.node(id);
            let value = node.value(&values, |s| match pool.symbols[s as usize].kind {
                SymbolKind::Parameter(p) => parameters.get(p).copied().unwrap_or(f64::NAN),
                SymbolKind::State(_) => 0.0,
            });
            values[i] = value;
            init.push(value);
            if pool.depends_on_state(id) {
                let g = |e: ExprId| reg[e.index()];
                instrs.push(match node {
                    Node::Symbol(s) => match pool.symbols[s as usize].kind {
                        SymbolKind::State(k) => Instr::State(r, k as u32),
                        SymbolKind::Parameter(_) => continue,
                    },
                    Node::Neg(a) => Instr::Neg(r, g(a)),
                    Node::Add(a, b) => Instr::Add(r, g(a), g(b)),
                    Node::Mul(a, b) => Instr::Mul(r, g(a), g(b)),
                    Node::Div(a, b) => Instr::Div(r, g(a), g(b)),
                    Node::Pow(a, b) => Instr::Pow(r, g(a), g(b)),
                    Node::Call(f, a) => Instr::Call(f, r, g(a)),
                    Node::Atan2(a, b) => Instr::Atan2(r, g(a), g(b)),
                    Node::Const(_) => continue,
                });
            }
        }
        let outputs = outputs.iter().map(|o| reg[o.index()]).collect();
        Tape {
            init,
            instrs,
            outputs,
        }
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// True when the tape has no output.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Number of instructions run per state.
    pub fn instructions(&self) -> usize {
        self.instrs.len()
    }

    /// A scratch buffer for [`Tape::eval_into`].
    pub fn scratch(&self) -> Vec<f64> {
        self.init.clone()
    }

    /// Resets `scratch` to a scratch buffer for [`Tape::eval_into`], reusing its storage.
    pub fn scratch_into(&self, scratch: &mut Vec<f64>) {
        scratch.clone_from(&self.init);
    }

    /// Evaluates the tape for `state` (values of the state variables in declaration order) and
    /// writes the outputs into `out`, which must have [`Tape::len`] entries.
    pub fn eval_into(&self, state: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        for ins in &self.instrs {
            match *ins {
                Instr::State(d, k) => {
                    scratch[d as usize] = state.get(k as usize).copied().unwrap_or(f64::NAN)
                }
                Instr::Neg(d, a) => scratch[d as usize] = -scratch[a as usize],
                Instr::Add(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] + scratch[b as usize]
                }
                Instr::Mul(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] * scratch[b as usize]
                }
                Instr::Div(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize] / scratch[b as usize]
                }
                Instr::Pow(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize].powf(scratch[b as usize])
                }
                Instr::Call(f, d, a) => scratch[d as usize] = f.apply(scratch[a as usize]),
                Instr::Atan2(d, a, b) => {
                    scratch[d as usize] = scratch[a as usize].atan2(scratch[b as usize])
                }
            }
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[r as usize];
        }
    }

    /// Evaluates the tape for `state` into a new vector.
    pub fn eval(&self, state: &[f64]) -> Vec<f64> {
        let mut scratch = self.scratch();
        let mut out = vec![0.0; self.outputs.len()];
        self.eval_into(state, &mut scratch, &mut out);
        out
    }
}
