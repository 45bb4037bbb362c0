//! Action formulas, effects and costs instantiated under a binding: quantifiers expanded,
//! equality and static atoms decided, into [`Prop`]s over fluent ids.

use super::{FluentId, GroundEffect, Grounder, Prop};
use crate::ir::{Atom, Effect, Formula, NumExpr, ObjId, Param, Term};

impl Grounder<'_> {
    /// The fluent of an atom, filled into the scratch atom (no allocation); `Err` with the
    /// truth value of a static atom.
    pub(super) fn lookup(&self, a: &Atom, env: &[(&str, ObjId)]) -> Result<Option<FluentId>, bool> {
        let mut g = self.scratch.borrow_mut();
        g.pred = a.pred;
        g.args.clear();
        g.args.extend(a.args.iter().map(|t| self.obj(t, env)));
        if self.static_pred[g.pred.0 as usize] {
            return Err(self.init.contains(&g));
        }
        Ok(self.index.get(&g))
    }

    pub(super) fn atom(&self, a: &Atom, env: &[(&str, ObjId)]) -> Prop {
        match self.lookup(a, env) {
            Err(b) => {
                if b {
                    Prop::True
                } else {
                    Prop::False
                }
            }
            Ok(Some(f)) => Prop::Lit(f, true),
            Ok(None) => Prop::False, // unreachable: never true
        }
    }

    pub(super) fn formula(&mut self, f: &Formula, env: &[(&str, ObjId)]) -> Prop {
        match f {
            Formula::True | Formula::Preference(..) => Prop::True,
            Formula::Atom(a) => {
                // Each literal of the ground formula costs its bytes of the budget: a goal of
                // nested quantifiers whose body reads fluents of every variable grows as the
                // product of their types (ten `exists` over five blocks: 98 million literals,
                // gigabytes). Constants fold away and cost nothing but their bindings.
                let p = self.atom(a, env);
                if matches!(p, Prop::Lit(..)) && !self.tick(std::mem::size_of::<Prop>() as u64) {
                    return Prop::False;
                }
                p
            }
            Formula::Eq(a, b) => {
                if self.obj(a, env) == self.obj(b, env) {
                    Prop::True
                } else {
                    Prop::False
                }
            }
            Formula::Not(x) => self.formula(x, env).negate(),
            Formula::And(xs) => Prop::and(xs.iter().map(|x| self.formula(x, env)).collect()),
            Formula::Or(xs) => Prop::or(xs.iter().map(|x| self.formula(x, env)).collect()),
            Formula::Imply(a, b) => {
                let (a, b) = (self.formula(a, env), self.formula(b, env));
                Prop::implies(a, b)
            }
            Formula::Forall(ps, x) => self.quantified(ps, x, env, true),
            Formula::Exists(ps, x) => self.quantified(ps, x, env, false),
        }
    }

    /// `forall` (`all`) or `exists` over `ps`, expanded over the parameters `x` reads. A
    /// parameter it does not read changes nothing but for an empty type (then the whole is
    /// vacuously true or false): expanding it anyway made nested quantifiers around a body
    /// that reads none of them cost the product of their types (twelve `exists` over five
    /// blocks: 244 million copies of one atom, gigabytes before the budget stopped them).
    fn quantified(&mut self, ps: &[Param], x: &Formula, env: &[(&str, ObjId)], all: bool) -> Prop {
        let join = |parts: Vec<Prop>| {
            if all {
                Prop::and(parts)
            } else {
                Prop::or(parts)
            }
        };
        let Some(ps) = self.read_params(ps, |n| reads(x, n)) else {
            return join(Vec::new());
        };
        let bs = self.bindings(&ps, env);
        join(bs.iter().map(|b| self.formula(x, b)).collect())
    }

    /// The parameters of `ps` that `read` says are read, for a quantifier (or a constraint's
    /// prefix) to bind: one not read changes nothing, so it is left out, unless its type has
    /// no object, which makes the whole vacuous (`None`). All of `ps`, borrowed, when every
    /// one is read.
    pub(super) fn read_params<'p>(
        &mut self,
        ps: &'p [Param],
        read: impl Fn(&str) -> bool,
    ) -> Option<std::borrow::Cow<'p, [Param]>> {
        if ps.iter().all(|p| read(&p.name)) {
            return Some(std::borrow::Cow::Borrowed(ps));
        }
        let mut kept = Vec::with_capacity(ps.len());
        for p in ps {
            if read(&p.name) {
                kept.push(p.clone());
            } else if self.objects(&p.ty).is_empty() {
                return None;
            }
        }
        Some(std::borrow::Cow::Owned(kept))
    }

    pub(super) fn effects(
        &mut self,
        e: &Effect,
        env: &[(&str, ObjId)],
        cond: Prop,
        out: &mut Vec<GroundEffect>,
        cost: &mut f64,
    ) {
        match e {
            Effect::Add(a) | Effect::Del(a) => {
                if let Ok(Some(f)) = self.lookup(a, env) {
                    out.push(GroundEffect {
                        cond,
                        fluent: f,
                        add: matches!(e, Effect::Add(_)),
                    });
                }
            }
            Effect::And(es) => es
                .iter()
                .for_each(|x| self.effects(x, env, cond.clone(), out, cost)),
            Effect::Forall(ps, x) => {
                // A variable the body never reads changes none of its effects, only how often
                // they apply: bound, twelve of them over five blocks made 244 million copies
                // of each. They are left out, and a cost in the body counts once per binding
                // of them, as every copy would have paid it. Over an empty type, nothing.
                let Some(kept) = self.read_params(ps, |n| effect_reads(x, n)) else {
                    return;
                };
                let copies: f64 = ps
                    .iter()
                    .filter(|p| !kept.iter().any(|k| k.name == p.name))
                    .map(|p| self.objects(&p.ty).len() as f64)
                    .product();
                let mut each = 0.0;
                for b in self.bindings(&kept, env) {
                    self.effects(x, &b, cond.clone(), out, &mut each);
                }
                *cost += each * copies;
            }
            Effect::When(c, x) => {
                let g = Prop::and(vec![cond, self.formula(c, env)]);
                if g != Prop::False {
                    self.effects(x, env, g, out, cost);
                }
            }
            Effect::IncreaseCost(x) => *cost += self.num(x, env),
        }
    }

    pub(super) fn num(&self, e: &NumExpr, env: &[(&str, ObjId)]) -> f64 {
        match e {
            NumExpr::Number(x) => *x,
            NumExpr::Fluent(f, args) => {
                let objs: Vec<ObjId> = args.iter().map(|t| self.obj(t, env)).collect();
                self.task
                    .problem
                    .numeric_init
                    .iter()
                    .find(|n| n.func == *f && n.args == objs)
                    .map_or(0.0, |n| n.value)
            }
            NumExpr::Add(xs) => xs.iter().map(|x| self.num(x, env)).sum(),
            NumExpr::Mul(xs) => xs.iter().map(|x| self.num(x, env)).product(),
            NumExpr::Sub(a, b) => self.num(a, env) - self.num(b, env),
            NumExpr::Div(a, b) => self.num(a, env) / self.num(b, env),
            NumExpr::Neg(a) => -self.num(a, env),
            NumExpr::IsViolated(_) | NumExpr::TotalTime => 0.0,
        }
    }
}

/// Whether effect `e` reads the variable `name` where it is free: in an atom it adds or
/// deletes, a condition, or a cost.
pub(super) fn effect_reads(e: &Effect, name: &str) -> bool {
    let term = |t: &Term| matches!(t, Term::Var(v) if v == name);
    match e {
        Effect::Add(a) | Effect::Del(a) => a.args.iter().any(term),
        Effect::And(es) => es.iter().any(|x| effect_reads(x, name)),
        Effect::Forall(ps, x) => !ps.iter().any(|p| p.name == name) && effect_reads(x, name),
        Effect::When(c, x) => reads(c, name) || effect_reads(x, name),
        Effect::IncreaseCost(n) => num_reads(n, name),
    }
}

/// Whether numeric expression `n` reads the variable `name`.
fn num_reads(n: &NumExpr, name: &str) -> bool {
    match n {
        NumExpr::Fluent(_, args) => args.iter().any(|t| matches!(t, Term::Var(v) if v == name)),
        NumExpr::Add(xs) | NumExpr::Mul(xs) => xs.iter().any(|x| num_reads(x, name)),
        NumExpr::Sub(a, b) | NumExpr::Div(a, b) => num_reads(a, name) || num_reads(b, name),
        NumExpr::Neg(a) => num_reads(a, name),
        NumExpr::Number(_) | NumExpr::IsViolated(_) | NumExpr::TotalTime => false,
    }
}

/// Whether `f` reads the variable `name` where it is free (a quantifier of its own that binds
/// `name` again hides it).
fn reads(f: &Formula, name: &str) -> bool {
    let term = |t: &Term| matches!(t, Term::Var(v) if v == name);
    match f {
        Formula::True => false,
        Formula::Atom(a) => a.args.iter().any(term),
        Formula::Eq(a, b) => term(a) || term(b),
        Formula::Not(x) | Formula::Preference(_, x) => reads(x, name),
        Formula::And(xs) | Formula::Or(xs) => xs.iter().any(|x| reads(x, name)),
        Formula::Imply(a, b) => reads(a, name) || reads(b, name),
        Formula::Forall(ps, x) | Formula::Exists(ps, x) => {
            !ps.iter().any(|p| p.name == name) && reads(x, name)
        }
    }
}
