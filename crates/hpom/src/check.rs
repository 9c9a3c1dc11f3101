//! Validation of libraries and scenarios: every fault at once, each at a JSON pointer.
//!
//! A library is checked as a whole (names unique, every reference resolves, no cycles of
//! sequences, branch points typed, every name an expression reads defined where it is
//! evaluated); a scenario is checked against its library. The result of a clean check is a
//! [`Compiled`] library: the document plus every expression parsed once.
//!
//! Sizes are bounded by [`Limits`] (counts per document, expression sizes, sequence depth,
//! expanded items), each limit named in its fault with its value; [`parse_library`] and
//! [`check_library`] use the defaults, the `_with` forms take others.
//!
//! Design: docs/design/input-limits.md

use crate::expr::{Expr, ExprError, ExprLimits};
use crate::model::*;
use crate::procedure::Registry;
use crate::scenario::{PlannedOperation, Scenario};
use crate::value::{ParamType, Value};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;

/// One fault: where (a JSON pointer into the document) and what.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Issue {
    /// RFC 6901 pointer, e.g. `/operations/2/options/1/bindings/trial_shots`.
    pub pointer: String,
    /// What is wrong, in words.
    pub message: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.pointer, self.message)
    }
}

/// A list of faults.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
#[error("{}", render(.0))]
pub struct Issues(pub Vec<Issue>);

fn render(issues: &[Issue]) -> String {
    issues
        .iter()
        .map(Issue::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Escapes one pointer segment (RFC 6901: `~` → `~0`, `/` → `~1`).
pub fn escape(segment: &str) -> String {
    segment.replace('~', "~0").replace('/', "~1")
}

/// The names of the rover state visible to every instruction source.
pub const STATE_NAMES: [&str; 7] = [
    "energy",
    "heading",
    "roll",
    "pitch",
    "time",
    "work_mode",
    "position",
];

/// The size limits of libraries and scenarios (see the module docs). Every fault over a
/// limit names it (`max_behaviors`, `max_expression_terms`, ...) and its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Each expression string: bytes, terms, nesting.
    pub expression: ExprLimits,
    /// Instructions in a library (`max_instructions`; default 10,000).
    pub max_instructions: usize,
    /// Sequences in a library (`max_sequences`; default 10,000).
    pub max_sequences: usize,
    /// Behaviors in a library (`max_behaviors`; default 10,000).
    pub max_behaviors: usize,
    /// Operations in a library (`max_operations`; default 10,000).
    pub max_operations: usize,
    /// Items of all sequences of a library, the items inside branch points included
    /// (`max_sequence_items`; default 100,000).
    pub max_sequence_items: usize,
    /// Nesting of sub-sequences and branch points, the outermost sequence being 1
    /// (`max_sequence_depth`; default 64, as stage 3 resolves; at most 128).
    pub max_sequence_depth: usize,
    /// Sequence items the check may visit in all, expanding sub-sequences where they are
    /// used (`max_expanded_items`; default 1,000,000).
    pub max_expanded_items: usize,
    /// Operations a scenario plans (`max_scenario_operations`; default 10,000).
    pub max_scenario_operations: usize,
}

/// The ceiling of [`Limits::max_sequence_depth`], whatever is configured: the check's walks
/// recurse once per level.
pub const MAX_SEQUENCE_DEPTH: usize = 128;

impl Limits {
    /// The default limits.
    pub const DEFAULT: Limits = Limits {
        expression: ExprLimits::DEFAULT,
        max_instructions: 10_000,
        max_sequences: 10_000,
        max_behaviors: 10_000,
        max_operations: 10_000,
        max_sequence_items: 100_000,
        max_sequence_depth: 64,
        max_expanded_items: 1_000_000,
        max_scenario_operations: 10_000,
    };

    fn sequence_depth(&self) -> usize {
        self.max_sequence_depth.min(MAX_SEQUENCE_DEPTH)
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// A fault over a count limit, at `pointer`.
fn over(pointer: &str, what: &str, n: usize, limit: &str, value: usize) -> Option<Issue> {
    (n > value).then(|| Issue {
        pointer: pointer.into(),
        message: format!("{n} {what}, over the limit {limit} = {value}"),
    })
}

/// Items of all sequences, nested branch items included (iteratively: no recursion on the
/// document's nesting).
fn count_items(lib: &Library) -> usize {
    let mut n = 0usize;
    let mut todo: Vec<&[SequenceItem]> = lib.sequences.iter().map(|s| &s.items[..]).collect();
    while let Some(items) = todo.pop() {
        n = n.saturating_add(items.len());
        for item in items {
            if let SequenceItem::Branch(b) = item {
                todo.push(&b.branch.items);
                todo.extend(b.branch.variants.values().map(|v| &v[..]));
            }
        }
    }
    n
}

/// The count limits of a library read from a document.
fn library_sizes(lib: &Library, limits: &Limits) -> Result<(), Issues> {
    let issues: Vec<Issue> = [
        over(
            "/instructions",
            "instructions",
            lib.instructions.len(),
            "max_instructions",
            limits.max_instructions,
        ),
        over(
            "/sequences",
            "sequences",
            lib.sequences.len(),
            "max_sequences",
            limits.max_sequences,
        ),
        over(
            "/behaviors",
            "behaviors",
            lib.behaviors.len(),
            "max_behaviors",
            limits.max_behaviors,
        ),
        over(
            "/operations",
            "operations",
            lib.operations.len(),
            "max_operations",
            limits.max_operations,
        ),
        over(
            "/sequences",
            "sequence items",
            count_items(lib),
            "max_sequence_items",
            limits.max_sequence_items,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    if issues.is_empty() {
        Ok(())
    } else {
        Err(Issues(issues))
    }
}

/// At most `max` characters of `text`, with `…` when cut (for messages that quote input).
fn quote(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… ({} bytes)", &text[..cut], text.len()),
    }
}

/// A library that passed [`check_library`]: the document and its parsed expressions.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The library.
    pub library: Library,
    exprs: HashMap<String, Expr>,
    expr_limits: ExprLimits,
    /// Every branch point reachable from each behavior's sequence, by behavior and name.
    pub branch_points: BTreeMap<String, BTreeMap<String, BranchPoint>>,
}

impl Compiled {
    /// The parsed form of `text` (every expression of the library is parsed once).
    pub fn expr(&self, text: &str) -> Result<Expr, ExprError> {
        match self.exprs.get(text) {
            Some(e) => Ok(e.clone()),
            None => Expr::parse_with(text, &self.expr_limits),
        }
    }

    /// The parsed form of `text`, borrowed when it is the library's.
    pub fn expr_ref(&self, text: &str) -> Option<&Expr> {
        self.exprs.get(text)
    }
}

/// Reads a library from JSON text within the default [`Limits`]: the first structural
/// fault with its pointer, or every count over its limit.
pub fn parse_library(text: &str) -> Result<Library, Issues> {
    parse_library_with(text, &Limits::DEFAULT)
}

/// Reads a library from JSON text within `limits`.
pub fn parse_library_with(text: &str, limits: &Limits) -> Result<Library, Issues> {
    let lib: Library = parse_json(text)?;
    library_sizes(&lib, limits)?;
    Ok(lib)
}

/// Reads a scenario from JSON text within the default [`Limits`]: the first structural
/// fault with its pointer.
pub fn parse_scenario(text: &str) -> Result<Scenario, Issues> {
    parse_scenario_with(text, &Limits::DEFAULT)
}

/// Reads a scenario from JSON text within `limits`.
pub fn parse_scenario_with(text: &str, limits: &Limits) -> Result<Scenario, Issues> {
    let sc: Scenario = parse_json(text)?;
    if let Some(i) = over(
        "/operations",
        "operations",
        sc.operations.len(),
        "max_scenario_operations",
        limits.max_scenario_operations,
    ) {
        return Err(Issues(vec![i]));
    }
    Ok(sc)
}

fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, Issues> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut pointer = String::new();
        for seg in e.path().iter() {
            use serde_path_to_error::Segment;
            match seg {
                Segment::Seq { index } => pointer.push_str(&format!("/{index}")),
                Segment::Map { key } | Segment::Enum { variant: key } => {
                    pointer.push('/');
                    pointer.push_str(&escape(key));
                }
                Segment::Unknown => pointer.push_str("/?"),
            }
        }
        let inner = e.into_inner();
        let message = if inner.is_syntax() || inner.is_eof() {
            format!(
                "invalid JSON at line {} column {}: {inner}",
                inner.line(),
                inner.column()
            )
        } else {
            inner.to_string()
        };
        Issues(vec![Issue {
            pointer: if pointer.is_empty() {
                "/".into()
            } else {
                pointer
            },
            message,
        }])
    })
}

/// One behavior's sequence being walked ([`Checker::walk`]): whose it is (for messages),
/// the sequences entered, the branch points met (with where), and the names its
/// instructions read.
struct BehaviorWalk<'w> {
    whose: &'w str,
    stack: Vec<String>,
    branches: BTreeMap<String, (BranchPoint, String)>,
    instruction_names: BTreeSet<String>,
}

struct Checker<'a> {
    lib: &'a Library,
    registry: &'a Registry,
    issues: Vec<Issue>,
    exprs: HashMap<String, Expr>,
    limits: Limits,
    /// Sequence items the walks may still visit (`max_expanded_items`).
    budget: usize,
    /// Whether the budget ran out (reported once).
    exhausted: bool,
    /// How deep the current walk is in sub-sequences and branch points (1: outermost).
    depth: usize,
}

impl<'a> Checker<'a> {
    fn issue(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        let pointer = pointer.into();
        let message = message.into();
        if !self
            .issues
            .iter()
            .any(|i| i.pointer == pointer && i.message == message)
        {
            self.issues.push(Issue { pointer, message });
        }
    }

    /// Parses `text` (reporting a syntax fault at `at`) and returns its names.
    fn parse(&mut self, at: &str, text: &str) -> Option<BTreeSet<String>> {
        if let Some(e) = self.exprs.get(text) {
            return Some(e.names());
        }
        match Expr::parse_with(text, &self.limits.expression) {
            Ok(e) => {
                let names = e.names();
                self.exprs.insert(text.to_string(), e);
                Some(names)
            }
            Err(err) => {
                self.issue(at, format!("expression '{}': {err}", quote(text, 80)));
                None
            }
        }
    }

    /// Takes one item from the expansion budget; past it, reports once (at `at`) and says no.
    fn charge(&mut self, at: &str) -> bool {
        if let Some(left) = self.budget.checked_sub(1) {
            self.budget = left;
            return true;
        }
        if !self.exhausted {
            self.exhausted = true;
            let n = self.limits.max_expanded_items;
            self.issue(
                at,
                format!(
                    "expanding the sequences where they are used visits more than {n} items, \
                     over the limit max_expanded_items = {n}"
                ),
            );
        }
        false
    }

    /// Enters one level of sub-sequence or branch nesting at `at`, or reports that it is
    /// too deep and says no. Pair each `true` with [`Checker::leave`].
    fn enter(&mut self, at: &str) -> bool {
        let max = self.limits.sequence_depth();
        if self.depth >= max {
            self.issue(
                at,
                format!(
                    "sequences and branch points nest more than {max} deep, \
                     over the limit max_sequence_depth = {max}"
                ),
            );
            return false;
        }
        self.depth += 1;
        true
    }

    fn leave(&mut self) {
        self.depth = self.depth.saturating_sub(1);
    }

    /// Parses and checks that every name is in `visible`.
    fn expr_in(&mut self, at: &str, text: &str, visible: &BTreeSet<String>, whose: &str) {
        if let Some(names) = self.parse(at, text) {
            for n in names.difference(visible) {
                self.issue(at, format!("reads '{n}', which {whose} does not define"));
            }
        }
    }

    fn unique<'b>(&mut self, base: &str, names: impl Iterator<Item = &'b str>, what: &str) {
        let mut seen = BTreeSet::new();
        for (i, n) in names.enumerate() {
            if n.is_empty() {
                self.issue(format!("{base}/{i}/name"), format!("{what} name is empty"));
            } else if !seen.insert(n) {
                self.issue(
                    format!("{base}/{i}/name"),
                    format!("duplicate {what} '{n}'"),
                );
            }
        }
    }

    fn param_decls(&mut self, base: &str, params: &[ParamDecl]) {
        self.unique(base, params.iter().map(|p| p.name.as_str()), "parameter");
        for (i, p) in params.iter().enumerate() {
            if p.ty == ParamType::Enum && p.values.is_empty() {
                self.issue(format!("{base}/{i}/values"), "an enum needs its values");
            }
            if let Some(d) = &p.default {
                self.json_value(&format!("{base}/{i}/default"), d, p.ty, &p.values);
            }
        }
    }

    fn json_value(&mut self, at: &str, v: &serde_json::Value, ty: ParamType, values: &[String]) {
        match Value::from_json(v) {
            None => self.issue(at, format!("'{v}' is not a value")),
            Some(val) => {
                if let Err(m) = ty.admit(&val, values) {
                    self.issue(at, m);
                }
            }
        }
    }

    fn source(&mut self, at: &str, src: &ValueSource, visible: &BTreeSet<String>, whose: &str) {
        match src {
            ValueSource::Number(x) => {
                if !x.is_finite() {
                    self.issue(at, "not a finite number");
                }
            }
            ValueSource::Text(t) => self.expr_in(at, t, visible, whose),
            ValueSource::Expr(e) => self.expr_in(&format!("{at}/expr"), &e.expr, visible, whose),
            ValueSource::Const(c) => {
                if Value::from_json(&c.value).is_none() {
                    self.issue(
                        format!("{at}/const"),
                        format!("'{}' is not a value", c.value),
                    );
                }
            }
            ValueSource::Procedure(p) => {
                match self.registry.get(&p.procedure) {
                    None => {
                        let known: Vec<&str> = self.registry.names().collect();
                        self.issue(
                            format!("{at}/procedure"),
                            format!(
                                "no procedure '{}' is registered (known: {})",
                                p.procedure,
                                known.join(", ")
                            ),
                        );
                    }
                    Some(proc_) => {
                        let outs = proc_.outputs();
                        if !outs.contains(&p.output) {
                            self.issue(
                                format!("{at}/output"),
                                format!(
                                    "procedure '{}' has no output '{}' (it has: {})",
                                    p.procedure,
                                    p.output,
                                    outs.join(", ")
                                ),
                            );
                        }
                    }
                }
                for (k, text) in &p.inputs {
                    self.expr_in(&format!("{at}/inputs/{}", escape(k)), text, visible, whose);
                }
            }
        }
    }

    /// Checks an instruction on its own: types, parse, procedures; names against
    /// `outer` (what the behavior provides) are checked per behavior in `walk`.
    fn instruction(
        &mut self,
        i: usize,
        ins: &VirtualInstruction,
        outer: Option<(&BTreeSet<String>, &str)>,
    ) {
        let base = format!("/instructions/{i}");
        let mut visible: BTreeSet<String> = STATE_NAMES.iter().map(|s| s.to_string()).collect();
        if let Some((o, _)) = outer {
            visible.extend(o.iter().cloned());
        }
        let whose = outer.map_or("the instruction".to_string(), |(_, w)| w.to_string());
        let check_names = outer.is_some();
        for (k, p) in ins.params.iter().enumerate() {
            let at = format!("{base}/params/{k}/value");
            if check_names {
                self.source(&at, &p.value, &visible, &whose);
            } else if p.ty == ParamType::Enum && p.values.is_empty() {
                self.issue(
                    format!("{base}/params/{k}/values"),
                    "an enum needs its values",
                );
            }
            if let (ValueSource::Const(c), false) = (&p.value, check_names) {
                self.json_value(&format!("{at}/const"), &c.value, p.ty, &p.values);
            }
            visible.insert(p.name.clone());
        }
        if check_names {
            self.source(&format!("{base}/duration"), &ins.duration, &visible, &whose);
        }
        visible.insert("duration".into());
        if let (Some(u), false) = (&ins.uncertainty, check_names) {
            for (field, v) in [
                ("duration_rel", u.duration_rel),
                ("energy_rel", u.energy_rel),
            ] {
                if v.is_some_and(|x| !(0.0..=1.0).contains(&x)) {
                    self.issue(
                        format!("{base}/uncertainty/{field}"),
                        "a relative spread is from 0 to 1",
                    );
                }
            }
        }
        if let (Some(e), true) = (&ins.energy, check_names) {
            self.source(&format!("{base}/energy"), e, &visible, &whose);
        }
        if check_names {
            for (field, v) in [
                ("position", &ins.sets.position),
                ("heading", &ins.sets.heading),
                ("work_mode", &ins.sets.work_mode),
            ] {
                if let Some(t) = v {
                    self.expr_in(&format!("{base}/sets/{field}"), t, &visible, &whose);
                }
            }
        }
    }

    /// Walks a sequence for one behavior: references, cycles, branch points, and the names
    /// each instruction reads (`visible`: the names in scope at `base`).
    fn walk(
        &mut self,
        items: &[SequenceItem],
        base: &str,
        visible: &BTreeSet<String>,
        w: &mut BehaviorWalk,
    ) {
        for (k, item) in items.iter().enumerate() {
            let at = format!("{base}/{k}");
            if !self.charge(&at) {
                return;
            }
            match item {
                SequenceItem::Instruction(ii) => {
                    let vis = self.item_args(&at, &ii.args, visible, w.whose);
                    match self
                        .lib
                        .instructions
                        .iter()
                        .position(|x| x.name == ii.instruction)
                    {
                        None => self.issue(
                            format!("{at}/instruction"),
                            format!("no instruction '{}'", ii.instruction),
                        ),
                        Some(idx) => {
                            let ins = &self.lib.instructions[idx];
                            (w.instruction_names).extend(ins.params.iter().map(|p| p.name.clone()));
                            self.instruction(idx, ins, Some((&vis, w.whose)));
                        }
                    }
                }
                SequenceItem::Sequence(si) => {
                    let vis = self.item_args(&at, &si.args, visible, w.whose);
                    if let Some(idx) = self.nested_sequence(&at, &si.sequence, &w.stack)
                        && self.enter(&at)
                    {
                        w.stack.push(si.sequence.clone());
                        let items = &self.lib.sequences[idx].items;
                        self.walk(items, &format!("/sequences/{idx}/items"), &vis, w);
                        w.stack.pop();
                        self.leave();
                    }
                }
                SequenceItem::Branch(b) => {
                    self.walk_branch(&format!("{at}/branch"), &b.branch, visible, w)
                }
            }
        }
    }

    /// An item's arguments, each an expression over `visible`: returns what is visible
    /// inside the item (its arguments too).
    fn item_args(
        &mut self,
        at: &str,
        args: &BTreeMap<String, String>,
        visible: &BTreeSet<String>,
        whose: &str,
    ) -> BTreeSet<String> {
        let mut vis = visible.clone();
        for (name, text) in args {
            self.expr_in(&format!("{at}/args/{}", escape(name)), text, visible, whose);
            vis.insert(name.clone());
        }
        vis
    }

    /// A branch point at `bat`: declared as its other uses are, and its items and variants
    /// walked with its variable (and a repeat's `iteration`) visible.
    fn walk_branch(
        &mut self,
        bat: &str,
        bp: &BranchPoint,
        visible: &BTreeSet<String>,
        w: &mut BehaviorWalk,
    ) {
        self.branch_point(bat, bp);
        if let Some((prev, prev_at)) = w.branches.get(&bp.name) {
            if prev.kind != bp.kind || prev.ty != bp.ty || prev.default != bp.default {
                self.issue(
                    format!("{bat}/name"),
                    format!(
                        "branch point '{}' is declared differently at {prev_at}",
                        bp.name
                    ),
                );
            }
        } else {
            (w.branches).insert(bp.name.clone(), (bp.clone(), bat.to_string()));
        }
        let mut vis = visible.clone();
        vis.insert(bp.name.clone());
        if bp.kind == BranchKind::Repeat {
            vis.insert("iteration".into());
        }
        if !self.enter(bat) {
            return;
        }
        self.walk(&bp.items, &format!("{bat}/items"), &vis, w);
        for (v, items) in &bp.variants {
            self.walk(items, &format!("{bat}/variants/{}", escape(v)), &vis, w);
        }
        self.leave();
    }

    fn branch_point(&mut self, at: &str, bp: &BranchPoint) {
        if bp.name.is_empty() {
            self.issue(format!("{at}/name"), "branch point name is empty");
        }
        match bp.kind {
            BranchKind::Repeat => {
                if bp.ty != ParamType::Int {
                    self.issue(format!("{at}/type"), "a repeat count is an int");
                }
                match bp.default.as_i64() {
                    Some(n) if n >= 0 => {}
                    _ => self.issue(
                        format!("{at}/default"),
                        format!("a repeat count is an int ≥ 0, found {}", bp.default),
                    ),
                }
                if !bp.variants.is_empty() {
                    self.issue(format!("{at}/variants"), "a repeat has items, not variants");
                }
            }
            BranchKind::Optional => {
                if bp.ty != ParamType::Bool {
                    self.issue(format!("{at}/type"), "an optional branch is a bool");
                }
                if !bp.default.is_boolean() {
                    self.issue(
                        format!("{at}/default"),
                        format!(
                            "an optional branch defaults to true or false, found {}",
                            bp.default
                        ),
                    );
                }
                if !bp.variants.is_empty() {
                    self.issue(
                        format!("{at}/variants"),
                        "an optional branch has items, not variants",
                    );
                }
            }
            BranchKind::Choice => {
                if bp.variants.is_empty() {
                    self.issue(format!("{at}/variants"), "a choice needs variants");
                }
                if !bp.items.is_empty() {
                    self.issue(format!("{at}/items"), "a choice has variants, not items");
                }
                let keys: Vec<String> = bp.variants.keys().cloned().collect();
                if bp.ty == ParamType::Enum && !bp.values.is_empty() {
                    let vals: BTreeSet<&String> = bp.values.iter().collect();
                    let ks: BTreeSet<&String> = keys.iter().collect();
                    if vals != ks {
                        self.issue(
                            format!("{at}/values"),
                            "the enum's values must be exactly the variant names",
                        );
                    }
                }
                let d = choice_key(&bp.default);
                if !bp.variants.contains_key(&d) {
                    self.issue(
                        format!("{at}/default"),
                        format!(
                            "default '{d}' is not one of the variants ({})",
                            keys.join(", ")
                        ),
                    );
                }
            }
        }
    }

    fn library(&mut self) {
        self.library_header();
        self.rover();
        self.unique_names();
        self.instructions_and_sequences();
        let lib = self.lib;
        for (i, b) in lib.behaviors.iter().enumerate() {
            self.behavior(i, b);
        }
        for (i, op) in lib.operations.iter().enumerate() {
            self.operation(i, op);
        }
        if let Some(d) = &lib.dictionary {
            self.dictionary(d);
        }
    }

    /// The command dictionary: every entry of an instruction of kind `command`, once;
    /// each argument one of its parameters, of a type that can carry it, with a sound
    /// range, values, decimal places and width; figures not negative.
    fn dictionary(&mut self, d: &CommandDictionary) {
        let lib = self.lib;
        if !(d.lead_s >= 0.0 && d.lead_s.is_finite()) {
            self.issue("/dictionary/lead_s", "must not be negative");
        }
        if d.max_package_bytes == Some(0) {
            self.issue("/dictionary/max_package_bytes", "must be at least 1");
        }
        for (i, g) in d.ground_only.iter().enumerate() {
            let at = format!("/dictionary/ground_only/{i}");
            if lib.instruction(g).is_none() {
                self.issue(at, format!("the library has no instruction '{g}'"));
            } else if d.command(g).is_some() {
                self.issue(
                    at,
                    format!("'{g}' is listed as ground-only and has a command"),
                );
            }
        }
        let mut seen = BTreeSet::new();
        let mut stems = BTreeSet::new();
        for (i, c) in d.commands.iter().enumerate() {
            let base = format!("/dictionary/commands/{i}");
            if !seen.insert(c.instruction.as_str()) {
                self.issue(
                    format!("{base}/instruction"),
                    format!("a second command for instruction '{}'", c.instruction),
                );
            }
            if c.stem.is_empty() || c.stem.chars().any(char::is_whitespace) {
                self.issue(format!("{base}/stem"), "a stem is a non-empty word");
            } else if !stems.insert(c.stem.as_str()) {
                self.issue(
                    format!("{base}/stem"),
                    format!("duplicate stem '{}'", c.stem),
                );
            }
            let Some(ins) = lib.instruction(&c.instruction) else {
                self.issue(
                    format!("{base}/instruction"),
                    format!("the library has no instruction '{}'", c.instruction),
                );
                continue;
            };
            if ins.kind != InstructionKind::Command {
                self.issue(
                    format!("{base}/instruction"),
                    format!(
                        "'{}' is not of kind command, so it produces no rover command",
                        c.instruction
                    ),
                );
            }
            self.command_args(&base, c, ins);
        }
    }

    /// The arguments of one dictionary command against its instruction's parameters.
    fn command_args(&mut self, base: &str, c: &CommandDef, ins: &VirtualInstruction) {
        let mut names = BTreeSet::new();
        for (k, a) in c.args.iter().enumerate() {
            let at = format!("{base}/args/{k}");
            if !names.insert(a.name.as_str()) {
                self.issue(
                    format!("{at}/name"),
                    format!("duplicate argument '{}'", a.name),
                );
            }
            let Some(p) = ins.params.iter().find(|p| p.name == a.name) else {
                self.issue(
                    format!("{at}/name"),
                    format!(
                        "instruction '{}' has no parameter '{}'",
                        c.instruction, a.name
                    ),
                );
                continue;
            };
            let carries = match a.ty {
                ArgType::Float => p.ty.is_numeric(),
                ArgType::Integer => matches!(p.ty, ParamType::Int),
                ArgType::Enum => matches!(p.ty, ParamType::Enum | ParamType::String),
                ArgType::Boolean => matches!(p.ty, ParamType::Bool),
                ArgType::String => {
                    matches!(
                        p.ty,
                        ParamType::String | ParamType::Enum | ParamType::Position
                    )
                }
            };
            if !carries {
                self.issue(
                    format!("{at}/type"),
                    format!(
                        "an argument of this type cannot carry parameter '{}'",
                        a.name
                    ),
                );
            }
            let numeric = matches!(a.ty, ArgType::Float | ArgType::Integer);
            match a.range {
                Some(_) if !numeric => {
                    self.issue(format!("{at}/range"), "only a float or integer has a range");
                }
                Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo <= hi) => {
                    self.issue(
                        format!("{at}/range"),
                        "a range is [min, max], finite, min ≤ max",
                    );
                }
                _ => {}
            }
            if a.ty == ArgType::Enum {
                if a.values.is_empty() {
                    self.issue(format!("{at}/values"), "an enum needs its values");
                }
                self.unique_values(&format!("{at}/values"), &a.values);
            } else if !a.values.is_empty() {
                self.issue(format!("{at}/values"), "only an enum has values");
            }
            if a.decimals.is_some() && a.ty != ArgType::Float {
                self.issue(format!("{at}/decimals"), "only a float has decimal places");
            } else if a.decimals.is_some_and(|d| d > MAX_DECIMALS) {
                self.issue(
                    format!("{at}/decimals"),
                    format!("at most {MAX_DECIMALS} decimal places"),
                );
            }
            if a.width.is_some() && a.ty != ArgType::String {
                self.issue(format!("{at}/width"), "only a string has a width");
            }
        }
    }

    fn unique_values(&mut self, at: &str, values: &[String]) {
        let mut seen = BTreeSet::new();
        for (i, v) in values.iter().enumerate() {
            if !seen.insert(v.as_str()) {
                self.issue(format!("{at}/{i}"), format!("duplicate value '{v}'"));
            }
        }
    }

    /// The format and version this hpom reads.
    fn library_header(&mut self) {
        let lib = self.lib;
        if lib.format != LIBRARY_FORMAT {
            self.issue(
                "/format",
                format!("expected '{LIBRARY_FORMAT}', found '{}'", lib.format),
            );
        }
        if lib.version != LIBRARY_VERSION {
            self.issue(
                "/version",
                format!(
                    "this hpom reads version {LIBRARY_VERSION}, found {}",
                    lib.version
                ),
            );
        }
    }

    /// Instructions, sequences, behaviors and operations each named once.
    fn unique_names(&mut self) {
        let lib = self.lib;
        self.unique(
            "/instructions",
            lib.instructions.iter().map(|x| x.name.as_str()),
            "instruction",
        );
        self.unique(
            "/sequences",
            lib.sequences.iter().map(|x| x.name.as_str()),
            "sequence",
        );
        self.unique(
            "/behaviors",
            lib.behaviors.iter().map(|x| x.name.as_str()),
            "behavior",
        );
        self.unique(
            "/operations",
            lib.operations.iter().map(|x| x.name.as_str()),
            "operation",
        );
    }

    /// Each instruction; each sequence on its own: cycles and references even when no
    /// behavior uses it.
    fn instructions_and_sequences(&mut self) {
        let lib = self.lib;
        for (i, ins) in lib.instructions.iter().enumerate() {
            self.unique(
                &format!("/instructions/{i}/params"),
                ins.params.iter().map(|p| p.name.as_str()),
                "parameter",
            );
            self.instruction(i, ins, None);
        }
        for (i, s) in lib.sequences.iter().enumerate() {
            let mut stack = vec![s.name.clone()];
            self.depth = 1;
            self.walk_structure(&s.items, &format!("/sequences/{i}/items"), &mut stack);
        }
    }

    /// One behavior: its parameters, its sequence walked with what it may read, its states,
    /// constraints, note and sizing.
    fn behavior(&mut self, i: usize, b: &Behavior) {
        let base = format!("/behaviors/{i}");
        self.param_decls(&format!("{base}/params"), &b.params);
        let params: BTreeSet<String> = b.params.iter().map(|p| p.name.clone()).collect();
        let (branches, ins_names) = self.behavior_sequence(&base, b, &params);
        let whose = format!("behavior '{}'", b.name);
        self.behavior_states(&base, b, &params, &whose);
        let mut cvis: BTreeSet<String> = params.union(&branches).cloned().collect();
        cvis.insert("duration".into());
        self.behavior_constraints(&base, b, &cvis, &whose);
        if let Some(n) = &b.note {
            let mut nvis = cvis.clone();
            nvis.extend(ins_names.iter().cloned());
            nvis.extend(["energy_start", "energy_end", "start", "end"].map(String::from));
            nvis.extend(STATE_NAMES.iter().map(|s| s.to_string()));
            self.expr_in(&format!("{base}/note"), n, &nvis, &whose);
        }
        self.behavior_sizing(&base, b);
    }

    /// Walks a behavior's sequence with its parameters and branch variables visible:
    /// returns its branch variables and the names of its instructions.
    fn behavior_sequence(
        &mut self,
        base: &str,
        b: &Behavior,
        params: &BTreeSet<String>,
    ) -> (BTreeSet<String>, BTreeSet<String>) {
        let lib = self.lib;
        match lib.sequences.iter().position(|s| s.name == b.sequence) {
            None => self.issue(
                format!("{base}/sequence"),
                format!("no sequence '{}'", b.sequence),
            ),
            Some(idx) => {
                let whose = format!("behavior '{}'", b.name);
                let mut vis = params.clone();
                // Branch variables are visible everywhere in the behavior.
                let mut pre = BTreeMap::new();
                self.collect_branches(&lib.sequences[idx].items, &mut pre, &mut Vec::new());
                vis.extend(pre.keys().cloned());
                let mut w = BehaviorWalk {
                    whose: &whose,
                    stack: vec![b.sequence.clone()],
                    branches: BTreeMap::new(),
                    instruction_names: BTreeSet::new(),
                };
                self.depth = 1;
                let items = &lib.sequences[idx].items;
                self.walk(items, &format!("/sequences/{idx}/items"), &vis, &mut w);
                return (w.branches.into_keys().collect(), w.instruction_names);
            }
        }
        (BTreeSet::new(), BTreeSet::new())
    }

    /// The positions a behavior needs and leaves, and work modes of the rover model.
    fn behavior_states(
        &mut self,
        base: &str,
        b: &Behavior,
        params: &BTreeSet<String>,
        whose: &str,
    ) {
        let modes: BTreeSet<&String> = self.lib.rover.modes.keys().collect();
        for (field, v) in [
            ("preconditions/position", &b.preconditions.position),
            ("effects/position", &b.effects.position),
        ] {
            if let Some(t) = v {
                self.expr_in(&format!("{base}/{field}"), t, params, whose);
            }
        }
        for (k, m) in b.preconditions.work_mode.iter().enumerate() {
            if !modes.contains(m) {
                self.issue(
                    format!("{base}/preconditions/work_mode/{k}"),
                    format!("the rover model has no work mode '{m}'"),
                );
            }
        }
        if let Some(m) = &b.effects.work_mode
            && !modes.contains(m)
        {
            self.issue(
                format!("{base}/effects/work_mode"),
                format!("the rover model has no work mode '{m}'"),
            );
        }
    }

    /// Constraints: expressions over what is visible at the behavior's end (`cvis`), a
    /// bracket with its window, and orderings that name behaviors of the library.
    fn behavior_constraints(
        &mut self,
        base: &str,
        b: &Behavior,
        cvis: &BTreeSet<String>,
        whose: &str,
    ) {
        let lib = self.lib;
        let c = &b.constraints;
        for (field, v) in [
            ("release", &c.release),
            ("deadline", &c.deadline),
            ("min_duration", &c.min_duration),
            ("max_duration", &c.max_duration),
            ("min_energy_at_start", &c.min_energy_at_start),
            ("window", &c.window),
        ] {
            if let Some(t) = v {
                self.expr_in(&format!("{base}/constraints/{field}"), t, cvis, whose);
            }
        }
        if c.bracket.is_some() && c.window.is_none() {
            self.issue(
                format!("{base}/constraints/bracket"),
                "a TT&C bracket needs the window it opens or closes (constraints/window)",
            );
        }
        if c.bracket.is_some() && b.insertable {
            self.issue(
                format!("{base}/constraints/bracket"),
                "a behavior the planner may insert cannot open or close a TT&C bracket",
            );
        }
        for (field, list) in [("after", &c.after), ("before", &c.before)] {
            for (k, other) in list.iter().enumerate() {
                if lib.behavior(other).is_none() {
                    self.issue(
                        format!("{base}/constraints/{field}/{k}"),
                        format!("no behavior '{other}'"),
                    );
                }
            }
        }
    }

    /// A sized behavior is insertable, sized by a numeric parameter; an insertable one has
    /// a default for every parameter.
    fn behavior_sizing(&mut self, base: &str, b: &Behavior) {
        if let Some(sz) = &b.sized {
            let numeric = b.params.iter().any(|p| {
                p.name == sz.param && p.default.as_ref().is_some_and(serde_json::Value::is_number)
            });
            if !b.insertable || !numeric {
                self.issue(
                    format!("{base}/sized/param"),
                    "only an insertable behavior is sized, by one of its parameters with a numeric default",
                );
            }
            if !(sz.margin.is_finite() && sz.margin >= 0.0) || sz.levels == 0 || sz.levels > 16 {
                self.issue(
                    format!("{base}/sized"),
                    "margin must be a number ≥ 0 and levels between 1 and 16",
                );
            }
        }
        if b.insertable && b.params.iter().any(|p| p.default.is_none()) {
            self.issue(
                format!("{base}/insertable"),
                "a behavior the planner may insert needs a default for every parameter",
            );
        }
    }

    /// The index of sequence `name` used at `at` inside the sequences on `stack`, or `None`
    /// after reporting why it cannot be entered (a cycle, or no such sequence).
    fn nested_sequence(&mut self, at: &str, name: &str, stack: &[String]) -> Option<usize> {
        if stack.iter().any(|s| s == name) {
            let mut cycle = stack.to_vec();
            cycle.push(name.to_owned());
            self.issue(
                format!("{at}/sequence"),
                format!("sequences nest in a cycle: {}", cycle.join(" → ")),
            );
            return None;
        }
        let idx = self.lib.sequences.iter().position(|s| s.name == name);
        if idx.is_none() {
            self.issue(format!("{at}/sequence"), format!("no sequence '{name}'"));
        }
        idx
    }

    /// References and cycles only (no name checks), for sequences on their own.
    fn walk_structure(&mut self, items: &[SequenceItem], base: &str, stack: &mut Vec<String>) {
        for (k, item) in items.iter().enumerate() {
            let at = format!("{base}/{k}");
            if !self.charge(&at) {
                return;
            }
            match item {
                SequenceItem::Instruction(ii) => {
                    for (name, text) in &ii.args {
                        self.parse(&format!("{at}/args/{}", escape(name)), text);
                    }
                    if self.lib.instruction(&ii.instruction).is_none() {
                        self.issue(
                            format!("{at}/instruction"),
                            format!("no instruction '{}'", ii.instruction),
                        );
                    }
                }
                SequenceItem::Sequence(si) => {
                    for (name, text) in &si.args {
                        self.parse(&format!("{at}/args/{}", escape(name)), text);
                    }
                    if let Some(idx) = self.nested_sequence(&at, &si.sequence, stack)
                        && self.enter(&at)
                    {
                        stack.push(si.sequence.clone());
                        let items = &self.lib.sequences[idx].items;
                        self.walk_structure(items, &format!("/sequences/{idx}/items"), stack);
                        stack.pop();
                        self.leave();
                    }
                }
                SequenceItem::Branch(b) => {
                    let bat = format!("{at}/branch");
                    self.branch_point(&bat, &b.branch);
                    if !self.enter(&bat) {
                        continue;
                    }
                    self.walk_structure(&b.branch.items, &format!("{bat}/items"), stack);
                    for (v, items) in &b.branch.variants {
                        self.walk_structure(items, &format!("{bat}/variants/{}", escape(v)), stack);
                    }
                    self.leave();
                }
            }
        }
    }

    fn collect_branches(
        &self,
        items: &[SequenceItem],
        out: &mut BTreeMap<String, BranchPoint>,
        stack: &mut Vec<String>,
    ) {
        collect_branch_points(self.lib, items, out, stack);
    }

    fn operation(&mut self, i: usize, op: &Operation) {
        let base = format!("/operations/{i}");
        self.operation_header(&base, op);
        let op_params: BTreeSet<String> = op.params.iter().map(|p| p.name.clone()).collect();
        let mut points = HashMap::new();
        let whose = format!("operation '{}'", op.name);
        for (j, opt) in op.options.iter().enumerate() {
            let obase = format!("{base}/options/{j}");
            if opt.behaviors.is_empty() {
                self.issue(
                    format!("{obase}/behaviors"),
                    "an option needs at least one behavior",
                );
            }
            let kinds = self.option_behaviors(&obase, opt, &op_params, &whose);
            self.option_bindings(&obase, opt, &kinds, &mut points);
        }
    }

    /// An operation's parameters, its options named once, its default option and order.
    fn operation_header(&mut self, base: &str, op: &Operation) {
        let lib = self.lib;
        self.param_decls(&format!("{base}/params"), &op.params);
        self.unique(
            &format!("{base}/options"),
            op.options.iter().map(|o| o.name.as_str()),
            "option",
        );
        if op.options.is_empty() {
            self.issue(
                format!("{base}/options"),
                "an operation needs at least one option",
            );
        }
        if !op.options.iter().any(|o| o.name == op.default_option) {
            self.issue(
                format!("{base}/default_option"),
                format!(
                    "no option '{}' in operation '{}'",
                    op.default_option, op.name
                ),
            );
        }
        for (k, kind) in op.default_order.iter().enumerate() {
            if lib.behavior(kind).is_none() {
                self.issue(
                    format!("{base}/default_order/{k}"),
                    format!("no behavior '{kind}'"),
                );
            }
        }
    }

    /// An option's behaviors: of the library, with the parameters they have and need (over
    /// the operation's, `op_params`). Returns their kinds.
    fn option_behaviors(
        &mut self,
        obase: &str,
        opt: &OperationOption,
        op_params: &BTreeSet<String>,
        whose: &str,
    ) -> Vec<&'a Behavior> {
        let lib = self.lib;
        let mut kinds: Vec<&Behavior> = Vec::new();
        for (k, ob) in opt.behaviors.iter().enumerate() {
            let bbase = format!("{obase}/behaviors/{k}");
            let Some(b) = lib.behavior(&ob.behavior) else {
                self.issue(
                    format!("{bbase}/behavior"),
                    format!("no behavior '{}'", ob.behavior),
                );
                continue;
            };
            kinds.push(b);
            for (name, text) in &ob.params {
                let at = format!("{bbase}/params/{}", escape(name));
                if !b.params.iter().any(|p| &p.name == name) {
                    self.issue(
                        at.clone(),
                        format!("behavior '{}' has no parameter '{name}'", b.name),
                    );
                }
                self.expr_in(&at, text, op_params, whose);
            }
            for p in &b.params {
                if p.default.is_none() && !ob.params.contains_key(&p.name) {
                    self.issue(
                        format!("{bbase}/params"),
                        format!(
                            "behavior '{}' needs parameter '{}' (it has no default)",
                            b.name, p.name
                        ),
                    );
                }
            }
        }
        kinds
    }

    /// An option's bindings: each names a branch point of its behaviors (`kinds`) and a
    /// value it admits. `points` keeps each behavior's branch points, collected once.
    fn option_bindings(
        &mut self,
        obase: &str,
        opt: &OperationOption,
        kinds: &[&'a Behavior],
        points: &mut HashMap<&'a str, BTreeMap<String, BranchPoint>>,
    ) {
        let lib = self.lib;
        for (key, value) in &opt.bindings {
            let at = format!("{obase}/bindings/{}", escape(key));
            let (only, var) = match key.split_once('.') {
                Some((b, v)) => (Some(b), v),
                None => (None, key.as_str()),
            };
            let targets: Vec<&Behavior> = kinds
                .iter()
                .copied()
                .filter(|b| only.is_none_or(|o| o == b.name))
                .collect();
            if let Some(o) = only
                && targets.is_empty()
            {
                self.issue(
                    at.clone(),
                    format!("option '{}' has no behavior '{o}'", opt.name),
                );
                continue;
            }
            let mut found = false;
            for b in &targets {
                // Once per behavior, not once per binding.
                let pts = points.entry(b.name.as_str()).or_insert_with(|| {
                    let mut pts = BTreeMap::new();
                    if let Some(seq) = lib.sequence(&b.sequence) {
                        collect_branch_points(lib, &seq.items, &mut pts, &mut Vec::new());
                    }
                    pts
                });
                if let Some(bp) = pts.get(var) {
                    found = true;
                    if let Err(m) = branch_value(bp, value) {
                        self.issue(
                            at.clone(),
                            format!("branch point '{var}' of behavior '{}': {m}", b.name),
                        );
                    }
                }
            }
            if !found {
                let names: Vec<String> = targets.iter().map(|b| format!("'{}'", b.name)).collect();
                let msg = if names.len() == 1 {
                    format!("behavior {} has no branch point '{var}'", names[0])
                } else {
                    format!(
                        "none of the behaviors {} has a branch point '{var}'",
                        names.join(", ")
                    )
                };
                self.issue(at, msg);
            }
        }
    }

    fn rover(&mut self) {
        let r = &self.lib.rover;
        if !(r.battery_wh > 0.0 && r.battery_wh.is_finite()) {
            self.issue("/rover/battery_wh", "the battery capacity must be positive");
        }
        if !(r.energy_max > 0.0 && r.energy_max.is_finite()) {
            self.issue("/rover/energy_max", "must be positive");
        }
        if !(r.energy_floor >= 0.0 && r.energy_floor < r.energy_max) {
            self.issue("/rover/energy_floor", "must lie in [0, energy_max)");
        }
        for (i, w) in r.wings.iter().enumerate() {
            if !(w.area_m2 >= 0.0 && w.area_m2.is_finite()) {
                self.issue(format!("/rover/wings/{i}/area_m2"), "must not be negative");
            }
            if !(0.0..=1.0).contains(&w.efficiency) {
                self.issue(format!("/rover/wings/{i}/efficiency"), "must lie in [0, 1]");
            }
        }
        for (m, w) in &r.modes {
            if !(w.is_finite() && *w >= 0.0) {
                self.issue(
                    format!("/rover/modes/{}", escape(m)),
                    "consumption must not be negative",
                );
            }
        }
        if r.uplink_bps.is_some_and(|b| !(b > 0.0 && b.is_finite())) {
            self.issue("/rover/uplink_bps", "must be positive");
        }
        if !(r.drive.speed_m_s > 0.0 && r.drive.speed_m_s.is_finite()) {
            self.issue("/rover/drive/speed_m_s", "must be positive");
        }
        if !(r.drive.turn_rate_deg_s > 0.0 && r.drive.turn_rate_deg_s.is_finite()) {
            self.issue("/rover/drive/turn_rate_deg_s", "must be positive");
        }
        if !r.modes.contains_key(&r.drive.mode) {
            self.issue(
                "/rover/drive/mode",
                format!("the rover model has no work mode '{}'", r.drive.mode),
            );
        }
        if !r.modes.contains_key(&r.idle_mode) {
            self.issue(
                "/rover/idle_mode",
                format!("the rover model has no work mode '{}'", r.idle_mode),
            );
        }
        let t = &self.lib.tolerances;
        for (f, v) in [
            ("duration_s", t.duration_s),
            ("duration_rel", t.duration_rel),
            ("energy", t.energy),
            ("angle_deg", t.angle_deg),
            ("numeric_rel", t.numeric_rel),
            ("telemetry/energy", t.telemetry.energy),
            ("telemetry/position_m", t.telemetry.position_m),
            ("telemetry/time_s", t.telemetry.time_s),
            ("telemetry/heading_deg", t.telemetry.heading_deg),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                self.issue(format!("/tolerances/{f}"), "must not be negative");
            }
        }
    }
}

/// The key of a choice's variant for a value (`true`, `3`, `high_rate`).
pub fn choice_key(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Checks a value for a branch point and returns it typed.
pub fn branch_value(bp: &BranchPoint, v: &serde_json::Value) -> Result<Value, String> {
    match bp.kind {
        BranchKind::Repeat => match v.as_i64() {
            Some(n) if n >= 0 => Ok(Value::Int(n)),
            _ => Err(format!("a repeat count is an int ≥ 0, found {v}")),
        },
        BranchKind::Optional => v
            .as_bool()
            .map(Value::Bool)
            .ok_or_else(|| format!("expected true or false, found {v}")),
        BranchKind::Choice => {
            let key = choice_key(v);
            if bp.variants.contains_key(&key) {
                Ok(Value::from_json(v).unwrap_or(Value::Str(key)))
            } else {
                Err(format!(
                    "'{key}' is not one of the variants ({})",
                    bp.variants.keys().cloned().collect::<Vec<_>>().join(", ")
                ))
            }
        }
    }
}

/// Every branch point reachable from `items` through sub-sequences (first declaration wins;
/// cycles are cut).
///
/// Each sequence is entered once (a second visit finds nothing the first did not), so the
/// work is linear in the library, and the recursion is at most [`MAX_SEQUENCE_DEPTH`] deep.
pub fn collect_branch_points(
    lib: &Library,
    items: &[SequenceItem],
    out: &mut BTreeMap<String, BranchPoint>,
    stack: &mut Vec<String>,
) {
    collect_points(lib, items, out, stack, &mut BTreeSet::new(), 0);
}

fn collect_points<'a>(
    lib: &'a Library,
    items: &'a [SequenceItem],
    out: &mut BTreeMap<String, BranchPoint>,
    stack: &mut Vec<String>,
    done: &mut BTreeSet<&'a str>,
    depth: usize,
) {
    if depth > MAX_SEQUENCE_DEPTH {
        return;
    }
    for item in items {
        match item {
            SequenceItem::Instruction(_) => {}
            SequenceItem::Sequence(s) => {
                if stack.contains(&s.sequence) || stack.len() > 64 || done.contains(&*s.sequence) {
                    continue;
                }
                if let Some(seq) = lib.sequence(&s.sequence) {
                    stack.push(s.sequence.clone());
                    collect_points(lib, &seq.items, out, stack, done, depth + 1);
                    stack.pop();
                    done.insert(&s.sequence);
                }
            }
            SequenceItem::Branch(b) => {
                out.entry(b.branch.name.clone())
                    .or_insert_with(|| b.branch.clone());
                collect_points(lib, &b.branch.items, out, stack, done, depth + 1);
                for items in b.branch.variants.values() {
                    collect_points(lib, items, out, stack, done, depth + 1);
                }
            }
        }
    }
}

/// Checks a library within the default [`Limits`]; on success returns it compiled.
pub fn check_library(lib: &Library, registry: &Registry) -> Result<Compiled, Issues> {
    check_library_with(lib, registry, &Limits::DEFAULT)
}

/// Checks a library within `limits` (its counts too, for a library not read by
/// [`parse_library_with`]); on success returns it compiled.
pub fn check_library_with(
    lib: &Library,
    registry: &Registry,
    limits: &Limits,
) -> Result<Compiled, Issues> {
    library_sizes(lib, limits)?;
    let mut c = Checker {
        lib,
        registry,
        issues: Vec::new(),
        exprs: HashMap::new(),
        limits: *limits,
        budget: limits.max_expanded_items,
        exhausted: false,
        depth: 1,
    };
    c.library();
    if !c.issues.is_empty() {
        return Err(Issues(c.issues));
    }
    let mut branch_points = BTreeMap::new();
    for b in &lib.behaviors {
        let mut pts = BTreeMap::new();
        if let Some(seq) = lib.sequence(&b.sequence) {
            collect_branch_points(lib, &seq.items, &mut pts, &mut vec![b.sequence.clone()]);
        }
        branch_points.insert(b.name.clone(), pts);
    }
    Ok(Compiled {
        library: lib.clone(),
        exprs: c.exprs,
        expr_limits: limits.expression,
        branch_points,
    })
}

/// Checks a scenario against a (checked) library: every fault at once.
pub fn check_scenario(sc: &Scenario, lib: &Library) -> Result<(), Issues> {
    let mut c = ScenarioCheck {
        sc,
        lib,
        names: BTreeSet::new(),
        issues: Vec::new(),
    };
    c.header();
    c.map();
    c.rover();
    c.forecasts();
    c.settings();
    for (i, po) in sc.operations.iter().enumerate() {
        c.operation(i, po);
    }
    if c.issues.is_empty() {
        Ok(())
    } else {
        Err(Issues(c.issues))
    }
}

/// A scenario being checked ([`check_scenario`]): what the later checks need of the earlier
/// ones (the waypoint names), and every issue found, in the order of the document.
struct ScenarioCheck<'a> {
    sc: &'a Scenario,
    lib: &'a Library,
    names: BTreeSet<&'a str>,
    issues: Vec<Issue>,
}

impl ScenarioCheck<'_> {
    fn issue(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.issues.push(Issue {
            pointer: pointer.into(),
            message: message.into(),
        });
    }

    /// The format and version this hpom reads, and a site on the Moon's globe.
    fn header(&mut self) {
        let sc = self.sc;
        if sc.format != crate::scenario::SCENARIO_FORMAT {
            self.issue(
                "/format",
                format!(
                    "expected '{}', found '{}'",
                    crate::scenario::SCENARIO_FORMAT,
                    sc.format
                ),
            );
        }
        if sc.version != crate::scenario::SCENARIO_VERSION {
            self.issue(
                "/version",
                format!(
                    "this hpom reads version {}, found {}",
                    crate::scenario::SCENARIO_VERSION,
                    sc.version
                ),
            );
        }
        if !(-180.0..=360.0).contains(&sc.site.longitude_deg) {
            self.issue("/site/longitude_deg", "must lie in [-180, 360]");
        }
        if !(-90.0..=90.0).contains(&sc.site.latitude_deg) {
            self.issue("/site/latitude_deg", "must lie in [-90, 90]");
        }
    }

    /// Waypoints named once and placed, edges between them, and a grid of a sane size.
    fn map(&mut self) {
        let map = &self.sc.map;
        for (i, w) in map.waypoints.iter().enumerate() {
            if !self.names.insert(w.name.as_str()) {
                self.issue(
                    format!("/map/waypoints/{i}/name"),
                    format!("duplicate waypoint '{}'", w.name),
                );
            }
            if !(w.x.is_finite() && w.y.is_finite()) {
                self.issue(format!("/map/waypoints/{i}"), "coordinates must be finite");
            }
        }
        for (i, e) in map.edges.iter().enumerate() {
            for (f, n) in [("from", &e.from), ("to", &e.to)] {
                if !self.names.contains(n.as_str()) {
                    self.issue(format!("/map/edges/{i}/{f}"), format!("no waypoint '{n}'"));
                }
            }
            if !(e.cost > 0.0 && e.cost.is_finite()) {
                self.issue(format!("/map/edges/{i}/cost"), "must be positive");
            }
        }
        if let Some(g) = &map.grid {
            if g.width == 0 || g.height == 0 || g.width.saturating_mul(g.height) > 4_000_000 {
                self.issue("/map/grid", "the grid needs 1 to 4 000 000 cells");
            }
            if !g.elevation.is_empty() && g.elevation.len() != g.width.saturating_mul(g.height) {
                self.issue(
                    "/map/grid/elevation",
                    format!(
                        "expected {} values, found {}",
                        g.width * g.height,
                        g.elevation.len()
                    ),
                );
            }
            if !(g.cell_m > 0.0 && g.cell_m.is_finite()) {
                self.issue("/map/grid/cell_m", "must be positive");
            }
        }
    }

    /// The rover starts at a waypoint, in a work mode of its model, with a possible charge.
    fn rover(&mut self) {
        let (rover, model) = (&self.sc.rover, &self.lib.rover);
        if !self.names.contains(rover.position.as_str()) {
            self.issue(
                "/rover/position",
                format!("no waypoint '{}'", rover.position),
            );
        }
        if !model.modes.contains_key(&rover.work_mode) {
            self.issue(
                "/rover/work_mode",
                format!("the rover model has no work mode '{}'", rover.work_mode),
            );
        }
        if !(0.0..=model.energy_max).contains(&rover.energy) {
            self.issue(
                "/rover/energy",
                format!("must lie in [0, {}]", model.energy_max),
            );
        }
    }

    /// Windows and Sun samples in time order; windows that do not overlap.
    fn forecasts(&mut self) {
        let forecasts = &self.sc.forecasts;
        let mut last_end = f64::NEG_INFINITY;
        for (i, w) in forecasts.communication.iter().enumerate() {
            if w.end.0 <= w.start.0 {
                self.issue(
                    format!("/forecasts/communication/{i}"),
                    "a window must end after it starts",
                );
            }
            if w.start.0 <= last_end {
                self.issue(
                    format!("/forecasts/communication/{i}/start"),
                    "windows must be in time order and not overlap",
                );
            }
            last_end = w.end.0;
            match w.uplink_bps {
                Some(b) if !(b > 0.0 && b.is_finite()) => self.issue(
                    format!("/forecasts/communication/{i}/uplink_bps"),
                    "must be positive",
                ),
                None if self.lib.dictionary.is_some() && self.lib.rover.uplink_bps.is_none() => {
                    self.issue(
                        format!("/forecasts/communication/{i}/uplink_bps"),
                        "the library has a command dictionary but no rover.uplink_bps: give this window's uplink rate",
                    );
                }
                _ => {}
            }
        }
        for (i, pair) in forecasts.sun.windows(2).enumerate() {
            if pair[1].time.0 <= pair[0].time.0 {
                self.issue(
                    format!("/forecasts/sun/{}", i + 1),
                    "sun samples must be in time order",
                );
            }
        }
    }

    /// At least one iteration, and something to plan.
    fn settings(&mut self) {
        if self.sc.settings.max_iterations == 0 {
            self.issue("/settings/max_iterations", "must be at least 1");
        }
        if self.sc.operations.is_empty() {
            self.issue(
                "/operations",
                "nothing to plan: the scenario lists no operations",
            );
        }
    }

    /// One planned operation: of the library, with one of its options and its parameters.
    fn operation(&mut self, i: usize, po: &PlannedOperation) {
        let base = format!("/operations/{i}");
        let Some(op) = self.lib.operation(&po.operation) else {
            self.issue(
                format!("{base}/operation"),
                format!("the library has no operation '{}'", po.operation),
            );
            return;
        };
        if let Some(o) = &po.option
            && !op.options.iter().any(|x| &x.name == o)
        {
            let opts: Vec<&str> = op.options.iter().map(|x| x.name.as_str()).collect();
            self.issue(
                format!("{base}/option"),
                format!(
                    "operation '{}' has no option '{o}' (it has: {})",
                    op.name,
                    opts.join(", ")
                ),
            );
        }
        for (k, v) in &po.params {
            let pointer = format!("{base}/params/{}", escape(k));
            match op.params.iter().find(|p| &p.name == k) {
                None => self.issue(
                    pointer,
                    format!("operation '{}' has no parameter '{k}'", op.name),
                ),
                Some(p) => {
                    if let Err(m) = p.ty.admit(v, &p.values) {
                        self.issue(pointer, m);
                    } else if p.ty == ParamType::Position
                        && let Value::Str(s) = v
                        && !self.names.contains(s.as_str())
                    {
                        self.issue(pointer, format!("no waypoint '{s}'"));
                    }
                }
            }
        }
        for p in &op.params {
            if p.default.is_none() && !po.params.contains_key(&p.name) {
                self.issue(
                    format!("{base}/params"),
                    format!("operation '{}' needs parameter '{}'", op.name, p.name),
                );
            }
        }
    }
}
