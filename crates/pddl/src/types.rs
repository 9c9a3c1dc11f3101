//! The type hierarchy and the objects of a task, shared by the checker, the validator and
//! the planner's grounding.

use crate::ast::{Domain, Problem, Type, Typed};
use std::collections::{HashMap, HashSet};

/// The declared types and their parents. `object` is the root; a type declared with
/// `(either a b)` as parent is a subtype of both, and so is a type declared twice, once
/// with parent `a` and once with `b` (multiple inheritance, as VAL's parser records it:
/// `pddl_type_tab.symbol_ref` lets a type be declared again, and `set_types` then keeps the
/// old parent and the new one, which `TypeHierarchy` turns into two edges).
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

/// Every object of a task (domain constants and problem objects) with its types.
///
/// An object listed more than once (`r1 - rover` and `r1 - agent`, or a problem object that
/// repeats a domain constant with another type) is one object that belongs to *every* type
/// it was given, as VAL reads it (`TypeChecker::subType` in VAL's `typecheck.cpp`: "the
/// meaning of the multiple declarations is that c is of both types t1 and t2, so can be
/// substituted for any variable of either type"). It keeps the place of its first listing.
#[derive(Clone, Debug, Default)]
pub struct Objects {
    order: Vec<String>,
    types: HashMap<String, Vec<Type>>,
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
            match objects.types.get_mut(&name.text) {
                Some(tys) => {
                    if !tys.contains(ty) {
                        tys.push(ty.clone());
                    }
                }
                None => {
                    objects.order.push(name.text.clone());
                    objects.types.insert(name.text.clone(), vec![ty.clone()]);
                }
            }
        }
        objects
    }

    /// The first declared type of object `name` (the one to show in messages).
    pub fn type_of(&self, name: &str) -> Option<&Type> {
        self.types.get(name).and_then(|t| t.first())
    }

    /// Every type object `name` was declared with, in the order given; empty if it is not
    /// an object.
    pub fn types_of(&self, name: &str) -> &[Type] {
        self.types.get(name).map_or(&[], Vec::as_slice)
    }

    /// Whether object `name` may stand where `declared` is expected: one of its types is
    /// admitted (VAL's rule for multiply declared constants).
    pub fn is_a(&self, tree: &TypeTree, name: &str, declared: &Type) -> bool {
        self.types_of(name).iter().any(|t| tree.admits(declared, t))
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
        self.order
            .iter()
            .filter(move |o| self.is_a(tree, o, ty))
            .map(String::as_str)
    }
}
