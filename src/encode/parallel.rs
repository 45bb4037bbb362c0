//! Parallel steps (Rintanen, Heljanko and Niemelä 2006), as chains of implications per
//! fluent, linear in the actions:
//!
//! - ∀-step: the actions of a step are pairwise non-interfering, so every order of them is
//!   valid; each chain is checked in both directions.
//! - ∃-step: one fixed order of the actions, and a step is valid when that order of its
//!   actions is: no action may falsify what a later one (in the order) needs. Each chain is
//!   checked forward only, and the order puts disabled actions before the actions that
//!   disable them where it can (the disabling graph's strongly connected components in
//!   topological order), so most chains need no clause at all.
//!
//! Both leave out of a chain the actions that the mutex invariants keep out of a step with
//! every partner the chain would check them against (`Exclusion`).

use super::{Encoder, Expr, Outlet, Var};
use crate::ground::{FluentId, Grounded};

/// The static interference of a parallel encoding, as ordered chains: in each chain, no
/// `writer` may be followed by a `reader` it is not.
#[derive(Debug, Default)]
pub(super) struct Interference {
    pub(super) chains: Vec<Chain>,
    /// Check each chain backward too (∀-step), not only forward (∃-step).
    pub(super) both_ways: bool,
    /// Actions whose effects touch a fluent that a constraint reads.
    pub(super) touching: Vec<usize>,
    /// Each action's place in the order a step's actions run in (∃-step; for ∀-step, any
    /// order with the touching actions last).
    pub(super) position: Vec<u32>,
}

/// One chain: actions in the step order, each a writer, a reader or both.
#[derive(Debug, Default)]
pub(super) struct Chain {
    pub(super) entries: Vec<(usize, bool, bool)>,
}

impl<O: Outlet> Encoder<'_, O> {
    /// A chain, forward (and backward when `both`): seen@i holds when a writer came at or
    /// before position i; a reader at j may not follow a writer before it
    /// (`seen@j-1 ⇒ ¬reader`). Writers after the last reader of a direction set nothing.
    pub(super) fn chain(&mut self, acts: &[Var], chain: &Chain, both: bool, prefix: &str) {
        let dirs: &[(&str, bool)] = if both {
            &[("f", false), ("b", true)]
        } else {
            &[("f", false)]
        };
        for &(dir, backward) in dirs {
            let n = chain.entries.len();
            let at = |pos: usize| {
                if backward {
                    chain.entries[n - 1 - pos]
                } else {
                    chain.entries[pos]
                }
            };
            let Some(last_reader) = (0..n).rev().find(|&p| at(p).2) else {
                continue;
            };
            let mut seen: Option<Var> = None;
            for pos in 0..=last_reader {
                let (a, writes, reads) = at(pos);
                let av = Expr::Var(acts[a]);
                if reads && let Some(s) = seen {
                    self.assert(&Expr::implies(Expr::Var(s), Expr::negate(av.clone())));
                }
                if writes && pos < last_reader {
                    // Only the direction the chain needs: a writer sets seen, seen persists.
                    let n = self.var(|| format!("{prefix}{dir}.{pos}"));
                    self.assert(&Expr::implies(av, Expr::Var(n)));
                    if let Some(s) = seen {
                        self.assert(&Expr::implies(Expr::Var(s), Expr::Var(n)));
                    }
                    seen = Some(n);
                }
            }
        }
    }

    pub(super) fn interference(&mut self) -> &std::rc::Rc<Interference> {
        if self.interference.is_none() {
            let i = match self.semantics {
                super::Semantics::ExistsStep => exists_step(self.g, &self.mutexes),
                _ => forall_step(self.g, &self.mutexes),
            };
            self.interference = Some(std::rc::Rc::new(i));
        }
        self.interference.as_ref().unwrap_or_else(|| unreachable!())
    }
}

/// Per fluent, the actions that delete it, add it, need it true and need it false (an
/// effect condition needs both: any change alters the effect), as sorted lists.
struct Uses {
    del: Vec<Vec<usize>>,
    add: Vec<Vec<usize>>,
    pos: Vec<Vec<usize>>,
    neg: Vec<Vec<usize>>,
}

fn uses(g: &Grounded) -> Uses {
    let nf = g.fluents.len();
    let mut u = Uses {
        del: vec![Vec::new(); nf],
        add: vec![Vec::new(); nf],
        pos: vec![Vec::new(); nf],
        neg: vec![Vec::new(); nf],
    };
    let mut lits = Vec::new();
    for (ai, a) in g.actions.iter().enumerate() {
        lits.clear();
        a.pre.literals(&mut lits);
        for &(f, p) in &lits {
            let v = if p { &mut u.pos } else { &mut u.neg };
            v[f as usize].push(ai);
        }
        for e in &a.effects {
            let v = if e.add { &mut u.add } else { &mut u.del };
            v[e.fluent as usize].push(ai);
            lits.clear();
            e.cond.literals(&mut lits);
            for &(f, _) in &lits {
                u.pos[f as usize].push(ai);
                u.neg[f as usize].push(ai);
            }
        }
    }
    for v in [&mut u.del, &mut u.add, &mut u.pos, &mut u.neg] {
        for l in v.iter_mut() {
            l.dedup();
        }
    }
    u
}

/// The actions whose effects touch a fluent that a hard user constraint reads.
fn touching(g: &Grounded) -> Vec<usize> {
    let mut read = vec![false; g.fluents.len()];
    let mut lits = Vec::new();
    for c in g.constraints.iter().filter(|c| !c.soft) {
        for part in &c.parts {
            lits.clear();
            part.formulas(&mut |f| f.literals(&mut lits));
            for &(f, _) in &lits {
                read[f as usize] = true;
            }
        }
    }
    g.actions
        .iter()
        .enumerate()
        .filter(|(_, a)| a.effects.iter().any(|e| read[e.fluent as usize]))
        .map(|(i, _)| i)
        .collect()
}

/// Pairs of actions that never share a step, by the mutex invariants the encoder asserts
/// at every state after the first (they hold in every state a parallel plan passes
/// through, as its steps are sequences of actions): two actions whose required
/// preconditions hold a mutex pair are never applicable together, and two whose
/// unconditional adds do are never in one step either (after a step every unconditional
/// add of it holds: the effect clauses forbid a delete of it in the same step). Such a pair
/// needs no interference clause, so a chain keeps only the writers and readers that have a
/// partner they could share a step with: on blocksworld every chain of `handempty`,
/// `clear` and `holding` goes, as in Madagascar.
#[derive(Default)]
struct Exclusion {
    /// Mutex partners of each fluent.
    partners: Vec<Vec<FluentId>>,
    /// Each action's required preconditions and unconditional adds.
    pre: Vec<Vec<FluentId>>,
    add: Vec<Vec<FluentId>>,
    /// The actions that require, and that add, each fluent.
    pre_users: Vec<Vec<u32>>,
    add_users: Vec<Vec<u32>>,
    /// `stamp[b] == round`: b is excluded by the action marked last.
    stamp: Vec<u32>,
    round: u32,
    /// Steps of work left (pruning stops, soundly, when it runs out).
    work: usize,
}

/// The work [`Exclusion::prune`] may do over a whole task (marks and scans).
const MAX_EXCLUSION_WORK: usize = 200_000_000;

impl Exclusion {
    fn new(g: &Grounded, mutexes: &[(FluentId, FluentId)]) -> Self {
        if mutexes.is_empty() {
            // Nothing to exclude (above the mutex analysis's size cap, on the largest
            // tasks): no tables, and no work, so `prune` leaves every chain whole.
            return Exclusion::default();
        }
        let nf = g.fluents.len();
        let mut partners: Vec<Vec<FluentId>> = vec![Vec::new(); nf];
        for &(p, q) in mutexes {
            partners[p as usize].push(q);
            partners[q as usize].push(p);
        }
        let pre: Vec<Vec<FluentId>> = g.actions.iter().map(|a| a.pre.required()).collect();
        let add: Vec<Vec<FluentId>> = g
            .actions
            .iter()
            .map(|a| {
                let mut v: Vec<FluentId> = a
                    .effects
                    .iter()
                    .filter(|e| e.add && e.cond == crate::ground::Prop::True)
                    .map(|e| e.fluent)
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        let users = |lists: &[Vec<FluentId>]| {
            let mut u: Vec<Vec<u32>> = vec![Vec::new(); nf];
            for (a, l) in lists.iter().enumerate() {
                for &f in l {
                    u[f as usize].push(a as u32);
                }
            }
            u
        };
        Exclusion {
            pre_users: users(&pre),
            add_users: users(&add),
            partners,
            pre,
            add,
            stamp: vec![0; g.actions.len()],
            round: 0,
            work: MAX_EXCLUSION_WORK,
        }
    }

    /// Marks the actions that never share a step with `a`; false when out of work.
    fn mark(&mut self, a: usize) -> bool {
        self.round += 1;
        let round = self.round;
        for (mine, users) in [
            (&self.pre[a], &self.pre_users),
            (&self.add[a], &self.add_users),
        ] {
            for &p in mine {
                for &q in &self.partners[p as usize] {
                    let us = &users[q as usize];
                    if self.work < us.len() {
                        self.work = 0;
                        return false;
                    }
                    self.work -= us.len();
                    for &b in us {
                        self.stamp[b as usize] = round;
                    }
                }
            }
        }
        true
    }

    /// For each action of `mine`, whether some other action of `others` on the side
    /// `side(mine, other)` allows could share a step with it; `None` when out of work.
    fn partnered(
        &mut self,
        mine: &[usize],
        others: &[usize],
        side: impl Fn(usize, usize) -> bool,
    ) -> Option<Vec<bool>> {
        let mut keep = Vec::with_capacity(mine.len());
        for &a in mine {
            if !self.mark(a) {
                return None;
            }
            keep.push(
                others
                    .iter()
                    .any(|&b| b != a && self.stamp[b] != self.round && side(a, b)),
            );
        }
        Some(keep)
    }

    /// Drops from writers `w` and readers `r` (sorted by `key`) those with no partner they
    /// could share a step with: a writer keeps its place with a reader after it (or, with
    /// `both` ways, anywhere), a reader with a writer before it. Leaves both lists as they
    /// are when out of work.
    fn prune(
        &mut self,
        w: &mut Vec<usize>,
        r: &mut Vec<usize>,
        key: impl Fn(usize) -> u32,
        both: bool,
    ) {
        // No work left, which is where the empty exclusion (no mutexes, no tables) starts:
        // the lists stay whole, even when one of them is empty.
        if self.work == 0 || self.work < w.len().saturating_mul(r.len()).saturating_mul(2) {
            self.work = 0;
            return;
        }
        self.work -= w.len() * r.len() * 2;
        // Writers need a reader after them, readers a writer before them (both ways: anywhere).
        let Some(keep_w) = self.partnered(w, r, |a, b| both || key(b) > key(a)) else {
            return;
        };
        let Some(keep_r) = self.partnered(r, w, |b, a| both || key(a) < key(b)) else {
            return;
        };
        let mut i = 0;
        w.retain(|_| (keep_w[i], i += 1).0);
        let mut j = 0;
        r.retain(|_| (keep_r[j], j += 1).0);
    }
}

/// The chain of writers `w` and readers `r` (action lists sorted by `key`), merged in that
/// order; `None` when no reader can follow a writer it is not.
fn merge(w: &[usize], r: &[usize], key: impl Fn(usize) -> u32) -> Option<Chain> {
    if w.is_empty() || r.is_empty() || (w.len() == 1 && r.len() == 1 && w[0] == r[0]) {
        return None;
    }
    let mut entries: Vec<(usize, bool, bool)> = Vec::with_capacity(w.len() + r.len());
    let (mut i, mut j) = (0, 0);
    loop {
        let e = match (w.get(i), r.get(j)) {
            (Some(&x), Some(&y)) if x == y => {
                i += 1;
                j += 1;
                (x, true, true)
            }
            (Some(&x), Some(&y)) if key(x) < key(y) => {
                i += 1;
                (x, true, false)
            }
            (Some(&x), None) => {
                i += 1;
                (x, true, false)
            }
            (_, Some(&y)) => {
                j += 1;
                (y, false, true)
            }
            (None, None) => break,
        };
        entries.push(e);
    }
    Some(Chain { entries })
}

/// The ∀-step interference of a ground task, as chains per fluent in index order:
/// deleters against the actions that need it true, adders against those that need it
/// false, adders against deleters.
pub(super) fn forall_step(g: &Grounded, mutexes: &[(FluentId, FluentId)]) -> Interference {
    let u = uses(g);
    let mut ex = Exclusion::new(g, mutexes);
    let mut chains = Vec::new();
    let id = |a: usize| a as u32;
    let (mut w, mut r) = (Vec::new(), Vec::new());
    for f in 0..g.fluents.len() {
        for (writers, readers) in [
            (&u.del[f], &u.pos[f]),
            (&u.add[f], &u.neg[f]),
            (&u.add[f], &u.del[f]),
        ] {
            w.clone_from(writers);
            r.clone_from(readers);
            ex.prune(&mut w, &mut r, id, true);
            chains.extend(merge(&w, &r, id));
        }
    }
    let touching = touching(g);
    let position = order_with_last(&(0..g.actions.len()).collect::<Vec<_>>(), &touching);
    Interference {
        chains,
        both_ways: true,
        touching,
        position,
    }
}

/// Positions for `order` with the `last` actions (sorted) moved behind all others, each
/// group keeping its order.
fn order_with_last(order: &[usize], last: &[usize]) -> Vec<u32> {
    let mut position = vec![0u32; order.len()];
    let is_last = |a: usize| last.binary_search(&a).is_ok();
    let mut p = 0u32;
    for pass in [false, true] {
        for &a in order.iter().filter(|&&a| is_last(a) == pass) {
            position[a] = p;
            p += 1;
        }
    }
    position
}

/// The disabling graph is walked only up to this many edges (then actions run in index
/// order, which is as sound and may allow fewer actions per step).
const MAX_DISABLING_EDGES: usize = 50_000_000;

/// The ∃-step interference of a ground task: the step order, and per fluent literal a
/// forward chain of the actions that falsify it against those that need it. Adders and
/// deleters of one fluent in one step already contradict each other in the effect clauses.
///
/// The order: action a disables b when a falsifies a literal b needs; b should run before
/// a. Tarjan's algorithm lists the strongly connected components of that graph with every
/// component after those it reaches, which is that order (within a component, index order).
/// The actions that touch what the constraints read go last, so that the states a step
/// passes through repeat its first state, as far as the constraints see, until its one
/// touching action.
pub(super) fn exists_step(g: &Grounded, mutexes: &[(FluentId, FluentId)]) -> Interference {
    let u = uses(g);
    let mut ex = Exclusion::new(g, mutexes);
    let n = g.actions.len();
    let nf = g.fluents.len();
    // Literal 2f: f true (falsified by deleters, needed by pos); 2f+1: f false.
    let writers = |l: usize| {
        if l.is_multiple_of(2) {
            &u.del[l / 2]
        } else {
            &u.add[l / 2]
        }
    };
    let readers = |l: usize| {
        if l.is_multiple_of(2) {
            &u.pos[l / 2]
        } else {
            &u.neg[l / 2]
        }
    };
    let edges: usize = (0..2 * nf)
        .map(|l| writers(l).len().saturating_mul(readers(l).len()))
        .fold(0, usize::saturating_add);
    let order: Vec<usize> = if edges <= MAX_DISABLING_EDGES {
        // The literals each action falsifies.
        let mut falsifies: Vec<Vec<usize>> = vec![Vec::new(); n];
        for l in 0..2 * nf {
            for &a in writers(l) {
                falsifies[a].push(l);
            }
        }
        tarjan(&falsifies, |l| readers(l).as_slice())
    } else {
        (0..n).collect()
    };
    let touching = touching(g);
    let position = order_with_last(&order, &touching);
    let key = |a: usize| position[a];
    let mut chains = Vec::new();
    let mut w: Vec<usize> = Vec::new();
    let mut r: Vec<usize> = Vec::new();
    for l in 0..2 * nf {
        if writers(l).is_empty() || readers(l).is_empty() {
            continue;
        }
        w.clear();
        w.extend_from_slice(writers(l));
        w.sort_unstable_by_key(|&a| key(a));
        r.clear();
        r.extend_from_slice(readers(l));
        r.sort_unstable_by_key(|&a| key(a));
        // Only a reader after some writer (other than itself) needs a clause.
        if r.last().is_none_or(|&b| key(b) <= key(w[0])) {
            continue;
        }
        ex.prune(&mut w, &mut r, key, false);
        chains.extend(merge(&w, &r, key));
    }
    Interference {
        chains,
        both_ways: false,
        touching,
        position,
    }
}

/// The vertices of a graph in the order Tarjan's algorithm closes their strongly connected
/// components: every component after every component it reaches, and within one, by index.
/// The successors of v are `heads(l)` for each label l in `labels[v]` (v itself excepted),
/// walked in place: a vertex may have thousands. Iterative: components may be large.
fn tarjan<'a>(labels: &[Vec<usize>], heads: impl Fn(usize) -> &'a [usize]) -> Vec<usize> {
    const NONE: u32 = u32::MAX;
    let n = labels.len();
    let mut index = vec![NONE; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<usize> = Vec::new();
    let mut out: Vec<usize> = Vec::with_capacity(n);
    let mut next = 0u32;
    // The call stack: (vertex, label cursor, head cursor).
    let mut calls: Vec<(usize, usize, usize)> = Vec::new();
    for root in 0..n {
        if index[root] != NONE {
            continue;
        }
        macro_rules! visit {
            ($v:expr) => {{
                let v = $v;
                index[v] = next;
                low[v] = next;
                next += 1;
                stack.push(v);
                on_stack[v] = true;
                calls.push((v, 0, 0));
            }};
        }
        visit!(root);
        while let Some(&mut (v, ref mut li, ref mut hi)) = calls.last_mut() {
            // The next successor, if any.
            let mut succ = None;
            while *li < labels[v].len() {
                let hs = heads(labels[v][*li]);
                if *hi < hs.len() {
                    let w = hs[*hi];
                    *hi += 1;
                    if w != v {
                        succ = Some(w);
                        break;
                    }
                } else {
                    *li += 1;
                    *hi = 0;
                }
            }
            if let Some(w) = succ {
                if index[w] == NONE {
                    visit!(w);
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(u, _, _)) = calls.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                let start = out.len();
                loop {
                    let w = stack.pop().unwrap_or_else(|| unreachable!());
                    on_stack[w] = false;
                    out.push(w);
                    if w == v {
                        break;
                    }
                }
                out[start..].sort_unstable();
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::tarjan;

    #[test]
    fn tarjan_puts_components_after_what_they_reach() {
        // 0 → 1 → 2 → 1, 3 → 0, 4 alone: {1,2} first, then 0, then 3; 4 on its own.
        let g: Vec<Vec<usize>> = vec![vec![1], vec![2], vec![1], vec![0], vec![]];
        let labels: Vec<Vec<usize>> = (0..5).map(|v| vec![v]).collect();
        let order = tarjan(&labels, |l| g[l].as_slice());
        let pos = |v: usize| order.iter().position(|&x| x == v).expect("every vertex");
        assert_eq!(order.len(), 5);
        assert!(pos(1) < pos(0) && pos(2) < pos(0) && pos(0) < pos(3));
        assert_eq!(
            pos(2),
            pos(1) + 1,
            "one component, in index order: {order:?}"
        );
    }
}
