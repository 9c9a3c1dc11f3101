//! The temporal planner of hpom: PDDL 2.1 durative actions with numeric fluents, duration
//! inequalities and PDDL 2.2 timed initial literals. Pure: no I/O, no clock — time limits,
//! cancellation and progress reports go through [`Observer`].
//!
//! The pipeline is [`solve()`]: ground ([`ground()`]), search ([`search`]), remove slack
//! ([`schedule`]), then validate the printed plan with the independent validator (crate
//! `validate`) before it may leave. A plan that fails validation is a bug reported as
//! [`SolveError::InvalidPlan`], never an output.
//!
//! # The search, and why
//!
//! - **Decision epochs with explicit time** ([`search`]), after Sapa and Temporal Fast
//!   Downward, rather than POPF's partial-order search with an STN. A state carries its clock,
//!   so timed literals, deadlines and numeric effects at either end of an action are plain
//!   state updates and every plan is valid by construction when happenings are kept ε (1 ms)
//!   apart; POPF's advantage — starting actions at instants other than epochs — matters for
//!   required concurrency, which this engine handles only where an action can start ε after
//!   some happening (see [`search`]'s docs for what it misses).
//! - **Phases.** First one action at a time (each durative action *compressed*, as
//!   Kairos' M2 and YAHSP do), which has no timing variants and finds first plans fast in the
//!   IPC 2002 domains; it gets half of the time budget (15 % with timed literals, where it
//!   rarely fits the windows). Then the concurrent engine, anytime, pruned by the best
//!   makespan so far.
//! - **Heuristics.** FF's relaxed plan over compressed actions with helpful actions
//!   ([`relaxed`]); with timed literals, a temporal relaxed planning graph that keeps
//!   window facts exact, so closed windows and passed deadlines are detected as dead ends
//!   ([`temporal`]). Lazy greedy best-first search with a helpful-actions queue and LAMA's
//!   boost on progress. Numeric start conditions enter the layered relaxation coarsely (after
//!   Metric-FF's monotonicity): one false in the state becomes reachable once a reachable
//!   action moves one of its variables the helpful way, and that action joins the relaxed
//!   plan; amounts are not counted, so repeated refuelling is under-estimated.
//! - **Makespan in the improvement phase: a portfolio of configurations.** The layered
//!   relaxed plan counts actions and ignores time, so in domains of independent agents
//!   (satellites, rovers) it lets one agent do everything: satellite-time p06 of IPC 2002
//!   stayed at makespan 239 for the whole budget. The concurrent phase therefore runs up to
//!   four configurations — ties between equal heuristic values first in first out, or
//!   earliest clock first; and, without timed literals, the layered relaxation or the
//!   temporal one ([`temporal`], built without windows), whose relaxed plan takes every fact
//!   from its *earliest* achiever and so spreads the work over agents that can act at once
//!   (TFD and POPF guide by time in the same spirit; Sapa's makespan heuristics too).
//!   Satellite p06: 239 → 56.1 (Kairos 1.0.6: 64.5). No configuration wins everywhere (by
//!   clock: elevator; FIFO layered: driverlog, satellite p05), so they take turns of a fixed
//!   number of expansions, each *resuming* its own search ([`search::Search`]) rather than
//!   restarting it — a restart loses the deep searches driverlog's better plans come from —
//!   and each prunes by the best makespan any of them has found. Until the first plan only
//!   the first runs, so a deep first plan is not slowed down. A configuration that
//!   exhausts the space below the bound ends the phase: no other can do better.
//! - **Threads** ([`SolveOptions::threads`]): the configurations are shared out among
//!   threads (thread 0 also runs the sequential first phase); the others send their plans to
//!   thread 0, which alone validates and reports them, and every thread prunes by one shared
//!   incumbent (an atomic). One thread is deterministic (turns are counted in expansions,
//!   not seconds); with several, which thread finds a plan first depends on timing.
//! - **Action elimination** (Nakhost & Müller 2010, greedy variant): every plan found is
//!   first stripped of steps it does not need — drop a step and every later one that then
//!   fails, keep the shorter plan if it still reaches the goal — with the validator as the
//!   judge and as the one that names the step that fails. Relaxed-plan guidance leaves
//!   detours (depots: a crate loaded, unloaded, loaded again) that no rescheduling removes.
//!   A step that alone may add a fact the goal (or a condition of such a needed step) needs,
//!   which neither the initial state nor a timed literal gives, is not tried, and a cascade
//!   stops at one: dropping it can only fail. Without this, an HPOM plan of n behaviors (all
//!   needed) cost up to 4 n failing validations of n steps each (1,499 behaviors: 6.2 s,
//!   1.9 s with it).
//! - **Slack removal** ([`schedule`]): the found plan is lifted to the partial order of its
//!   happenings (last writer and readers of every fact and value, over-all conditions at both
//!   ends of their action) and rescheduled earliest-first on the 1 ms grid; the result is
//!   kept only if it validates.
//! - **Deterministic**: no randomness, ties broken by insertion order (and clock); the same
//!   input and options give the same plans (the time limit decides only how far it gets).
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
