//! Compiled expressions: the parameter-only part folded once per set of parameter values (a
//! design), the rest a flat instruction list run per state.

use super::{ExprId, ExprPool, Func, Node, SymbolKind};
use std::sync::Arc;

/// One tape instruction: the destination register first, then the operands' registers (or,
/// for `State` and `Parameter`, the index of the state variable or parameter).
#[derive(Debug, Clone, Copy)]
enum Instr {
    State(u32, u32),
    Parameter(u32, u32),
    Neg(u32, u32),
    Add(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    Pow(u32, u32, u32),
    Call(Func, u32, u32),
    Atan2(u32, u32, u32),
}

/// A compiled set of expressions: the parameter-only part is folded at compile time (and again
/// by [`Tape::bind`] for other parameter values), the state-dependent part is a flat
/// instruction list.
///
/// Evaluation is allocation-free given a scratch buffer from [`Tape::scratch`], and costs one
/// arithmetic operation per state-dependent node. The instructions are shared between the
/// tapes of one model's designs: a clone copies only the folded values.
#[derive(Debug, Clone)]
pub struct Tape {
    init: Vec<f64>,
    instrs: Arc<[Instr]>,
    /// The parameter-dependent nodes that do not depend on the state, in pool order: what
    /// [`Tape::bind`] folds again.
    parameter_instrs: Arc<[Instr]>,
    outputs: Arc<[u32]>,
}

/// The instruction that computes `node` into register `r`, its operands' registers from `g`;
/// `None` for numbers.
fn instruction(pool: &ExprPool, node: Node, r: u32, g: impl Fn(ExprId) -> u32) -> Option<Instr> {
    Some(match node {
        Node::Symbol(s) => match pool.symbols[s as usize].kind {
            SymbolKind::State(k) => Instr::State(r, k as u32),
            SymbolKind::Parameter(p) => Instr::Parameter(r, p as u32),
        },
        Node::Neg(a) => Instr::Neg(r, g(a)),
        Node::Add(a, b) => Instr::Add(r, g(a), g(b)),
        Node::Mul(a, b) => Instr::Mul(r, g(a), g(b)),
        Node::Div(a, b) => Instr::Div(r, g(a), g(b)),
        Node::Pow(a, b) => Instr::Pow(r, g(a), g(b)),
        Node::Call(f, a) => Instr::Call(f, r, g(a)),
        Node::Atan2(a, b) => Instr::Atan2(r, g(a), g(b)),
        Node::Const(_) => return None,
    })
}

impl Tape {
    /// Compiles `outputs` of `pool`. `parameters[i]` is the value of parameter `i`.
    pub fn compile(pool: &ExprPool, outputs: &[ExprId], parameters: &[f64]) -> Tape {
        let needed = pool.reachable(outputs);
        let mut reg = vec![u32::MAX; pool.len()];
        let mut init = Vec::new();
        let mut instrs = Vec::new();
        let mut parameter_instrs = Vec::new();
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
            let Some(ins) = instruction(pool, node, r, |e: ExprId| reg[e.index()]) else {
                continue;
            };
            if pool.depends_on_state(id) {
                instrs.push(ins);
            } else {
                parameter_instrs.push(ins);
            }
        }
        let outputs = outputs.iter().map(|o| reg[o.index()]).collect();
        Tape {
            init,
            instrs: instrs.into(),
            parameter_instrs: parameter_instrs.into(),
            outputs,
        }
    }

    /// Folds the parameter-only part again for other parameter values (`parameters[i]` the
    /// value of parameter `i`): the same tape as [`Tape::compile`] with them, bit for bit, at
    /// the cost of one operation per parameter-dependent node.
    ///
    /// ```
    /// use quasistatic_model::expr::{ExprPool, SymbolKind, Tape};
    /// let mut pool = ExprPool::new();
    /// let (a, x) = (pool.symbol("a", SymbolKind::Parameter(0)), pool.symbol("x", SymbolKind::State(0)));
    /// let a2 = pool.mul(a, a);
    /// let e = pool.mul(a2, x);
    /// let mut tape = Tape::compile(&pool, &[e], &[2.0]);
    /// assert_eq!(tape.eval(&[3.0]), vec![12.0]);
    /// tape.bind(&[5.0]);
    /// assert_eq!(tape.eval(&[3.0]), Tape::compile(&pool, &[e], &[5.0]).eval(&[3.0]));
    /// ```
    pub fn bind(&mut self, parameters: &[f64]) {
        let parameter = |p: u32| parameters.get(p as usize).copied().unwrap_or(f64::NAN);
        run(&self.parameter_instrs, &mut self.init, &[], parameter);
    }

    /// True when the tape reads parameter `p` (so that [`Tape::bind`] with another value of it
    /// changes its outputs).
    pub fn reads_parameter(&self, p: usize) -> bool {
        self.parameter_instrs
            .iter()
            .any(|i| matches!(*i, Instr::Parameter(_, q) if q as usize == p))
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
        run(&self.instrs, scratch, state, |_| f64::NAN);
        for (o, &r) in out.iter_mut().zip(self.outputs.iter()) {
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

/// One state-dependent instruction of an exported tape ([`Tape::export`]): the operation, the
/// destination register and the operands' registers (unused ones 0; for `State`, the first
/// operand is the state variable's index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TapeOp {
    /// `d = state[a]`.
    State,
    /// `d = -a`.
    Neg,
    /// `d = a + b`.
    Add,
    /// `d = a * b`.
    Mul,
    /// `d = a / b`.
    Div,
    /// `d = a ^ b`.
    Pow,
    /// `d = f(a)`.
    Call(Func),
    /// `d = atan2(a, b)`.
    Atan2,
}

/// A tape as plain data, for a compiled rover (`quasistatic compile`): the registers'
/// initial values (every parameter-only node folded), the per-state instructions and the
/// output registers. Running the instructions in order over a copy of `init` and reading
/// `outputs` is [`Tape::eval_into`].
#[derive(Debug, Clone, PartialEq)]
pub struct TapeExport {
    /// Initial register values.
    pub init: Vec<f64>,
    /// `(operation, destination, a, b)`, in order.
    pub instrs: Vec<(TapeOp, u32, u32, u32)>,
    /// The register of each output.
    pub outputs: Vec<u32>,
}

impl Tape {
    /// The tape as plain data (see [`TapeExport`]).
    pub fn export(&self) -> TapeExport {
        let instrs = self
            .instrs
            .iter()
            .filter_map(|ins| {
                Some(match *ins {
                    Instr::State(d, k) => (TapeOp::State, d, k, 0),
                    // Parameters are folded into `init` (they live in `parameter_instrs`).
                    Instr::Parameter(..) => return None,
                    Instr::Neg(d, a) => (TapeOp::Neg, d, a, 0),
                    Instr::Add(d, a, b) => (TapeOp::Add, d, a, b),
                    Instr::Mul(d, a, b) => (TapeOp::Mul, d, a, b),
                    Instr::Div(d, a, b) => (TapeOp::Div, d, a, b),
                    Instr::Pow(d, a, b) => (TapeOp::Pow, d, a, b),
                    Instr::Call(f, d, a) => (TapeOp::Call(f), d, a, 0),
                    Instr::Atan2(d, a, b) => (TapeOp::Atan2, d, a, b),
                })
            })
            .collect();
        TapeExport {
            init: self.init.clone(),
            instrs,
            outputs: self.outputs.to_vec(),
        }
    }
}

/// Runs `instrs` over the registers `scratch`, with the state variables' values `state` and the
/// parameters' values from `parameter`.
fn run(instrs: &[Instr], scratch: &mut [f64], state: &[f64], parameter: impl Fn(u32) -> f64) {
    for ins in instrs {
        match *ins {
            Instr::State(d, k) => {
                scratch[d as usize] = state.get(k as usize).copied().unwrap_or(f64::NAN)
            }
            Instr::Parameter(d, p) => scratch[d as usize] = parameter(p),
            Instr::Neg(d, a) => scratch[d as usize] = -scratch[a as usize],
            Instr::Add(d, a, b) => scratch[d as usize] = scratch[a as usize] + scratch[b as usize],
            Instr::Mul(d, a, b) => scratch[d as usize] = scratch[a as usize] * scratch[b as usize],
            Instr::Div(d, a, b) => scratch[d as usize] = scratch[a as usize] / scratch[b as usize],
            Instr::Pow(d, a, b) => {
                scratch[d as usize] = scratch[a as usize].powf(scratch[b as usize])
            }
            Instr::Call(f, d, a) => scratch[d as usize] = f.apply(scratch[a as usize]),
            Instr::Atan2(d, a, b) => {
                scratch[d as usize] = scratch[a as usize].atan2(scratch[b as usize])
            }
        }
    }
}
