//! Spec constraints ground: quantifier prefixes and filters expanded, attribute tests
//! decided from the scene, action patterns matched against the ground actions.

use super::{ConstraintPart, GroundAction, Grounder, Prop};
use crate::ir::scene::AttrValue;
use crate::ir::spec::{AttrTest, Body, CmpOp, Operand, Quant, SFormula, SpecConstraint};
use crate::ir::{ObjId, Term};

impl<'a> Grounder<'a> {
    pub(super) fn attr_value(&self, o: &Operand, env: &[(&str, ObjId)]) -> Option<AttrValue> {
        match o {
            Operand::Value(v) => Some(v.clone()),
            Operand::Attr { attr, of } => self.scene.get(self.obj(of, env), attr).cloned(),
        }
    }

    pub(super) fn attr(&self, t: &AttrTest, env: &[(&str, ObjId)]) -> bool {
        match t {
            AttrTest::Flag { attr, of } => {
                self.scene.get(self.obj(of, env), attr) == Some(&AttrValue::Bool(true))
            }
            AttrTest::Has { attr, of, value } => match self.scene.get(self.obj(of, env), attr) {
                Some(AttrValue::List(xs)) => xs.contains(value),
                Some(x) => x == value,
                None => false,
            },
            AttrTest::Compare { left, op, right } => {
                match (self.attr_value(left, env), self.attr_value(right, env)) {
                    (Some(a), Some(b)) => crate::ir::scene::compare(&a, *op, &b),
                    _ => *op == CmpOp::Ne,
                }
            }
        }
    }

    pub(super) fn quant<'s>(
        &mut self,
        q: &'s Quant,
        env: &[(&'s str, ObjId)],
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        let all = self.bindings(&q.params, env);
        match &q.filter {
            Some(f) => all
                .into_iter()
                .filter(|b| self.sformula(f, b) == Prop::True)
                .collect(),
            None => all,
        }
    }

    /// A hard constraint's prefix without the variables nothing after them reads (its body,
    /// its action pattern, a filter): each binding of those gives the same constraint again,
    /// so one stands for all, unless their type has no object (`None`: no instance at all).
    /// Twelve such variables over five blocks made 244 million copies. A soft constraint
    /// keeps them: a preference is violated once per binding.
    pub(super) fn read_prefix(&mut self, sc: &SpecConstraint) -> Option<Vec<Quant>> {
        if sc.soft {
            return Some(sc.prefix.clone());
        }
        let formulas = sc.body.formulas();
        let body_reads = |n: &str| {
            formulas.iter().any(|f| sreads(f, n))
                || matches!(&sc.body, Body::Implication { args, .. }
                    if args.iter().any(|t| matches!(t, Term::Var(v) if v == n)))
        };
        let mut out = Vec::with_capacity(sc.prefix.len());
        for (i, q) in sc.prefix.iter().enumerate() {
            let filters = || sc.prefix[i..].iter().filter_map(|l| l.filter.as_deref());
            let params = self.read_params(&q.params, |n| {
                body_reads(n) || filters().any(|f| sreads(f, n))
            })?;
            out.push(Quant {
                params: params.into_owned(),
                filter: q.filter.clone(),
            });
        }
        Some(out)
    }

    /// The bindings of a constraint's prefix; for a hard one, none and grounding stopped past
    /// [`super::MAX_INSTANCES`] (told before they are made where no filter could drop some).
    pub(super) fn prefix<'s>(
        &mut self,
        prefix: &'s [Quant],
        hard: bool,
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        let cap = if hard {
            super::MAX_INSTANCES
        } else {
            usize::MAX
        };
        let mut out = vec![Vec::new()];
        for q in prefix {
            let size = q
                .params
                .iter()
                .map(|p| self.objects(&p.ty).len())
                .fold(1usize, usize::saturating_mul);
            if q.filter.is_none() && out.len().saturating_mul(size) > cap {
                self.stop(super::Stop::Instances);
                return Vec::new();
            }
            out = out.iter().flat_map(|e| self.quant(q, e)).collect();
            if out.len() > cap {
                self.stop(super::Stop::Instances);
                return Vec::new();
            }
        }
        out
    }

    pub(super) fn sformula(&mut self, f: &SFormula, env: &[(&str, ObjId)]) -> Prop {
        match f {
            SFormula::True => Prop::True,
            SFormula::False => Prop::False,
            SFormula::Atom(a) => self.atom(a, env),
            SFormula::Eq(a, b) => {
                if self.obj(a, env) == self.obj(b, env) {
                    Prop::True
                } else {
                    Prop::False
                }
            }
            SFormula::Attr(t) => {
                if self.attr(t, env) {
                    Prop::True
                } else {
                    Prop::False
                }
            }
            SFormula::Not(x) => self.sformula(x, env).negate(),
            SFormula::And(xs) => Prop::and(xs.iter().map(|x| self.sformula(x, env)).collect()),
            SFormula::Or(xs) => Prop::or(xs.iter().map(|x| self.sformula(x, env)).collect()),
            SFormula::Imply(a, b) => {
                let (a, b) = (self.sformula(a, env), self.sformula(b, env));
                Prop::implies(a, b)
            }
            SFormula::Forall(q, x) => self.squantified(q, x, env, true),
            SFormula::Exists(q, x) => self.squantified(q, x, env, false),
        }
    }

    /// `forall` (`all`) or `exists` over the variables of `q` that its body or filter reads;
    /// one neither reads needs an object of its type, nothing more (as in PDDL formulas:
    /// `Grounder::quantified`).
    fn squantified(&mut self, q: &Quant, x: &SFormula, env: &[(&str, ObjId)], all: bool) -> Prop {
        let join = |parts: Vec<Prop>| {
            if all {
                Prop::and(parts)
            } else {
                Prop::or(parts)
            }
        };
        let read =
            |name: &str| sreads(x, name) || q.filter.as_deref().is_some_and(|f| sreads(f, name));
        let Some(params) = self.read_params(&q.params, read) else {
            return join(Vec::new());
        };
        let kept;
        let q = match params {
            std::borrow::Cow::Borrowed(_) => q,
            std::borrow::Cow::Owned(params) => {
                kept = Quant {
                    params,
                    filter: q.filter.clone(),
                };
                &kept
            }
        };
        let bs = self.quant(q, env);
        join(bs.iter().map(|b| self.sformula(x, b)).collect())
    }

    pub(super) fn kind(
        &mut self,
        b: &Body,
        env: &[(&str, ObjId)],
        actions: &[GroundAction],
    ) -> ConstraintPart {
        let n = |x: u64| usize::try_from(x).unwrap_or(usize::MAX);
        match b {
            Body::Goal(f) | Body::AtEnd(f) => ConstraintPart::AtEnd(self.sformula(f, env)),
            Body::Always(f) => ConstraintPart::Always(self.sformula(f, env)),
            Body::Never(f) => ConstraintPart::Always(self.sformula(f, env).negate()),
            Body::Sometime(f) => ConstraintPart::Sometime(self.sformula(f, env)),
            Body::AtMostOnce(f) => ConstraintPart::AtMostOnce(self.sformula(f, env)),
            Body::SometimeBefore(a, b) => {
                ConstraintPart::SometimeBefore(self.sformula(a, env), self.sformula(b, env))
            }
            Body::SometimeAfter(a, b) => {
                ConstraintPart::SometimeAfter(self.sformula(a, env), self.sformula(b, env))
            }
            Body::Within(t, f) => ConstraintPart::Within(n(*t), self.sformula(f, env)),
            Body::AlwaysWithin(t, a, b) => {
                ConstraintPart::AlwaysWithin(n(*t), self.sformula(a, env), self.sformula(b, env))
            }
            Body::HoldDuring(a, b, f) => {
                ConstraintPart::HoldDuring(n(*a), n(*b), self.sformula(f, env))
            }
            Body::HoldAfter(t, f) => ConstraintPart::HoldAfter(n(*t), self.sformula(f, env)),
            Body::Implication {
                action,
                args,
                params,
                filter,
                condition,
            } => {
                let mut out = Vec::new();
                let k = self.task.domain.action(*action).params.len();
                for (i, ga) in actions.iter().enumerate() {
                    if ga.schema != *action {
                        continue;
                    }
                    // Match the pattern against the action's parameters.
                    let mut e: Vec<(&str, ObjId)> = env.to_vec();
                    let mut ok = true;
                    for (t, &o) in args.iter().zip(&ga.args[..k]) {
                        match t {
                            Term::Obj(x) => ok &= *x == o,
                            Term::Var(v) => match e.iter().rev().find(|(n, _)| n == v) {
                                Some((_, b)) => ok &= *b == o,
                                None if params.iter().any(|p| &p.name == v) => {
                                    e.push((v.as_str(), o))
                                }
                                None => {}
                            },
                        }
                    }
                    if !ok {
                        continue;
                    }
                    if let Some(fl) = filter
                        && self.sformula(fl, &e) != Prop::True
                    {
                        continue;
                    }
                    let cond = condition.as_ref().map(|(r, f)| (*r, self.sformula(f, &e)));
                    out.push((i, cond));
                }
                ConstraintPart::Implication(out)
            }
        }
    }
}

/// Whether `f` reads the variable `name` where it is free.
fn sreads(f: &SFormula, name: &str) -> bool {
    let term = |t: &Term| matches!(t, Term::Var(v) if v == name);
    let operand = |o: &Operand| matches!(o, Operand::Attr { of, .. } if term(of));
    match f {
        SFormula::True | SFormula::False => false,
        SFormula::Atom(a) => a.args.iter().any(term),
        SFormula::Eq(a, b) => term(a) || term(b),
        SFormula::Attr(AttrTest::Flag { of, .. } | AttrTest::Has { of, .. }) => term(of),
        SFormula::Attr(AttrTest::Compare { left, right, .. }) => operand(left) || operand(right),
        SFormula::Not(x) => sreads(x, name),
        SFormula::And(xs) | SFormula::Or(xs) => xs.iter().any(|x| sreads(x, name)),
        SFormula::Imply(a, b) => sreads(a, name) || sreads(b, name),
        SFormula::Forall(q, x) | SFormula::Exists(q, x) => {
            !q.params.iter().any(|p| p.name == name)
                && (sreads(x, name) || q.filter.as_deref().is_some_and(|f| sreads(f, name)))
        }
    }
}
