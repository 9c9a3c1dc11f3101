//! The small expression language of libraries: how parameters, durations, energies and
//! constraints are computed from behavior parameters, branch variables and earlier results.
//!
//! ```text
//! expr    := or
//! or      := and ("||" and)*          and := cmp ("&&" cmp)*
//! cmp     := sum (("<"|"<="|">"|">="|"=="|"!=") sum)?
//! sum     := product (("+"|"-") product)*
//! product := unary (("*"|"/"|"%") unary)*
//! unary   := ("-"|"!") unary | primary
//! primary := number | 'text' | "text" | true | false | name | name "(" expr,* ")" | "(" expr ")"
//! ```
//!
//! Functions: `min`, `max`, `abs`, `sqrt`, `floor`, `ceil`, `round`, `if(c, a, b)`, `sin` and
//! `cos` (degrees), `len`, plus whatever the [`Scope`] provides (the job's
//! `window_start(i)` / `window_end(i)`, in seconds from the plan's origin). Numbers are
//! `f64`; `+` also joins text. Evaluation never panics: every fault is an [`ExprError`].

use crate::value::Value;
use std::collections::BTreeSet;

/// A parsed expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A literal.
    Lit(Value),
    /// A name looked up in the scope.
    Var(String),
    /// A function call.
    Call(String, Vec<Expr>),
    /// A unary operator: `-` or `!`.
    Unary(char, Box<Expr>),
    /// A binary operator.
    Binary(BinOp, Box<Expr>, Box<Expr>),
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum BinOp {
    Or,
    And,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    Add,
    Sub,
    Mul,
    Div,
    Rem,
}

/// A fault in an expression's text or evaluation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExprError {
    /// The text does not parse.
    #[error("at column {column}: {message}")]
    Syntax {
        /// 1-based column of the fault.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// A name the scope does not define.
    #[error("unknown name '{0}'")]
    Unknown(String),
    /// A function that does not exist or got the wrong arguments.
    #[error("{0}")]
    Call(String),
    /// Operands of the wrong kind, or arithmetic without a result.
    #[error("{0}")]
    Type(String),
}

/// Where names and job functions are looked up.
pub trait Scope {
    /// The value of `name`, if defined.
    fn get(&self, name: &str) -> Option<Value>;
    /// A job-provided function, if the scope has one of that name.
    fn call(&self, _name: &str, _args: &[Value]) -> Option<Result<Value, String>> {
        None
    }
}

/// The built-in functions and their arities (`None`: any number ≥ 1).
const FUNCTIONS: [(&str, Option<usize>); 11] = [
    ("min", None),
    ("max", None),
    ("abs", Some(1)),
    ("sqrt", Some(1)),
    ("floor", Some(1)),
    ("ceil", Some(1)),
    ("round", Some(1)),
    ("if", Some(3)),
    ("sin", Some(1)),
    ("cos", Some(1)),
    ("len", Some(1)),
];

/// Functions the job scope provides.
pub const JOB_FUNCTIONS: [&str; 2] = ["window_start", "window_end"];

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn fail<T>(&self, message: impl Into<String>) -> Result<T, ExprError> {
        Err(ExprError::Syntax {
            column: self.i + 1,
            message: message.into(),
        })
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn eat(&mut self, tok: &str) -> bool {
        self.ws();
        if self.s[self.i..].starts_with(tok.as_bytes()) {
            // `<` must not eat the start of `<=`, and so on.
            let next = self.s.get(self.i + tok.len()).copied();
            if matches!(tok, "<" | ">" | "!" | "=") && next == Some(b'=') {
                return false;
            }
            self.i += tok.len();
            true
        } else {
            false
        }
    }

    fn expr(&mut self, depth: usize) -> Result<Expr, ExprError> {
        if depth > 64 {
            return self.fail("expression nested too deeply");
        }
        let mut lhs = self.and(depth)?;
        while self.eat("||") {
            let rhs = self.and(depth)?;
            lhs = Expr::Binary(BinOp::Or, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn and(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let mut lhs = self.cmp(depth)?;
        while self.eat("&&") {
            let rhs = self.cmp(depth)?;
            lhs = Expr::Binary(BinOp::And, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn cmp(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let lhs = self.sum(depth)?;
        for (tok, op) in [
            ("<=", BinOp::Le),
            (">=", BinOp::Ge),
            ("==", BinOp::Eq),
            ("!=", BinOp::Ne),
            ("<", BinOp::Lt),
            (">", BinOp::Gt),
        ] {
            if self.eat(tok) {
                let rhs = self.sum(depth)?;
                return Ok(Expr::Binary(op, Box::new(lhs), Box::new(rhs)));
            }
        }
        Ok(lhs)
    }

    fn sum(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let mut lhs = self.product(depth)?;
        loop {
            let op = if self.eat("+") {
                BinOp::Add
            } else if self.eat("-") {
                BinOp::Sub
            } else {
                return Ok(lhs);
            };
            let rhs = self.product(depth)?;
            lhs = Expr::Binary(op, Box::new(lhs), Box::new(rhs));
        }
    }

    fn product(&mut self, depth: usize) -> Result<Expr, ExprError> {
        let mut lhs = self.unary(depth)?;
        loop {
            let op = if self.eat("*") {
                BinOp::Mul
            } else if self.eat("/") {
                BinOp::Div
            } else if self.eat("%") {
                BinOp::Rem
            } else {
                return Ok(lhs);
            };
            let rhs = self.unary(depth)?;
            lhs = Expr::Binary(op, Box::new(lhs), Box::new(rhs));
        }
    }

    fn unary(&mut self, depth: usize) -> Result<Expr, ExprError> {
        if depth > 64 {
            return self.fail("expression nested too deeply");
        }
        if self.eat("-") {
            return Ok(Expr::Unary('-', Box::new(self.unary(depth + 1)?)));
        }
        if self.eat("!") {
            return Ok(Expr::Unary('!', Box::new(self.unary(depth + 1)?)));
        }
        self.primary(depth)
    }

    fn primary(&mut self, depth: usize) -> Result<Expr, ExprError> {
        self.ws();
        let Some(&c) = self.s.get(self.i) else {
            return self.fail("expected a value, found the end");
        };
        if self.eat("(") {
            let e = self.expr(depth + 1)?;
            if !self.eat(")") {
                return self.fail("expected ')'");
            }
            return Ok(e);
        }
        if c.is_ascii_digit() || c == b'.' {
            let start = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_ascii_digit()
                    || self.s[self.i] == b'.'
                    || ((self.s[self.i] == b'e' || self.s[self.i] == b'E')
                        && self.i + 1 < self.s.len()))
            {
                if (self.s[self.i] == b'e' || self.s[self.i] == b'E')
                    && matches!(self.s.get(self.i + 1), Some(b'-' | b'+'))
                {
                    self.i += 1;
                }
                self.i += 1;
            }
            let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            return match text.parse::<f64>() {
                Ok(v) => Ok(Expr::Lit(Value::Float(v))),
                Err(_) => {
                    self.i = start;
                    self.fail(format!("'{text}' is not a number"))
                }
            };
        }
        if c == b'\'' || c == b'"' {
            let start = self.i + 1;
            let mut j = start;
            while j < self.s.len() && self.s[j] != c {
                j += 1;
            }
            if j >= self.s.len() {
                return self.fail("unterminated text");
            }
            let text = String::from_utf8_lossy(&self.s[start..j]).into_owned();
            self.i = j + 1;
            return Ok(Expr::Lit(Value::Str(text)));
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
            {
                self.i += 1;
            }
            let name = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
            match name.as_str() {
                "true" => return Ok(Expr::Lit(Value::Bool(true))),
                "false" => return Ok(Expr::Lit(Value::Bool(false))),
                _ => {}
            }
            if self.eat("(") {
                let mut args = Vec::new();
                if !self.eat(")") {
                    loop {
                        args.push(self.expr(depth + 1)?);
                        if self.eat(")") {
                            break;
                        }
                        if !self.eat(",") {
                            return self.fail("expected ',' or ')'");
                        }
                    }
                }
                let known = FUNCTIONS.iter().find(|(f, _)| *f == name);
                match known {
                    Some((_, Some(n))) if args.len() != *n => {
                        return self.fail(format!("{name} takes {n} argument(s)"));
                    }
                    Some((_, None)) if args.is_empty() => {
                        return self.fail(format!("{name} takes at least one argument"));
                    }
                    None if !JOB_FUNCTIONS.contains(&name.as_str()) => {
                        return self.fail(format!("unknown function '{name}'"));
                    }
                    _ => {}
                }
                return Ok(Expr::Call(name, args));
            }
            return Ok(Expr::Var(name));
        }
        self.fail(format!("unexpected '{}'", c as char))
    }
}

impl Expr {
    /// Parses an expression.
    pub fn parse(text: &str) -> Result<Expr, ExprError> {
        let mut p = Parser {
            s: text.as_bytes(),
            i: 0,
        };
        let e = p.expr(0)?;
        p.ws();
        if p.i < p.s.len() {
            return p.fail(format!("unexpected '{}'", p.s[p.i] as char));
        }
        Ok(e)
    }

    /// The names the expression reads (not function names).
    pub fn names(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.collect(&mut out);
        out
    }

    fn collect(&self, out: &mut BTreeSet<String>) {
        match self {
            Expr::Lit(_) => {}
            Expr::Var(n) => {
                out.insert(n.clone());
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.collect(out)),
            Expr::Unary(_, e) => e.collect(out),
            Expr::Binary(_, a, b) => {
                a.collect(out);
                b.collect(out);
            }
        }
    }

    /// Evaluates the expression in `scope`.
    pub fn eval(&self, scope: &dyn Scope) -> Result<Value, ExprError> {
        match self {
            Expr::Lit(v) => Ok(v.clone()),
            Expr::Var(n) => scope.get(n).ok_or_else(|| ExprError::Unknown(n.clone())),
            Expr::Unary('-', e) => match e.eval(scope)? {
                Value::Int(i) => Ok(Value::Int(-i)),
                Value::Float(f) => Ok(Value::Float(-f)),
                v => Err(ExprError::Type(format!("cannot negate {} '{v}'", v.kind()))),
            },
            Expr::Unary(_, e) => match e.eval(scope)? {
                Value::Bool(b) => Ok(Value::Bool(!b)),
                v => Err(ExprError::Type(format!("'!' needs a bool, found '{v}'"))),
            },
            Expr::Binary(op, a, b) => {
                if matches!(op, BinOp::And | BinOp::Or) {
                    let av = truth(a.eval(scope)?)?;
                    if (*op == BinOp::And && !av) || (*op == BinOp::Or && av) {
                        return Ok(Value::Bool(av));
                    }
                    return Ok(Value::Bool(truth(b.eval(scope)?)?));
                }
                binary(*op, a.eval(scope)?, b.eval(scope)?)
            }
            Expr::Call(name, args) => {
                if name == "if" {
                    let c = truth(args[0].eval(scope)?)?;
                    return args[if c { 1 } else { 2 }].eval(scope);
                }
                let vals = args
                    .iter()
                    .map(|a| a.eval(scope))
                    .collect::<Result<Vec<_>, _>>()?;
                call(name, &vals, scope)
            }
        }
    }

    /// Evaluates to a finite number.
    pub fn eval_f64(&self, scope: &dyn Scope) -> Result<f64, ExprError> {
        let v = self.eval(scope)?;
        match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(ExprError::Type(format!("expected a number, found '{v}'"))),
        }
    }
}

fn truth(v: Value) -> Result<bool, ExprError> {
    v.as_bool()
        .ok_or_else(|| ExprError::Type(format!("expected a bool, found '{v}'")))
}

fn num(v: &Value, what: &str) -> Result<f64, ExprError> {
    v.as_f64()
        .ok_or_else(|| ExprError::Type(format!("{what} needs numbers, found '{v}'")))
}

fn binary(op: BinOp, a: Value, b: Value) -> Result<Value, ExprError> {
    use BinOp::*;
    match op {
        Eq | Ne => {
            let same = match (a.as_f64(), b.as_f64()) {
                (Some(x), Some(y)) => x == y,
                _ => a == b,
            };
            Ok(Value::Bool(same == (op == Eq)))
        }
        Add => match (&a, &b) {
            (Value::Str(x), _) => Ok(Value::Str(format!("{x}{b}"))),
            (_, Value::Str(y)) => Ok(Value::Str(format!("{a}{y}"))),
            _ => Ok(Value::Float(num(&a, "+")? + num(&b, "+")?)),
        },
        Sub => Ok(Value::Float(num(&a, "-")? - num(&b, "-")?)),
        Mul => Ok(Value::Float(num(&a, "*")? * num(&b, "*")?)),
        Div | Rem => {
            let (x, y) = (num(&a, "/")?, num(&b, "/")?);
            if y == 0.0 {
                return Err(ExprError::Type("division by zero".into()));
            }
            Ok(Value::Float(if op == Div { x / y } else { x % y }))
        }
        Lt | Le | Gt | Ge => {
            let (x, y) = (num(&a, "comparison")?, num(&b, "comparison")?);
            Ok(Value::Bool(match op {
                Lt => x < y,
                Le => x <= y,
                Gt => x > y,
                _ => x >= y,
            }))
        }
        And | Or => Err(ExprError::Type("internal: logic operator".into())),
    }
}

fn call(name: &str, args: &[Value], scope: &dyn Scope) -> Result<Value, ExprError> {
    let one = || num(&args[0], name);
    let v = match name {
        "min" | "max" => {
            let mut acc = num(&args[0], name)?;
            for a in &args[1..] {
                let x = num(a, name)?;
                acc = if name == "min" {
                    acc.min(x)
                } else {
                    acc.max(x)
                };
            }
            acc
        }
        "abs" => one()?.abs(),
        "sqrt" => {
            let x = one()?;
            if x < 0.0 {
                return Err(ExprError::Type(format!("sqrt of negative {x}")));
            }
            x.sqrt()
        }
        "floor" => one()?.floor(),
        "ceil" => one()?.ceil(),
        "round" => one()?.round(),
        "sin" => one()?.to_radians().sin(),
        "cos" => one()?.to_radians().cos(),
        "len" => match &args[0] {
            Value::List(l) => l.len() as f64,
            Value::Str(s) => s.chars().count() as f64,
            v => return Err(ExprError::Type(format!("len needs a list, found '{v}'"))),
        },
        _ => {
            return match scope.call(name, args) {
                Some(r) => r.map_err(ExprError::Call),
                None => Err(ExprError::Call(format!(
                    "function '{name}' is not available here"
                ))),
            };
        }
    };
    Ok(Value::Float(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    struct Map(BTreeMap<String, Value>);
    impl Scope for Map {
        fn get(&self, name: &str) -> Option<Value> {
            self.0.get(name).cloned()
        }
    }

    fn scope() -> Map {
        let mut m = BTreeMap::new();
        m.insert("volume".into(), Value::Float(600.0));
        m.insert("rate".into(), Value::Str("high".into()));
        m.insert("shots".into(), Value::Int(3));
        Map(m)
    }

    fn ev(s: &str) -> Value {
        Expr::parse(s).unwrap().eval(&scope()).unwrap()
    }

    #[test]
    fn arithmetic_precedence_and_functions() {
        assert_eq!(ev("1 + 2 * 3"), Value::Float(7.0));
        assert_eq!(ev("(1 + 2) * 3"), Value::Float(9.0));
        assert_eq!(ev("-2 * -3"), Value::Float(6.0));
        assert_eq!(ev("volume * 1000 / 2048"), Value::Float(600_000.0 / 2048.0));
        assert_eq!(ev("if(rate == 'high', 2048, 256)"), Value::Float(2048.0));
        assert_eq!(ev("max(shots, 5, 2)"), Value::Float(5.0));
        assert_eq!(ev("shots >= 3 && !(rate != 'high')"), Value::Bool(true));
        assert_eq!(ev("1.5e3"), Value::Float(1500.0));
        assert_eq!(ev("'S' + 2"), Value::Str("S2".into()));
    }

    #[test]
    fn faults_are_errors() {
        assert!(matches!(Expr::parse("1 +"), Err(ExprError::Syntax { .. })));
        assert!(matches!(
            Expr::parse("foo(1)"),
            Err(ExprError::Syntax { .. })
        ));
        assert!(matches!(
            Expr::parse("min()"),
            Err(ExprError::Syntax { .. })
        ));
        assert!(matches!(Expr::parse("1 2"), Err(ExprError::Syntax { .. })));
        let s = scope();
        assert!(Expr::parse("nope + 1").unwrap().eval(&s).is_err());
        assert!(Expr::parse("1 / 0").unwrap().eval(&s).is_err());
        assert!(Expr::parse("rate * 2").unwrap().eval(&s).is_err());
        assert!(Expr::parse("window_end(0)").unwrap().eval(&s).is_err());
        let deep = "(".repeat(200) + &")".repeat(200);
        assert!(Expr::parse(&deep).is_err());
    }

    #[test]
    fn names_are_collected() {
        let e = Expr::parse("if(a > b, min(c, 1), d)").unwrap();
        let n: Vec<String> = e.names().into_iter().collect();
        assert_eq!(n, ["a", "b", "c", "d"]);
    }
}
