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

use crate::diag::{Diagnostic, Diagnostics, codes};
use crate::ir::scene::{AttrValue, Scene};
use crate::ir::spec::{AttrTest, Body, CmpOp, Operand, Quant, Reading, SFormula, Spec};
use crate::ir::{
    Atom, Effect, Formula, FormulaDisplay, GroundAtom, NumExpr, ObjId, Param, Task, Term, TypeSpec,
};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

pub type FluentId = u32;

/// A propositional formula in negation normal form.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum G {
    True,
    False,
    /// A fluent, positive or negated.
    Lit(FluentId, bool),
    And(Vec<G>),
    Or(Vec<G>),
}

impl G {
    /// A conjunction, simplified: `True` parts dropped, nested conjunctions flattened. The
    /// common case (nothing to simplify) keeps the vector it was given.
    pub fn and(parts: Vec<G>) -> G {
        G::junction(parts, true)
    }
    pub fn or(parts: Vec<G>) -> G {
        G::junction(parts, false)
    }
    fn junction(mut parts: Vec<G>, and: bool) -> G {
        let (unit, zero) = if and {
            (G::True, G::False)
        } else {
            (G::False, G::True)
        };
        let nested = |x: &G| matches!((x, and), (G::And(_), true) | (G::Or(_), false));
        if parts.contains(&zero) {
            return zero;
        }
        if parts.iter().any(nested) {
            let mut out = Vec::with_capacity(parts.len());
            for p in parts {
                match p {
                    G::And(xs) if and => out.extend(xs),
                    G::Or(xs) if !and => out.extend(xs),
                    x => out.push(x),
                }
            }
            parts = out;
        }
        parts.retain(|x| *x != unit);
        match parts.len() {
            0 => unit,
            1 => parts.pop().unwrap_or(unit),
            _ if and => G::And(parts),
            _ => G::Or(parts),
        }
    }
    /// The fluents the formula needs true whatever else holds: the positive literals of its
    /// top-level conjunction (what the delete relaxation and the mutex analysis keep of a
    /// precondition or goal), sorted, once each.
    pub fn required(&self) -> Vec<FluentId> {
        fn walk(g: &G, out: &mut Vec<FluentId>) {
            match g {
                G::Lit(f, true) => out.push(*f),
                G::And(xs) => xs.iter().for_each(|x| walk(x, out)),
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
            G::True | G::False => {}
            G::Lit(f, pos) => out.push((*f, *pos)),
            G::And(xs) | G::Or(xs) => xs.iter().for_each(|x| x.literals(out)),
        }
    }

    pub fn negate(self) -> G {
        match self {
            G::True => G::False,
            G::False => G::True,
            G::Lit(f, p) => G::Lit(f, !p),
            G::And(xs) => G::or(xs.into_iter().map(G::negate).collect()),
            G::Or(xs) => G::and(xs.into_iter().map(G::negate).collect()),
        }
    }
    pub fn implies(a: G, b: G) -> G {
        G::or(vec![a.negate(), b])
    }
}

/// One effect of a ground action: under `cond` (read in the state before), the fluent becomes
/// true (`add`) or false.
#[derive(Debug, Clone, PartialEq)]
pub struct GEffect {
    pub cond: G,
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
}

#[derive(Debug, Clone, PartialEq)]
pub struct GroundAction {
    pub schema: crate::ir::ActionId,
    /// The objects of the parameters, then of the PDDL 1.2 `:vars`.
    pub args: Vec<ObjId>,
    /// `(stack c b)`, as a plan names it (parameters only).
    pub name: String,
    pub pre: G,
    pub effects: Vec<GEffect>,
    pub cost: f64,
}

/// A constraint, ground: what the encoder asserts, state by state.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum GKind {
    Always(G),
    /// Holds in the final state.
    AtEnd(G),
    Sometime(G),
    AtMostOnce(G),
    SometimeBefore(G, G),
    SometimeAfter(G, G),
    Within(usize, G),
    AlwaysWithin(usize, G, G),
    HoldDuring(usize, usize, G),
    HoldAfter(usize, G),
    /// The matching ground actions (indices) with their conditions; `None` means forbidden.
    Implication(Vec<(usize, Option<(Reading, G)>)>),
}

impl GKind {
    /// Calls `f` on every formula of the part (for implications, their conditions).
    pub fn formulas(&self, f: &mut dyn FnMut(&G)) {
        match self {
            GKind::Always(a)
            | GKind::AtEnd(a)
            | GKind::Sometime(a)
            | GKind::AtMostOnce(a)
            | GKind::Within(_, a)
            | GKind::HoldDuring(_, _, a)
            | GKind::HoldAfter(_, a) => f(a),
            GKind::SometimeBefore(a, b)
            | GKind::SometimeAfter(a, b)
            | GKind::AlwaysWithin(_, a, b) => {
                f(a);
                f(b);
            }
            GKind::Implication(m) => m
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
            GKind::Within(..)
                | GKind::AlwaysWithin(..)
                | GKind::HoldDuring(..)
                | GKind::HoldAfter(..)
        )
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct GConstraint {
    /// Index of the constraint in the spec.
    pub index: usize,
    /// A name for unsat cores: the label, or `constraint-N`.
    pub name: String,
    /// One entry per binding of the statement's prefix.
    pub parts: Vec<GKind>,
    pub soft: bool,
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
    pub goal: G,
    pub constraints: Vec<GConstraint>,
    pub stats: Stats,
}

/// The bindings of one schema found so far: a bit per binding when the schema's `n^k`
/// bindings are few (`DENSE_BINDINGS`), else packed into a `u64` when they fit (up to four
/// objects below 2^16, which is every task a SAT planner can take), else as vectors.
#[derive(Debug, Clone, Default)]
struct Found {
    n: u64,
    bits: Vec<u64>,
    packed: HashSet<u64>,
    other: HashSet<Vec<ObjId>>,
}

const DENSE_BINDINGS: u64 = 1 << 24;

impl Found {
    fn new(n: u64, k: usize) -> Found {
        let size = u32::try_from(k)
            .ok()
            .and_then(|k| n.checked_pow(k))
            .filter(|&s| s <= DENSE_BINDINGS);
        Found {
            n,
            bits: size.map_or(Vec::new(), |s| vec![0; s.div_ceil(64).max(1) as usize]),
            ..Found::default()
        }
    }

    fn insert(&mut self, b: &[ObjId]) -> bool {
        if !self.bits.is_empty() && b.iter().all(|o| u64::from(o.0) < self.n) {
            let i = b.iter().fold(0u64, |i, o| i * self.n + u64::from(o.0)) as usize;
            let (w, m) = (i / 64, 1u64 << (i % 64));
            let new = self.bits[w] & m == 0;
            self.bits[w] |= m;
            return new;
        }
        match bindings_key(b) {
            Some(k) => self.packed.insert(k),
            None => self.other.insert(b.to_vec()),
        }
    }
}

/// A binding of up to four objects below 2^16 as a `u64` (16 bits each, `o + 1`): keys of
/// bindings of one length order as the bindings do.
fn bindings_key(b: &[ObjId]) -> Option<u64> {
    (b.len() <= 4 && b.iter().all(|o| o.0 < 0xffff))
        .then(|| b.iter().fold(0u64, |k, o| k << 16 | u64::from(o.0 + 1)))
}

/// Bindings of one schema, `k` objects each, in one flat vector (no allocation per binding).
#[derive(Debug, Clone, Default)]
struct Flat {
    k: usize,
    data: Vec<ObjId>,
    len: usize,
}

impl Flat {
    fn new(k: usize) -> Flat {
        Flat {
            k,
            ..Flat::default()
        }
    }
    fn push(&mut self, b: &[ObjId]) {
        self.data.extend_from_slice(b);
        self.len += 1;
    }
    fn get(&self, i: usize) -> &[ObjId] {
        &self.data[i * self.k..(i + 1) * self.k]
    }
    fn clear(&mut self) {
        self.data.clear();
        self.len = 0;
    }
    /// The indices of the bindings, in the bindings' order.
    fn order(&self) -> Vec<u32> {
        let keys: Option<Vec<(u64, u32)>> = (0..self.len)
            .map(|i| bindings_key(self.get(i)).map(|k| (k, i as u32)))
            .collect();
        match keys {
            Some(mut keys) => {
                keys.sort_unstable();
                keys.into_iter().map(|(_, i)| i).collect()
            }
            None => {
                let mut ix: Vec<u32> = (0..self.len as u32).collect();
                ix.sort_unstable_by(|&a, &b| self.get(a as usize).cmp(self.get(b as usize)));
                ix
            }
        }
    }
}

/// Where a predicate's atoms sit in a dense array: the predicates of arity at most three whose
/// atoms over all `n` objects number at most `DENSE_PRED` (and, together, at most
/// `DENSE_TOTAL`) get the slots `base + a0 * n^(k-1) + ... + ak`.
#[derive(Debug)]
struct Shape {
    n: u64,
    base: Vec<Option<(usize, usize)>>,
    total: usize,
}

const DENSE_PRED: u64 = 1 << 21;
const DENSE_TOTAL: usize = 1 << 23;

impl Shape {
    fn new(task: &Task) -> Shape {
        let n = (task.domain.constants.len() + task.problem.objects.len()) as u64;
        let mut total = 0usize;
        let base = task
            .domain
            .predicates
            .iter()
            .map(|p| {
                let k = p.params.len();
                let size = n.checked_pow(k as u32).filter(|&s| s <= DENSE_PRED)? as usize;
                if k > 3 || total + size > DENSE_TOTAL {
                    return None;
                }
                total += size;
                Some((total - size, k))
            })
            .collect();
        Shape { n, base, total }
    }

    fn slot(&self, a: &GroundAtom) -> Option<usize> {
        let &(base, k) = self.base.get(a.pred.0 as usize)?.as_ref()?;
        if a.args.len() != k {
            return None;
        }
        let mut i = 0u64;
        for o in &a.args {
            let o = u64::from(o.0);
            if o >= self.n {
                return None;
            }
            i = i * self.n + o;
        }
        Some(base + i as usize)
    }
}

/// A map from ground atoms to `u32`s: the grounder's inner loop. Atoms of small predicates
/// live in a dense array (no hashing; `v + 1`, 0 for absent); other atoms of at most three
/// objects (below 2^16) are packed into a `u64` key, so that hashing and comparing never
/// follow a pointer; the rest go to an ordinary map.
#[derive(Debug, Clone)]
struct AtomMap {
    shape: std::rc::Rc<Shape>,
    dense: Vec<u32>,
    packed: HashMap<u64, u32>,
    other: HashMap<GroundAtom, u32>,
}

/// An atom of at most three objects as `pred, a0 + 1, a1 + 1, a2 + 1` in 16 bits each, absent
/// arguments 0. Distinct atoms get distinct keys, and keys order as the atoms do (predicate,
/// then arguments lexicographically, a prefix first), so fluents are sorted by key.
fn pack(a: &GroundAtom) -> Option<u64> {
    if a.args.len() > 3 || a.pred.0 > 0xffff || a.args.iter().any(|o| o.0 >= 0xffff) {
        return None;
    }
    let mut k = u64::from(a.pred.0);
    for i in 0..3 {
        k = k << 16 | a.args.get(i).map_or(0, |o| u64::from(o.0 + 1));
    }
    Some(k)
}

impl AtomMap {
    fn new(shape: &std::rc::Rc<Shape>) -> AtomMap {
        AtomMap {
            shape: shape.clone(),
            dense: vec![0; shape.total],
            packed: HashMap::default(),
            other: HashMap::default(),
        }
    }
    fn get(&self, a: &GroundAtom) -> Option<u32> {
        if let Some(i) = self.shape.slot(a) {
            return self.dense[i].checked_sub(1);
        }
        match pack(a) {
            Some(k) => self.packed.get(&k).copied(),
            None => self.other.get(a).copied(),
        }
    }
    fn contains(&self, a: &GroundAtom) -> bool {
        self.get(a).is_some()
    }
    /// Inserts (`v` below `u32::MAX`); true when the atom was not there.
    fn insert(&mut self, a: &GroundAtom, v: u32) -> bool {
        if let Some(i) = self.shape.slot(a) {
            let new = self.dense[i] == 0;
            self.dense[i] = v + 1;
            return new;
        }
        match pack(a) {
            Some(k) => self.packed.insert(k, v).is_none(),
            None => self.other.insert(a.clone(), v).is_none(),
        }
    }
}

type AtomSet = AtomMap;

/// An action schema prepared for the reachability search: its positive precondition atoms
/// as patterns, each also filed under the parameter after which it can be checked.
struct Schema {
    pats: Vec<Pattern>,
    at_level: Vec<Vec<Pattern>>,
    domains: Vec<std::rc::Rc<Vec<ObjId>>>,
    types: Vec<TypeSpec>,
}

impl Schema {
    fn new(c: &mut Ctx<'_>, params: &[Param], atoms: &[&Atom]) -> Schema {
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
struct Template {
    pre: Vec<(Pattern, bool)>,
    eqs: Vec<(Slot, Slot, bool)>,
    effects: Vec<(Pattern, bool)>,
    cost: f64,
}

impl Template {
    fn new(a: &crate::ir::Action, params: &[Param]) -> Option<Template> {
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
struct Pattern {
    pred: crate::ir::PredId,
    slots: Vec<Slot>,
}

impl Pattern {
    /// Makes `g` the pattern's atom under a binding (no allocation once `g` has room).
    fn fill(&self, b: &[ObjId], g: &mut GroundAtom) {
        g.pred = self.pred;
        g.args.clear();
        g.args.extend(self.slots.iter().map(|s| match *s {
            Slot::Obj(o) => o,
            Slot::Param(i) => b[i],
        }));
    }
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    Obj(ObjId),
    Param(usize),
}

/// The state of the relaxed reachability search: the atoms reached (a set, and in order of
/// arrival, which is also the worklist), and per schema the bindings found.
struct Reach {
    atoms: AtomSet,
    queue: Vec<GroundAtom>,
    found: Vec<Found>,
    bindings: Vec<Flat>,
}

struct Ctx<'a> {
    task: &'a Task,
    scene: &'a Scene,
    objects_of: HashMap<TypeSpec, std::rc::Rc<Vec<ObjId>>>,
    static_pred: Vec<bool>,
    init: AtomSet,
    index: AtomMap,
    /// A reusable atom for lookups, so that reading an atom allocates nothing.
    scratch: std::cell::RefCell<GroundAtom>,
}

/// The static side of grounding, for lowerings that keep formulas lifted (PDDL3 output): the
/// bindings a spec quantifier keeps (its filter decided as grounding decides it) and the truth
/// of attribute tests.
pub struct Statics<'a> {
    c: Ctx<'a>,
}

impl std::fmt::Debug for Statics<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Statics").finish_non_exhaustive()
    }
}

impl<'a> Statics<'a> {
    /// For a task, its scene and its grounding (whose fluents decide what a filter's fluent
    /// atoms mean, exactly as in `ground`).
    pub fn new(task: &'a Task, scene: &'a Scene, g: &Grounded) -> Self {
        let (mut c, _) = Ctx::new(task, scene);
        for (i, f) in g.fluents.iter().enumerate() {
            c.index.insert(f, i as FluentId);
        }
        Statics { c }
    }

    /// The bindings of a quantifier under `env` that its filter keeps.
    pub fn quant<'s>(
        &mut self,
        q: &'s Quant,
        env: &[(&'s str, ObjId)],
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        self.c.quant(q, env)
    }

    /// Whether an attribute test holds under `env`.
    pub fn attr(&self, t: &AttrTest, env: &[(&str, ObjId)]) -> bool {
        self.c.attr(t, env)
    }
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
pub fn ground(
    task: &Task,
    spec: Option<&Spec>,
    scene: &Scene,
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
    let (mut c, distinct) = Ctx::new(task, scene);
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
            .map(|sc| Found::new(shape.n, sc.types.len()))
            .collect(),
        bindings: schemas.iter().map(|sc| Flat::new(sc.types.len())).collect(),
    };
    let mut next = r.queue.len();
    let mut outs: Vec<Flat> = r.bindings.clone();
    let mut fixed: Vec<Option<ObjId>> = Vec::new();
    for (ai, sc) in schemas.iter().enumerate() {
        fixed.clear();
        fixed.resize(sc.types.len(), None);
        c.expand(ai, sc, &templates[ai], &fixed, &mut outs[ai], &mut r);
    }
    let mut args: Vec<ObjId> = Vec::new();
    while next < r.queue.len() {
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
    let orders: Vec<Vec<u32>> = bindings.iter().map(Flat::order).collect();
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
    let plain_objects = (0..n_objects).all(|o| plain(fd.object_name(ObjId(o as u32))));
    let plain_preds = task.domain.predicates.iter().all(|p| plain(&p.name));
    let fluent_names = unique_names(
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
        let params = &params[ai];
        for &i in &orders[ai] {
            let b = bindings[ai].get(i as usize).to_vec();
            let (pre, effects, cost) = match &templates[ai] {
                Some(t) => {
                    let pre = c.template_pre(t, &b);
                    if pre == G::False {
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
                    if pre == G::False {
                        continue;
                    }
                    let mut effects = Vec::new();
                    let mut cost = 0.0;
                    c.effects(&a.effect, &env, G::True, &mut effects, &mut cost);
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
        .all(|a| a.vars.is_empty() && plain(&a.name));
    let action_names = unique_names(
        actions
            .iter()
            .map(|a| a.name[1..a.name.len() - 1].replace(' ', "_")),
        plain_objects && plain_actions,
    );

    // Goal and constraints.
    let goal = c.formula(&task.problem.goal, &Vec::new());
    let mut constraints = Vec::new();
    if let Some(spec) = spec {
        for (i, sc) in spec.constraints.iter().enumerate() {
            let name = sc
                .label
                .clone()
                .unwrap_or_else(|| format!("constraint-{}", i + 1));
            let mut parts = Vec::new();
            for env in c.prefix(&sc.prefix) {
                parts.push(c.kind(&sc.body, &env, &actions));
            }
            if !parts.is_empty() {
                constraints.push(GConstraint {
                    index: i,
                    name,
                    parts,
                    soft: sc.soft,
                });
            }
        }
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

/// Whether a byte may stand in an SMT-LIB simple symbol.
fn symbol_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"_-.!$%&*+/<=>?^~".contains(&b)
}

/// Whether a name part is kept as it is in a joined name and holds no `_`, so that names
/// joined with `_` from such parts are unique when the parts are.
fn plain(name: &str) -> bool {
    name.bytes().all(|b| b != b'_' && symbol_byte(b))
}

/// Names made quoted-safe for SMT-LIB (other characters become `_`) and unique (a suffix
/// `~2`, `~3` on repeats); `known_unique` says the caller knows that they are (the check,
/// a hash of every name, is skipped).
fn unique_names(names: impl Iterator<Item = String>, known_unique: bool) -> Vec<String> {
    let mut names: Vec<String> = names
        .map(|n| {
            if n.bytes().all(symbol_byte) {
                return n;
            }
            n.chars()
                .map(|ch| {
                    if ch.is_ascii() && symbol_byte(ch as u8) {
                        ch
                    } else {
                        '_'
                    }
                })
                .collect()
        })
        .collect();
    if known_unique {
        return names;
    }
    // Counted over borrowed names; only repeats (rare) are renamed.
    let mut count: HashMap<&str, usize> = HashMap::default();
    let mut repeats = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let k = count.entry(n.as_str()).or_insert(0);
        *k += 1;
        if *k > 1 {
            repeats.push((i, *k));
        }
    }
    drop(count);
    for (i, k) in repeats {
        names[i] = format!("{}~{k}", names[i]);
    }
    names
}

/// The atoms of a formula's top-level conjunction whose arguments are parameters or objects.
fn positive_atoms(f: &Formula) -> Vec<&Atom> {
    match f {
        Formula::Atom(a) => vec![a],
        Formula::And(xs) => xs.iter().flat_map(positive_atoms).collect(),
        _ => vec![],
    }
}

impl<'a> Ctx<'a> {
    /// A context with the static predicates (those no action changes), the initial state as
    /// a set and an empty fluent index; also the positions in `:init` of its distinct atoms.
    fn new(task: &'a Task, scene: &'a Scene) -> (Ctx<'a>, Vec<usize>) {
        let mut static_pred = vec![true; task.domain.predicates.len()];
        for a in &task.domain.actions {
            mark_changed(&a.effect, &mut static_pred);
        }
        let shape = std::rc::Rc::new(Shape::new(task));
        let mut init = AtomSet::new(&shape);
        let distinct = (0..task.problem.init.len())
            .filter(|&i| init.insert(&task.problem.init[i], 0))
            .collect();
        let c = Ctx {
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

    /// The bindings of schema `ai` with `fixed` fixed (found into `out`, a scratch of the
    /// schema's width), each recorded in `r`.
    fn expand(
        &mut self,
        ai: usize,
        sc: &Schema,
        tpl: &Option<Template>,
        fixed: &[Option<ObjId>],
        out: &mut Flat,
        r: &mut Reach,
    ) {
        out.clear();
        self.enumerate(sc, fixed, &r.atoms, out);
        for i in 0..out.len {
            self.discover(ai, out.get(i), tpl, r);
        }
    }

    /// Records a newly found ground action and makes its (relaxed) adds reachable.
    fn discover(&mut self, ai: usize, b: &[ObjId], tpl: &Option<Template>, r: &mut Reach) {
        if !r.found[ai].insert(b) {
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
    fn enumerate(&self, sc: &Schema, fixed: &[Option<ObjId>], reach: &AtomSet, out: &mut Flat) {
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

    fn holds_pattern(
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
    fn search(
        &self,
        i: usize,
        sc: &Schema,
        fixed: &[Option<ObjId>],
        reach: &AtomSet,
        cur: &mut Vec<ObjId>,
        probe: &mut GroundAtom,
        out: &mut Flat,
    ) {
        let one = fixed[i].map(|o| [o]);
        let domain: &[ObjId] = match &one {
            Some(x) => x,
            None => &sc.domains[i],
        };
        for &o in domain {
            cur.push(o);
            let ok = sc.at_level[i]
                .iter()
                .all(|a| self.holds_pattern(a, cur, reach, probe));
            if ok {
                if i + 1 == sc.types.len() {
                    out.push(cur);
                } else {
                    self.search(i + 1, sc, fixed, reach, cur, probe, out);
                }
            }
            cur.pop();
        }
    }

    fn holds_relaxed(&self, a: &GroundAtom, reach: &AtomSet) -> bool {
        if self.static_pred[a.pred.0 as usize] {
            self.init.contains(a)
        } else {
            reach.contains(a)
        }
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

    /// Makes the (relaxed) adds of an effect reachable; an atom is copied only when new.
    fn relaxed_adds(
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
                for b in self.bindings(ps, env) {
                    self.relaxed_adds(x, &b, reach, queue);
                }
            }
            Effect::When(_, x) => self.relaxed_adds(x, env, reach, queue),
            Effect::Del(_) | Effect::IncreaseCost(_) => {}
        }
    }

    fn bindings<'s>(
        &mut self,
        ps: &'s [Param],
        env: &[(&'s str, ObjId)],
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        let mut out = vec![env.to_vec()];
        for p in ps {
            let objs = self.objects(&p.ty);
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

    /// The fluent of a pattern under a binding (see `lookup`).
    fn lookup_pattern(&self, p: &Pattern, b: &[ObjId]) -> Result<Option<FluentId>, bool> {
        let mut g = self.scratch.borrow_mut();
        p.fill(b, &mut g);
        if self.static_pred[g.pred.0 as usize] {
            return Err(self.init.contains(&g));
        }
        Ok(self.index.get(&g))
    }

    fn template_pre(&self, t: &Template, b: &[ObjId]) -> G {
        let obj = |s: Slot| match s {
            Slot::Obj(o) => o,
            Slot::Param(i) => b[i],
        };
        let mut parts = Vec::with_capacity(t.pre.len());
        for &(x, y, pos) in &t.eqs {
            if (obj(x) == obj(y)) != pos {
                return G::False;
            }
        }
        for (p, pos) in &t.pre {
            let atom = match self.lookup_pattern(p, b) {
                Err(true) => G::True,
                Err(false) | Ok(None) => G::False,
                Ok(Some(f)) => G::Lit(f, true),
            };
            parts.push(if *pos { atom } else { atom.negate() });
        }
        G::and(parts)
    }

    fn template_effects(&self, t: &Template, b: &[ObjId]) -> Vec<GEffect> {
        t.effects
            .iter()
            .filter_map(|(p, add)| match self.lookup_pattern(p, b) {
                Ok(Some(f)) => Some(GEffect {
                    cond: G::True,
                    fluent: f,
                    add: *add,
                }),
                _ => None,
            })
            .collect()
    }

    /// The fluent of an atom, filled into the scratch atom (no allocation); `Err` with the
    /// truth value of a static atom.
    fn lookup(&self, a: &Atom, env: &[(&str, ObjId)]) -> Result<Option<FluentId>, bool> {
        let mut g = self.scratch.borrow_mut();
        g.pred = a.pred;
        g.args.clear();
        g.args.extend(a.args.iter().map(|t| self.obj(t, env)));
        if self.static_pred[g.pred.0 as usize] {
            return Err(self.init.contains(&g));
        }
        Ok(self.index.get(&g))
    }

    fn atom(&self, a: &Atom, env: &[(&str, ObjId)]) -> G {
        match self.lookup(a, env) {
            Err(b) => {
                if b {
                    G::True
                } else {
                    G::False
                }
            }
            Ok(Some(f)) => G::Lit(f, true),
            Ok(None) => G::False, // unreachable: never true
        }
    }

    fn formula(&mut self, f: &Formula, env: &[(&str, ObjId)]) -> G {
        match f {
            Formula::True | Formula::Preference(..) => G::True,
            Formula::Atom(a) => self.atom(a, env),
            Formula::Eq(a, b) => {
                if self.obj(a, env) == self.obj(b, env) {
                    G::True
                } else {
                    G::False
                }
            }
            Formula::Not(x) => self.formula(x, env).negate(),
            Formula::And(xs) => G::and(xs.iter().map(|x| self.formula(x, env)).collect()),
            Formula::Or(xs) => G::or(xs.iter().map(|x| self.formula(x, env)).collect()),
            Formula::Imply(a, b) => {
                let (a, b) = (self.formula(a, env), self.formula(b, env));
                G::implies(a, b)
            }
            Formula::Forall(ps, x) => {
                let bs = self.bindings(ps, env);
                G::and(bs.iter().map(|b| self.formula(x, b)).collect())
            }
            Formula::Exists(ps, x) => {
                let bs = self.bindings(ps, env);
                G::or(bs.iter().map(|b| self.formula(x, b)).collect())
            }
        }
    }

    fn effects(
        &mut self,
        e: &Effect,
        env: &[(&str, ObjId)],
        cond: G,
        out: &mut Vec<GEffect>,
        cost: &mut f64,
    ) {
        match e {
            Effect::Add(a) | Effect::Del(a) => {
                if let Ok(Some(f)) = self.lookup(a, env) {
                    out.push(GEffect {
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
                for b in self.bindings(ps, env) {
                    self.effects(x, &b, cond.clone(), out, cost);
                }
            }
            Effect::When(c, x) => {
                let g = G::and(vec![cond, self.formula(c, env)]);
                if g != G::False {
                    self.effects(x, env, g, out, cost);
                }
            }
            Effect::IncreaseCost(x) => *cost += self.num(x, env),
        }
    }

    fn num(&self, e: &NumExpr, env: &[(&str, ObjId)]) -> f64 {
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

    fn attr_value(&self, o: &Operand, env: &[(&str, ObjId)]) -> Option<AttrValue> {
        match o {
            Operand::Value(v) => Some(v.clone()),
            Operand::Attr { attr, of } => self.scene.get(self.obj(of, env), attr).cloned(),
        }
    }

    fn attr(&self, t: &AttrTest, env: &[(&str, ObjId)]) -> bool {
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
                    (Some(a), Some(b)) => crate::check::compare(&a, *op, &b),
                    _ => *op == CmpOp::Ne,
                }
            }
        }
    }

    fn quant<'s>(&mut self, q: &'s Quant, env: &[(&'s str, ObjId)]) -> Vec<Vec<(&'s str, ObjId)>> {
        let all = self.bindings(&q.params, env);
        match &q.filter {
            Some(f) => all
                .into_iter()
                .filter(|b| self.sformula(f, b) == G::True)
                .collect(),
            None => all,
        }
    }

    fn prefix<'s>(&mut self, prefix: &'s [Quant]) -> Vec<Vec<(&'s str, ObjId)>> {
        let mut out = vec![Vec::new()];
        for q in prefix {
            out = out.iter().flat_map(|e| self.quant(q, e)).collect();
        }
        out
    }

    fn sformula(&mut self, f: &SFormula, env: &[(&str, ObjId)]) -> G {
        match f {
            SFormula::True => G::True,
            SFormula::False => G::False,
            SFormula::Atom(a) => self.atom(a, env),
            SFormula::Eq(a, b) => {
                if self.obj(a, env) == self.obj(b, env) {
                    G::True
                } else {
                    G::False
                }
            }
            SFormula::Attr(t) => {
                if self.attr(t, env) {
                    G::True
                } else {
                    G::False
                }
            }
            SFormula::Not(x) => self.sformula(x, env).negate(),
            SFormula::And(xs) => G::and(xs.iter().map(|x| self.sformula(x, env)).collect()),
            SFormula::Or(xs) => G::or(xs.iter().map(|x| self.sformula(x, env)).collect()),
            SFormula::Imply(a, b) => {
                let (a, b) = (self.sformula(a, env), self.sformula(b, env));
                G::implies(a, b)
            }
            SFormula::Forall(q, x) => {
                let bs = self.quant(q, env);
                G::and(bs.iter().map(|b| self.sformula(x, b)).collect())
            }
            SFormula::Exists(q, x) => {
                let bs = self.quant(q, env);
                G::or(bs.iter().map(|b| self.sformula(x, b)).collect())
            }
        }
    }

    fn kind(&mut self, b: &Body, env: &[(&str, ObjId)], actions: &[GroundAction]) -> GKind {
        let n = |x: f64| x.max(0.0) as usize;
        match b {
            Body::Goal(f) | Body::AtEnd(f) => GKind::AtEnd(self.sformula(f, env)),
            Body::Always(f) => GKind::Always(self.sformula(f, env)),
            Body::Never(f) => GKind::Always(self.sformula(f, env).negate()),
            Body::Sometime(f) => GKind::Sometime(self.sformula(f, env)),
            Body::AtMostOnce(f) => GKind::AtMostOnce(self.sformula(f, env)),
            Body::SometimeBefore(a, b) => {
                GKind::SometimeBefore(self.sformula(a, env), self.sformula(b, env))
            }
            Body::SometimeAfter(a, b) => {
                GKind::SometimeAfter(self.sformula(a, env), self.sformula(b, env))
            }
            Body::Within(t, f) => GKind::Within(n(*t), self.sformula(f, env)),
            Body::AlwaysWithin(t, a, b) => {
                GKind::AlwaysWithin(n(*t), self.sformula(a, env), self.sformula(b, env))
            }
            Body::HoldDuring(a, b, f) => GKind::HoldDuring(n(*a), n(*b), self.sformula(f, env)),
            Body::HoldAfter(t, f) => GKind::HoldAfter(n(*t), self.sformula(f, env)),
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
                    if let Some(fl) = filter {
                        if self.sformula(fl, &e) != G::True {
                            continue;
                        }
                    }
                    let cond = condition.as_ref().map(|(r, f)| (*r, self.sformula(f, &e)));
                    out.push((i, cond));
                }
                GKind::Implication(out)
            }
        }
    }
}
