//! Compile-time evaluation of spec formulas: attribute tests, equality, static predicates and
//! (for the unsolvability check) the initial state. Kleene three-valued: what depends on a
//! fluent is [`Tri::Unknown`] in static mode.

use super::{ConstraintReport, QuantReport};
use crate::ir::scene::{AttrValue, Scene};
use crate::ir::spec::{AttrTest, Body, CmpOp, Operand, Quant, SFormula, SpecConstraint};
use crate::ir::{Effect, FormulaDisplay, GroundAtom, ObjId, Param, PredId, Task, Term};
use std::collections::HashSet;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tri {
    True,
    False,
    Unknown,
}

impl Tri {
    fn from(b: bool) -> Tri {
        if b { Tri::True } else { Tri::False }
    }
    fn not(self) -> Tri {
        match self {
            Tri::True => Tri::False,
            Tri::False => Tri::True,
            Tri::Unknown => Tri::Unknown,
        }
    }
}

/// Variable bindings, innermost last.
pub type Binding = Vec<(String, ObjId)>;

/// What evaluation needs of a task, computed once.
#[derive(Debug)]
pub struct StaticEval<'a> {
    pub task: &'a Task,
    pub scene: &'a Scene,
    init: HashSet<GroundAtom>,
    /// Per predicate: does an action (or a derived rule) change it?
    fluent: Vec<bool>,
    /// In init mode, fluent atoms are read from the initial state instead of being unknown.
    init_mode: bool,
    /// Evaluation steps left before answers become [`Tri::Unknown`]: the compile-time checks
    /// are best effort, and nested quantifiers over large problems must not make them slow.
    budget: std::cell::Cell<usize>,
}

/// Evaluation steps one statement's compile-time checks may take.
pub const BUDGET: usize = 200_000;

impl<'a> StaticEval<'a> {
    pub fn new(task: &'a Task, scene: &'a Scene) -> Self {
        let mut fluent = vec![false; task.domain.predicates.len()];
        fn mark(e: &Effect, fluent: &mut [bool]) {
            match e {
                Effect::Add(a) | Effect::Del(a) => fluent[a.pred.0 as usize] = true,
                Effect::And(es) => es.iter().for_each(|x| mark(x, fluent)),
                Effect::Forall(_, x) | Effect::When(_, x) => mark(x, fluent),
                Effect::IncreaseCost(_) => {}
            }
        }
        for a in &task.domain.actions {
            mark(&a.effect, &mut fluent);
        }
        for d in &task.domain.derived {
            fluent[d.pred.0 as usize] = true;
        }
        let init = task.problem.init.iter().cloned().collect();
        StaticEval {
            task,
            scene,
            init,
            fluent,
            init_mode: false,
            budget: std::cell::Cell::new(BUDGET),
        }
    }

    pub fn is_fluent(&self, p: PredId) -> bool {
        self.fluent[p.0 as usize]
    }

    /// An action's precondition with only the static facts known (fluents unknown, Kleene
    /// logic): `False` means no state of any plan lets the action be taken with these
    /// arguments. Quantifiers are left unknown.
    pub fn precondition(&self, f: &crate::ir::Formula, env: &Binding) -> Tri {
        use crate::ir::Formula as F;
        let not = |t: Tri| match t {
            Tri::True => Tri::False,
            Tri::False => Tri::True,
            Tri::Unknown => Tri::Unknown,
        };
        match f {
            F::True | F::Preference(..) => Tri::True,
            F::Atom(a) => {
                if self.is_fluent(a.pred) {
                    return Tri::Unknown;
                }
                let args: Option<Vec<ObjId>> = a.args.iter().map(|t| self.obj(t, env)).collect();
                match args {
                    Some(args) => {
                        if self.init.contains(&GroundAtom { pred: a.pred, args }) {
                            Tri::True
                        } else {
                            Tri::False
                        }
                    }
                    None => Tri::Unknown,
                }
            }
            F::Eq(x, y) => match (self.obj(x, env), self.obj(y, env)) {
                (Some(a), Some(b)) if a == b => Tri::True,
                (Some(_), Some(_)) => Tri::False,
                _ => Tri::Unknown,
            },
            F::Not(x) => not(self.precondition(x, env)),
            F::And(xs) => {
                let mut out = Tri::True;
                for x in xs {
                    match self.precondition(x, env) {
                        Tri::False => return Tri::False,
                        Tri::Unknown => out = Tri::Unknown,
                        Tri::True => {}
                    }
                }
                out
            }
            F::Or(xs) => {
                let mut out = Tri::False;
                for x in xs {
                    match self.precondition(x, env) {
                        Tri::True => return Tri::True,
                        Tri::Unknown => out = Tri::Unknown,
                        Tri::False => {}
                    }
                }
                out
            }
            F::Imply(a, b) => match (self.precondition(a, env), self.precondition(b, env)) {
                (Tri::False, _) | (_, Tri::True) => Tri::True,
                (Tri::True, Tri::False) => Tri::False,
                _ => Tri::Unknown,
            },
            F::Forall(..) | F::Exists(..) => Tri::Unknown,
        }
    }

    fn obj(&self, t: &Term, env: &Binding) -> Option<ObjId> {
        match t {
            Term::Obj(o) => Some(*o),
            Term::Var(v) => env.iter().rev().find(|(n, _)| n == v).map(|(_, o)| *o),
        }
    }

    fn operand(&self, o: &Operand, env: &Binding) -> Option<AttrValue> {
        match o {
            Operand::Value(v) => Some(v.clone()),
            Operand::Attr { attr, of } => self
                .obj(of, env)
                .and_then(|x| self.scene.get(x, attr))
                .cloned(),
        }
    }

    fn attr(&self, t: &AttrTest, env: &Binding) -> bool {
        match t {
            AttrTest::Flag { attr, of } => {
                self.obj(of, env).and_then(|o| self.scene.get(o, attr))
                    == Some(&AttrValue::Bool(true))
            }
            AttrTest::Has { attr, of, value } => {
                match self.obj(of, env).and_then(|o| self.scene.get(o, attr)) {
                    Some(AttrValue::List(xs)) => xs.contains(value),
                    Some(x) => x == value,
                    None => false,
                }
            }
            AttrTest::Compare { left, op, right } => {
                let (Some(a), Some(b)) = (self.operand(left, env), self.operand(right, env)) else {
                    // An object without the attribute: only `!=` holds.
                    return *op == CmpOp::Ne;
                };
                crate::ir::scene::compare(&a, *op, &b)
            }
        }
    }

    /// The bindings of a quantifier's variables that pass its filter (filters are static).
    pub fn bindings(&self, q: &Quant, env: &Binding) -> Vec<Binding> {
        self.enumerate(q, env, usize::MAX).unwrap_or_default()
    }

    /// Like [`StaticEval::bindings`], within the evaluation budget: `None` when it would run out.
    pub fn bindings_capped(&self, q: &Quant, env: &Binding) -> Option<Vec<Binding>> {
        let r = self.enumerate(q, env, self.budget.get());
        match &r {
            Some(v) => self.budget.set(self.budget.get().saturating_sub(v.len())),
            None => self.budget.set(0),
        }
        r
    }

    /// How many bindings a quantifier has, `None` past the budget. Without a filter it is the
    /// product of the types' sizes.
    pub fn count_capped(&self, q: &Quant, env: &Binding) -> Option<usize> {
        if q.filter.is_none() {
            return Some(
                q.params
                    .iter()
                    .map(|p| self.task.objects_of(&p.ty).count())
                    .product(),
            );
        }
        self.bindings_capped(q, env).map(|v| v.len())
    }

    fn enumerate(&self, q: &Quant, env: &Binding, cap: usize) -> Option<Vec<Binding>> {
        let domains: Vec<Vec<ObjId>> = q
            .params
            .iter()
            .map(|p| self.task.objects_of(&p.ty).collect())
            .collect();
        let total = domains
            .iter()
            .try_fold(1usize, |acc, d| acc.checked_mul(d.len()))?;
        if total > cap {
            return None;
        }
        let mut out = Vec::with_capacity(total);
        let mut idx = vec![0usize; domains.len()];
        if domains.iter().any(Vec::is_empty) {
            return Some(out);
        }
        loop {
            let mut b = env.clone();
            for (p, (d, &i)) in q.params.iter().zip(domains.iter().zip(&idx)) {
                b.push((p.name.clone(), d[i]));
            }
            let keep = match &q.filter {
                Some(f) => self.eval(f, &b) == Tri::True,
                None => true,
            };
            if keep {
                out.push(b);
            }
            // next index, odometer style
            let mut k = idx.len();
            loop {
                if k == 0 {
                    return Some(out);
                }
                k -= 1;
                idx[k] += 1;
                if idx[k] < domains[k].len() {
                    break;
                }
                idx[k] = 0;
            }
        }
    }

    /// Gives the full budget back (before each statement's checks).
    pub fn reset_budget(&self) {
        self.budget.set(BUDGET);
    }

    pub fn eval(&self, f: &SFormula, env: &Binding) -> Tri {
        let left = self.budget.get();
        if left == 0 {
            return Tri::Unknown;
        }
        self.budget.set(left - 1);
        match f {
            SFormula::True => Tri::True,
            SFormula::False => Tri::False,
            SFormula::Atom(a) => {
                if self.is_fluent(a.pred) && !self.init_mode {
                    return Tri::Unknown;
                }
                if self.task.domain.derived.iter().any(|d| d.pred == a.pred) {
                    return Tri::Unknown;
                }
                let args: Option<Vec<ObjId>> = a.args.iter().map(|t| self.obj(t, env)).collect();
                match args {
                    Some(args) => Tri::from(self.init.contains(&GroundAtom { pred: a.pred, args })),
                    None => Tri::Unknown,
                }
            }
            SFormula::Eq(a, b) => match (self.obj(a, env), self.obj(b, env)) {
                (Some(x), Some(y)) => Tri::from(x == y),
                _ => Tri::Unknown,
            },
            SFormula::Attr(t) => Tri::from(self.attr(t, env)),
            SFormula::Not(x) => self.eval(x, env).not(),
            SFormula::And(xs) => {
                let mut r = Tri::True;
                for x in xs {
                    match self.eval(x, env) {
                        Tri::False => return Tri::False,
                        Tri::Unknown => r = Tri::Unknown,
                        Tri::True => {}
                    }
                }
                r
            }
            SFormula::Or(xs) => {
                let mut r = Tri::False;
                for x in xs {
                    match self.eval(x, env) {
                        Tri::True => return Tri::True,
                        Tri::Unknown => r = Tri::Unknown,
                        Tri::False => {}
                    }
                }
                r
            }
            SFormula::Imply(a, b) => match (self.eval(a, env), self.eval(b, env)) {
                (Tri::False, _) | (_, Tri::True) => Tri::True,
                (Tri::True, Tri::False) => Tri::False,
                _ => Tri::Unknown,
            },
            SFormula::Forall(q, body) => {
                let mut r = Tri::True;
                let Some(bs) = self.bindings_capped(q, env) else {
                    return Tri::Unknown;
                };
                for b in bs {
                    match self.eval(body, &b) {
                        Tri::False => return Tri::False,
                        Tri::Unknown => r = Tri::Unknown,
                        Tri::True => {}
                    }
                }
                r
            }
            SFormula::Exists(q, body) => {
                let mut r = Tri::False;
                let Some(bs) = self.bindings_capped(q, env) else {
                    return Tri::Unknown;
                };
                for b in bs {
                    match self.eval(body, &b) {
                        Tri::True => return Tri::True,
                        Tri::Unknown => r = Tri::Unknown,
                        Tri::False => {}
                    }
                }
                r
            }
        }
    }

    /// Whether a quantifier-free formula is true in every state, false in every state, or
    /// neither, by its truth table over the ground fluent atoms it names (static atoms and
    /// attributes as they are): `Tri::True`, `Tri::False`, or `Unknown` (also when it names
    /// more than 10 fluent atoms, or has a quantifier). Every assignment is tried, reachable
    /// or not, so an answer is never a false finding.
    pub fn truth_table(&self, f: &SFormula, env: &Binding) -> Tri {
        fn atoms(
            c: &StaticEval<'_>,
            f: &SFormula,
            env: &Binding,
            out: &mut Vec<GroundAtom>,
        ) -> bool {
            match f {
                SFormula::True | SFormula::False | SFormula::Eq(..) | SFormula::Attr(_) => true,
                SFormula::Atom(a) => {
                    if !c.is_fluent(a.pred) {
                        return true;
                    }
                    let Some(args) = a.args.iter().map(|t| c.obj(t, env)).collect() else {
                        return false;
                    };
                    let g = GroundAtom { pred: a.pred, args };
                    if !out.contains(&g) {
                        out.push(g);
                    }
                    true
                }
                SFormula::Not(x) => atoms(c, x, env, out),
                SFormula::And(xs) | SFormula::Or(xs) => xs.iter().all(|x| atoms(c, x, env, out)),
                SFormula::Imply(a, b) => atoms(c, a, env, out) && atoms(c, b, env, out),
                SFormula::Forall(..) | SFormula::Exists(..) => false,
            }
        }
        let mut fl = Vec::new();
        if !atoms(self, f, env, &mut fl) || fl.len() > 10 || fl.is_empty() {
            return Tri::Unknown;
        }
        let statics: HashSet<GroundAtom> = self
            .init
            .iter()
            .filter(|a| !self.is_fluent(a.pred))
            .cloned()
            .collect();
        let (mut any_true, mut any_false) = (false, false);
        for bits in 0u32..(1 << fl.len()) {
            let mut state = statics.clone();
            for (i, a) in fl.iter().enumerate() {
                if bits >> i & 1 == 1 {
                    state.insert(a.clone());
                }
            }
            let ctx = StaticEval {
                task: self.task,
                scene: self.scene,
                init: state,
                fluent: self.fluent.clone(),
                init_mode: true,
                budget: std::cell::Cell::new(BUDGET),
            };
            match ctx.eval(f, env) {
                Tri::True => any_true = true,
                Tri::False => any_false = true,
                Tri::Unknown => return Tri::Unknown,
            }
            if any_true && any_false {
                return Tri::Unknown;
            }
        }
        match (any_true, any_false) {
            (true, false) => Tri::True,
            (false, true) => Tri::False,
            _ => Tri::Unknown,
        }
    }

    /// The same context, reading fluents from the initial state.
    pub fn in_init(&self) -> StaticEval<'a> {
        StaticEval {
            task: self.task,
            scene: self.scene,
            init: self.init.clone(),
            fluent: self.fluent.clone(),
            init_mode: true,
            budget: std::cell::Cell::new(BUDGET),
        }
    }
}

/// Evaluates a formula at compile time: attributes, equality, static predicates.
pub fn eval_static(task: &Task, scene: &Scene, f: &SFormula, env: &Binding) -> Tri {
    StaticEval::new(task, scene).eval(f, env)
}

/// Evaluates a formula in the initial state.
pub fn eval_init(task: &Task, scene: &Scene, f: &SFormula, env: &Binding) -> Tri {
    StaticEval::new(task, scene).in_init().eval(f, env)
}

/// How many bindings a quantifier has under `env`.
pub fn count_bindings(task: &Task, scene: &Scene, q: &Quant, env: &Binding) -> usize {
    StaticEval::new(task, scene).bindings(q, env).len()
}

/// The bindings of a statement's prefix, within the budget.
pub fn prefix_bindings_capped(ctx: &StaticEval<'_>, prefix: &[Quant]) -> Option<Vec<Binding>> {
    let mut out = vec![Binding::new()];
    for q in prefix {
        let mut next = Vec::new();
        for b in &out {
            next.extend(ctx.bindings_capped(q, b)?);
        }
        out = next;
    }
    Some(out)
}

/// The ground actions an implication's pattern and filter match, under `env`.
pub fn ground_actions(
    ctx: &StaticEval<'_>,
    params: &[Param],
    filter: Option<&SFormula>,
    env: &Binding,
) -> Vec<Binding> {
    let q = Quant {
        params: params.to_vec(),
        filter: filter.map(|f| Box::new(f.clone())),
    };
    ctx.bindings(&q, env)
}

/// The bindings around a part of a statement: listed while there are at most [`BUDGET`],
/// else only counted (an upper bound where a filter would have dropped some: `exact` false).
/// Listing them all made a spec of twelve nested `exists` over five blocks take every byte of
/// the machine before a single one was ground.
enum Outer {
    Listed(Vec<Binding>),
    Counted { n: usize, exact: bool },
}

impl Outer {
    fn count(&self) -> (usize, bool) {
        match self {
            Outer::Listed(v) => (v.len(), true),
            Outer::Counted { n, exact } => (*n, *exact),
        }
    }

    /// Within `q`: its bindings under each outer one.
    fn within(&self, ctx: &StaticEval<'_>, q: &Quant) -> Outer {
        let size = combinations(ctx, &q.params);
        let (n, exact) = self.count();
        match self {
            Outer::Listed(envs) if n.saturating_mul(size) <= BUDGET => {
                Outer::Listed(envs.iter().flat_map(|e| ctx.bindings(q, e)).collect())
            }
            _ => Outer::Counted {
                n: n.saturating_mul(size),
                exact: exact && q.filter.is_none(),
            },
        }
    }

    /// One binding of the variables around (the first objects), for what does not depend on
    /// which: `None` when there is none.
    fn any(&self, ctx: &StaticEval<'_>, prefix: &[Quant]) -> Option<Binding> {
        match self {
            Outer::Listed(v) => v.first().cloned(),
            Outer::Counted { .. } => prefix
                .iter()
                .flat_map(|q| &q.params)
                .map(|p| Some((p.name.clone(), ctx.task.objects_of(&p.ty).next()?)))
                .collect(),
        }
    }
}

/// How many bindings `params` have before any filter: the product of their types' sizes.
fn combinations(ctx: &StaticEval<'_>, params: &[Param]) -> usize {
    params
        .iter()
        .map(|p| ctx.task.objects_of(&p.ty).count())
        .fold(1, usize::saturating_mul)
}

fn quantifiers(ctx: &StaticEval<'_>, f: &SFormula, outer: &Outer, out: &mut Vec<QuantReport>) {
    match f {
        SFormula::Not(x) => quantifiers(ctx, x, outer, out),
        SFormula::And(xs) | SFormula::Or(xs) => {
            xs.iter().for_each(|x| quantifiers(ctx, x, outer, out))
        }
        SFormula::Imply(a, b) => {
            quantifiers(ctx, a, outer, out);
            quantifiers(ctx, b, outer, out);
        }
        SFormula::Forall(q, body) | SFormula::Exists(q, body) => {
            let inner = outer.within(ctx, q);
            let fd = FormulaDisplay::for_task(ctx.task);
            let (bindings, exact) = inner.count();
            out.push(QuantReport {
                vars: fd.params(&q.params),
                bindings,
                exact,
            });
            quantifiers(ctx, body, &inner, out);
        }
        _ => {}
    }
}

pub(super) fn report_one(task: &Task, scene: &Scene, c: &SpecConstraint) -> ConstraintReport {
    let ctx = StaticEval::new(task, scene);
    let envs = c
        .prefix
        .iter()
        .fold(Outer::Listed(vec![Binding::new()]), |o, q| {
            o.within(&ctx, q)
        });
    let envs = match &c.body {
        Body::Implication { params, filter, .. } => {
            let most = combinations(&ctx, params);
            let (n, exact) = envs.count();
            match &envs {
                Outer::Listed(v) if n.saturating_mul(most) <= BUDGET => Outer::Listed(
                    v.iter()
                        .flat_map(|e| ground_actions(&ctx, params, filter.as_ref(), e))
                        .collect(),
                ),
                _ => {
                    // The pattern's actions under one binding: as many under every other,
                    // before the filter.
                    let per = envs
                        .any(&ctx, &c.prefix)
                        .map_or(0, |e| ground_actions(&ctx, params, None, &e).len());
                    Outer::Counted {
                        n: n.saturating_mul(per),
                        exact: exact && filter.is_none(),
                    }
                }
            }
        }
        _ => envs,
    };
    let (groundings, groundings_exact) = envs.count();
    let reading = match &c.body {
        Body::Implication { condition, .. } => {
            Some(condition.as_ref().map_or("never", |(r, _)| r.name()))
        }
        _ => None,
    };
    let mut qs = Vec::new();
    match &c.body {
        Body::Implication {
            condition: Some((_, f)),
            ..
        } => quantifiers(&ctx, f, &envs, &mut qs),
        Body::Implication { .. } => {}
        b => b
            .formulas()
            .into_iter()
            .for_each(|f| quantifiers(&ctx, f, &envs, &mut qs)),
    }
    ConstraintReport {
        label: c.label.clone(),
        class: c.body.class(),
        source: c.source,
        soft: c.soft,
        reading,
        groundings,
        groundings_exact,
        quantifiers: qs,
    }
}
