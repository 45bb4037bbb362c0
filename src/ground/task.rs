//! The ground task: propositional formulas over fluent ids, ground actions, ground
//! constraints. What grounding produces and every encoder and compiler reads.

use crate::ir::spec::Reading;
use crate::ir::{GroundAtom, ObjId};

pub type FluentId = u32;

/// A propositional formula in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Prop {
    True,
    False,
    /// A fluent, positive or negated.
    Lit(FluentId, bool),
    And(Vec<Prop>),
    Or(Vec<Prop>),
}

impl Prop {
    /// A conjunction, simplified: `True` parts dropped, nested conjunctions flattened. The
    /// common case (nothing to simplify) keeps the vector it was given.
    pub fn and(parts: Vec<Prop>) -> Prop {
        Prop::junction(parts, true)
    }
    pub fn or(parts: Vec<Prop>) -> Prop {
        Prop::junction(parts, false)
    }
    fn junction(mut parts: Vec<Prop>, and: bool) -> Prop {
        let (unit, zero) = if and {
            (Prop::True, Prop::False)
        } else {
            (Prop::False, Prop::True)
        };
        let nested = |x: &Prop| matches!((x, and), (Prop::And(_), true) | (Prop::Or(_), false));
        if parts.contains(&zero) {
            return zero;
        }
        if parts.iter().any(nested) {
            let mut out = Vec::with_capacity(parts.len());
            for p in parts {
                match p {
                    Prop::And(xs) if and => out.extend(xs),
                    Prop::Or(xs) if !and => out.extend(xs),
                    x => out.push(x),
                }
            }
            parts = out;
        }
        parts.retain(|x| *x != unit);
        match parts.len() {
            0 => unit,
            1 => parts.pop().unwrap_or(unit),
            _ if and => Prop::And(parts),
            _ => Prop::Or(parts),
        }
    }
    /// Whether the formula holds in a state (a truth value per fluent).
    pub fn holds(&self, s: &[bool]) -> bool {
        match self {
            Prop::True => true,
            Prop::False => false,
            Prop::Lit(f, v) => s.get(*f as usize).copied().unwrap_or(false) == *v,
            Prop::And(xs) => xs.iter().all(|x| x.holds(s)),
            Prop::Or(xs) => xs.iter().any(|x| x.holds(s)),
        }
    }
    /// The fluents the formula needs true whatever else holds: the positive literals of its
    /// top-level conjunction (what the delete relaxation and the mutex analysis keep of a
    /// precondition or goal), sorted, once each.
    pub fn required(&self) -> Vec<FluentId> {
        fn walk(g: &Prop, out: &mut Vec<FluentId>) {
            match g {
                Prop::Lit(f, true) => out.push(*f),
                Prop::And(xs) => xs.iter().for_each(|x| walk(x, out)),
                _ => {}
            }
        }
        let mut v = Vec::new();
        walk(self, &mut v);
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The literals the formula mentions, with their polarity, in order (repeats kept).
    pub fn literals(&self, out: &mut Vec<(FluentId, bool)>) {
        match self {
            Prop::True | Prop::False => {}
            Prop::Lit(f, pos) => out.push((*f, *pos)),
            Prop::And(xs) | Prop::Or(xs) => xs.iter().for_each(|x| x.literals(out)),
        }
    }

    pub fn negate(self) -> Prop {
        match self {
            Prop::True => Prop::False,
            Prop::False => Prop::True,
            Prop::Lit(f, p) => Prop::Lit(f, !p),
            Prop::And(xs) => Prop::or(xs.into_iter().map(Prop::negate).collect()),
            Prop::Or(xs) => Prop::and(xs.into_iter().map(Prop::negate).collect()),
        }
    }
    pub fn implies(a: Prop, b: Prop) -> Prop {
        Prop::or(vec![a.negate(), b])
    }
}

/// One effect of a ground action: under `cond` (read in the state before), the fluent becomes
/// true (`add`) or false.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundEffect {
    pub cond: Prop,
    pub fluent: FluentId,
    pub add: bool,
}

impl GroundAction {
    /// The fluents it may add (under any condition), sorted, once each.
    pub fn adds(&self) -> Vec<FluentId> {
        let mut v: Vec<FluentId> = self
            .effects
            .iter()
            .filter(|e| e.add)
            .map(|e| e.fluent)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }
    /// Applies the effects to a state (conditions read before any change; deletes first,
    /// then adds, as PDDL does). The precondition is not checked.
    pub fn apply(&self, s: &mut [bool]) {
        let fire: Vec<bool> = self.effects.iter().map(|e| e.cond.holds(s)).collect();
        for add in [false, true] {
            for (e, &f) in self.effects.iter().zip(&fire) {
                if f && e.add == add
                    && let Some(x) = s.get_mut(e.fluent as usize)
                {
                    *x = add;
                }
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct GroundAction {
    pub schema: crate::ir::ActionId,
    /// The objects of the parameters, then of the PDDL 1.2 `:vars`.
    pub args: Vec<ObjId>,
    /// `(stack c b)`, as a plan names it (parameters only).
    pub name: String,
    pub pre: Prop,
    pub effects: Vec<GroundEffect>,
    pub cost: f64,
}

/// A constraint, ground: what the encoder asserts, state by state.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum ConstraintPart {
    Always(Prop),
    /// Holds in the final state.
    AtEnd(Prop),
    Sometime(Prop),
    AtMostOnce(Prop),
    SometimeBefore(Prop, Prop),
    SometimeAfter(Prop, Prop),
    Within(usize, Prop),
    AlwaysWithin(usize, Prop, Prop),
    HoldDuring(usize, usize, Prop),
    HoldAfter(usize, Prop),
    /// The matching ground actions (indices) with their conditions; `None` means forbidden.
    Implication(Vec<(usize, Option<(Reading, Prop)>)>),
}

impl ConstraintPart {
    /// Calls `f` on every formula of the part (for implications, their conditions).
    pub fn formulas(&self, f: &mut dyn FnMut(&Prop)) {
        match self {
            ConstraintPart::Always(a)
            | ConstraintPart::AtEnd(a)
            | ConstraintPart::Sometime(a)
            | ConstraintPart::AtMostOnce(a)
            | ConstraintPart::Within(_, a)
            | ConstraintPart::HoldDuring(_, _, a)
            | ConstraintPart::HoldAfter(_, a) => f(a),
            ConstraintPart::SometimeBefore(a, b)
            | ConstraintPart::SometimeAfter(a, b)
            | ConstraintPart::AlwaysWithin(_, a, b) => {
                f(a);
                f(b);
            }
            ConstraintPart::Implication(m) => m
                .iter()
                .filter_map(|(_, c)| c.as_ref())
                .for_each(|(_, g)| f(g)),
        }
    }

    /// Whether the part counts steps (`within`, `always-within`, `hold-during`,
    /// `hold-after`): such parts mean something else when one step holds several actions.
    pub fn counts_steps(&self) -> bool {
        matches!(
            self,
            ConstraintPart::Within(..)
                | ConstraintPart::AlwaysWithin(..)
                | ConstraintPart::HoldDuring(..)
                | ConstraintPart::HoldAfter(..)
        )
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct GroundConstraint {
    /// Index of the constraint in the spec.
    pub index: usize,
    /// A name for unsat cores: the label, or `constraint-N`.
    pub name: String,
    /// One entry per binding of the statement's prefix.
    pub parts: Vec<ConstraintPart>,
    pub soft: bool,
}

impl GroundConstraint {
    /// Hard, and counting steps (`within`, ...): parallel steps and the compiled task (no
    /// counters) cannot hold it.
    pub fn counts_steps(&self) -> bool {
        !self.soft && self.parts.iter().any(ConstraintPart::counts_steps)
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stats {
    pub fluents: usize,
    pub actions: usize,
    pub static_atoms: usize,
}

/// A ground task.
#[derive(Debug, Clone, PartialEq)]
pub struct Grounded {
    pub fluents: Vec<GroundAtom>,
    /// Readable, unique names: `on_b1_b2`.
    pub fluent_names: Vec<String>,
    pub init: Vec<bool>,
    pub actions: Vec<GroundAction>,
    pub action_names: Vec<String>,
    pub goal: Prop,
    pub constraints: Vec<GroundConstraint>,
    pub stats: Stats,
}
