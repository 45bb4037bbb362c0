//! PDDL3 output: the domain and the problem with a `(:constraints ...)` section holding every
//! state constraint of the spec (and of the input's own PDDL3 constraints), for the planners
//! that read PDDL3.
//!
//! - Quantifiers stay lifted (`forall (?x - block) ...`) unless a filter or an attribute test
//!   needs their objects: then they are expanded over the objects the filter keeps, decided
//!   exactly as grounding decides them (`ground::Statics`), and attribute tests become `(and)`
//!   or `(or)`.
//! - Implications name actions, which PDDL3 constraints cannot, so they change the domain. A
//!   state-conditioned one (`forbid A unless φ`) adds `(imply (and (= ?p o) ...) φ)` to A's
//!   precondition for each matching grounding; a bare `forbid` adds `(not (and (= ?p o) ...))`.
//!   A latched one (`forbid A until φ`) adds a 0-ary fluent `castl-did-N`, set by a conditional
//!   effect of the matching groundings, and the constraint `(sometime-before (castl-did-N) φ)`:
//!   `castl-did-N` first holds in the state after the first matching action, and
//!   `sometime-before` asks φ of a state strictly before it, that is, at or before the action,
//!   which is the latched reading. The groundings come from `ground`, so the added
//!   preconditions are ground formulas over the action's parameters. They name the problem's
//!   objects, so those become the domain's constants (the domain is this problem's anyway).
//! - A soft statement becomes a `preference`; a soft implication has no PDDL3 form and is
//!   rejected.

use crate::ground::{ConstraintPart, Grounded, Statics};
use crate::ir::scene::Scene;
use crate::ir::spec::{Body, Quant, Reading, SFormula, Spec};
use crate::ir::{
    Atom, Constraint, Domain, Effect, Formula, ObjId, Predicate, Problem, Requirement, Task, Term,
};

/// A spec constraint PDDL3 cannot express.
#[derive(Debug, Clone, PartialEq)]
pub struct Unsupported {
    /// Index into the spec's constraints.
    pub constraint: usize,
    pub what: &'static str,
}

/// The lowered pair.
#[derive(Debug, Clone)]
pub struct Pddl3 {
    pub domain: Domain,
    pub problem: Problem,
}

type Env<'s> = Vec<(&'s str, ObjId)>;

struct Lower<'a> {
    statics: Statics<'a>,
}

fn has_attr(f: &SFormula) -> bool {
    match f {
        SFormula::Attr(_) => true,
        SFormula::True | SFormula::False | SFormula::Atom(_) | SFormula::Eq(..) => false,
        SFormula::Not(x) => has_attr(x),
        SFormula::And(xs) | SFormula::Or(xs) => xs.iter().any(has_attr),
        SFormula::Imply(a, b) => has_attr(a) || has_attr(b),
        SFormula::Forall(q, x) | SFormula::Exists(q, x) => q.filter.is_some() || has_attr(x),
    }
}

fn body_formulas(b: &Body) -> Vec<&SFormula> {
    match b {
        Body::Goal(f)
        | Body::Always(f)
        | Body::Never(f)
        | Body::Sometime(f)
        | Body::AtMostOnce(f)
        | Body::AtEnd(f)
        | Body::Within(_, f)
        | Body::HoldDuring(_, _, f)
        | Body::HoldAfter(_, f) => vec![f],
        Body::SometimeBefore(a, b) | Body::SometimeAfter(a, b) | Body::AlwaysWithin(_, a, b) => {
            vec![a, b]
        }
        Body::Implication { .. } => vec![],
    }
}

fn term(t: &Term, env: &[(&str, ObjId)]) -> Term {
    match t {
        Term::Var(v) => env
            .iter()
            .rev()
            .find(|(n, _)| *n == v.as_str())
            .map_or_else(|| t.clone(), |(_, o)| Term::Obj(*o)),
        Term::Obj(_) => t.clone(),
    }
}

fn falsity() -> Formula {
    Formula::Or(Vec::new())
}

impl<'a> Lower<'a> {
    fn formula<'s>(&mut self, f: &'s SFormula, env: &mut Env<'s>) -> Formula {
        match f {
            SFormula::True => Formula::True,
            SFormula::False => falsity(),
            SFormula::Atom(a) => Formula::Atom(Atom {
                pred: a.pred,
                args: a.args.iter().map(|t| term(t, env)).collect(),
            }),
            SFormula::Eq(a, b) => Formula::Eq(term(a, env), term(b, env)),
            SFormula::Attr(t) => {
                if self.statics.attr(t, env) {
                    Formula::True
                } else {
                    falsity()
                }
            }
            SFormula::Not(x) => Formula::Not(Box::new(self.formula(x, env))),
            SFormula::And(xs) => Formula::And(xs.iter().map(|x| self.formula(x, env)).collect()),
            SFormula::Or(xs) => Formula::Or(xs.iter().map(|x| self.formula(x, env)).collect()),
            SFormula::Imply(a, b) => Formula::Imply(
                Box::new(self.formula(a, env)),
                Box::new(self.formula(b, env)),
            ),
            SFormula::Forall(q, x) | SFormula::Exists(q, x) => {
                let all = matches!(f, SFormula::Forall(..));
                if q.filter.is_none() && !has_attr(x) {
                    let inner = Box::new(self.formula(x, env));
                    return if all {
                        Formula::Forall(q.params.clone(), inner)
                    } else {
                        Formula::Exists(q.params.clone(), inner)
                    };
                }
                let parts: Vec<Formula> = self
                    .statics
                    .quant(q, env)
                    .into_iter()
                    .map(|mut b| self.formula(x, &mut b))
                    .collect();
                if all {
                    Formula::And(parts)
                } else {
                    Formula::Or(parts)
                }
            }
        }
    }

    fn body<'s>(&mut self, b: &'s Body, env: &mut Env<'s>) -> Constraint {
        match b {
            Body::Goal(f) | Body::AtEnd(f) => Constraint::AtEnd(self.formula(f, env)),
            Body::Always(f) => Constraint::Always(self.formula(f, env)),
            Body::Never(f) => Constraint::Always(Formula::Not(Box::new(self.formula(f, env)))),
            Body::Sometime(f) => Constraint::Sometime(self.formula(f, env)),
            Body::AtMostOnce(f) => Constraint::AtMostOnce(self.formula(f, env)),
            Body::SometimeBefore(a, c) => {
                Constraint::SometimeBefore(self.formula(a, env), self.formula(c, env))
            }
            Body::SometimeAfter(a, c) => {
                Constraint::SometimeAfter(self.formula(a, env), self.formula(c, env))
            }
            Body::Within(t, f) => Constraint::Within(*t as f64, self.formula(f, env)),
            Body::AlwaysWithin(t, a, c) => {
                Constraint::AlwaysWithin(*t as f64, self.formula(a, env), self.formula(c, env))
            }
            Body::HoldDuring(a, c, f) => {
                Constraint::HoldDuring(*a as f64, *c as f64, self.formula(f, env))
            }
            Body::HoldAfter(t, f) => Constraint::HoldAfter(*t as f64, self.formula(f, env)),
            Body::Implication { .. } => Constraint::And(Vec::new()),
        }
    }

    /// The statement with its prefix: lifted `forall`, or expanded where objects matter.
    fn statement<'s>(
        &mut self,
        prefix: &'s [Quant],
        body: &'s Body,
        expand: bool,
        env: &mut Env<'s>,
    ) -> Constraint {
        let Some((q, rest)) = prefix.split_first() else {
            return self.body(body, env);
        };
        if q.filter.is_none() && !expand {
            return Constraint::Forall(
                q.params.clone(),
                Box::new(self.statement(rest, body, expand, env)),
            );
        }
        let bindings = self.statics.quant(q, env);
        Constraint::And(
            bindings
                .into_iter()
                .map(|mut b| self.statement(rest, body, expand, &mut b))
                .collect(),
        )
    }
}

/// Lowers a task and its spec to PDDL3.
pub fn lower(
    task: &Task,
    spec: &Spec,
    scene: &Scene,
    g: &Grounded,
) -> Result<Pddl3, Vec<Unsupported>> {
    let mut domain = task.domain.clone();
    let mut problem = task.problem.clone();
    domain.constraints = None;
    problem.constraints = None;
    let mut lw = Lower {
        statics: Statics::new(task, scene, g),
    };
    let mut out = Vec::new();
    let mut bad = Vec::new();
    let mut soft = false;
    // Per action schema: extra precondition parts and extra effects.
    let mut pre: Vec<Vec<Formula>> = vec![Vec::new(); domain.actions.len()];
    let mut eff: Vec<Vec<Effect>> = vec![Vec::new(); domain.actions.len()];
    let mut did = 0usize;
    let (mut eq, mut cond) = (false, false);
    for (k, sc) in spec.constraints.iter().enumerate() {
        if let Body::Implication { .. } = sc.body {
            if sc.soft {
                bad.push(Unsupported {
                    constraint: k,
                    what: "a soft implication (PDDL3 preferences cannot name actions)",
                });
                continue;
            }
            for gc in g.constraints.iter().filter(|c| c.index == k) {
                for part in &gc.parts {
                    let ConstraintPart::Implication(matches) = part else {
                        continue;
                    };
                    for (ai, c) in matches {
                        let ga = &g.actions[*ai];
                        let schema = ga.schema.0 as usize;
                        let a = &domain.actions[schema];
                        let binding = Formula::And(
                            a.params
                                .iter()
                                .zip(&ga.args)
                                .map(|(p, &o)| Formula::Eq(Term::Var(p.name.clone()), Term::Obj(o)))
                                .collect(),
                        );
                        eq |= !a.params.is_empty();
                        match c {
                            None => pre[schema].push(Formula::Not(Box::new(binding))),
                            Some((Reading::State, phi)) => pre[schema].push(Formula::Imply(
                                Box::new(binding),
                                Box::new(crate::back::ground_formula(phi, g, 0)),
                            )),
                            Some((Reading::Latched, phi)) => {
                                let name = format!("castl-did-{did}");
                                did += 1;
                                domain.predicates.push(Predicate {
                                    name,
                                    params: Vec::new(),
                                });
                                domain.spans.predicates.push(crate::diag::Span::new(
                                    crate::diag::FileId(0),
                                    0,
                                    0,
                                ));
                                let atom = Atom {
                                    pred: crate::ir::PredId((domain.predicates.len() - 1) as u32),
                                    args: Vec::new(),
                                };
                                eff[schema].push(Effect::When(
                                    binding,
                                    Box::new(Effect::Add(atom.clone())),
                                ));
                                cond = true;
                                out.push(Constraint::SometimeBefore(
                                    Formula::Atom(atom),
                                    crate::back::ground_formula(phi, g, 0),
                                ));
                            }
                        }
                    }
                }
            }
            continue;
        }
        let expand = body_formulas(&sc.body).into_iter().any(has_attr)
            || sc.prefix.iter().any(|q| q.filter.is_some());
        let mut env = Vec::new();
        let c = lw.statement(&sc.prefix, &sc.body, expand, &mut env);
        if sc.soft {
            soft = true;
            out.push(Constraint::Preference(sc.label.clone(), Box::new(c)));
        } else {
            out.push(c);
        }
    }
    if !bad.is_empty() {
        return Err(bad);
    }
    for (i, a) in domain.actions.iter_mut().enumerate() {
        if !pre[i].is_empty() {
            let mut parts = vec![a.precondition.clone()];
            parts.append(&mut pre[i]);
            a.precondition = Formula::And(parts);
        }
        if !eff[i].is_empty() {
            let mut parts = vec![a.effect.clone()];
            parts.append(&mut eff[i]);
            a.effect = Effect::And(parts);
        }
    }
    // The added preconditions name the problem's objects, which a domain can only name as
    // constants: the objects move to the domain's constants, in order, so every object keeps
    // its id (constants come first, then objects).
    if eq || cond {
        for o in problem.objects.drain(..) {
            domain.constants.push(o);
            domain
                .spans
                .constants
                .push(crate::diag::Span::new(crate::diag::FileId(0), 0, 0));
        }
        problem.spans.objects.clear();
    }
    let reqs = &mut domain.requirements;
    if !out.is_empty() {
        Requirement::Constraints.declare_in(reqs);
    }
    if soft {
        Requirement::Preferences.declare_in(reqs);
    }
    if eq {
        Requirement::Equality.declare_in(reqs);
        Requirement::NegativePreconditions.declare_in(reqs);
        Requirement::DisjunctivePreconditions.declare_in(reqs);
    }
    if cond {
        Requirement::ConditionalEffects.declare_in(reqs);
    }
    // What the constraints' formulas use needs its flag too (castl's own check says so).
    let mut used = Vec::new();
    for c in &out {
        constraint_features(c, &mut used);
    }
    for r in used {
        r.declare_in(reqs);
    }
    if !out.is_empty() {
        problem.constraints = Some(Constraint::And(out));
    }
    Ok(Pddl3 { domain, problem })
}

/// The requirement flags a constraint's formulas need.
fn constraint_features(c: &Constraint, out: &mut Vec<Requirement>) {
    match c {
        Constraint::And(xs) => xs.iter().for_each(|x| constraint_features(x, out)),
        Constraint::Forall(_, x) => {
            out.push(Requirement::UniversalPreconditions);
            constraint_features(x, out);
        }
        Constraint::Preference(_, x) => constraint_features(x, out),
        Constraint::AtEnd(f)
        | Constraint::Always(f)
        | Constraint::Sometime(f)
        | Constraint::Within(_, f)
        | Constraint::AtMostOnce(f)
        | Constraint::HoldDuring(_, _, f)
        | Constraint::HoldAfter(_, f) => f.requirements(out),
        Constraint::SometimeAfter(a, b)
        | Constraint::SometimeBefore(a, b)
        | Constraint::AlwaysWithin(_, a, b) => {
            a.requirements(out);
            b.requirements(out);
        }
    }
}
