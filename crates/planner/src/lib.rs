//! The temporal planner of hpom. Its first stage, described here, is the ground task
//! ([`task`]) and the grounder ([`ground()`]) that builds it from a parsed PDDL 2.1 domain and
//! problem (with PDDL 2.2 timed initial literals). Pure: no I/O, no clock.
//!
//! # The ground task
//!
//! The task is shaped for a forward search over snap actions in the style of POPF (Coles et
//! al. 2010): each durative action is a start snap action, an end snap action and an
//! invariant; TILs are events pinned in time.
//!
//! - Facts and numeric variables get dense ids ([`FactId`], [`NumId`]), so a state is a bitset
//!   ([`FactSet`]) plus a `Vec<f64>`. Only *fluent* ones get ids; everything that never
//!   changes is folded into the conditions as a constant. An undefined numeric value is NaN,
//!   and every evaluation helper treats reading it as failure.
//! - A [`Condition`] is split into sorted positive and negative fact lists, numeric
//!   comparisons and a general remainder ([`Formula`], negation normal form) that is `true`
//!   for the plain conjunctions nearly all IPC temporal domains use. Checking one is then a
//!   few bit tests.
//! - [`Effects`] list adds, deletes (adds win, as PDDL 2.1 applies deletes first) and numeric
//!   effects, plus conditional effects. For durative actions a conditional effect keeps the
//!   timed parts of its condition as written ([`TimedCondition`]).
//! - Duration constraints stay constraints, folded to constants where they read only static
//!   functions; [`Durative::constant_duration`] and [`Durative::constant_bounds`] say when
//!   the duration does not depend on the state.
//! - [`TaskIndex`] lists the readers, adders, deleters and numeric readers and writers of
//!   every fact and variable. These are what the search needs for POPF's ordering
//!   constraints and for VAL's rule that no event may touch what a simultaneous one reads or
//!   changes (Howey, Long and Fox 2004).
//!
//! # The grounder
//!
//! It follows Fast Downward's translator (Helmert 2009): a lifted, delete-relaxed reachability
//! analysis decides which ground actions and atoms can ever matter, and only those are built.
//! Choices and reasons:
//!
//! - **Semi-naive Datalog evaluation** ([`ground`](mod@ground) module, `reach`). A schema is
//!   instantiated by joining the positive atoms of its condition against the atoms reached so
//!   far, always matching next the atom with the fewest candidates under the current binding
//!   (an index by predicate, position and object). Cheap tests (equality, negative static
//!   atoms, static comparisons) prune partial bindings. The cost is proportional to the ground
//!   actions found, not to the product of the parameter types.
//! - **Static function tables as relations.** A static function the action cannot do without
//!   (its duration, unconditional effect amounts, top-level comparisons) is joined like a
//!   static predicate over its defined values, so undefined combinations are never
//!   enumerated: in satellite, `(= ?duration (slew_time ?from ?to))` binds `?to` from the
//!   defined slew times rather than from every direction. Reading an undefined static value
//!   makes an action inapplicable (PDDL 2.1, Fox and Long 2003), so such actions are dropped.
//! - **Snap actions in the relaxation.** Each durative schema gives two rules. A start rule
//!   (body: the at-start condition) reaches the start effects. A full rule (body: every
//!   condition) decides that the ground action exists and reaches its end effects. An
//!   over-all or at-end condition may therefore be established by the action's own start, or
//!   by actions that start while it runs. This is the temporal relaxed planning graph of
//!   CRIKEY3 and POPF (Coles et al. 2008, 2010), and it keeps required-concurrency domains
//!   (match-cellar, TMS) intact, where treating every condition as a precondition would prune
//!   the actions they need. One refinement keeps it tight: an over-all atom of a predicate
//!   that no start effect adds must already hold when the action starts, so the start rule
//!   joins it too. In depots, a hoist then only lifts crates where it stands.
//! - **TILs.** Atoms a TIL adds count as reachable. Predicates a TIL touches stay fluent, so
//!   facts only TILs add remain facts.
//! - **Folding in rounds.** Predicates and functions no effect or TIL changes are static and
//!   folded while instantiating. After that, rounds of simplification repeat until nothing
//!   changes:
//!   - a fluent atom that holds initially and is never deleted becomes `true`;
//!   - one that ground relaxed reachability no longer reaches becomes `false`;
//!   - a numeric variable no remaining action writes becomes a constant;
//!   - actions whose conditions become false, or that are left without effects, are dropped.
//! - **Errors, not panics.** [`GroundError`] names the action, fact, procedure or limit
//!   concerned. [`GroundLimits`] bounds the reachable ground actions and facts, so oversized
//!   tasks fail fast. HPOM `:processes` procedures are rejected: the planner needs the
//!   standard form with the numbers filled in (SPEC §3).
//!
//! Quantifiers are expanded over the objects. `imply` and negations are pushed down, and a
//! negated comparison takes the opposite operator, which is false on undefined values. The
//! result is checked against a brute-force oracle on the syntax tree (`tests/oracle.rs`).
//!
//! # References
//!
//! - M. Helmert, "Concise finite-domain representations for PDDL planning tasks", AIJ 173,
//!   2009 (the translator's reachability analysis and instantiation).
//! - M. Fox, D. Long, "PDDL2.1: an extension to PDDL for expressing temporal planning
//!   domains", JAIR 20, 2003. S. Edelkamp, J. Hoffmann, "PDDL2.2", TR 195, Freiburg, 2004.
//! - A. Coles, M. Fox, D. Long, A. Smith, "Planning with problems requiring temporal
//!   coordination", AAAI 2008. A. Coles, A. Coles, M. Fox, D. Long, "Forward-chaining
//!   partial-order planning", ICAPS 2010.
//! - R. Howey, D. Long, M. Fox, "VAL: automatic plan validation, continuous effects and mixed
//!   initiative planning using PDDL", ICTAI 2004.

pub mod ground;
pub mod relaxed;
pub mod schedule;
pub mod search;
pub mod solve;
pub mod task;
pub mod temporal;

pub use ground::{GroundError, GroundLimits, ground};
pub use solve::{Found, Observer, SolveError, SolveOptions, Solved, solve};
pub use task::*;
