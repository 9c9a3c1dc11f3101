//! Mutual exclusion inside one happening, as VAL's `Ownership.cpp` decides it.
//!
//! VAL records, per ground atom and per fluent, who "owns" it in the happening and how:
//! read by a condition, added, deleted, increased/decreased, or assigned. An owner of `None`
//! means several events share it (several readers, or several commuting increases). The
//! rules below are VAL's case by case, including its asymmetries; the comments name the
//! VAL function each one follows.

use crate::eval::expr_reads;
use crate::ground::{GCond, GExpr, Id};
use pddl::ast::AssignOp;
use std::collections::HashMap;

/// Who touches something in a happening: an event, or a spanning conditional effect.
pub(crate) type Owner = u32;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropUse {
    /// Read by a condition (VAL's `E_PRE`, `E_PPRE`, `E_NPRE`, which behave alike here).
    Pre,
    Add,
    Del,
    /// Read, then deleted by the same event.
    DelPre,
    /// Read, then added by the same event.
    AddPre,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FluentUse {
    Pre,
    /// `increase` / `decrease`.
    Additive,
    /// `assign`, `scale-up`, `scale-down`.
    Assign,
}

#[derive(Clone, Debug)]
struct Entry<U> {
    owner: Option<Owner>,
    how: U,
    /// Everyone who touched it, for the report (VAL only keeps `owner`).
    touched_by: Vec<Owner>,
}

impl<U> Entry<U> {
    fn new(owner: Owner, how: U) -> Self {
        Entry {
            owner: Some(owner),
            how,
            touched_by: vec![owner],
        }
    }

    fn touch(&mut self, by: Owner) {
        if !self.touched_by.contains(&by) {
            self.touched_by.push(by);
        }
    }

    fn other_than(&self, me: Owner) -> Option<Owner> {
        self.touched_by.iter().copied().find(|o| *o != me)
    }
}

/// A mutex violation: `by` wants `what` but `other` already uses it incompatibly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Conflict {
    /// The event whose use was refused.
    pub by: Owner,
    /// An event that used it before (`None` if it is `by` itself).
    pub other: Option<Owner>,
    /// The atom or fluent.
    pub on: Thing,
}

/// An atom or a fluent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Thing {
    Atom(Id),
    Fluent(Id),
}

/// The ownership records of one happening.
#[derive(Debug, Default)]
pub(crate) struct Ownership {
    props: HashMap<Id, Entry<PropUse>>,
    fluents: HashMap<Id, Entry<FluentUse>>,
}

impl Ownership {
    pub(crate) fn clear(&mut self) {
        self.props.clear();
        self.fluents.clear();
    }

    fn prop_conflict(&self, by: Owner, a: Id) -> Conflict {
        Conflict {
            by,
            other: self.props.get(&a).and_then(|e| e.other_than(by)),
            on: Thing::Atom(a),
        }
    }

    fn fluent_conflict(&self, by: Owner, f: Id) -> Conflict {
        Conflict {
            by,
            other: self.fluents.get(&f).and_then(|e| e.other_than(by)),
            on: Thing::Fluent(f),
        }
    }

    /// `Ownership::markOwnedPrecondition`.
    fn mark_pre(&mut self, by: Owner, a: Id) -> Result<(), Conflict> {
        match self.props.get_mut(&a) {
            Some(e) if e.how == PropUse::Pre => {
                if e.owner != Some(by) {
                    e.owner = None;
                }
                e.touch(by);
                Ok(())
            }
            Some(e) => {
                if e.owner == Some(by) {
                    Ok(())
                } else {
                    Err(self.prop_conflict(by, a))
                }
            }
            None => {
                self.props.insert(a, Entry::new(by, PropUse::Pre));
                Ok(())
            }
        }
    }

    /// `Ownership::markOwnedPreconditionFEs` over every fluent of `e`.
    pub(crate) fn mark_expr(&mut self, by: Owner, e: &GExpr) -> Result<(), Conflict> {
        let mut fs = Vec::new();
        expr_reads(e, &mut fs);
        for f in fs {
            self.mark_fluent_pre(by, f)?;
        }
        Ok(())
    }

    fn mark_fluent_pre(&mut self, by: Owner, f: Id) -> Result<(), Conflict> {
        match self.fluents.get_mut(&f) {
            Some(e) if e.owner == Some(by) => Ok(()),
            Some(e) if e.how == FluentUse::Pre => {
                e.owner = None;
                e.touch(by);
                Ok(())
            }
            Some(_) => Err(self.fluent_conflict(by, f)),
            None => {
                self.fluents.insert(f, Entry::new(by, FluentUse::Pre));
                Ok(())
            }
        }
    }

    /// `Proposition::markOwnedPreconditions`: every atom and fluent of the condition, whatever
    /// its truth, stopping at the first refusal as VAL's conjunction does.
    pub(crate) fn mark_cond(&mut self, by: Owner, c: &GCond) -> Result<(), Conflict> {
        match c {
            GCond::Equal(..) => Ok(()),
            GCond::Atom(a) => self.mark_pre(by, *a),
            GCond::Not(c) => self.mark_cond(by, c),
            GCond::And(cs) | GCond::Or(cs) => {
                for c in cs {
                    self.mark_cond(by, c)?;
                }
                Ok(())
            }
            GCond::Imply(a, b) => {
                self.mark_cond(by, a)?;
                self.mark_cond(by, b)
            }
            GCond::Cmp { lhs, rhs, .. } => {
                self.mark_expr(by, lhs)?;
                self.mark_expr(by, rhs)
            }
        }
    }

    /// `Ownership::ownsForAdd`.
    pub(crate) fn add(&mut self, by: Owner, a: Id) -> Result<(), Conflict> {
        let Some(e) = self.props.get_mut(&a) else {
            self.props.insert(a, Entry::new(by, PropUse::Add));
            return Ok(());
        };
        if e.owner != Some(by) && e.how != PropUse::Add {
            return Err(self.prop_conflict(by, a));
        }
        e.touch(by);
        match e.how {
            PropUse::Pre => {
                e.how = PropUse::AddPre;
                Ok(())
            }
            PropUse::Del | PropUse::Add => Ok(()),
            // VAL refuses a second add after "read then added/deleted" by the same event.
            PropUse::DelPre | PropUse::AddPre => Err(self.prop_conflict(by, a)),
        }
    }

    /// `Ownership::ownsForDel`.
    pub(crate) fn del(&mut self, by: Owner, a: Id) -> Result<(), Conflict> {
        let Some(e) = self.props.get_mut(&a) else {
            self.props.insert(a, Entry::new(by, PropUse::Del));
            return Ok(());
        };
        if e.owner != Some(by) && e.how != PropUse::Del {
            return Err(self.prop_conflict(by, a));
        }
        e.touch(by);
        if e.how == PropUse::Pre {
            e.how = PropUse::DelPre;
        }
        Ok(())
    }

    /// `Ownership::markOwnedEffectFE`.
    pub(crate) fn update(
        &mut self,
        by: Owner,
        f: Id,
        op: AssignOp,
        rhs: &GExpr,
    ) -> Result<(), Conflict> {
        self.mark_expr(by, rhs)?;
        let additive = matches!(op, AssignOp::Increase | AssignOp::Decrease);
        let Some(e) = self.fluents.get_mut(&f) else {
            let how = if additive {
                FluentUse::Additive
            } else {
                FluentUse::Assign
            };
            self.fluents.insert(f, Entry::new(by, how));
            return Ok(());
        };
        if e.owner != Some(by) {
            if e.how == FluentUse::Additive && additive {
                // Commuting additive updates are fine.
                e.owner = None;
                e.touch(by);
                return Ok(());
            }
            return Err(self.fluent_conflict(by, f));
        }
        match e.how {
            FluentUse::Pre => {
                e.how = if additive {
                    FluentUse::Additive
                } else {
                    FluentUse::Assign
                };
                Ok(())
            }
            FluentUse::Additive if additive => Ok(()),
            // One event both assigning and updating, or assigning twice.
            FluentUse::Additive | FluentUse::Assign => Err(Conflict {
                by,
                other: None,
                on: Thing::Fluent(f),
            }),
        }
    }
}
