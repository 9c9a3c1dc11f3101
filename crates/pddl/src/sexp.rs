//! The first reading pass: text into s-expressions.
//!
//! PDDL is Lisp-shaped, so the file is read once into a tree of lists and atoms and the
//! grammar works on that tree. The reader is iterative with an explicit stack and a depth
//! limit, so no input — however deep or malformed — can overflow the stack.

use crate::span::{Diagnostic, Span};

/// How deeply lists may nest; real PDDL stays below 30.
pub const MAX_DEPTH: usize = 256;

/// An atom or a parenthesised list, with its location.
#[derive(Clone, Debug, PartialEq)]
pub enum Sexp {
    /// A symbol, keyword, variable or number, lower-cased.
    Atom(String, Span),
    /// `( ... )`.
    List(Vec<Sexp>, Span),
}

impl Sexp {
    /// Where the expression was written.
    pub fn span(&self) -> Span {
        match self {
            Sexp::Atom(_, s) | Sexp::List(_, s) => *s,
        }
    }

    /// The atom's text, if it is an atom.
    pub fn atom(&self) -> Option<&str> {
        match self {
            Sexp::Atom(a, _) => Some(a),
            Sexp::List(..) => None,
        }
    }

    /// The list's items, if it is a list.
    pub fn list(&self) -> Option<&[Sexp]> {
        match self {
            Sexp::List(items, _) => Some(items),
            Sexp::Atom(..) => None,
        }
    }
}

/// Whether `b` separates tokens: ASCII whitespace including vertical tab (which
/// `u8::is_ascii_whitespace` leaves out).
pub fn is_space(b: u8) -> bool {
    b.is_ascii_whitespace() || b == 0x0b
}

/// Reads every top-level expression of `text`.
pub fn read_all(text: &str) -> Result<Vec<Sexp>, Diagnostic> {
    let bytes = text.as_bytes();
    let mut stack: Vec<(usize, Vec<Sexp>)> = Vec::new();
    let mut top = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(Diagnostic::new(
                        Span::new(i, i + 1),
                        format!("lists nest deeper than {MAX_DEPTH} levels"),
                    ));
                }
                stack.push((i, Vec::new()));
                i += 1;
            }
            b')' => {
                let Some((start, items)) = stack.pop() else {
                    return Err(Diagnostic::new(
                        Span::new(i, i + 1),
                        "expected an expression, found ')' with no matching '('",
                    ));
                };
                let list = Sexp::List(items, Span::new(start, i + 1));
                match stack.last_mut() {
                    Some((_, parent)) => parent.push(list),
                    None => top.push(list),
                }
                i += 1;
            }
            _ if is_space(b) => i += 1,
            _ => {
                let start = i;
                while i < bytes.len() {
                    let c = bytes[i];
                    if c == b'(' || c == b')' || c == b';' || is_space(c) {
                        break;
                    }
                    i += 1;
                }
                // Only ASCII bytes end an atom, so `start..i` is on char boundaries.
                let raw = &text[start..i];
                let atom = if raw.bytes().any(|c| c.is_ascii_uppercase()) {
                    raw.to_ascii_lowercase()
                } else {
                    raw.to_owned()
                };
                let atom = Sexp::Atom(atom, Span::new(start, i));
                match stack.last_mut() {
                    Some((_, parent)) => parent.push(atom),
                    None => top.push(atom),
                }
            }
        }
    }
    if let Some((start, _)) = stack.first() {
        return Err(Diagnostic::new(
            Span::new(*start, *start + 1),
            "expected ')' to close this '(', found the end of the file",
        ));
    }
    Ok(top)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_nested_lists_and_lowercases() {
        let t = read_all("(Define (P ?X) ; c\n 1.5)").unwrap();
        assert_eq!(t.len(), 1);
        let items = t[0].list().unwrap();
        assert_eq!(items[0].atom(), Some("define"));
        assert_eq!(items[1].list().unwrap()[1].atom(), Some("?x"));
        assert_eq!(items[2].atom(), Some("1.5"));
    }

    #[test]
    fn unbalanced_is_an_error_not_a_panic() {
        assert!(read_all("(a (b)").is_err());
        assert!(read_all("a)").is_err());
        let deep = "(".repeat(100_000);
        assert!(read_all(&deep).is_err());
    }
}
