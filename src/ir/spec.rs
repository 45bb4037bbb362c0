//! The checked constraint spec: every name resolved, every filter's attributes known to exist.
//! Produced by `crate::check` from a spec's AST, or from a problem's PDDL3 `:constraints`.

use super::scene::AttrValue;
pub use super::scene::CmpOp;
use super::{ActionId, Atom, Param, Term};
use crate::diag::Span;

/// How an implication's condition is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reading {
    /// `unless φ`: φ holds in the state where the action is taken (the paper's and IDTMP's).
    State,
    /// `until φ`: φ has held in some state up to and including the one where it is taken.
    Latched,
}

impl Reading {
    pub fn keyword(self) -> &'static str {
        match self {
            Reading::State => "unless",
            Reading::Latched => "until",
        }
    }
    /// The name in JSON summaries.
    pub fn name(self) -> &'static str {
        match self {
            Reading::State => "state-conditioned",
            Reading::Latched => "latched",
        }
    }
}

/// Where a constraint came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A castl spec file (DSL or JSON).
    Spec,
    /// The problem's own PDDL3 `:constraints`.
    Problem,
    /// The domain's PDDL3 `:constraints`.
    Domain,
}

impl Source {
    pub fn name(self) -> &'static str {
        match self {
            Source::Spec => "spec",
            Source::Problem => "problem",
            Source::Domain => "domain",
        }
    }
}

/// Spans beside the IR: equality ignores them.
#[derive(Debug, Clone, Copy, Default)]
pub struct Loc(pub Option<Span>);

impl PartialEq for Loc {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Variables and an optional static filter on them (attributes, equality, static predicates).
#[derive(Debug, Clone, PartialEq)]
pub struct Quant {
    pub params: Vec<Param>,
    pub filter: Option<Box<SFormula>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    pub constraints: Vec<SpecConstraint>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SpecConstraint {
    pub label: Option<String>,
    /// Statement-level quantifiers: the constraint holds for each binding.
    pub prefix: Vec<Quant>,
    pub body: Body,
    pub source: Source,
    /// A PDDL3 preference: reported, never enforced.
    pub soft: bool,
    pub loc: Loc,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// Eventual: holds at the end (joins the goal).
    Goal(SFormula),
    Always(SFormula),
    Never(SFormula),
    /// `forbid action(args) where filter [unless|until condition]`. The pattern's new
    /// variables are `params` (typed by the action's parameters).
    Implication {
        action: ActionId,
        args: Vec<Term>,
        params: Vec<Param>,
        filter: Option<SFormula>,
        condition: Option<(Reading, SFormula)>,
    },
    Sometime(SFormula),
    AtMostOnce(SFormula),
    SometimeBefore(SFormula, SFormula),
    SometimeAfter(SFormula, SFormula),
    AtEnd(SFormula),
    Within(u64, SFormula),
    AlwaysWithin(u64, SFormula, SFormula),
    HoldDuring(u64, u64, SFormula),
    HoldAfter(u64, SFormula),
}

impl Body {
    /// The class as summaries report it: the PDDL3 keyword of a trajectory operator, or `goal`
    /// / `implication`. `never φ` is PDDL3's `always (not φ)`.
    pub fn class(&self) -> &'static str {
        match self {
            Body::Goal(_) => "goal",
            Body::Always(_) | Body::Never(_) => "always",
            Body::Implication { .. } => "implication",
            Body::Sometime(_) => "sometime",
            Body::AtMostOnce(_) => "at-most-once",
            Body::SometimeBefore(..) => "sometime-before",
            Body::SometimeAfter(..) => "sometime-after",
            Body::AtEnd(_) => "at end",
            Body::Within(..) => "within",
            Body::AlwaysWithin(..) => "always-within",
            Body::HoldDuring(..) => "hold-during",
            Body::HoldAfter(..) => "hold-after",
        }
    }
    /// The formulas of the body, in order.
    pub fn formulas(&self) -> Vec<&SFormula> {
        match self {
            Body::Goal(f)
            | Body::Always(f)
            | Body::Never(f)
            | Body::Sometime(f)
            | Body::AtMostOnce(f)
            | Body::AtEnd(f) => vec![f],
            Body::Within(_, f) | Body::HoldDuring(_, _, f) | Body::HoldAfter(_, f) => vec![f],
            Body::SometimeBefore(a, b)
            | Body::SometimeAfter(a, b)
            | Body::AlwaysWithin(_, a, b) => vec![a, b],
            Body::Implication {
                filter, condition, ..
            } => filter
                .iter()
                .chain(condition.iter().map(|(_, c)| c))
                .collect(),
        }
    }
}

/// An operand of an attribute comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum Operand {
    /// `color(?b)`
    Attr { attr: String, of: Term },
    /// `blue`, `2`, `"light blue"`
    Value(AttrValue),
}

/// A test of static attributes, decided at compile time.
#[derive(Debug, Clone, PartialEq)]
pub enum AttrTest {
    /// `heavy(?b)`: a boolean attribute is true.
    Flag { attr: String, of: Term },
    /// `has(?r, bed)`: a list attribute holds the value.
    Has {
        attr: String,
        of: Term,
        value: AttrValue,
    },
    /// `color(?b) = blue`, `size(?a) < size(?b)`.
    Compare {
        left: Operand,
        op: CmpOp,
        right: Operand,
    },
}

/// A formula of a spec: PDDL's formulas plus attribute tests and filtered quantifiers.
#[derive(Debug, Clone, PartialEq)]
pub enum SFormula {
    True,
    False,
    Atom(Atom),
    Eq(Term, Term),
    Attr(AttrTest),
    Not(Box<SFormula>),
    And(Vec<SFormula>),
    Or(Vec<SFormula>),
    Imply(Box<SFormula>, Box<SFormula>),
    Forall(Quant, Box<SFormula>),
    Exists(Quant, Box<SFormula>),
}
