//! The expression parser: a tokenizer and a recursive-descent parser with a bounded depth.

use super::fold::PartialSum;
use super::{ExprId, ExprPool, Func};
use crate::error::InvalidKind;
use std::collections::HashMap;

/// A syntax or name error inside one expression, at a byte offset of the expression text.
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    /// Byte offset of the offending token in the expression text.
    pub offset: usize,
    /// Length in bytes of the offending token (at least 1).
    pub len: usize,
    /// What is wrong.
    pub message: String,
    /// How to fix it, when there is something to say.
    pub help: Option<String>,
    /// [`InvalidKind::UnknownName`] for an unknown name or function,
    /// [`InvalidKind::Expression`] for the rest.
    pub kind: InvalidKind,
}

/// How deeply parentheses and function calls may be nested in one expression. Real models stay
/// far below; the limit keeps a pathological expression from overflowing the parser's stack.
pub const MAX_NESTING: usize = 200;

/// Parses `text` into `pool`, resolving names through `names`.
///
/// The grammar: numbers, names, `+ - * / ^` with the usual precedence (`^` binds tightest and
/// is right-associative), unary minus, parentheses, the functions of [`Func::ALL`] with one
/// argument, `atan2(y, x)` and the constant `pi`. Parentheses and function calls may be nested
/// at most [`MAX_NESTING`] levels deep.
pub fn parse(
    text: &str,
    pool: &mut ExprPool,
    names: &HashMap<String, ExprId>,
) -> Result<ExprId, ExprError> {
    let tokens = tokenize(text)?;
    let mut parser = Parser {
        tokens,
        pos: 0,
        pool,
        names,
        text_len: text.len(),
        depth: 0,
    };
    let e = parser.expr()?;
    if let Some(t) = parser.tokens.get(parser.pos) {
        return Err(ExprError {
            kind: InvalidKind::Expression,
            offset: t.offset,
            len: t.len,
            message: format!("unexpected `{}` after a complete expression", t.text),
            help: Some("an operator such as `*` or `+` may be missing".into()),
        });
    }
    Ok(e)
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    offset: usize,
    len: usize,
    text: String,
}

fn tokenize(text: &str) -> Result<Vec<Token>, ExprError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < bytes.len() && ((bytes[i] as char).is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let save = i;
                i += 1;
                if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
                    i += 1;
                }
                if i < bytes.len() && (bytes[i] as char).is_ascii_digit() {
                    while i < bytes.len() && (bytes[i] as char).is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let s = &text[start..i];
            let v: f64 = s.parse().map_err(|_| ExprError {
                kind: InvalidKind::Expression,
                offset: start,
                len: i - start,
                message: format!("`{s}` is not a number"),
                help: None,
            })?;
            out.push(Token {
                tok: Tok::Num(v),
                offset: start,
                len: i - start,
                text: s.to_string(),
            });
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < bytes.len()
                && ((bytes[i] as char).is_ascii_alphanumeric() || bytes[i] == b'_')
            {
                i += 1;
            }
            let s = &text[start..i];
            out.push(Token {
                tok: Tok::Name(s.to_string()),
                offset: start,
                len: i - start,
                text: s.to_string(),
            });
        } else if "+-*/^(),".contains(c) {
            out.push(Token {
                tok: Tok::Op(c),
                offset: i,
                len: 1,
                text: c.to_string(),
            });
            i += 1;
        } else {
            let ch = text[i..].chars().next().unwrap_or('?');
            return Err(ExprError {
                kind: InvalidKind::Expression,
                offset: i,
                len: ch.len_utf8(),
                message: format!("unexpected character `{ch}`"),
                help: Some(
                    "expressions use numbers, names, + - * / ^, parentheses and function calls"
                        .into(),
                ),
            });
        }
    }
    Ok(out)
}

struct Parser<'a> {
    tokens: Vec<Token>,
    pos: usize,
    pool: &'a mut ExprPool,
    names: &'a HashMap<String, ExprId>,
    text_len: usize,
    /// Parentheses and function calls open at the current token.
    depth: usize,
}

impl Parser<'_> {
    fn peek_op(&self) -> Option<char> {
        match self.tokens.get(self.pos) {
            Some(Token {
                tok: Tok::Op(c), ..
            }) => Some(*c),
            _ => None,
        }
    }

    fn end_error(&self, what: &str) -> ExprError {
        match self.tokens.get(self.pos) {
            Some(t) => ExprError {
                kind: InvalidKind::Expression,
                offset: t.offset,
                len: t.len,
                message: format!("expected {what}, found `{}`", t.text),
                help: None,
            },
            None => ExprError {
                kind: InvalidKind::Expression,
                offset: self.text_len,
                len: 1,
                message: format!("expected {what}, found the end of the expression"),
                help: Some("the expression is incomplete".into()),
            },
        }
    }

    fn expect_op(&mut self, c: char) -> Result<(), ExprError> {
        if self.peek_op() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.end_error(&format!("`{c}`")))
        }
    }

    /// Consumes the `(` at the current token, one level deeper: the parser recurses once per
    /// level, so the depth is limited to keep the stack bounded.
    fn open(&mut self) -> Result<(), ExprError> {
        if self.depth >= MAX_NESTING {
            let (offset, len) = self
                .tokens
                .get(self.pos)
                .map_or((self.text_len, 1), |t| (t.offset, t.len));
            return Err(ExprError {
                kind: InvalidKind::Expression,
                offset,
                len,
                message: format!("expression nested more than {MAX_NESTING} levels deep"),
                help: Some("split it into parameters".into()),
            });
        }
        self.depth += 1;
        self.expect_op('(')
    }

    /// Consumes the `)` that closes the innermost level.
    fn close(&mut self) -> Result<(), ExprError> {
        self.expect_op(')')?;
        self.depth -= 1;
        Ok(())
    }

    fn expr(&mut self) -> Result<ExprId, ExprError> {
        // The terms of `a + b - c + ...` are added as they are read, exactly as pairwise `add`
        // and `sub` would while the sum is short; a long sum merges its remaining terms at
        // once instead of once per `+` (see `ExprPool::sum`).
        let mut sum = PartialSum::default();
        let first = self.term()?;
        self.pool.push_sum_item(&mut sum, first, false);
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            let rhs = self.term()?;
            self.pool.push_sum_item(&mut sum, rhs, op == '-');
        }
        Ok(self.pool.finish_sum(sum))
    }

    fn term(&mut self) -> Result<ExprId, ExprError> {
        let mut lhs = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek_op() {
            self.pos += 1;
            let rhs = self.unary()?;
            lhs = if op == '*' {
                self.pool.mul(lhs, rhs)
            } else {
                self.pool.div(lhs, rhs)
            };
        }
        Ok(lhs)
    }

    /// The number of `-` in a run of unary signs (`- + - x`): the signs are counted, not
    /// recursed on.
    fn signs(&mut self) -> usize {
        let mut minus = 0;
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.pos += 1;
            minus += usize::from(op == '-');
        }
        minus
    }

    /// `e` negated `minus` times. Negating twice gives `e` back, so at most three negations
    /// are made; making the first two even when they cancel keeps the pool's nodes (and so
    /// the order in which later sums are printed) the same as negating once per sign.
    fn negate(&mut self, e: ExprId, minus: usize) -> ExprId {
        let times = if minus < 2 { minus } else { 2 + minus % 2 };
        (0..times).fold(e, |e, _| self.pool.neg(e))
    }

    fn unary(&mut self) -> Result<ExprId, ExprError> {
        let minus = self.signs();
        let e = self.power()?;
        Ok(self.negate(e, minus))
    }

    fn power(&mut self) -> Result<ExprId, ExprError> {
        // `a ^ -b ^ c` is `a ^ (-(b ^ c))`: the chain of exponents, each with its signs, is
        // read left to right and folded from the right, without recursing on its length.
        let base = self.atom()?;
        let mut exponents: Vec<(ExprId, usize)> = Vec::new();
        while self.peek_op() == Some('^') {
            self.pos += 1;
            let minus = self.signs();
            exponents.push((self.atom()?, minus));
        }
        let mut exponent: Option<ExprId> = None;
        for &(atom, minus) in exponents.iter().rev() {
            let e = match exponent {
                None => atom,
                Some(inner) => self.pool.pow(atom, inner),
            };
            exponent = Some(self.negate(e, minus));
        }
        Ok(match exponent {
            None => base,
            Some(e) => self.pool.pow(base, e),
        })
    }

    fn atom(&mut self) -> Result<ExprId, ExprError> {
        let Some(token) = self.tokens.get(self.pos).cloned() else {
            return Err(self.end_error("a number, a name or `(`"));
        };
        match token.tok {
            Tok::Num(v) => {
                self.pos += 1;
                Ok(self.pool.constant(v))
            }
            Tok::Op('(') => {
                self.open()?;
                let e = self.expr()?;
                self.close()?;
                Ok(e)
            }
            Tok::Op(_) => Err(self.end_error("a number, a name or `(`")),
            Tok::Name(name) => {
                self.pos += 1;
                if self.peek_op() == Some('(') {
                    return self.call(&name, (token.offset, token.len));
                }
                if let Some(&id) = self.names.get(&name) {
                    return Ok(id);
                }
                if name == "pi" {
                    return Ok(self.pool.constant(std::f64::consts::PI));
                }
                // Sorted, so that a tie between equally close names is broken the same way on
                // every run (the map's order is random).
                let mut known: Vec<&str> = self.names.keys().map(String::as_str).collect();
                known.sort_unstable();
                let help = match did_you_mean(&name, known.into_iter()) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => "declare it under `parameters` or `state`".to_string(),
                };
                Err(ExprError {
                    kind: InvalidKind::UnknownName,
                    offset: token.offset,
                    len: token.len,
                    message: format!("unknown name `{name}`"),
                    help: Some(help),
                })
            }
        }
    }

    /// The call of the function `name`, whose token is at `(offset, len)`, from its `(` on.
    fn call(&mut self, name: &str, (offset, len): (usize, usize)) -> Result<ExprId, ExprError> {
        self.open()?;
        let a = self.expr()?;
        if name == "atan2" {
            self.expect_op(',')?;
            let b = self.expr()?;
            self.close()?;
            return Ok(self.pool.atan2(a, b));
        }
        self.close()?;
        let Some(&(_, f)) = Func::ALL.iter().find(|(n, _)| *n == name) else {
            let mut known: Vec<&str> = Func::ALL.iter().map(|(n, _)| *n).collect();
            known.push("atan2");
            return Err(ExprError {
                kind: InvalidKind::UnknownName,
                offset,
                len,
                message: format!("unknown function `{name}`"),
                help: Some(match did_you_mean(name, known.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => format!("known functions: {}", known.join(", ")),
                }),
            });
        };
        Ok(self.pool.call(f, a))
    }
}

/// The closest candidate to `name` by edit distance (Levenshtein, over characters), if it is
/// close enough to be a likely typo.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = strsim::levenshtein(name, c);
        let limit = (name.len().max(c.len()) / 3).max(1);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}
