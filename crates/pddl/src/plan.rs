//! Plans in the IPC formats.
//!
//! Temporal: `0.000: (action arg ...) [duration]`, one happening a line; sequential:
//! `(action arg ...)`, optionally numbered `1: (action ...)`. `;` starts a comment. The
//! reader works on tokens, not lines, so a step split over lines still reads; every fault
//! carries its location.

use crate::ast::Name;
use crate::span::{Diagnostic, Diagnostics, Span};
use std::fmt;

/// One step of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    /// The start time; `None` in a sequential plan without times.
    pub time: Option<f64>,
    /// The action's name, lower-cased.
    pub action: Name,
    /// The arguments, lower-cased object names.
    pub args: Vec<Name>,
    /// `[d]`; `None` for an instantaneous action.
    pub duration: Option<f64>,
    /// The whole step.
    pub span: Span,
}

/// A parsed plan: its steps in file order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Plan {
    /// The steps, as written.
    pub steps: Vec<PlanStep>,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Open,
    Close,
    LBracket,
    RBracket,
    Colon,
    Word(String),
}

fn tokens(text: &str) -> Vec<(Tok, Span)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        let single = match b {
            b'(' => Some(Tok::Open),
            b')' => Some(Tok::Close),
            b'[' => Some(Tok::LBracket),
            b']' => Some(Tok::RBracket),
            b':' => Some(Tok::Colon),
            _ => None,
        };
        if let Some(t) = single {
            out.push((t, Span::new(i, i + 1)));
            i += 1;
        } else if b == b';' {
            while i < bytes.len() && bytes[i] != b'\n' {
                i += 1;
            }
        } else if crate::sexp::is_space(b) {
            i += 1;
        } else {
            let start = i;
            while i < bytes.len()
                && !b"()[]:;".contains(&bytes[i])
                && !crate::sexp::is_space(bytes[i])
            {
                i += 1;
            }
            out.push((
                Tok::Word(text[start..i].to_ascii_lowercase()),
                Span::new(start, i),
            ));
        }
    }
    out
}

fn number(word: &str, span: Span, what: &str) -> Result<f64, Diagnostic> {
    match word.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Diagnostic::new(
            span,
            format!("expected a finite {what}, found '{word}'"),
        )),
        Err(_) => Err(Diagnostic::new(
            span,
            format!("expected a {what} (a number), found '{word}'"),
        )),
    }
}

/// Reads a plan in either IPC format, reporting every malformed step.
pub fn parse_plan(text: &str) -> Result<Plan, Diagnostics> {
    let toks = tokens(text);
    let mut steps = Vec::new();
    let mut errors = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        match step(&toks, &mut i) {
            Ok(s) => steps.push(s),
            Err(d) => {
                errors.push(d);
                // Resynchronise at the next line that starts a step.
                let line_of = |s: Span| text[..s.start as usize].matches('\n').count();
                let bad_line = toks.get(i).map(|t| line_of(t.1));
                while i < toks.len() && Some(line_of(toks[i].1)) == bad_line {
                    i += 1;
                }
            }
        }
    }
    if errors.is_empty() {
        Ok(Plan { steps })
    } else {
        Err(Diagnostics(errors))
    }
}

fn step(toks: &[(Tok, Span)], i: &mut usize) -> Result<PlanStep, Diagnostic> {
    let start_span = toks[*i].1;
    let mut time = None;
    if let Tok::Word(w) = &toks[*i].0 {
        let t = number(w, toks[*i].1, "start time")?;
        if t < 0.0 {
            return Err(Diagnostic::new(
                toks[*i].1,
                format!("expected a start time >= 0, found {w}"),
            ));
        }
        *i += 1;
        match toks.get(*i) {
            Some((Tok::Colon, _)) => *i += 1,
            Some((_, s)) => return Err(Diagnostic::new(*s, "expected ':' after the start time")),
            None => {
                return Err(Diagnostic::new(
                    start_span,
                    "expected ':' after the start time, found the end of the plan",
                ));
            }
        }
        time = Some(t);
    }
    match toks.get(*i) {
        Some((Tok::Open, _)) => *i += 1,
        Some((_, s)) => return Err(Diagnostic::new(*s, "expected '(' to open an action")),
        None => {
            return Err(Diagnostic::new(
                start_span,
                "expected '(' to open an action, found the end of the plan",
            ));
        }
    }
    let mut words = Vec::new();
    let close = loop {
        match toks.get(*i) {
            Some((Tok::Word(w), s)) => {
                words.push(Name {
                    text: w.clone(),
                    span: *s,
                });
                *i += 1;
            }
            Some((Tok::Close, s)) => {
                *i += 1;
                break *s;
            }
            Some((_, s)) => {
                return Err(Diagnostic::new(
                    *s,
                    "expected an action name, an argument or ')'",
                ));
            }
            None => {
                return Err(Diagnostic::new(
                    start_span,
                    "expected ')' to close the action, found the end of the plan",
                ));
            }
        }
    };
    if words.is_empty() {
        return Err(Diagnostic::new(
            start_span.to(close),
            "expected an action name, found '()'",
        ));
    }
    let action = words.remove(0);
    let mut end = close;
    let mut duration = None;
    if let Some((Tok::LBracket, _)) = toks.get(*i) {
        *i += 1;
        let (Some((Tok::Word(w), s)), Some((Tok::RBracket, rb))) = (toks.get(*i), toks.get(*i + 1))
        else {
            let s = toks.get(*i).map(|t| t.1).unwrap_or(close);
            return Err(Diagnostic::new(s, "expected '[duration]'"));
        };
        let d = number(w, *s, "duration")?;
        if d < 0.0 {
            return Err(Diagnostic::new(
                *s,
                format!("expected a duration >= 0, found {w}"),
            ));
        }
        duration = Some(d);
        end = *rb;
        *i += 2;
    }
    Ok(PlanStep {
        time,
        action,
        args: words,
        duration,
        span: start_span.to(end),
    })
}

/// Formats a time or duration in plain decimal: at least three decimals (the IPC's
/// millisecond grid), more only where the value needs them; never an exponent, never `-0`.
pub fn format_number(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let fixed = format!("{v:.3}");
    if fixed.parse::<f64>().ok() == Some(v) {
        fixed
    } else {
        let s = format!("{v}");
        if s.contains('.') { s } else { format!("{s}.0") }
    }
}

impl fmt::Display for PlanStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(t) = self.time {
            write!(f, "{}: ", format_number(t))?;
        }
        write!(f, "({}", self.action)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")?;
        if let Some(d) = self.duration {
            write!(f, " [{}]", format_number(d))?;
        }
        Ok(())
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in &self.steps {
            writeln!(f, "{s}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_temporal_and_sequential_steps() {
        let p = parse_plan("; c\n0.000: (Navigate r w1 w2) [5.5]\n1.5:(x)\n(y a)\n").unwrap();
        assert_eq!(p.steps.len(), 3);
        assert_eq!(p.steps[0].action.text, "navigate");
        assert_eq!(p.steps[0].duration, Some(5.5));
        assert_eq!(p.steps[1].time, Some(1.5));
        assert_eq!(p.steps[2].time, None);
        assert_eq!(
            p.to_string(),
            "0.000: (navigate r w1 w2) [5.500]\n1.500: (x)\n(y a)\n"
        );
        assert_eq!(parse_plan(&p.to_string()).unwrap(), p);
    }

    #[test]
    fn reports_every_bad_line() {
        let e = parse_plan("0.0 (a)\nx: (b)\n2: (c) [q]\n3: (ok)\n").unwrap_err();
        assert_eq!(e.0.len(), 3);
    }

    #[test]
    fn vertical_tab_separates_tokens() {
        let p = parse_plan("Q\n\n\x0b").unwrap_err();
        assert_eq!(p.0.len(), 1);
        assert_eq!(parse_plan("(a\x0bb)").unwrap().steps[0].args.len(), 1);
    }

    #[test]
    fn numbers_print_plainly() {
        assert_eq!(format_number(-0.0), "0.000");
        assert_eq!(format_number(1e20), "100000000000000000000.000");
        assert_eq!(format_number(0.1234), "0.1234");
    }
}
