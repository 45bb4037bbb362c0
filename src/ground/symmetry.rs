//! Interchangeable objects of a ground task: classes of objects such that swapping any two
//! of a class maps the ground task onto itself (fluents, initial state, actions with their
//! preconditions, effects and costs, goal, constraints). Childsnack's sandwiches, trays and
//! same-kind bread portions are such classes.
//!
//! The encoder breaks these symmetries (lex-leader on first use, as symmetry breaking in SAT
//! planning does): a member may be used by an action only once the member before it has been.
//! Any plan, its objects renamed within their classes in the order of first use, satisfies
//! this and has the same length, so no horizon loses its plans; but refuting a horizon no
//! longer explores every renaming of every partial plan, which is what made step-optimal
//! childsnack out of reach.
//!
//! The check is on the ground task alone, so it needs no knowledge of types, statics or
//! scenes: whatever grounding made of them is what is compared. It is conservative: a swap
//! whose images differ only in the order of parts the grounder did not sort is not a
//! symmetry here.

use super::{ConstraintPart, GroundEffect, Grounded, Prop};
use crate::ir::{ActionId, GroundAtom, ObjId};
use rustc_hash::FxHashMap as HashMap;

/// Above this many actions no symmetry is looked for (such tasks are beyond a SAT planner's
/// horizon anyway, and the check would cost more than it saves).
pub const MAX_ACTIONS: usize = 200_000;

/// The classes of interchangeable objects (two members or more, in object order), in the
/// order of their first members.
pub fn classes(g: &Grounded) -> Vec<Vec<ObjId>> {
    if g.actions.len() > MAX_ACTIONS {
        return Vec::new();
    }
    let t = Tables::new(g);
    // Candidates: objects with the same occurrence signature.
    let mut by_sig: HashMap<Signature, Vec<ObjId>> = HashMap::default();
    let mut order: Vec<Signature> = Vec::new();
    for o in 0..t.n_objects {
        let o = ObjId(o as u32);
        let sig = t.signature(g, o);
        if sig.is_empty() {
            continue;
        }
        let e = by_sig.entry(sig.clone()).or_default();
        if e.is_empty() {
            order.push(sig);
        }
        e.push(o);
    }
    let goal = canon(&g.goal);
    let constraints: Vec<Vec<ConstraintPart>> = g
        .constraints
        .iter()
        .map(|c| canon_parts(&c.parts))
        .collect();
    let mut out = Vec::new();
    for sig in order {
        let members = &by_sig[&sig];
        let mut cls: Vec<Vec<ObjId>> = Vec::new();
        for &o in members {
            match cls
                .iter_mut()
                .find(|c| t.swap_is_symmetry(g, c[0], o, &goal, &constraints))
            {
                Some(c) => c.push(o),
                None => cls.push(vec![o]),
            }
        }
        out.extend(cls.into_iter().filter(|c| c.len() > 1));
    }
    out.sort();
    out
}

/// What an object's occurrences look like, whatever its name: per occurrence, fluent (0) or
/// action (1), its predicate or schema, the positions the object fills as a bit set, and
/// whether the fluent is initially true; sorted.
type Signature = Vec<(u8, u32, u32, bool)>;

/// Occurrence lists and lookups of a ground task.
struct Tables {
    n_objects: usize,
    fluent_of: HashMap<GroundAtom, u32>,
    action_of: HashMap<(ActionId, Vec<ObjId>), u32>,
    fluents_with: Vec<Vec<u32>>,
    /// The initially true ones among them.
    true_with: Vec<Vec<u32>>,
    actions_with: Vec<Vec<u32>>,
}

impl Tables {
    fn new(g: &Grounded) -> Tables {
        let n_objects = g
            .fluents
            .iter()
            .flat_map(|f| &f.args)
            .chain(g.actions.iter().flat_map(|a| &a.args))
            .map(|o| o.0 as usize + 1)
            .max()
            .unwrap_or(0);
        let mut t = Tables {
            n_objects,
            fluent_of: HashMap::default(),
            action_of: HashMap::default(),
            fluents_with: vec![Vec::new(); n_objects],
            true_with: vec![Vec::new(); n_objects],
            actions_with: vec![Vec::new(); n_objects],
        };
        for (i, f) in g.fluents.iter().enumerate() {
            t.fluent_of.insert(f.clone(), i as u32);
            for o in dedup(&f.args) {
                t.fluents_with[o.0 as usize].push(i as u32);
                if g.init[i] {
                    t.true_with[o.0 as usize].push(i as u32);
                }
            }
        }
        // An action is filed under the objects of its arguments and of every fluent it
        // reads or writes (a `forall` effect reaches objects no argument names), so that a
        // swap checks every action it changes.
        let mut lits = Vec::new();
        for (i, a) in g.actions.iter().enumerate() {
            t.action_of.insert((a.schema, a.args.clone()), i as u32);
            let mut objs = a.args.clone();
            lits.clear();
            a.pre.literals(&mut lits);
            for e in &a.effects {
                e.cond.literals(&mut lits);
                lits.push((e.fluent, e.add));
            }
            for &(f, _) in &lits {
                objs.extend_from_slice(&g.fluents[f as usize].args);
            }
            for o in dedup(&objs) {
                t.actions_with[o.0 as usize].push(i as u32);
            }
        }
        t
    }

    fn signature(&self, g: &Grounded, o: ObjId) -> Signature {
        let positions = |args: &[ObjId]| {
            args.iter()
                .enumerate()
                .filter(|(_, x)| **x == o)
                .fold(0u32, |m, (i, _)| m | 1 << (i % 32))
        };
        let mut s: Signature = self.fluents_with[o.0 as usize]
            .iter()
            .map(|&f| {
                let f = f as usize;
                (
                    0,
                    g.fluents[f].pred.0,
                    positions(&g.fluents[f].args),
                    g.init[f],
                )
            })
            .chain(self.actions_with[o.0 as usize].iter().map(|&a| {
                let a = &g.actions[a as usize];
                (1, a.schema.0, positions(&a.args), false)
            }))
            .collect();
        s.sort_unstable();
        s
    }

    /// Whether swapping `a` and `b` maps the ground task onto itself.
    fn swap_is_symmetry(
        &self,
        g: &Grounded,
        a: ObjId,
        b: ObjId,
        goal: &Prop,
        constraints: &[Vec<ConstraintPart>],
    ) -> bool {
        let sw = |o: ObjId| {
            if o == a {
                b
            } else if o == b {
                a
            } else {
                o
            }
        };
        let swapped = |args: &[ObjId]| args.iter().map(|&o| sw(o)).collect::<Vec<ObjId>>();
        // The fluent the swap makes of fluent f, if it is one.
        let image = |f: u32| {
            let atom = &g.fluents[f as usize];
            let image = GroundAtom {
                pred: atom.pred,
                args: swapped(&atom.args),
            };
            self.fluent_of.get(&image).copied()
        };
        // The initially true fluents first: they are few, and where objects differ they
        // usually differ there, so most failing swaps fail after a lookup or two.
        for &f in self.true_with[a.0 as usize]
            .iter()
            .chain(&self.true_with[b.0 as usize])
        {
            if !image(f).is_some_and(|i| g.init[i as usize]) {
                return false;
            }
        }
        // The fluent map, on the fluents that mention a or b (the others map to themselves).
        let mut fmap: HashMap<u32, u32> = HashMap::default();
        for &f in self.fluents_with[a.0 as usize]
            .iter()
            .chain(&self.fluents_with[b.0 as usize])
        {
            let Some(fi) = image(f) else {
                return false;
            };
            if g.init[f as usize] != g.init[fi as usize] {
                return false;
            }
            fmap.insert(f, fi);
        }
        let mut amap: HashMap<u32, u32> = HashMap::default();
        for &x in self.actions_with[a.0 as usize]
            .iter()
            .chain(&self.actions_with[b.0 as usize])
        {
            let act = &g.actions[x as usize];
            let Some(&y) = self.action_of.get(&(act.schema, swapped(&act.args))) else {
                return false;
            };
            amap.insert(x, y);
        }
        let fm = |f: u32| fmap.get(&f).copied().unwrap_or(f);
        for (&x, &y) in &amap {
            let (ax, ay) = (&g.actions[x as usize], &g.actions[y as usize]);
            if ax.cost != ay.cost
                || map_g(&ax.pre, &fm) != ay.pre
                || ax.effects.len() != ay.effects.len()
                || ax
                    .effects
                    .iter()
                    .zip(&ay.effects)
                    .any(|(ex, ey)| map_effect(ex, &fm) != *ey)
            {
                return false;
            }
        }
        if canon(&map_g(&g.goal, &fm)) != *goal {
            return false;
        }
        let am = |x: usize| amap.get(&(x as u32)).map_or(x, |&y| y as usize);
        g.constraints.iter().zip(constraints).all(|(c, want)| {
            let parts: Vec<ConstraintPart> = c
                .parts
                .iter()
                .map(|p| map_kind(p, &|x| map_g(x, &fm), &am))
                .collect();
            canon_parts(&parts) == *want
        })
    }
}

fn dedup(args: &[ObjId]) -> Vec<ObjId> {
    let mut v = args.to_vec();
    v.sort_unstable();
    v.dedup();
    v
}

fn map_g(x: &Prop, f: &dyn Fn(u32) -> u32) -> Prop {
    match x {
        Prop::True => Prop::True,
        Prop::False => Prop::False,
        Prop::Lit(v, pos) => Prop::Lit(f(*v), *pos),
        Prop::And(xs) => Prop::And(xs.iter().map(|x| map_g(x, f)).collect()),
        Prop::Or(xs) => Prop::Or(xs.iter().map(|x| map_g(x, f)).collect()),
    }
}

fn map_effect(e: &GroundEffect, f: &dyn Fn(u32) -> u32) -> GroundEffect {
    GroundEffect {
        cond: map_g(&e.cond, f),
        fluent: f(e.fluent),
        add: e.add,
    }
}

/// A part with its formulas mapped by `m` and its action indices by `a`.
fn map_kind(
    k: &ConstraintPart,
    m: &dyn Fn(&Prop) -> Prop,
    a: &dyn Fn(usize) -> usize,
) -> ConstraintPart {
    match k {
        ConstraintPart::Always(x) => ConstraintPart::Always(m(x)),
        ConstraintPart::AtEnd(x) => ConstraintPart::AtEnd(m(x)),
        ConstraintPart::Sometime(x) => ConstraintPart::Sometime(m(x)),
        ConstraintPart::AtMostOnce(x) => ConstraintPart::AtMostOnce(m(x)),
        ConstraintPart::SometimeBefore(x, y) => ConstraintPart::SometimeBefore(m(x), m(y)),
        ConstraintPart::SometimeAfter(x, y) => ConstraintPart::SometimeAfter(m(x), m(y)),
        ConstraintPart::Within(n, x) => ConstraintPart::Within(*n, m(x)),
        ConstraintPart::AlwaysWithin(n, x, y) => ConstraintPart::AlwaysWithin(*n, m(x), m(y)),
        ConstraintPart::HoldDuring(i, j, x) => ConstraintPart::HoldDuring(*i, *j, m(x)),
        ConstraintPart::HoldAfter(n, x) => ConstraintPart::HoldAfter(*n, m(x)),
        ConstraintPart::Implication(v) => ConstraintPart::Implication(
            v.iter()
                .map(|(i, c)| (a(*i), c.as_ref().map(|(r, x)| (*r, m(x)))))
                .collect(),
        ),
    }
}

/// A formula with the parts of every junction sorted, so that formulas equal up to the
/// order of their parts compare equal.
fn canon(x: &Prop) -> Prop {
    match x {
        Prop::And(xs) | Prop::Or(xs) => {
            let mut v: Vec<Prop> = xs.iter().map(canon).collect();
            v.sort();
            if matches!(x, Prop::And(_)) {
                Prop::And(v)
            } else {
                Prop::Or(v)
            }
        }
        x => x.clone(),
    }
}

/// A constraint's parts, each canonical, sorted (the parts are a conjunction: their order,
/// the order of the bindings, does not matter).
fn canon_parts(parts: &[ConstraintPart]) -> Vec<ConstraintPart> {
    let mut v: Vec<ConstraintPart> = parts.iter().map(canon_kind).collect();
    v.sort();
    v
}

/// A part with its formulas canonical and an implication's matches sorted.
fn canon_kind(k: &ConstraintPart) -> ConstraintPart {
    match map_kind(k, &canon, &|a| a) {
        ConstraintPart::Implication(mut v) => {
            v.sort();
            ConstraintPart::Implication(v)
        }
        k => k,
    }
}
