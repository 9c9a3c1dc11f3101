//! PDDL for hpom: the syntax tree, parser, checker and printer of PDDL 2.1 temporal domains
//! and problems (with PDDL 2.2 timed initial literals and the HPOM `:processes` extension),
//! and the IPC plan formats.
//!
//! Pure: every function takes text and returns values; file names only appear in rendered
//! diagnostics. Reading goes in two passes — [`sexp`] turns text into nested lists, then the
//! grammar builds the [`ast`] — so the grammar never deals with characters and every node
//! keeps a [`Span`] for `file:line:column` messages.

pub mod ast;
pub mod check;
pub mod parse;
pub mod plan;
pub mod print;
pub mod sexp;
pub mod span;
pub mod types;

pub use ast::*;
pub use check::{Report, check_domain, check_domain_report, check_problem, check_problem_report};
pub use parse::{
    PddlFile, parse_any, parse_domain, parse_domain_warned, parse_problem, parse_problem_warned,
};
pub use plan::{Plan, PlanStep, parse_plan};
pub use print::{print_domain, print_problem};
pub use span::{Diagnostic, Diagnostics, LineCol, LineIndex, Span};
pub use types::{Objects, TypeTree};
