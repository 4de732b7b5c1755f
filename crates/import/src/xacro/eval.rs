//! The Python-like expressions of xacro's `${...}`: numbers, strings, booleans, `+ - * / // %
//! **`, comparisons, `and or not`, `a if c else b`, calls of the common math functions and
//! names looked up in the properties.

/// A value of an expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number.
    Num(f64),
    /// A string.
    Str(String),
    /// A boolean.
    Bool(bool),
}

impl Value {
    /// The value as text, as xacro writes it into an attribute.
    pub fn text(&self) -> String {
        match self {
            Value::Num(v) => {
                if v.fract() == 0.0 && v.abs() < 1e15 {
                    format!("{}", *v as i64)
                } else {
                    format!("{v}")
                }
            }
            Value::Str(s) => s.clone(),
            Value::Bool(b) => if *b { "True" } else { "False" }.to_string(),
        }
    }

    /// The value as a number, if it is one (a numeric string too).
    pub fn num(&self) -> Option<f64> {
        match self {
            Value::Num(v) => Some(*v),
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            Value::Str(s) => s.trim().parse().ok(),
        }
    }

    /// Python truthiness (and xacro's `true`/`false`/`1`/`0` strings).
    pub fn truth(&self) -> Result<bool, String> {
        match self {
            Value::Bool(b) => Ok(*b),
            Value::Num(v) => Ok(*v != 0.0),
            Value::Str(s) => match s.trim() {
                "true" | "True" | "1" => Ok(true),
                "false" | "False" | "0" | "" => Ok(false),
                other => other
                    .parse::<f64>()
                    .map(|v| v != 0.0)
                    .map_err(|_| format!("`{other}` is not a boolean")),
            },
        }
    }
}

/// Looks names up.
pub trait Scope {
    /// The value of `name`, or an error message.
    fn lookup(&mut self, name: &str) -> Result<Value, String>;
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Str(String),
    Name(String),
    Op(&'static str),
}

fn tokens(src: &str) -> Result<Vec<Tok>, String> {
    const OPS: [&str; 21] = [
        "**", "//", "==", "!=", "<=", ">=", "+", "-", "*", "/", "%", "<", ">", "(", ")", ",", "[",
        "]", ".", "?", ":",
    ];
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && i + 1 < b.len() && (b[i + 1] as char).is_ascii_digit())
        {
            let start = i;
            while i < b.len() && ((b[i] as char).is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                i += 1;
                if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                    i += 1;
                }
                while i < b.len() && (b[i] as char).is_ascii_digit() {
                    i += 1;
                }
            }
            let v = src[start..i]
                .parse()
                .map_err(|_| format!("bad number `{}`", &src[start..i]))?;
            out.push(Tok::Num(v));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && ((b[i] as char).is_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push(Tok::Name(src[start..i].to_string()));
        } else if c == '\'' || c == '"' {
            let end = src[i + 1..]
                .find(c)
                .ok_or_else(|| "unterminated string".to_string())?;
            out.push(Tok::Str(src[i + 1..i + 1 + end].to_string()));
            i += end + 2;
        } else if let Some(op) = OPS.iter().find(|op| src[i..].starts_with(**op)) {
            out.push(Tok::Op(op));
            i += op.len();
        } else {
            return Err(format!("unexpected character `{c}`"));
        }
    }
    Ok(out)
}

/// Evaluates `src` with names from `scope`.
pub fn eval(src: &str, scope: &mut dyn Scope) -> Result<Value, String> {
    let toks = tokens(src)?;
    let mut p = Parser {
        toks,
        at: 0,
        scope,
        depth: 0,
    };
    let v = p.ternary()?;
    if p.at != p.toks.len() {
        return Err(format!("unexpected `{}`", p.describe()));
    }
    Ok(v)
}

struct Parser<'a> {
    toks: Vec<Tok>,
    at: usize,
    scope: &'a mut dyn Scope,
    depth: usize,
}

fn num(v: &Value) -> Result<f64, String> {
    v.num()
        .ok_or_else(|| format!("`{}` is not a number", v.text()))
}

impl Parser<'_> {
    fn describe(&self) -> String {
        match self.toks.get(self.at) {
            Some(Tok::Num(v)) => v.to_string(),
            Some(Tok::Str(s)) => format!("'{s}'"),
            Some(Tok::Name(n)) => n.clone(),
            Some(Tok::Op(o)) => (*o).to_string(),
            None => "end".into(),
        }
    }
    fn eat_op(&mut self, op: &str) -> bool {
        if matches!(self.toks.get(self.at), Some(Tok::Op(o)) if *o == op) {
            self.at += 1;
            true
        } else {
            false
        }
    }
    fn eat_name(&mut self, name: &str) -> bool {
        if matches!(self.toks.get(self.at), Some(Tok::Name(n)) if n == name) {
            self.at += 1;
            true
        } else {
            false
        }
    }
    fn ternary(&mut self) -> Result<Value, String> {
        self.depth += 1;
        if self.depth > 200 {
            return Err("expression nested too deeply".into());
        }
        let a = self.or()?;
        let v = if self.eat_name("if") {
            let c = self.or()?;
            if !self.eat_name("else") {
                return Err("`if` without `else`".into());
            }
            let b = self.ternary()?;
            if c.truth()? { a } else { b }
        } else {
            a
        };
        self.depth -= 1;
        Ok(v)
    }
    fn or(&mut self) -> Result<Value, String> {
        let mut a = self.and()?;
        while self.eat_name("or") {
            let b = self.and()?;
            a = if a.truth()? { a } else { b };
        }
        Ok(a)
    }
    fn and(&mut self) -> Result<Value, String> {
        let mut a = self.not()?;
        while self.eat_name("and") {
            let b = self.not()?;
            a = if a.truth()? { b } else { a };
        }
        Ok(a)
    }
    fn not(&mut self) -> Result<Value, String> {
        if self.eat_name("not") {
            return Ok(Value::Bool(!self.not()?.truth()?));
        }
        self.compare()
    }
    fn compare(&mut self) -> Result<Value, String> {
        let a = self.sum()?;
        for op in ["==", "!=", "<=", ">=", "<", ">"] {
            if self.eat_op(op) {
                let b = self.sum()?;
                let r = match (&a, &b) {
                    (Value::Str(x), Value::Str(y)) => match op {
                        "==" => x == y,
                        "!=" => x != y,
                        _ => return Err("strings compare only with == and !=".into()),
                    },
                    _ => {
                        let (x, y) = (num(&a)?, num(&b)?);
                        match op {
                            "==" => x == y,
                            "!=" => x != y,
                            "<=" => x <= y,
                            ">=" => x >= y,
                            "<" => x < y,
                            _ => x > y,
                        }
                    }
                };
                return Ok(Value::Bool(r));
            }
        }
        Ok(a)
    }
    fn sum(&mut self) -> Result<Value, String> {
        let mut a = self.product()?;
        loop {
            if self.eat_op("+") {
                let b = self.product()?;
                a = match (&a, &b) {
                    (Value::Str(x), Value::Str(y)) => Value::Str(format!("{x}{y}")),
                    _ => Value::Num(num(&a)? + num(&b)?),
                };
            } else if self.eat_op("-") {
                let b = self.product()?;
                a = Value::Num(num(&a)? - num(&b)?);
            } else {
                return Ok(a);
            }
        }
    }
    fn product(&mut self) -> Result<Value, String> {
        let mut a = self.unary()?;
        loop {
            let op = ["*", "//", "/", "%"].into_iter().find(|op| self.eat_op(op));
            let Some(op) = op else { return Ok(a) };
            let b = self.unary()?;
            let (x, y) = (num(&a)?, num(&b)?);
            a = Value::Num(match op {
                "*" => x * y,
                "/" => x / y,
                "//" => (x / y).floor(),
                _ => x - y * (x / y).floor(),
            });
        }
    }
    fn unary(&mut self) -> Result<Value, String> {
        if self.eat_op("-") {
            return Ok(Value::Num(-num(&self.unary()?)?));
        }
        if self.eat_op("+") {
            return Ok(Value::Num(num(&self.unary()?)?));
        }
        let base = self.atom()?;
        if self.eat_op("**") {
            let e = self.unary()?;
            return Ok(Value::Num(num(&base)?.powf(num(&e)?)));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Value, String> {
        let tok = self.toks.get(self.at).cloned();
        self.at += 1;
        match tok {
            Some(Tok::Num(v)) => Ok(Value::Num(v)),
            Some(Tok::Str(s)) => Ok(Value::Str(s)),
            Some(Tok::Op("(")) => {
                let v = self.ternary()?;
                if !self.eat_op(")") {
                    return Err("missing `)`".into());
                }
                Ok(v)
            }
            Some(Tok::Name(n)) => self.name(n),
            _ => {
                self.at -= 1;
                Err(format!("unexpected `{}`", self.describe()))
            }
        }
    }
    fn name(&mut self, mut n: String) -> Result<Value, String> {
        // `math.pi`, `math.sin(x)`: the module prefix is dropped.
        while self.eat_op(".") {
            match self.toks.get(self.at).cloned() {
                Some(Tok::Name(m)) => {
                    self.at += 1;
                    n = m;
                }
                _ => return Err("a name must follow `.`".into()),
            }
        }
        if self.eat_op("(") {
            let mut args = Vec::new();
            if !self.eat_op(")") {
                loop {
                    args.push(self.ternary()?);
                    if self.eat_op(")") {
                        break;
                    }
                    if !self.eat_op(",") {
                        return Err("missing `)` after the arguments".into());
                    }
                }
            }
            return call(&n, &args);
        }
        match n.as_str() {
            "pi" => Ok(Value::Num(std::f64::consts::PI)),
            "e" => Ok(Value::Num(std::f64::consts::E)),
            "inf" => Ok(Value::Num(f64::INFINITY)),
            "True" | "true" => Ok(Value::Bool(true)),
            "False" | "false" => Ok(Value::Bool(false)),
            _ => self.scope.lookup(&n),
        }
    }
}

fn call(f: &str, args: &[Value]) -> Result<Value, String> {
    let x = |i: usize| -> Result<f64, String> {
        args.get(i)
            .ok_or_else(|| format!("`{f}` needs more arguments"))
            .and_then(num)
    };
    let v = match f {
        "sin" => x(0)?.sin(),
        "cos" => x(0)?.cos(),
        "tan" => x(0)?.tan(),
        "asin" => x(0)?.asin(),
        "acos" => x(0)?.acos(),
        "atan" => x(0)?.atan(),
        "atan2" => x(0)?.atan2(x(1)?),
        "sqrt" => x(0)?.sqrt(),
        "exp" => x(0)?.exp(),
        "log" => x(0)?.ln(),
        "fabs" | "abs" => x(0)?.abs(),
        "floor" => x(0)?.floor(),
        "ceil" => x(0)?.ceil(),
        "pow" => x(0)?.powf(x(1)?),
        "radians" => x(0)?.to_radians(),
        "degrees" => x(0)?.to_degrees(),
        "float" => x(0)?,
        "int" => x(0)?.trunc(),
        "round" => x(0)?.round(),
        "hypot" => x(0)?.hypot(x(1)?),
        "min" | "max" => {
            let mut v = x(0)?;
            for i in 1..args.len() {
                v = if f == "min" {
                    v.min(x(i)?)
                } else {
                    v.max(x(i)?)
                };
            }
            v
        }
        "str" => {
            return args
                .first()
                .map(|a| Value::Str(a.text()))
                .ok_or_else(|| "`str` needs an argument".into());
        }
        _ => return Err(format!("unknown function `{f}`")),
    };
    Ok(Value::Num(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Names;
    impl Scope for Names {
        fn lookup(&mut self, name: &str) -> Result<Value, String> {
            match name {
                "r" => Ok(Value::Num(0.5)),
                "side" => Ok(Value::Str("left".into())),
                _ => Err(format!("unknown `{name}`")),
            }
        }
    }

    fn ev(s: &str) -> Value {
        eval(s, &mut Names).unwrap_or(Value::Str("error".into()))
    }

    #[test]
    fn arithmetic_follows_python() {
        assert_eq!(ev("1 + 2 * 3"), Value::Num(7.0));
        assert_eq!(ev("2 ** 3 ** 2"), Value::Num(512.0));
        assert_eq!(ev("-r * 2"), Value::Num(-1.0));
        assert_eq!(ev("7 // 2"), Value::Num(3.0));
        assert_eq!(ev("math.pi / 2"), Value::Num(std::f64::consts::FRAC_PI_2));
        assert_eq!(ev("radians(180)"), Value::Num(std::f64::consts::PI));
    }

    #[test]
    fn conditions_and_strings() {
        assert_eq!(ev("side == 'left'"), Value::Bool(true));
        assert_eq!(ev("1 if side == 'right' else -1"), Value::Num(-1.0));
        assert_eq!(ev("not r > 1 and True"), Value::Bool(true));
        assert_eq!(ev("side + '_wheel'"), Value::Str("left_wheel".into()));
        assert!(eval("unknown + 1", &mut Names).is_err());
        assert!(eval("(1 + 2", &mut Names).is_err());
    }
}
