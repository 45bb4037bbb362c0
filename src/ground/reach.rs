//! Relaxed reachability: schemas prepared once (precondition patterns by level, parameter
//! domains), STRIPS-like schemas compiled into templates, and the worklist steps that find
//! each ground action when its last positive precondition atom becomes reachable.

use super::atoms::AtomSet;
use super::bindings::{BindingSet, BindingTable};
use super::{FluentId, GroundEffect, Grounder, Prop};
use crate::ir::Formula;
use crate::ir::NumExpr;
use crate::ir::Term;
use crate::ir::{Atom, Effect, GroundAtom, ObjId, Param, TypeSpec};

/// An action schema prepared for the reachability search: its positive precondition atoms
/// as patterns, each also filed under the parameter after which it can be checked.
pub(super) struct Schema {
    pub(super) pats: Vec<Pattern>,
    pub(super) at_level: Vec<Vec<Pattern>>,
    pub(super) domains: Vec<std::rc::Rc<Vec<ObjId>>>,
    pub(super) types: Vec<TypeSpec>,
}

impl Schema {
    pub(super) fn new(c: &mut Grounder<'_>, params: &[Param], atoms: &[&Atom]) -> Schema {
        let pos = |v: &str| params.iter().position(|p| p.name == v);
        let mut pats = Vec::new();
        let mut at_level: Vec<Vec<Pattern>> = vec![Vec::new(); params.len().max(1)];
        for a in atoms {
            let slots: Option<Vec<Slot>> = a
                .args
                .iter()
                .map(|t| match t {
                    Term::Obj(o) => Some(Slot::Obj(*o)),
                    Term::Var(v) => pos(v).map(Slot::Param),
                })
                .collect();
            // An atom over a variable that is not a parameter is not checked here.
            let Some(slots) = slots else { continue };
            let level = slots
                .iter()
                .map(|s| match s {
                    Slot::Param(i) => *i,
                    Slot::Obj(_) => 0,
                })
                .max()
                .unwrap_or(0);
            let p = Pattern {
                pred: a.pred,
                slots,
            };
            at_level[level].push(p.clone());
            pats.push(p);
        }
        Schema {
            pats,
            at_level,
            domains: params.iter().map(|p| c.objects(&p.ty)).collect(),
            types: params.iter().map(|p| p.ty.clone()).collect(),
        }
    }
}

/// A STRIPS-like action schema (a conjunction of literals and equalities; unconditional adds
/// and deletes; a constant cost), compiled once so that each grounding only fills slots.
pub(super) struct Template {
    pub(super) pre: Vec<(Pattern, bool)>,
    pub(super) eqs: Vec<(Slot, Slot, bool)>,
    pub(super) effects: Vec<(Pattern, bool)>,
    pub(super) cost: f64,
}

impl Template {
    pub(super) fn new(a: &crate::ir::Action, params: &[Param]) -> Option<Template> {
        let slot = |t: &Term| -> Option<Slot> {
            match t {
                Term::Obj(o) => Some(Slot::Obj(*o)),
                Term::Var(v) => params.iter().position(|p| &p.name == v).map(Slot::Param),
            }
        };
        let pattern = |at: &Atom| -> Option<Pattern> {
            Some(Pattern {
                pred: at.pred,
                slots: at.args.iter().map(slot).collect::<Option<Vec<_>>>()?,
            })
        };
        let mut t = Template {
            pre: Vec::new(),
            eqs: Vec::new(),
            effects: Vec::new(),
            cost: 0.0,
        };
        fn lits(
            f: &Formula,
            t: &mut Template,
            pattern: &dyn Fn(&Atom) -> Option<Pattern>,
            slot: &dyn Fn(&Term) -> Option<Slot>,
        ) -> Option<()> {
            match f {
                Formula::True => {}
                Formula::Atom(a) => t.pre.push((pattern(a)?, true)),
                Formula::Eq(x, y) => t.eqs.push((slot(x)?, slot(y)?, true)),
                Formula::Not(x) => match &**x {
                    Formula::Atom(a) => t.pre.push((pattern(a)?, false)),
                    Formula::Eq(x, y) => t.eqs.push((slot(x)?, slot(y)?, false)),
                    _ => return None,
                },
                Formula::And(xs) => {
                    for x in xs {
                        lits(x, t, pattern, slot)?;
                    }
                }
                _ => return None,
            }
            Some(())
        }
        fn effs(
            e: &Effect,
            t: &mut Template,
            pattern: &dyn Fn(&Atom) -> Option<Pattern>,
        ) -> Option<()> {
            match e {
                Effect::Add(a) => t.effects.push((pattern(a)?, true)),
                Effect::Del(a) => t.effects.push((pattern(a)?, false)),
                Effect::And(es) => {
                    for x in es {
                        effs(x, t, pattern)?;
                    }
                }
                Effect::IncreaseCost(NumExpr::Number(x)) => t.cost += *x,
                _ => return None,
            }
            Some(())
        }
        lits(&a.precondition, &mut t, &pattern, &slot)?;
        effs(&a.effect, &mut t, &pattern)?;
        Some(t)
    }
}

/// A precondition atom with its arguments resolved: objects, or positions of parameters.
#[derive(Debug, Clone)]
pub(super) struct Pattern {
    pub(super) pred: crate::ir::PredId,
    pub(super) slots: Vec<Slot>,
}

impl Pattern {
    /// Makes `g` the pattern's atom under a binding (no allocation once `g` has room).
    pub(super) fn fill(&self, b: &[ObjId], g: &mut GroundAtom) {
        g.pred = self.pred;
        g.args.clear();
        g.args.extend(self.slots.iter().map(|s| match *s {
            Slot::Obj(o) => o,
            Slot::Param(i) => b[i],
        }));
    }
}

#[derive(Debug, Clone, Copy)]
pub(super) enum Slot {
    Obj(ObjId),
    Param(usize),
}

/// The state of the relaxed reachability search: the atoms reached (a set, and in order of
/// arrival, which is also the worklist), and per schema the bindings found.
pub(super) struct Reach {
    pub(super) atoms: AtomSet,
    pub(super) queue: Vec<GroundAtom>,
    pub(super) found: Vec<BindingSet>,
    pub(super) bindings: Vec<BindingTable>,
}

/// The work a ground action is charged (see `Limits`): with the default budget, at most
/// two million ground actions.
pub(super) const ACTION_COST: u64 = 200;

/// The work a binding found by [`Grounder::enumerate`] is charged per object in it, its
/// size in bytes: with the default budget the table of bindings found holds at most 400 MB.
/// Reachability finds each ground action about once (when its last precondition atom
/// arrives), so on real tasks this is a few percent of what their actions cost (the
/// 500-block blocksworld: 4 MB of bindings against 100 M units in all).
const BINDING_BYTES: u64 = std::mem::size_of::<ObjId>() as u64;

impl Grounder<'_> {
    /// The bindings of schema `ai` with `fixed` fixed (found into `out`, a scratch of the
    /// schema's width), each recorded in `r`.
    pub(super) fn expand(
        &mut self,
        ai: usize,
        sc: &Schema,
        tpl: &Option<Template>,
        fixed: &[Option<ObjId>],
        out: &mut BindingTable,
        r: &mut Reach,
    ) {
        out.clear();
        self.focus(self.task.domain.spans.actions.get(ai).copied());
        self.enumerate(sc, fixed, &r.atoms, out);
        for i in 0..out.len {
            // Past the budget, the rest would only fill the set of bindings found.
            if self.stopped.get().is_some() {
                break;
            }
            self.discover(ai, out.get(i), tpl, r);
        }
    }

    /// Records a newly found ground action and makes its (relaxed) adds reachable.
    pub(super) fn discover(
        &mut self,
        ai: usize,
        b: &[ObjId],
        tpl: &Option<Template>,
        r: &mut Reach,
    ) {
        if !r.found[ai].insert(b) {
            return;
        }
        // A ground action costs about what it will take in memory, so the budget caps the
        // task at a few million actions.
        if !self.tick(ACTION_COST) {
            return;
        }
        if let Some(t) = tpl {
            // A template's adds are patterns: fill them from the binding.
            let mut g = self.scratch.borrow_mut();
            for (p, add) in &t.effects {
                if !add || self.static_pred[p.pred.0 as usize] {
                    continue;
                }
                p.fill(b, &mut g);
                if r.atoms.insert(&g, 0) {
                    r.queue.push(g.clone());
                }
            }
            drop(g);
            r.bindings[ai].push(b);
            return;
        }
        let task = self.task;
        let a = &task.domain.actions[ai];
        let env: Vec<(&str, ObjId)> = a
            .params
            .iter()
            .chain(&a.vars)
            .map(|p| p.name.as_str())
            .zip(b.iter().copied())
            .collect();
        self.relaxed_adds(&a.effect, &env, &mut r.atoms, &mut r.queue);
        r.bindings[ai].push(b);
    }

    /// Every binding of the schema's parameters (those in `fixed` fixed) under which its
    /// positive precondition atoms hold (statics in `:init`, fluents in `reach`), into `out`.
    pub(super) fn enumerate(
        &self,
        sc: &Schema,
        fixed: &[Option<ObjId>],
        reach: &AtomSet,
        out: &mut BindingTable,
    ) {
        let mut probe = self.scratch.borrow_mut();
        if sc.types.is_empty() {
            if sc.at_level[0]
                .iter()
                .all(|a| self.holds_pattern(a, &[], reach, &mut probe))
            {
                out.push(&[]);
            }
            return;
        }
        let mut cur: Vec<ObjId> = Vec::with_capacity(sc.types.len());
        self.search(0, sc, fixed, reach, &mut cur, &mut probe, out);
    }

    pub(super) fn holds_pattern(
        &self,
        a: &Pattern,
        cur: &[ObjId],
        reach: &AtomSet,
        probe: &mut GroundAtom,
    ) -> bool {
        a.fill(cur, probe);
        self.holds_relaxed(probe, reach)
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn search(
        &self,
        i: usize,
        sc: &Schema,
        fixed: &[Option<ObjId>],
        reach: &AtomSet,
        cur: &mut Vec<ObjId>,
        probe: &mut GroundAtom,
        out: &mut BindingTable,
    ) {
        let one = fixed[i].map(|o| [o]);
        let domain: &[ObjId] = match &one {
            Some(x) => x,
            None => &sc.domains[i],
        };
        if !self.tick(domain.len() as u64) {
            return;
        }
        for &o in domain {
            cur.push(o);
            let ok = sc.at_level[i]
                .iter()
                .all(|a| self.holds_pattern(a, cur, reach, probe));
            if ok {
                if i + 1 == sc.types.len() {
                    // A binding held costs its bytes: the budget bounds what the table of
                    // bindings found holds (a schema whose precondition leaves six
                    // parameters free over 30 objects filled 24 GB before it stopped).
                    if !self.tick(BINDING_BYTES * sc.types.len() as u64) {
                        return;
                    }
                    out.push(cur);
                } else {
                    self.search(i + 1, sc, fixed, reach, cur, probe, out);
                }
            }
            cur.pop();
        }
    }

    pub(super) fn holds_relaxed(&self, a: &GroundAtom, reach: &AtomSet) -> bool {
        if self.static_pred[a.pred.0 as usize] {
            self.init.contains(a)
        } else {
            reach.contains(a)
        }
    }

    /// Makes the (relaxed) adds of an effect reachable; an atom is copied only when new.
    pub(super) fn relaxed_adds(
        &mut self,
        e: &Effect,
        env: &[(&str, ObjId)],
        reach: &mut AtomSet,
        queue: &mut Vec<GroundAtom>,
    ) {
        match e {
            Effect::Add(a) => {
                if self.static_pred[a.pred.0 as usize] {
                    return;
                }
                let mut g = self.scratch.borrow_mut();
                g.pred = a.pred;
                g.args.clear();
                g.args.extend(a.args.iter().map(|t| self.obj(t, env)));
                if reach.insert(&g, 0) {
                    queue.push(g.clone());
                }
            }
            Effect::And(es) => es
                .iter()
                .for_each(|x| self.relaxed_adds(x, env, reach, queue)),
            Effect::Forall(ps, x) => {
                // A variable the body does not read adds nothing new (as in `effects`).
                let Some(kept) = self.read_params(ps, |n| super::lower::effect_reads(x, n)) else {
                    return;
                };
                for b in self.bindings(&kept, env) {
                    self.relaxed_adds(x, &b, reach, queue);
                }
            }
            Effect::When(_, x) => self.relaxed_adds(x, env, reach, queue),
            Effect::Del(_) | Effect::IncreaseCost(_) => {}
        }
    }

    /// The fluent of a pattern under a binding (see `lookup`).
    pub(super) fn lookup_pattern(
        &self,
        p: &Pattern,
        b: &[ObjId],
    ) -> Result<Option<FluentId>, bool> {
        let mut g = self.scratch.borrow_mut();
        p.fill(b, &mut g);
        if self.static_pred[g.pred.0 as usize] {
            return Err(self.init.contains(&g));
        }
        Ok(self.index.get(&g))
    }

    pub(super) fn template_pre(&self, t: &Template, b: &[ObjId]) -> Prop {
        let obj = |s: Slot| match s {
            Slot::Obj(o) => o,
            Slot::Param(i) => b[i],
        };
        let mut parts = Vec::with_capacity(t.pre.len());
        for &(x, y, pos) in &t.eqs {
            if (obj(x) == obj(y)) != pos {
                return Prop::False;
            }
        }
        for (p, pos) in &t.pre {
            let atom = match self.lookup_pattern(p, b) {
                Err(true) => Prop::True,
                Err(false) | Ok(None) => Prop::False,
                Ok(Some(f)) => Prop::Lit(f, true),
            };
            parts.push(if *pos { atom } else { atom.negate() });
        }
        Prop::and(parts)
    }

    pub(super) fn template_effects(&self, t: &Template, b: &[ObjId]) -> Vec<GroundEffect> {
        t.effects
            .iter()
            .filter_map(|(p, add)| match self.lookup_pattern(p, b) {
                Ok(Some(f)) => Some(GroundEffect {
                    cond: Prop::True,
                    fluent: f,
                    add: *add,
                }),
                _ => None,
            })
            .collect()
    }
}
