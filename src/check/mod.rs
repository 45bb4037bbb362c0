//! The checker: a spec's AST, resolved against a task and a scene, to the spec IR.
//!
//! It reports every mistake in one pass: unknown predicates, actions, objects, types,
//! attributes and variables; wrong arity; arguments of the wrong type; attribute values that
//! never occur; filters that are not static. Then, on what resolved: quantifiers over no
//! object (warning), constraints that are trivially true or false once attributes are
//! evaluated (warning), and `always φ` false in the initial state (error: no plan can exist).
//! [`report`] counts the groundings each constraint expands to.

mod eval;
mod resolve;
pub mod schema;

pub use eval::{Binding, Tri, count_bindings, eval_init, eval_static, ground_actions};
pub use resolve::check_spec;

use crate::ir::spec::{Body, Quant, SFormula, Source, Spec, SpecConstraint};
use crate::ir::{Constraint, Formula, Task};

/// A problem's (and its domain's) PDDL3 `:constraints`, one spec constraint per top-level
/// conjunct, preferences kept as soft constraints labelled with their names.
pub fn from_pddl3(task: &Task) -> Vec<SpecConstraint> {
    let mut out = Vec::new();
    let sources = [
        (
            task.domain.constraints.as_ref(),
            &task.domain.spans.constraints,
            Source::Domain,
        ),
        (
            task.problem.constraints.as_ref(),
            &task.problem.spans.constraints,
            Source::Problem,
        ),
    ];
    for (c, spans, source) in sources {
        let Some(c) = c else { continue };
        for (i, conj) in c.conjuncts().into_iter().enumerate() {
            convert(
                conj,
                source,
                spans.get(i).copied(),
                Vec::new(),
                None,
                &mut out,
            );
        }
    }
    out
}

/// Splits a PDDL3 constraint into spec constraints: `forall` becomes a prefix, `preference` a
/// soft label, and an `and` under either is distributed (`forall x. (A and B)` is
/// `(forall x. A) and (forall x. B)`), so every operator is one entry.
fn convert(
    c: &Constraint,
    source: Source,
    span: Option<crate::diag::Span>,
    prefix: Vec<Quant>,
    pref: Option<(Option<String>,)>,
    out: &mut Vec<SpecConstraint>,
) {
    let f = |x: &Formula| from_formula(x);
    let body = match c {
        Constraint::And(cs) => {
            for x in cs {
                convert(x, source, span, prefix.clone(), pref.clone(), out);
            }
            return;
        }
        Constraint::Forall(ps, inner) => {
            let mut p = prefix;
            p.push(Quant {
                params: ps.clone(),
                filter: None,
            });
            convert(inner, source, span, p, pref, out);
            return;
        }
        Constraint::Preference(name, inner) => {
            convert(inner, source, span, prefix, Some((name.clone(),)), out);
            return;
        }
        Constraint::AtEnd(x) => Body::AtEnd(f(x)),
        Constraint::Always(x) => Body::Always(f(x)),
        Constraint::Sometime(x) => Body::Sometime(f(x)),
        Constraint::Within(t, x) => Body::Within(steps(*t), f(x)),
        Constraint::AtMostOnce(x) => Body::AtMostOnce(f(x)),
        Constraint::SometimeAfter(a, b) => Body::SometimeAfter(f(a), f(b)),
        Constraint::SometimeBefore(a, b) => Body::SometimeBefore(f(a), f(b)),
        Constraint::AlwaysWithin(t, a, b) => Body::AlwaysWithin(steps(*t), f(a), f(b)),
        Constraint::HoldDuring(a, b, x) => Body::HoldDuring(steps(*a), steps(*b), f(x)),
        Constraint::HoldAfter(t, x) => Body::HoldAfter(steps(*t), f(x)),
    };
    let (label, soft) = match pref {
        Some((name,)) => (name, true),
        None => (None, false),
    };
    out.push(SpecConstraint {
        label,
        prefix,
        body,
        source,
        soft,
        loc: crate::ir::spec::Loc(span),
    });
}

/// A PDDL formula as a spec formula.
pub fn from_formula(f: &Formula) -> SFormula {
    match f {
        Formula::True => SFormula::True,
        Formula::Atom(a) => SFormula::Atom(a.clone()),
        Formula::Eq(a, b) => SFormula::Eq(a.clone(), b.clone()),
        Formula::Not(x) => SFormula::Not(Box::new(from_formula(x))),
        Formula::And(xs) => SFormula::And(xs.iter().map(from_formula).collect()),
        Formula::Or(xs) => SFormula::Or(xs.iter().map(from_formula).collect()),
        Formula::Imply(a, b) => {
            SFormula::Imply(Box::new(from_formula(a)), Box::new(from_formula(b)))
        }
        Formula::Forall(ps, x) => SFormula::Forall(
            Quant {
                params: ps.clone(),
                filter: None,
            },
            Box::new(from_formula(x)),
        ),
        Formula::Exists(ps, x) => SFormula::Exists(
            Quant {
                params: ps.clone(),
                filter: None,
            },
            Box::new(from_formula(x)),
        ),
        // A preference inside a constraint's formula is soft; as a hard formula it is true.
        Formula::Preference(_, _) => SFormula::True,
    }
}

/// What the compiler understood of one constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintReport {
    pub label: Option<String>,
    pub class: &'static str,
    pub source: Source,
    pub soft: bool,
    /// The reading of an implication (`state-conditioned` or `latched`), or `never` for a
    /// `forbid` without a condition.
    pub reading: Option<&'static str>,
    /// Ground instances: bindings of the statement's `forall` prefix that pass its filters,
    /// times, for an implication, the ground actions its pattern and filter match.
    pub groundings: usize,
    /// False when `groundings` is an upper bound: past `eval::BUDGET` bindings they are
    /// counted, not listed, and a filter's are not read.
    pub groundings_exact: bool,
    /// For each quantifier inside the formulas, in order: the bindings it expands to, summed
    /// over the bindings of the variables around it.
    pub quantifiers: Vec<QuantReport>,
}

/// One quantifier of a constraint's formulas in a [`ConstraintReport`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QuantReport {
    /// Its variables as written (`?b - block`).
    pub vars: String,
    /// Its bindings, summed over those of the variables around it.
    pub bindings: usize,
    /// False when `bindings` is an upper bound (counted past the budget, filters not read).
    pub exact: bool,
}

/// Counts what every constraint expands to.
pub fn report(task: &Task, scene: &crate::ir::scene::Scene, spec: &Spec) -> Vec<ConstraintReport> {
    spec.constraints
        .iter()
        .map(|c| eval::report_one(task, scene, c))
        .collect()
}

/// A PDDL3 time bound read as a step count: truncated, negative and NaN as 0, saturating.
fn steps(t: f64) -> u64 {
    t.max(0.0) as u64
}
