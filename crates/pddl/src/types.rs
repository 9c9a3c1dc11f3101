//! The type hierarchy and the objects of a task, shared by the checker, the validator and
//! the planner's grounding.

use crate::ast::{Domain, Problem, Type, Typed};
use std::collections::{HashMap, HashSet};

/// The declared types and their parents. `object` is the root; a type declared with
/// `(either a b)` as parent is a subtype of both.
#[derive(Clone, Debug, Default)]
pub struct TypeTree {
    parents: HashMap<String, Vec<String>>,
}

impl TypeTree {
    /// The hierarchy of `domain`'s `:types`.
    pub fn new(domain: &Domain) -> Self {
        let mut parents: HashMap<String, Vec<String>> = HashMap::new();
        parents.insert("object".into(), Vec::new());
        for t in &domain.types {
            let entry = parents.entry(t.name.text.clone()).or_default();
            for p in t.ty.names() {
                if p.text != t.name.text && !entry.contains(&p.text) {
                    entry.push(p.text.clone());
                }
            }
        }
        // Parents named only as parents are types too (some IPC domains never list them).
        let named: Vec<String> = parents.values().flatten().cloned().collect();
        for p in named {
            parents.entry(p).or_default();
        }
        TypeTree { parents }
    }

    /// Whether `name` is a declared type (or `object`).
    pub fn contains(&self, name: &str) -> bool {
        self.parents.contains_key(name)
    }

    /// Whether `sub` is `sup` or below it. Tolerates cycles in bad input.
    pub fn is_subtype(&self, sub: &str, sup: &str) -> bool {
        if sub == sup || sup == "object" {
            return true;
        }
        let mut seen = HashSet::new();
        let mut todo = vec![sub];
        while let Some(t) = todo.pop() {
            if t == sup {
                return true;
            }
            if seen.insert(t)
                && let Some(ps) = self.parents.get(t)
            {
                todo.extend(ps.iter().map(String::as_str));
            }
        }
        false
    }

    /// Whether a value of type `actual` may stand where `declared` is expected: each type
    /// `actual` may be is below one of `declared`'s.
    pub fn admits(&self, declared: &Type, actual: &Type) -> bool {
        actual.names().iter().all(|a| {
            declared
                .names()
                .iter()
                .any(|d| self.is_subtype(&a.text, &d.text))
        })
    }
}

/// Every object of a task (domain constants and problem objects) with its type.
#[derive(Clone, Debug, Default)]
pub struct Objects {
    order: Vec<String>,
    types: HashMap<String, Type>,
}

impl Objects {
    /// The constants of `domain` followed by the objects of `problem`.
    pub fn new(domain: &Domain, problem: Option<&Problem>) -> Self {
        let mut objects = Objects::default();
        let all = domain
            .constants
            .iter()
            .chain(problem.into_iter().flat_map(|p| p.objects.iter()));
        for Typed { name, ty } in all {
            if !objects.types.contains_key(&name.text) {
                objects.order.push(name.text.clone());
                objects.types.insert(name.text.clone(), ty.clone());
            }
        }
        objects
    }

    /// The declared type of object `name`.
    pub fn type_of(&self, name: &str) -> Option<&Type> {
        self.types.get(name)
    }

    /// All object names in declaration order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.order.iter().map(String::as_str)
    }

    /// The objects that may stand where `ty` is expected, in declaration order.
    pub fn of_type<'a>(
        &'a self,
        tree: &'a TypeTree,
        ty: &'a Type,
    ) -> impl Iterator<Item = &'a str> {
        self.order.iter().filter_map(move |o| {
            let t = self.types.get(o)?;
            tree.admits(ty, t).then_some(o.as_str())
        })
    }
}
