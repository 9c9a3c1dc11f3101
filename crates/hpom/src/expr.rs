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
//! Sizes are bounded at parse ([`ExprLimits`], at most [`MAX_NESTING`]), and the tree is a
//! flat arena walked iteratively, so no input can overflow the stack.
//!
//! Design: docs/design/input-limits.md

use crate::value::Value;
use std::collections::BTreeSet;
use std::fmt;

/// The hard ceiling on nesting depth: [`ExprLimits::max_depth`] above it is taken as this.
/// The parser descends once per nesting level (a handful of small frames), so this bounds
/// its stack whatever the configuration says.
pub const MAX_NESTING: usize = 256;

/// The size limits of one expression. The defaults are far above what real libraries write
/// (the CE-4 library's longest expression has 95 bytes and 11 terms).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExprLimits {
    /// Longest text, in bytes (`max_expression_bytes`; default 16,384).
    pub max_bytes: usize,
    /// Most terms: literals, names, calls and operators (`max_expression_terms`; default
    /// 4,096).
    pub max_terms: usize,
    /// Deepest nesting of parentheses, call arguments and unary operators
    /// (`max_expression_depth`; default 64, at most [`MAX_NESTING`]).
    pub max_depth: usize,
}

impl ExprLimits {
    /// The default limits.
    pub const DEFAULT: ExprLimits = ExprLimits {
        max_bytes: 16 * 1024,
        max_terms: 4096,
        max_depth: 64,
    };
}

impl Default for ExprLimits {
    fn default() -> Self {
        ExprLimits::DEFAULT
    }
}

/// A parsed expression: a flat arena of nodes (see the module docs), the root last.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    nodes: Vec<Node>,
}

/// One node; children are indices of earlier nodes.
#[derive(Clone, Debug, PartialEq)]
enum Node {
    /// A literal.
    Lit(Value),
    /// A name looked up in the scope.
    Var(String),
    /// A function call.
    Call(String, Vec<usize>),
    /// A unary operator: `-` or `!`.
    Unary(char, usize),
    /// A binary operator.
    Binary(BinOp, usize, usize),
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

impl BinOp {
    /// The operator's text.
    pub fn symbol(self) -> &'static str {
        use BinOp::*;
        match self {
            Or => "||",
            And => "&&",
            Lt => "<",
            Le => "<=",
            Gt => ">",
            Ge => ">=",
            Eq => "==",
            Ne => "!=",
            Add => "+",
            Sub => "-",
            Mul => "*",
            Div => "/",
            Rem => "%",
        }
    }

    /// Binding strength: `||` 1, `&&` 2, comparisons 3, sums 4, products 5.
    fn precedence(self) -> u8 {
        use BinOp::*;
        match self {
            Or => 1,
            And => 2,
            Lt | Le | Gt | Ge | Eq | Ne => 3,
            Add | Sub => 4,
            Mul | Div | Rem => 5,
        }
    }
}

/// Unary operators bind at this strength; literals, names, calls and parentheses above it.
const UNARY: u8 = 6;
const ATOM: u8 = 7;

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
    /// The text is over one of the [`ExprLimits`].
    #[error("{what}, over the limit {limit} = {value}")]
    Limit {
        /// The limit's name: `max_expression_bytes`, `max_expression_terms` or
        /// `max_expression_depth`.
        limit: &'static str,
        /// Its value.
        value: usize,
        /// What is too big, in words.
        what: String,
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
    nodes: Vec<Node>,
    limits: ExprLimits,
}

impl Parser<'_> {
    fn fail<T>(&self, message: impl Into<String>) -> Result<T, ExprError> {
        Err(ExprError::Syntax {
            column: self.i + 1,
            message: message.into(),
        })
    }

    /// Adds a node (one term), refusing the expression past `max_terms`.
    fn push(&mut self, node: Node) -> Result<usize, ExprError> {
        if self.nodes.len() >= self.limits.max_terms {
            return Err(ExprError::Limit {
                limit: "max_expression_terms",
                value: self.limits.max_terms,
                what: format!(
                    "the expression has more than {} terms (at column {})",
                    self.limits.max_terms,
                    self.i + 1
                ),
            });
        }
        self.nodes.push(node);
        Ok(self.nodes.len() - 1)
    }

    fn nest(&self, depth: usize) -> Result<(), ExprError> {
        let max = self.limits.max_depth.min(MAX_NESTING);
        if depth > max {
            return Err(ExprError::Limit {
                limit: "max_expression_depth",
                value: max,
                what: format!(
                    "the expression nests more than {max} deep (at column {})",
                    self.i + 1
                ),
            });
        }
        Ok(())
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

    fn binary(&mut self, op: BinOp, lhs: usize, rhs: usize) -> Result<usize, ExprError> {
        self.push(Node::Binary(op, lhs, rhs))
    }

    fn expr(&mut self, depth: usize) -> Result<usize, ExprError> {
        self.nest(depth)?;
        let mut lhs = self.and(depth)?;
        while self.eat("||") {
            let rhs = self.and(depth)?;
            lhs = self.binary(BinOp::Or, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn and(&mut self, depth: usize) -> Result<usize, ExprError> {
        let mut lhs = self.cmp(depth)?;
        while self.eat("&&") {
            let rhs = self.cmp(depth)?;
            lhs = self.binary(BinOp::And, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn cmp(&mut self, depth: usize) -> Result<usize, ExprError> {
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
                return self.binary(op, lhs, rhs);
            }
        }
        Ok(lhs)
    }

    fn sum(&mut self, depth: usize) -> Result<usize, ExprError> {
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
            lhs = self.binary(op, lhs, rhs)?;
        }
    }

    fn product(&mut self, depth: usize) -> Result<usize, ExprError> {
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
            lhs = self.binary(op, lhs, rhs)?;
        }
    }

    fn unary(&mut self, depth: usize) -> Result<usize, ExprError> {
        self.nest(depth)?;
        for op in ['-', '!'] {
            if self.eat(if op == '-' { "-" } else { "!" }) {
                let e = self.unary(depth + 1)?;
                return self.push(Node::Unary(op, e));
            }
        }
        self.primary(depth)
    }

    fn primary(&mut self, depth: usize) -> Result<usize, ExprError> {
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
                Ok(v) => self.push(Node::Lit(Value::Float(v))),
                Err(_) => {
                    let message = format!("'{text}' is not a number");
                    self.i = start;
                    self.fail(message)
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
            return self.push(Node::Lit(Value::Str(text)));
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
                "true" => return self.push(Node::Lit(Value::Bool(true))),
                "false" => return self.push(Node::Lit(Value::Bool(false))),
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
                return self.push(Node::Call(name, args));
            }
            return self.push(Node::Var(name));
        }
        // `c` may be the first byte of a multi-byte character: name the character.
        let ch = std::str::from_utf8(&self.s[self.i..])
            .ok()
            .and_then(|s| s.chars().next())
            .unwrap_or(c as char);
        self.fail(format!("unexpected '{ch}'"))
    }
}

/// One step of [`Expr::eval`]'s explicit stack.
enum Task {
    /// Evaluate node i, pushing its value.
    Eval(usize),
    /// Node i's operands are on the value stack: apply it.
    Apply(usize),
    /// The left operand of `&&` / `||` node i is on the stack: short-circuit or go on.
    Logic(usize),
    /// The right operand of a logic operator is on the stack: it must be a bool.
    Truth,
    /// The condition of `if` node i is on the stack: evaluate one branch.
    If(usize),
}

/// One step of the printer's explicit stack.
enum Print<'a> {
    /// Print node i; parenthesised when it binds more loosely than `min`.
    Node(usize, u8),
    /// Print this text.
    Text(&'a str),
}

impl Expr {
    /// Parses an expression within the default [`ExprLimits`].
    pub fn parse(text: &str) -> Result<Expr, ExprError> {
        Expr::parse_with(text, &ExprLimits::DEFAULT)
    }

    /// Parses an expression within `limits`.
    pub fn parse_with(text: &str, limits: &ExprLimits) -> Result<Expr, ExprError> {
        if text.len() > limits.max_bytes {
            return Err(ExprError::Limit {
                limit: "max_expression_bytes",
                value: limits.max_bytes,
                what: format!("the expression is {} bytes long", text.len()),
            });
        }
        let mut p = Parser {
            s: text.as_bytes(),
            i: 0,
            nodes: Vec::new(),
            limits: *limits,
        };
        p.expr(0)?;
        p.ws();
        if p.i < p.s.len() {
            let ch = text[p.i..].chars().next().unwrap_or('?');
            return p.fail(format!("unexpected '{ch}'"));
        }
        Ok(Expr { nodes: p.nodes })
    }

    /// How many terms (literals, names, calls, operators) the expression has.
    pub fn terms(&self) -> usize {
        self.nodes.len()
    }

    fn root(&self) -> usize {
        self.nodes.len().saturating_sub(1)
    }

    /// The names the expression reads (not function names).
    pub fn names(&self) -> BTreeSet<String> {
        self.nodes
            .iter()
            .filter_map(|n| match n {
                Node::Var(v) => Some(v.clone()),
                _ => None,
            })
            .collect()
    }

    /// Evaluates the expression in `scope` (iteratively: see the module docs).
    pub fn eval(&self, scope: &dyn Scope) -> Result<Value, ExprError> {
        let internal = || ExprError::Type("internal: malformed expression".into());
        let node = |i: usize| self.nodes.get(i).ok_or_else(internal);
        let mut tasks = vec![Task::Eval(self.root())];
        let mut vals: Vec<Value> = Vec::new();
        while let Some(task) = tasks.pop() {
            match task {
                Task::Eval(i) => match node(i)? {
                    Node::Lit(v) => vals.push(v.clone()),
                    Node::Var(n) => {
                        vals.push(scope.get(n).ok_or_else(|| ExprError::Unknown(n.clone()))?)
                    }
                    Node::Unary(_, a) => {
                        tasks.push(Task::Apply(i));
                        tasks.push(Task::Eval(*a));
                    }
                    Node::Binary(BinOp::And | BinOp::Or, a, _) => {
                        tasks.push(Task::Logic(i));
                        tasks.push(Task::Eval(*a));
                    }
                    Node::Binary(_, a, b) => {
                        tasks.push(Task::Apply(i));
                        tasks.push(Task::Eval(*b));
                        tasks.push(Task::Eval(*a));
                    }
                    Node::Call(name, args) if name == "if" => {
                        tasks.push(Task::If(i));
                        tasks.push(Task::Eval(*args.first().ok_or_else(internal)?));
                    }
                    Node::Call(_, args) => {
                        tasks.push(Task::Apply(i));
                        tasks.extend(args.iter().rev().map(|a| Task::Eval(*a)));
                    }
                },
                Task::Logic(i) => {
                    let Node::Binary(op, _, b) = node(i)? else {
                        return Err(internal());
                    };
                    let av = truth(vals.pop().ok_or_else(internal)?)?;
                    if (*op == BinOp::And && !av) || (*op == BinOp::Or && av) {
                        vals.push(Value::Bool(av));
                    } else {
                        tasks.push(Task::Truth);
                        tasks.push(Task::Eval(*b));
                    }
                }
                Task::Truth => {
                    let v = truth(vals.pop().ok_or_else(internal)?)?;
                    vals.push(Value::Bool(v));
                }
                Task::If(i) => {
                    let Node::Call(_, args) = node(i)? else {
                        return Err(internal());
                    };
                    let c = truth(vals.pop().ok_or_else(internal)?)?;
                    let arm = args.get(if c { 1 } else { 2 }).ok_or_else(internal)?;
                    tasks.push(Task::Eval(*arm));
                }
                Task::Apply(i) => {
                    let v = match node(i)? {
                        Node::Unary(op, _) => unary(*op, vals.pop().ok_or_else(internal)?)?,
                        Node::Binary(op, _, _) => {
                            let b = vals.pop().ok_or_else(internal)?;
                            let a = vals.pop().ok_or_else(internal)?;
                            binary(*op, a, b)?
                        }
                        Node::Call(name, args) => {
                            let at = vals.len().checked_sub(args.len()).ok_or_else(internal)?;
                            let given = vals.split_off(at);
                            call(name, &given, scope)?
                        }
                        Node::Lit(_) | Node::Var(_) => return Err(internal()),
                    };
                    vals.push(v);
                }
            }
        }
        match (vals.pop(), vals.is_empty()) {
            (Some(v), true) => Ok(v),
            _ => Err(internal()),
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

    /// How tightly node `i` binds, for parenthesising.
    fn binds(&self, i: usize) -> u8 {
        match self.nodes.get(i) {
            Some(Node::Binary(op, _, _)) => op.precedence(),
            Some(Node::Unary(..)) => UNARY,
            _ => ATOM,
        }
    }
}

/// Prints the expression in the language's own syntax, with the fewest parentheses; the
/// text parses back to the same expression. Iterative (an explicit stack).
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.nodes.is_empty() {
            return Ok(());
        }
        let mut stack = vec![Print::Node(self.root(), 0)];
        while let Some(step) = stack.pop() {
            let (i, min) = match step {
                Print::Text(t) => {
                    f.write_str(t)?;
                    continue;
                }
                Print::Node(i, min) => (i, min),
            };
            let Some(node) = self.nodes.get(i) else {
                return Err(fmt::Error);
            };
            let mine = self.binds(i);
            let paren = mine < min;
            if paren {
                f.write_str("(")?;
                stack.push(Print::Text(")"));
            }
            // Pushed in reverse: the stack pops the first part first.
            match node {
                Node::Lit(v) => literal(f, v)?,
                Node::Var(n) => f.write_str(n)?,
                Node::Unary(op, a) => {
                    f.write_str(if *op == '-' { "-" } else { "!" })?;
                    stack.push(Print::Node(*a, UNARY));
                }
                Node::Binary(op, a, b) => {
                    let p = op.precedence();
                    // Left-associative chains print flat; a comparison takes no comparison
                    // on either side (the grammar has one per `cmp`).
                    let left = if p == 3 { p + 1 } else { p };
                    stack.push(Print::Node(*b, p + 1));
                    stack.push(Print::Text(" "));
                    stack.push(Print::Text(op.symbol()));
                    stack.push(Print::Text(" "));
                    stack.push(Print::Node(*a, left));
                }
                Node::Call(name, args) => {
                    f.write_str(name)?;
                    f.write_str("(")?;
                    stack.push(Print::Text(")"));
                    for (k, a) in args.iter().enumerate().rev() {
                        stack.push(Print::Node(*a, 0));
                        if k > 0 {
                            stack.push(Print::Text(", "));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// A literal as the parser reads it back.
fn literal(f: &mut fmt::Formatter<'_>, v: &Value) -> fmt::Result {
    match v {
        // Whole numbers as written (`2048`); others in Rust's shortest round-trip form.
        Value::Float(x) if x.fract() == 0.0 && x.abs() < 1e15 => write!(f, "{x}"),
        Value::Float(x) if x.is_finite() => write!(f, "{x:?}"),
        Value::Float(x) if x.is_nan() => f.write_str("(0 / 0)"),
        Value::Float(x) if *x > 0.0 => f.write_str("1e999"),
        Value::Float(_) => f.write_str("(-1e999)"),
        Value::Str(s) if s.contains('\'') => write!(f, "\"{s}\""),
        Value::Str(s) => write!(f, "'{s}'"),
        other => write!(f, "{other}"),
    }
}

fn unary(op: char, v: Value) -> Result<Value, ExprError> {
    match (op, v) {
        ('-', Value::Int(i)) => Ok(i
            .checked_neg()
            .map_or(Value::Float(-(i as f64)), Value::Int)),
        ('-', Value::Float(x)) => Ok(Value::Float(-x)),
        ('-', v) => Err(ExprError::Type(format!("cannot negate {} '{v}'", v.kind()))),
        (_, Value::Bool(b)) => Ok(Value::Bool(!b)),
        (_, v) => Err(ExprError::Type(format!("'!' needs a bool, found '{v}'"))),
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
    if !FUNCTIONS.iter().any(|(f, _)| *f == name) {
        return match scope.call(name, args) {
            Some(r) => r.map_err(ExprError::Call),
            None => Err(ExprError::Call(format!(
                "function '{name}' is not available here"
            ))),
        };
    }
    let Some(first) = args.first() else {
        return Err(ExprError::Call(format!("{name} needs an argument")));
    };
    let one = || num(first, name);
    let v = match name {
        "min" | "max" => {
            let mut acc = num(first, name)?;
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
        "len" => match first {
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

    fn chain(n: usize) -> String {
        let mut s = String::with_capacity(4 * n);
        s.push('1');
        for _ in 1..n {
            s.push_str(" + 1");
        }
        s
    }

    fn limit_of(e: Result<Expr, ExprError>) -> &'static str {
        match e {
            Err(ExprError::Limit { limit, .. }) => limit,
            other => panic!("expected a limit error, found {other:?}"),
        }
    }

    #[test]
    fn a_long_flat_chain_is_refused_by_a_named_limit() {
        let text = chain(200_000);
        let err = Expr::parse(&text).unwrap_err();
        assert!(
            err.to_string()
                .contains("over the limit max_expression_bytes = 16384"),
            "{err}"
        );
        let roomy = ExprLimits {
            max_bytes: usize::MAX,
            ..ExprLimits::DEFAULT
        };
        let err = Expr::parse_with(&text, &roomy).unwrap_err();
        assert!(
            err.to_string()
                .contains("over the limit max_expression_terms = 4096"),
            "{err}"
        );
        // Within the default limits, a flat chain is fine.
        assert_eq!(ev(&chain(2000)), Value::Float(2000.0));
    }

    #[test]
    fn deep_nesting_is_refused_by_a_named_limit() {
        let deep = "(".repeat(100_000) + "1" + &")".repeat(100_000);
        assert_eq!(limit_of(Expr::parse(&deep)), "max_expression_bytes");
        let roomy = ExprLimits {
            max_bytes: usize::MAX,
            max_terms: usize::MAX,
            max_depth: usize::MAX,
        };
        let err = Expr::parse_with(&deep, &roomy).unwrap_err();
        assert!(
            err.to_string()
                .contains(&format!("max_expression_depth = {MAX_NESTING}")),
            "{err}"
        );
        let unary = "-".repeat(100_000) + "1";
        assert_eq!(
            limit_of(Expr::parse_with(&unary, &roomy)),
            "max_expression_depth"
        );
        let calls = "abs(".repeat(70) + "1" + &")".repeat(70);
        assert_eq!(limit_of(Expr::parse(&calls)), "max_expression_depth");
        let ok = "(".repeat(60) + "1" + &")".repeat(60);
        assert_eq!(ev(&ok), Value::Float(1.0));
    }

    /// Every walk of a parsed tree is iterative: a 200,000-term chain (admitted by roomy
    /// limits) parses, evaluates, prints, reads back and drops on a 256 KiB stack.
    #[test]
    fn walks_do_not_recurse_on_a_long_chain() {
        let handle = std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(|| {
                let roomy = ExprLimits {
                    max_bytes: usize::MAX,
                    max_terms: usize::MAX,
                    ..ExprLimits::DEFAULT
                };
                let text = chain(200_000) + " > 0 && true || x";
                let e = Expr::parse_with(&text, &roomy).unwrap();
                assert_eq!(e.eval(&scope()).unwrap(), Value::Bool(true));
                assert_eq!(e.names().len(), 1);
                let printed = e.to_string();
                assert!(printed == text, "the chain prints as it was written");
                let again = Expr::parse_with(&printed, &roomy).unwrap();
                assert!(again == e);
                let copy = e.clone();
                drop(e);
                drop(again);
                copy.terms()
            })
            .unwrap();
        assert_eq!(handle.join().unwrap(), 400_005);
    }

    #[test]
    fn printing_round_trips_with_the_fewest_parentheses() {
        for (text, printed) in [
            ("(1 + 2) * 3", "(1 + 2) * 3"),
            ("1 - (2 - 3)", "1 - (2 - 3)"),
            ("(1 - 2) - 3", "1 - 2 - 3"),
            ("-(1 + 2)", "-(1 + 2)"),
            ("- -x", "--x"),
            (
                "!(a < b) || (a < b) == false",
                "!(a < b) || (a < b) == false",
            ),
            ("if(rate=='high',2048,256)", "if(rate == 'high', 2048, 256)"),
            ("\"it's\" + 'q\"'", "\"it's\" + 'q\"'"),
            ("1e999 * .5e-3", "1e999 * 0.0005"),
            ("window_start()", "window_start()"),
            ("a && (b || c) && d", "a && (b || c) && d"),
        ] {
            let e = Expr::parse(text).unwrap();
            assert_eq!(e.to_string(), printed, "{text}");
            assert_eq!(Expr::parse(printed).unwrap(), e, "{text}");
        }
    }

    #[test]
    fn negating_the_smallest_int_does_not_overflow() {
        let mut m = BTreeMap::new();
        m.insert("n".into(), Value::Int(i64::MIN));
        let v = Expr::parse("-n").unwrap().eval(&Map(m)).unwrap();
        assert_eq!(v, Value::Float(-(i64::MIN as f64)));
    }
}
