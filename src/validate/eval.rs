//! The validator's own semantics: states, formula evaluation, effects, derived predicates.
//! (Written apart from `check`'s compile-time evaluator on purpose: see the module above.)

use crate::ir::scene::{AttrValue, Scene};
use crate::ir::spec::{AttrTest, Body, CmpOp, Operand, Quant, SFormula, SpecConstraint};
use crate::ir::{
    Atom, Effect, Formula, FormulaDisplay, GroundAtom, NumExpr, ObjId, Param, PredId, Task, Term,
    TypeSpec,
};
use std::cell::RefCell;
use std::collections::{HashMap, HashSet};

/// Variable bindings, innermost last.
pub type Env = Vec<(String, ObjId)>;

/// A state: the true ground atoms (derived ones included).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct State {
    atoms: HashSet<GroundAtom>,
}

impl State {
    fn has(&self, a: &GroundAtom) -> bool {
        self.atoms.contains(a)
    }
}

#[derive(Debug)]
pub struct Evaluator<'a> {
    task: &'a Task,
    scene: &'a Scene,
    fd: FormulaDisplay<'a>,
    objects_of: RefCell<HashMap<TypeSpec, Vec<ObjId>>>,
    /// Derived rules by stratum.
    strata: Vec<Vec<usize>>,
    derived_preds: HashSet<PredId>,
}

impl<'a> Evaluator<'a> {
    pub fn new(task: &'a Task, scene: &'a Scene) -> Self {
        let derived_preds: HashSet<PredId> = task.domain.derived.iter().map(|d| d.pred).collect();
        let strata = stratify(task, &derived_preds);
        Evaluator {
            task,
            scene,
            fd: FormulaDisplay::for_task(task),
            objects_of: RefCell::new(HashMap::new()),
            strata,
            derived_preds,
        }
    }

    fn objects(&self, ty: &TypeSpec) -> Vec<ObjId> {
        if let Some(v) = self.objects_of.borrow().get(ty) {
            return v.clone();
        }
        let v: Vec<ObjId> = self.task.objects_of(ty).collect();
        self.objects_of.borrow_mut().insert(ty.clone(), v.clone());
        v
    }

    pub fn initial_state(&self) -> State {
        let mut s = State {
            atoms: self.task.problem.init.iter().cloned().collect(),
        };
        self.derive(&mut s);
        s
    }

    /// Every binding of `params` (in object order) extending `env`.
    pub fn bindings(&self, params: &[Param], env: &Env) -> Vec<Env> {
        let mut out = vec![env.clone()];
        for p in params {
            let objs = self.objects(&p.ty);
            out = out
                .into_iter()
                .flat_map(|b| {
                    objs.iter().map(move |&o| {
                        let mut b2 = b.clone();
                        b2.push((p.name.clone(), o));
                        b2
                    })
                })
                .collect();
        }
        out
    }

    /// The bindings that decide a spec quantifier over the body `x`: as
    /// [`Evaluator::deciding`], a variable counted as read when the body or the filter reads
    /// it, the filter applied.
    fn squant(&self, q: &Quant, x: &SFormula, env: &Env, state: &State) -> Option<Vec<Env>> {
        let read = |n: &str| sreads(x, n) || q.filter.as_deref().is_some_and(|f| sreads(f, n));
        let all = self.deciding(&q.params, read, env)?;
        Some(self.filtered(q, all, state))
    }

    fn quant_bindings(&self, q: &Quant, env: &Env, state: &State) -> Vec<Env> {
        self.filtered(q, self.bindings(&q.params, env), state)
    }

    /// The bindings of `all` that pass `q`'s filter in `state`.
    fn filtered(&self, q: &Quant, all: Vec<Env>, state: &State) -> Vec<Env> {
        match &q.filter {
            Some(f) => all
                .into_iter()
                .filter(|b| self.sholds(f, b, state))
                .collect(),
            None => all,
        }
    }

    /// A hard constraint's prefix, less the variables that nothing after them reads (its
    /// formulas, its action pattern, the prefix's filters): every binding of one gives the
    /// same instance, so one instance stands for them all, and none when its type has no
    /// object (`None`). Soft constraints keep them (a preference counts every binding).
    pub fn read_prefix(&self, c: &SpecConstraint) -> Option<Vec<Quant>> {
        if c.soft {
            return Some(c.prefix.clone());
        }
        let formulas = c.body.formulas();
        let read = |n: &str, from: usize| {
            formulas.iter().any(|f| sreads(f, n))
                || match &c.body {
                    Body::Implication { args, .. } => {
                        args.iter().any(|t| matches!(t, Term::Var(v) if v == n))
                    }
                    _ => false,
                }
                || c.prefix[from..]
                    .iter()
                    .filter_map(|q| q.filter.as_deref())
                    .any(|f| sreads(f, n))
        };
        let mut out = Vec::new();
        for (i, q) in c.prefix.iter().enumerate() {
            let params = self.read_params(&q.params, |n| read(n, i))?;
            out.push(Quant {
                params: params.into_owned(),
                filter: q.filter.clone(),
            });
        }
        Some(out)
    }

    /// The bindings of a constraint's `forall` prefix (filters are static: read in the initial state).
    pub fn prefix_bindings(&self, prefix: &[Quant]) -> Vec<Env> {
        let init = self.initial_state();
        let mut out = vec![Env::new()];
        for q in prefix {
            out = out
                .iter()
                .flat_map(|e| self.quant_bindings(q, e, &init))
                .collect();
        }
        out
    }

    fn obj(&self, t: &Term, env: &Env) -> ObjId {
        match t {
            Term::Obj(o) => *o,
            Term::Var(v) => env
                .iter()
                .rev()
                .find(|(n, _)| n == v)
                .map(|(_, o)| *o)
                .unwrap_or_else(|| unreachable!("the checker binds every variable ({v})")),
        }
    }

    fn ground(&self, a: &Atom, env: &Env) -> GroundAtom {
        GroundAtom {
            pred: a.pred,
            args: a.args.iter().map(|t| self.obj(t, env)).collect(),
        }
    }

    /// Whether a PDDL formula holds (preferences count as true: they are soft).
    pub fn holds(&self, f: &Formula, env: &Env, s: &State) -> bool {
        match f {
            Formula::True | Formula::Preference(..) => true,
            Formula::Atom(a) => s.has(&self.ground(a, env)),
            Formula::Eq(a, b) => self.obj(a, env) == self.obj(b, env),
            Formula::Not(x) => !self.holds(x, env, s),
            Formula::And(xs) => xs.iter().all(|x| self.holds(x, env, s)),
            Formula::Or(xs) => xs.iter().any(|x| self.holds(x, env, s)),
            Formula::Imply(a, b) => !self.holds(a, env, s) || self.holds(b, env, s),
            Formula::Forall(ps, x) => self
                .deciding(ps, |n| reads(x, n), env)
                .is_none_or(|bs| bs.iter().all(|b| self.holds(x, b, s))),
            Formula::Exists(ps, x) => self
                .deciding(ps, |n| reads(x, n), env)
                .is_some_and(|bs| bs.iter().any(|b| self.holds(x, b, s))),
        }
    }

    /// The bindings that decide a quantifier over `ps`: those of the variables its body
    /// `reads`, each with `env`. A variable it does not read changes nothing, but for a type
    /// without objects, which makes the quantifier vacuous: `None`. (Twelve nested `exists`
    /// around one atom took the validator minutes per state when it bound every variable.)
    fn deciding(&self, ps: &[Param], reads: impl Fn(&str) -> bool, env: &Env) -> Option<Vec<Env>> {
        self.read_params(ps, reads)
            .map(|ps| self.bindings(&ps, env))
    }

    /// The parameters of `ps` that `read` says are read (all of `ps`, borrowed, when every one
    /// is); `None` when one not read has a type without objects.
    fn read_params<'p>(
        &self,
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

    /// Whether a spec formula holds.
    pub fn sholds(&self, f: &SFormula, env: &Env, s: &State) -> bool {
        match f {
            SFormula::True => true,
            SFormula::False => false,
            SFormula::Atom(a) => s.has(&self.ground(a, env)),
            SFormula::Eq(a, b) => self.obj(a, env) == self.obj(b, env),
            SFormula::Attr(t) => self.attr(t, env),
            SFormula::Not(x) => !self.sholds(x, env, s),
            SFormula::And(xs) => xs.iter().all(|x| self.sholds(x, env, s)),
            SFormula::Or(xs) => xs.iter().any(|x| self.sholds(x, env, s)),
            SFormula::Imply(a, b) => !self.sholds(a, env, s) || self.sholds(b, env, s),
            SFormula::Forall(q, x) => self
                .squant(q, x, env, s)
                .is_none_or(|bs| bs.iter().all(|b| self.sholds(x, b, s))),
            SFormula::Exists(q, x) => self
                .squant(q, x, env, s)
                .is_some_and(|bs| bs.iter().any(|b| self.sholds(x, b, s))),
        }
    }

    fn attr_value(&self, o: &Operand, env: &Env) -> Option<AttrValue> {
        match o {
            Operand::Value(v) => Some(v.clone()),
            Operand::Attr { attr, of } => self.scene.get(self.obj(of, env), attr).cloned(),
        }
    }

    fn attr(&self, t: &AttrTest, env: &Env) -> bool {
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
                    (Some(a), Some(b)) => {
                        let ord = match (&a, &b) {
                            (AttrValue::Num(x), AttrValue::Num(y)) => x.partial_cmp(y),
                            (AttrValue::Str(x), AttrValue::Str(y)) => Some(x.cmp(y)),
                            (AttrValue::Bool(x), AttrValue::Bool(y)) => Some(x.cmp(y)),
                            (AttrValue::List(xs), v) | (v, AttrValue::List(xs)) => {
                                let has = xs.contains(v);
                                return match op {
                                    CmpOp::Eq => has,
                                    CmpOp::Ne => !has,
                                    _ => false,
                                };
                            }
                            _ => None,
                        };
                        use std::cmp::Ordering::*;
                        match (ord, op) {
                            (None, CmpOp::Ne) => true,
                            (None, _) => false,
                            (Some(o), CmpOp::Eq) => o == Equal,
                            (Some(o), CmpOp::Ne) => o != Equal,
                            (Some(o), CmpOp::Lt) => o == Less,
                            (Some(o), CmpOp::Le) => o != Greater,
                            (Some(o), CmpOp::Gt) => o == Greater,
                            (Some(o), CmpOp::Ge) => o != Less,
                        }
                    }
                    _ => *op == CmpOp::Ne,
                }
            }
        }
    }

    /// The atoms an effect adds and deletes and the costs it incurs, conditions read in `s`.
    pub fn effects(
        &self,
        e: &Effect,
        env: &Env,
        s: &State,
        adds: &mut Vec<GroundAtom>,
        dels: &mut Vec<GroundAtom>,
        costs: &mut Vec<NumExpr>,
    ) {
        match e {
            Effect::Add(a) => adds.push(self.ground(a, env)),
            Effect::Del(a) => dels.push(self.ground(a, env)),
            Effect::And(es) => es
                .iter()
                .for_each(|x| self.effects(x, env, s, adds, dels, costs)),
            Effect::Forall(ps, x) => {
                // Bound only where the body reads a variable: every binding of one it does not
                // read adds and deletes the same atoms, and pays its costs once more. Over a
                // type without objects, no effect.
                let Some(kept) = self.read_params(ps, |n| effect_reads(x, n)) else {
                    return;
                };
                let copies: f64 = ps
                    .iter()
                    .filter(|p| kept.iter().all(|k| k.name != p.name))
                    .map(|p| self.objects(&p.ty).len() as f64)
                    .product();
                let mut paid = Vec::new();
                for b in self.bindings(&kept, env) {
                    self.effects(x, &b, s, adds, dels, &mut paid);
                }
                costs.extend(paid.into_iter().map(|c| {
                    if copies == 1.0 {
                        c
                    } else {
                        NumExpr::Mul(vec![NumExpr::Number(copies), c])
                    }
                }));
            }
            Effect::When(c, x) => {
                if self.holds(c, env, s) {
                    self.effects(x, env, s, adds, dels, costs);
                }
            }
            Effect::IncreaseCost(x) => costs.push(ground_num(x, env)),
        }
    }

    /// The next state, in place: deletes first, then adds; derived predicates recomputed.
    pub fn apply(&self, s: &mut State, adds: Vec<GroundAtom>, dels: &[GroundAtom]) {
        if !self.derived_preds.is_empty() {
            s.atoms.retain(|a| !self.derived_preds.contains(&a.pred));
        }
        for d in dels {
            s.atoms.remove(d);
        }
        s.atoms.extend(adds);
        self.derive(s);
    }

    /// Derived predicates: a fixpoint per stratum.
    fn derive(&self, s: &mut State) {
        for stratum in &self.strata {
            loop {
                let mut new = Vec::new();
                for &i in stratum {
                    let d = &self.task.domain.derived[i];
                    for b in self.bindings(&d.params, &Vec::new()) {
                        let atom = GroundAtom {
                            pred: d.pred,
                            args: b.iter().map(|(_, o)| *o).collect(),
                        };
                        if !s.has(&atom) && self.holds(&d.body, &b, s) {
                            new.push(atom);
                        }
                    }
                }
                if new.is_empty() {
                    break;
                }
                s.atoms.extend(new);
            }
        }
    }

    /// The first false literal of a false formula, instantiated, and a repair hint.
    pub fn explain_false(
        &self,
        f: &Formula,
        env: &Env,
        s: &State,
        step: usize,
    ) -> (String, String) {
        match f {
            Formula::Atom(a) => {
                let g = self.fd.ground_atom(&self.ground(a, env));
                (g.clone(), format!("make {g} true before step {step}"))
            }
            Formula::Not(x) if matches!(x.as_ref(), Formula::Atom(_)) => {
                let Formula::Atom(a) = x.as_ref() else {
                    unreachable!()
                };
                let g = self.fd.ground_atom(&self.ground(a, env));
                (
                    format!("(not {g})"),
                    format!("make {g} false before step {step}"),
                )
            }
            Formula::And(xs) => match xs.iter().find(|x| !self.holds(x, env, s)) {
                Some(x) => self.explain_false(x, env, s, step),
                None => ("(and)".into(), String::new()),
            },
            Formula::Forall(ps, x) => match self
                .bindings(ps, env)
                .into_iter()
                .find(|b| !self.holds(x, b, s))
            {
                Some(b) => self.explain_false(x, &b, s, step),
                None => (self.instantiated(f, env), String::new()),
            },
            _ => {
                let t = self.instantiated(f, env);
                (t.clone(), format!("make {t} true before step {step}"))
            }
        }
    }

    /// The goal's false conjuncts, instantiated.
    pub fn unmet_goals(&self, f: &Formula, s: &State) -> Vec<String> {
        match f {
            Formula::And(xs) => xs.iter().flat_map(|x| self.unmet_goals(x, s)).collect(),
            x if !self.holds(x, &Vec::new(), s) => vec![self.instantiated(x, &Vec::new())],
            _ => vec![],
        }
    }

    /// A formula's text with the bound variables replaced by their objects.
    fn instantiated(&self, f: &Formula, env: &Env) -> String {
        self.fd.formula(&subst(f, env))
    }
}

fn subst_t(t: &Term, env: &Env) -> Term {
    match t {
        Term::Var(v) => env
            .iter()
            .rev()
            .find(|(n, _)| n == v)
            .map_or_else(|| t.clone(), |(_, o)| Term::Obj(*o)),
        Term::Obj(_) => t.clone(),
    }
}

fn subst(f: &Formula, env: &Env) -> Formula {
    let a = |a: &Atom| Atom {
        pred: a.pred,
        args: a.args.iter().map(|t| subst_t(t, env)).collect(),
    };
    match f {
        Formula::True => Formula::True,
        Formula::Atom(x) => Formula::Atom(a(x)),
        Formula::Eq(x, y) => Formula::Eq(subst_t(x, env), subst_t(y, env)),
        Formula::Not(x) => Formula::Not(Box::new(subst(x, env))),
        Formula::And(xs) => Formula::And(xs.iter().map(|x| subst(x, env)).collect()),
        Formula::Or(xs) => Formula::Or(xs.iter().map(|x| subst(x, env)).collect()),
        Formula::Imply(x, y) => Formula::Imply(Box::new(subst(x, env)), Box::new(subst(y, env))),
        // Quantified variables shadow: keep the inner formula as written.
        Formula::Forall(ps, x) => Formula::Forall(ps.clone(), Box::new(subst(x, &shadow(env, ps)))),
        Formula::Exists(ps, x) => Formula::Exists(ps.clone(), Box::new(subst(x, &shadow(env, ps)))),
        Formula::Preference(n, x) => Formula::Preference(n.clone(), Box::new(subst(x, env))),
    }
}

fn shadow(env: &Env, ps: &[Param]) -> Env {
    env.iter()
        .filter(|(n, _)| !ps.iter().any(|p| &p.name == n))
        .cloned()
        .collect()
}

fn ground_num(e: &NumExpr, env: &Env) -> NumExpr {
    let g = |x: &NumExpr| ground_num(x, env);
    match e {
        NumExpr::Fluent(f, args) => {
            NumExpr::Fluent(*f, args.iter().map(|t| subst_t(t, env)).collect())
        }
        NumExpr::Add(xs) => NumExpr::Add(xs.iter().map(g).collect()),
        NumExpr::Mul(xs) => NumExpr::Mul(xs.iter().map(g).collect()),
        NumExpr::Sub(a, b) => NumExpr::Sub(Box::new(g(a)), Box::new(g(b))),
        NumExpr::Div(a, b) => NumExpr::Div(Box::new(g(a)), Box::new(g(b))),
        NumExpr::Neg(a) => NumExpr::Neg(Box::new(g(a))),
        other => other.clone(),
    }
}

/// Strata of derived rules: a rule that reads a derived predicate under a negation goes
/// above the rules defining it. Unstratifiable programs fall back to one stratum.
fn stratify(task: &Task, derived: &HashSet<PredId>) -> Vec<Vec<usize>> {
    let rules = &task.domain.derived;
    if rules.is_empty() {
        return vec![];
    }
    fn deps(f: &Formula, neg: bool, out: &mut Vec<(PredId, bool)>) {
        match f {
            Formula::Atom(a) => out.push((a.pred, neg)),
            Formula::Not(x) => deps(x, !neg, out),
            Formula::And(xs) | Formula::Or(xs) => xs.iter().for_each(|x| deps(x, neg, out)),
            Formula::Imply(a, b) => {
                deps(a, !neg, out);
                deps(b, neg, out);
            }
            // A universal quantifier is a negated existential: its body counts as negative too.
            Formula::Forall(_, x) => {
                deps(x, neg, out);
                deps(x, !neg, out);
            }
            Formula::Exists(_, x) | Formula::Preference(_, x) => deps(x, neg, out),
            Formula::True | Formula::Eq(..) => {}
        }
    }
    let mut level: HashMap<PredId, usize> = derived.iter().map(|&p| (p, 0)).collect();
    let limit = derived.len() + 1;
    let mut changed = true;
    let mut rounds = 0;
    while changed && rounds <= limit {
        changed = false;
        rounds += 1;
        for r in rules {
            let mut ds = Vec::new();
            deps(&r.body, false, &mut ds);
            for (q, neg) in ds {
                if let Some(&lq) = level.get(&q) {
                    let need = if neg && q != r.pred { lq + 1 } else { lq };
                    if level[&r.pred] < need {
                        level.insert(r.pred, need);
                        changed = true;
                    }
                }
            }
        }
    }
    if changed {
        return vec![(0..rules.len()).collect()];
    }
    let top = level.values().copied().max().unwrap_or(0);
    (0..=top)
        .map(|l| {
            (0..rules.len())
                .filter(|&i| level[&rules[i].pred] == l)
                .collect()
        })
        .collect()
}

/// Whether the PDDL formula `f` reads the variable `name` where it is free.
fn reads(f: &Formula, name: &str) -> bool {
    let var = |t: &Term| matches!(t, Term::Var(v) if v == name);
    match f {
        Formula::True => false,
        Formula::Atom(a) => a.args.iter().any(var),
        Formula::Eq(a, b) => var(a) || var(b),
        Formula::Not(x) | Formula::Preference(_, x) => reads(x, name),
        Formula::And(xs) | Formula::Or(xs) => xs.iter().any(|x| reads(x, name)),
        Formula::Imply(a, b) => reads(a, name) || reads(b, name),
        Formula::Forall(ps, x) | Formula::Exists(ps, x) => {
            ps.iter().all(|p| p.name != name) && reads(x, name)
        }
    }
}

/// Whether the effect `e` reads the variable `name` where it is free (an atom, a `when`
/// condition, a cost).
fn effect_reads(e: &Effect, name: &str) -> bool {
    let var = |t: &Term| matches!(t, Term::Var(v) if v == name);
    fn num(n: &NumExpr, var: &dyn Fn(&Term) -> bool) -> bool {
        match n {
            NumExpr::Fluent(_, args) => args.iter().any(var),
            NumExpr::Add(xs) | NumExpr::Mul(xs) => xs.iter().any(|x| num(x, var)),
            NumExpr::Sub(a, b) | NumExpr::Div(a, b) => num(a, var) || num(b, var),
            NumExpr::Neg(a) => num(a, var),
            NumExpr::Number(_) | NumExpr::IsViolated(_) | NumExpr::TotalTime => false,
        }
    }
    match e {
        Effect::Add(a) | Effect::Del(a) => a.args.iter().any(var),
        Effect::And(es) => es.iter().any(|x| effect_reads(x, name)),
        Effect::Forall(ps, x) => ps.iter().all(|p| p.name != name) && effect_reads(x, name),
        Effect::When(c, x) => reads(c, name) || effect_reads(x, name),
        Effect::IncreaseCost(n) => num(n, &var),
    }
}

/// Whether the spec formula `f` reads the variable `name` where it is free.
fn sreads(f: &SFormula, name: &str) -> bool {
    let var = |t: &Term| matches!(t, Term::Var(v) if v == name);
    let side = |o: &Operand| match o {
        Operand::Attr { of, .. } => var(of),
        Operand::Value(_) => false,
    };
    match f {
        SFormula::True | SFormula::False => false,
        SFormula::Atom(a) => a.args.iter().any(var),
        SFormula::Eq(a, b) => var(a) || var(b),
        SFormula::Attr(t) => match t {
            AttrTest::Flag { of, .. } | AttrTest::Has { of, .. } => var(of),
            AttrTest::Compare { left, right, .. } => side(left) || side(right),
        },
        SFormula::Not(x) => sreads(x, name),
        SFormula::And(xs) | SFormula::Or(xs) => xs.iter().any(|x| sreads(x, name)),
        SFormula::Imply(a, b) => sreads(a, name) || sreads(b, name),
        SFormula::Forall(q, x) | SFormula::Exists(q, x) => {
            q.params.iter().all(|p| p.name != name)
                && (sreads(x, name) || q.filter.as_deref().is_some_and(|f| sreads(f, name)))
        }
    }
}
