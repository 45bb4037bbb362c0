//! Grounding: action schemas, atoms and constraints instantiated over typed objects.
//!
//! Pruned by static predicates (those no action changes, read from `:init`) and by relaxed
//! reachability (a fixpoint that ignores deletes): only reachable fluents and actions are kept.
//! Bindings are enumerated by backtracking over the parameters, checking each positive
//! precondition atom of the top-level conjunction as soon as its arguments are bound, so the
//! work follows the output. Groundings that repeat an object are kept (PDDL allows them
//! unless `=` forbids it). Quantifiers, equality, static atoms and attribute filters are all
//! decided here: what comes out is propositional, over fluent ids.

pub mod bound;
pub mod mutex;
pub mod symmetry;

use self::atoms::AtomMap;
use self::atoms::AtomSet;
use self::atoms::Shape;
use self::atoms::pack;
use self::bindings::BindingSet;
use self::bindings::BindingTable;
use self::reach::Reach;
use self::reach::Schema;
use self::reach::Slot;
use self::reach::Template;
use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::scene::Scene;
use crate::ir::spec::Spec;
use crate::ir::{
    Atom, Effect, Formula, FormulaDisplay, GroundAtom, ObjId, Param, Task, Term, TypeSpec,
};
use crate::names;
use rustc_hash::FxHashMap as HashMap;

mod atoms;
mod bindings;
mod constraints;
mod index;
mod lower;
mod reach;
mod statics;
mod task;

pub use index::{Fact, Index, Lemma, Since};
pub use statics::Statics;
pub use task::*;

struct Grounder<'a> {
    task: &'a Task,
    scene: &'a Scene,
    objects_of: HashMap<TypeSpec, std::rc::Rc<Vec<ObjId>>>,
    static_pred: Vec<bool>,
    init: AtomSet,
    index: AtomMap,
    /// A reusable atom for lookups, so that reading an atom allocates nothing.
    scratch: std::cell::RefCell<GroundAtom>,
    limits: Limits,
    /// Work spent so far, why grounding stopped (if it did), and what was being ground.
    work: std::cell::Cell<u64>,
    stopped: std::cell::Cell<Option<Stop>>,
    at: std::cell::Cell<Option<crate::diag::Span>>,
}

fn mark_changed(e: &Effect, s: &mut [bool]) {
    match e {
        Effect::Add(a) | Effect::Del(a) => s[a.pred.0 as usize] = false,
        Effect::And(es) => es.iter().for_each(|x| mark_changed(x, s)),
        Effect::Forall(_, x) | Effect::When(_, x) => mark_changed(x, s),
        Effect::IncreaseCost(_) => {}
    }
}

/// Grounds a task and its spec. Features the encoders cannot express are errors here.
/// What grounding may spend: a deadline, and a budget of work (bindings tried, bindings
/// held by their bytes, actions made), beyond which the task is "too large" (a located
/// error, never an out-of-memory abort).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub deadline: Option<std::time::Instant>,
    pub max_work: u64,
}

impl Default for Limits {
    fn default() -> Self {
        // About a minute of grounding and a few GB at most; the 500-block task takes a
        // quarter of it (100 M units, 501,000 actions).
        Limits {
            deadline: None,
            max_work: 400_000_000,
        }
    }
}

/// Why grounding stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Deadline,
    TooLarge,
    /// A spec constraint's prefix has more than [`MAX_INSTANCES`] bindings.
    Instances,
}

/// The most instances one hard spec constraint may ground to (the bindings of its `forall`
/// prefix that it reads): each is a constraint of its own at every step, for every backend.
/// Ten prefix variables over five blocks (9.8 million) took 5.3 GB to ground and encode one
/// step, and `solve` ran out of memory. Soft constraints (PDDL3 preferences, reported, never
/// enforced) have no cap: IPC-2006 storage has preferences of 1.3 and 2.3 million instances.
pub const MAX_INSTANCES: usize = 2_000_000;

fn stopped_diagnostic(stop: Stop, at: Option<crate::diag::Span>, budget: u64) -> Diagnostic {
    let (code, msg, label, help) = match stop {
        Stop::Deadline => (
            codes::TIME_LIMIT,
            "the time limit ran out while grounding".to_string(),
            "grounding this",
            "give more time (--timeout), or a smaller task".to_string(),
        ),
        Stop::TooLarge => (
            codes::TOO_LARGE,
            format!(
                "this task is too large to ground: past the grounding budget of {budget} units \
                 (one per binding tried and per byte of the bindings held, {} per ground action)",
                reach::ACTION_COST
            ),
            "expanding this",
            "fewer objects, fewer parameters per action, or fewer nested quantifiers".to_string(),
        ),
        Stop::Instances => (
            codes::TOO_LARGE,
            format!("this constraint expands to more than {MAX_INSTANCES} instances"),
            "one instance per binding of these variables",
            "quantify over fewer variables, or filter them (`forall ?x: block where heavy(?x) . ...`)"
                .to_string(),
        ),
    };
    match at {
        Some(sp) => Diagnostic::error(code, sp, msg).with_label(label),
        None => Diagnostic::error_nowhere(code, msg),
    }
    .with_help(help)
}

/// Grounds a task and its spec with the default limits (no deadline).
pub fn ground(
    task: &Task,
    spec: Option<&Spec>,
    scene: &Scene,
    diags: &mut Diagnostics,
) -> Option<Grounded> {
    ground_with(task, spec, scene, Limits::default(), diags)
}

/// Grounds a task and its spec within `limits`. A deadline that passes is an E0903, a
/// budget exceeded an E0011 at what was being ground (an action schema, the goal, a
/// constraint).
pub fn ground_with(
    task: &Task,
    spec: Option<&Spec>,
    scene: &Scene,
    limits: Limits,
    diags: &mut Diagnostics,
) -> Option<Grounded> {
    if !task.domain.derived.is_empty() {
        let span = task.domain.spans.derived.first().copied();
        let msg = "unsupported by the planning encoders: derived predicates (:derived-predicates)";
        diags.push(
            match span {
                Some(s) => {
                    Diagnostic::error(codes::UNSUPPORTED, s, msg).with_label("a derived predicate")
                }
                None => Diagnostic::error_nowhere(codes::UNSUPPORTED, msg),
            }
            .with_help("`castl validate` handles them; compile them away first to plan with castl"),
        );
        return None;
    }
    let (mut c, distinct) = Grounder::new(task, scene);
    c.limits = limits;
    for a in &task.domain.actions {
        for p in a.params.iter().chain(&a.vars) {
            c.objects(&p.ty);
        }
    }
    for i in 0..task.domain.types.len() {
        c.objects(&TypeSpec(vec![crate::ir::TypeId(i as u32)]));
    }
    let reached: Vec<GroundAtom> = distinct
        .iter()
        .map(|&i| task.problem.init[i].clone())
        .collect();
    let static_atoms = reached
        .iter()
        .filter(|a| c.static_pred[a.pred.0 as usize])
        .count();
    let shape = std::rc::Rc::clone(&c.init.shape);

    // Relaxed reachability, driven by a worklist: every atom that becomes reachable wakes only
    // the schemas with a precondition atom of its predicate, with that atom's arguments fixed,
    // so each ground action is found once, when its last precondition atom arrives.
    let params: Vec<Vec<Param>> = task
        .domain
        .actions
        .iter()
        .map(|a| a.params.iter().chain(&a.vars).cloned().collect())
        .collect();
    let templates: Vec<Option<Template>> = task
        .domain
        .actions
        .iter()
        .zip(&params)
        .map(|(a, ps)| Template::new(a, ps))
        .collect();
    let schemas: Vec<Schema> = task
        .domain
        .actions
        .iter()
        .zip(&params)
        .map(|(a, ps)| Schema::new(&mut c, ps, &positive_atoms(&a.precondition)))
        .collect();
    let mut r = Reach {
        atoms: c.init.clone(),
        queue: reached,
        found: schemas
            .iter()
            .map(|sc| BindingSet::new(shape.n, sc.types.len()))
            .collect(),
        bindings: schemas
            .iter()
            .map(|sc| BindingTable::new(sc.types.len()))
            .collect(),
    };
    let mut next = r.queue.len();
    let mut outs: Vec<BindingTable> = r.bindings.clone();
    let mut fixed: Vec<Option<ObjId>> = Vec::new();
    for (ai, sc) in schemas.iter().enumerate() {
        fixed.clear();
        fixed.resize(sc.types.len(), None);
        c.expand(ai, sc, &templates[ai], &fixed, &mut outs[ai], &mut r);
    }
    let mut args: Vec<ObjId> = Vec::new();
    while next < r.queue.len() {
        if c.stopped.get().is_some() {
            break;
        }
        let pred = r.queue[next].pred;
        args.clear();
        args.extend_from_slice(&r.queue[next].args);
        next += 1;
        for (ai, sc) in schemas.iter().enumerate() {
            for pat in sc.pats.iter().filter(|p| p.pred == pred) {
                // Unify the pattern with the new atom: fixed parameters, or no match.
                fixed.clear();
                fixed.resize(sc.types.len(), None);
                let mut ok = true;
                for (slot, &o) in pat.slots.iter().zip(&args) {
                    match *slot {
                        Slot::Obj(x) => ok &= x == o,
                        Slot::Param(i) => match fixed[i] {
                            Some(y) => ok &= y == o,
                            None => fixed[i] = Some(o),
                        },
                    }
                }
                if !ok
                    || fixed
                        .iter()
                        .zip(&sc.types)
                        .any(|(f, ty)| f.is_some_and(|o| !c.task.is_instance(o, ty)))
                {
                    continue;
                }
                c.expand(ai, sc, &templates[ai], &fixed, &mut outs[ai], &mut r);
            }
        }
    }
    drop(outs);
    let Reach {
        queue: reached,
        bindings,
        ..
    } = r;
    let orders: Vec<Vec<u32>> = bindings.iter().map(BindingTable::order).collect();
    // Fluents: reachable atoms of predicates some action changes, in a stable order.
    let mut fluents: Vec<GroundAtom> = reached
        .into_iter()
        .filter(|a| !c.static_pred[a.pred.0 as usize])
        .collect();
    // Packed keys order as atoms do: when every fluent packs, sort the keys (no pointer
    // chasing) and file them in the index directly.
    let keys: Option<Vec<(u64, u32)>> = fluents
        .iter()
        .enumerate()
        .map(|(i, f)| pack(f).map(|k| (k, i as u32)))
        .collect();
    match keys {
        Some(mut keys) => {
            keys.sort_unstable();
            let mut old: Vec<Option<GroundAtom>> = fluents.into_iter().map(Some).collect();
            fluents = keys
                .iter()
                .filter_map(|&(_, i)| old[i as usize].take())
                .collect();
            for (i, f) in fluents.iter().enumerate() {
                c.index.insert(f, i as FluentId);
            }
        }
        None => {
            fluents.sort_unstable();
            for (i, f) in fluents.iter().enumerate() {
                c.index.insert(f, i as FluentId);
            }
        }
    }
    let fd = FormulaDisplay::for_task(task);
    // `p_o1_o2` names are unique when no part needs sanitizing or holds a `_`.
    let n_objects = task.domain.constants.len() + task.problem.objects.len();
    let plain_objects = (0..n_objects).all(|o| names::plain(fd.object_name(ObjId(o as u32))));
    let plain_preds = task.domain.predicates.iter().all(|p| names::plain(&p.name));
    let fluent_names = names::unique_symbols(
        fluents.iter().map(|f| {
            let name = &task.domain.pred(f.pred).name;
            let mut s = String::with_capacity(name.len() + 8 * f.args.len());
            s.push_str(name);
            for &o in &f.args {
                s.push('_');
                s.push_str(fd.object_name(o));
            }
            s
        }),
        plain_objects && plain_preds,
    );
    let init_vec: Vec<bool> = fluents.iter().map(|f| c.init.contains(f)).collect();

    // Ground actions: STRIPS-like schemas through a template compiled once, the others by
    // walking their formulas (both give the same result).
    let mut actions = Vec::new();
    actions.reserve_exact(orders.iter().map(Vec::len).sum());
    for (ai, a) in task.domain.actions.iter().enumerate() {
        c.focus(task.domain.spans.actions.get(ai).copied());
        if c.stopped.get().is_some() {
            break;
        }
        let params = &params[ai];
        for &i in &orders[ai] {
            if !c.tick(1) {
                break;
            }
            let b = bindings[ai].get(i as usize).to_vec();
            let (pre, effects, cost) = match &templates[ai] {
                Some(t) => {
                    let pre = c.template_pre(t, &b);
                    if pre == Prop::False {
                        continue;
                    }
                    (pre, c.template_effects(t, &b), t.cost)
                }
                None => {
                    let env: Vec<(&str, ObjId)> = params
                        .iter()
                        .map(|p| p.name.as_str())
                        .zip(b.iter().copied())
                        .collect();
                    let pre = c.formula(&a.precondition, &env);
                    if pre == Prop::False {
                        continue;
                    }
                    let mut effects = Vec::new();
                    let mut cost = 0.0;
                    c.effects(&a.effect, &env, Prop::True, &mut effects, &mut cost);
                    (pre, effects, cost)
                }
            };
            let mut name = String::with_capacity(a.name.len() + 8 * a.params.len() + 2);
            name.push('(');
            name.push_str(&a.name);
            for &o in &b[..a.params.len()] {
                name.push(' ');
                name.push_str(fd.object_name(o));
            }
            name.push(')');
            actions.push(GroundAction {
                schema: crate::ir::ActionId(ai as u32),
                args: b,
                name,
                pre,
                effects,
                cost,
            });
        }
    }
    // As for fluents; a schema with `:vars` can give two actions one name.
    let plain_actions = task
        .domain
        .actions
        .iter()
        .all(|a| a.vars.is_empty() && names::plain(&a.name));
    let action_names = names::unique_symbols(
        actions
            .iter()
            .map(|a| a.name[1..a.name.len() - 1].replace(' ', "_")),
        plain_objects && plain_actions,
    );

    // Goal and constraints.
    c.focus(task.problem.spans.goal);
    let goal = c.formula(&task.problem.goal, &Vec::new());
    let mut constraints = Vec::new();
    if let Some(spec) = spec {
        for (i, sc) in spec.constraints.iter().enumerate() {
            let name = sc
                .label
                .clone()
                .unwrap_or_else(|| format!("constraint-{}", i + 1));
            let mut parts = Vec::new();
            c.focus(sc.loc.0);
            let Some(prefix) = c.read_prefix(sc) else {
                continue;
            };
            for env in c.prefix(&prefix, !sc.soft) {
                parts.push(c.kind(&sc.body, &env, &actions));
            }
            if !parts.is_empty() {
                constraints.push(GroundConstraint {
                    index: i,
                    name,
                    parts,
                    soft: sc.soft,
                });
            }
        }
    }
    if let Some(stop) = c.stopped.get() {
        diags.push(stopped_diagnostic(stop, c.at.get(), c.limits.max_work));
        return None;
    }
    let stats = Stats {
        fluents: fluents.len(),
        actions: actions.len(),
        static_atoms,
    };
    Some(Grounded {
        fluents,
        fluent_names,
        init: init_vec,
        actions,
        action_names,
        goal,
        constraints,
        stats,
    })
}

/// The atoms of a formula's top-level conjunction whose arguments are parameters or objects.
fn positive_atoms(f: &Formula) -> Vec<&Atom> {
    match f {
        Formula::Atom(a) => vec![a],
        Formula::And(xs) => xs.iter().flat_map(positive_atoms).collect(),
        _ => vec![],
    }
}

impl<'a> Grounder<'a> {
    /// A context with the static predicates (those no action changes), the initial state as
    /// a set and an empty fluent index; also the positions in `:init` of its distinct atoms.
    fn new(task: &'a Task, scene: &'a Scene) -> (Grounder<'a>, Vec<usize>) {
        let mut static_pred = vec![true; task.domain.predicates.len()];
        for a in &task.domain.actions {
            mark_changed(&a.effect, &mut static_pred);
        }
        let shape = std::rc::Rc::new(Shape::new(task));
        let mut init = AtomSet::new(&shape);
        let distinct = (0..task.problem.init.len())
            .filter(|&i| init.insert(&task.problem.init[i], 0))
            .collect();
        let c = Grounder {
            task,
            scene,
            objects_of: HashMap::default(),
            static_pred,
            init,
            index: AtomMap::new(&shape),
            scratch: std::cell::RefCell::new(GroundAtom {
                pred: crate::ir::PredId(0),
                args: Vec::new(),
            }),
            limits: Limits::default(),
            work: std::cell::Cell::new(0),
            stopped: std::cell::Cell::new(None),
            at: std::cell::Cell::new(None),
        };
        (c, distinct)
    }

    /// The objects of a type, shared (cloning the handle, not the list).
    fn objects(&mut self, ty: &TypeSpec) -> std::rc::Rc<Vec<ObjId>> {
        if let Some(v) = self.objects_of.get(ty) {
            return v.clone();
        }
        let v = std::rc::Rc::new(self.task.objects_of(ty).collect::<Vec<ObjId>>());
        self.objects_of.insert(ty.clone(), v.clone());
        v
    }

    fn obj(&self, t: &Term, env: &[(&str, ObjId)]) -> ObjId {
        match t {
            Term::Obj(o) => *o,
            Term::Var(v) => env
                .iter()
                .rev()
                .find(|(n, _)| n == v)
                .map(|(_, o)| *o)
                .unwrap_or_else(|| unreachable!("the checker binds {v}")),
        }
    }

    /// Says what is being ground (for the "too large" error), unless grounding stopped.
    fn focus(&self, at: Option<crate::diag::Span>) {
        if self.stopped.get().is_none() {
            self.at.set(at);
        }
    }

    /// Stops grounding for `why`, unless it has stopped already.
    fn stop(&self, why: Stop) {
        if self.stopped.get().is_none() {
            self.stopped.set(Some(why));
        }
    }

    /// Spends `n` units of work; false once grounding must stop (the budget is spent or the
    /// deadline, checked every few thousand units, has passed).
    fn tick(&self, n: u64) -> bool {
        if self.stopped.get().is_some() {
            return false;
        }
        let before = self.work.get();
        let now = before.saturating_add(n);
        self.work.set(now);
        if now > self.limits.max_work {
            self.stopped.set(Some(Stop::TooLarge));
            return false;
        }
        if before >> 12 != now >> 12
            && self
                .limits
                .deadline
                .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.stopped.set(Some(Stop::Deadline));
            return false;
        }
        true
    }

    fn bindings<'s>(
        &mut self,
        ps: &'s [Param],
        env: &[(&'s str, ObjId)],
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        let mut out = vec![env.to_vec()];
        for p in ps {
            let objs = self.objects(&p.ty);
            // Each binding costs its width: the budget bounds memory as well as time.
            let cost = (out.len() as u64)
                .saturating_mul(objs.len() as u64)
                .saturating_mul(env.len() as u64 + ps.len() as u64 + 1);
            if !self.tick(cost) {
                return Vec::new();
            }
            out = out
                .into_iter()
                .flat_map(|b| {
                    objs.iter().map(move |&o| {
                        let mut b2 = b.clone();
                        b2.push((p.name.as_str(), o));
                        b2
                    })
                })
                .collect();
        }
        out
    }
}
