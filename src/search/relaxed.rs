//! The delete relaxation of a compiled task, for the heuristics: h_FF with preferred
//! operators (Hoffmann and Nebel 2001; Richter and Helmert 2009) for the satisficing search,
//! and LM-cut (`ground::bound`) for the optimal one.
//!
//! Facts are the fluents, then one fact "f is false" for each fluent some precondition,
//! effect condition or goal reads negatively: an action that deletes f adds it. A
//! precondition becomes its clauses in disjunctive normal form, one relaxed operator each;
//! past [`MAX_CLAUSES`] clauses only its top-level literals are kept (a weaker condition,
//! still a relaxation). For h_FF an action has one operator per distinct effect condition
//! (the condition joins the precondition); for LM-cut, one per precondition clause with every
//! add, conditional or not, so that one application is one operator and the bound stays
//! admissible.

use crate::back::classical::Compiled;
use crate::ground::Prop;
use crate::ground::bound;
use crate::ground::bound::Flat;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Above this many clauses a condition is approximated by its top-level literals.
pub const MAX_CLAUSES: usize = 16;

pub(super) const INF: u32 = u32::MAX;

type Clause = Vec<(u32, bool)>;

/// The clauses of `p` in disjunctive normal form, contradictory ones dropped; `None` past
/// the cap.
fn dnf(p: &Prop, cap: usize) -> Option<Vec<Clause>> {
    match p {
        Prop::True => Some(vec![Vec::new()]),
        Prop::False => Some(Vec::new()),
        Prop::Lit(f, v) => Some(vec![vec![(*f, *v)]]),
        Prop::Or(xs) => {
            let mut out = Vec::new();
            for x in xs {
                out.extend(dnf(x, cap)?);
                if out.len() > cap {
                    return None;
                }
            }
            Some(out)
        }
        Prop::And(xs) => {
            let mut out: Vec<Clause> = vec![Vec::new()];
            for x in xs {
                let d = dnf(x, cap)?;
                let mut next = Vec::with_capacity(out.len() * d.len());
                for a in &out {
                    for b in &d {
                        let mut c = a.clone();
                        let mut ok = true;
                        for &(f, v) in b {
                            if c.contains(&(f, !v)) {
                                ok = false;
                                break;
                            }
                            if !c.contains(&(f, v)) {
                                c.push((f, v));
                            }
                        }
                        if ok {
                            next.push(c);
                        }
                    }
                }
                if next.len() > cap {
                    return None;
                }
                out = next;
            }
            Some(out)
        }
    }
}

/// The literals of a conjunction's top level.
fn top_literals(p: &Prop) -> Clause {
    match p {
        Prop::Lit(f, v) => vec![(*f, *v)],
        Prop::And(xs) => xs
            .iter()
            .filter_map(|x| match x {
                Prop::Lit(f, v) => Some((*f, *v)),
                _ => None,
            })
            .collect(),
        _ => Vec::new(),
    }
}

fn clauses(p: &Prop) -> Vec<Clause> {
    dnf(p, MAX_CLAUSES).unwrap_or_else(|| vec![top_literals(p)])
}

/// The relaxed task, with scratch space for one evaluation at a time.
#[derive(Debug, Clone)]
pub struct Relaxation {
    n: usize,
    /// The fact "fluent f is false", when some condition reads it.
    neg: Vec<Option<u32>>,
    n_facts: usize,
    goal_fact: usize,
    /// Operators: precondition facts, added facts, the compiled action (`u32::MAX`: a goal
    /// operator, of cost 0). Flat, one slice per operator (per fact for `pre_of`): the
    /// evaluation walks them millions of times, and nested vectors cost a pointer each.
    pre: Flat,
    add: Flat,
    action: Vec<u32>,
    /// How many preconditions each operator has (copied into `unsat` per evaluation).
    pre_len: Vec<u32>,
    /// Operators with no precondition.
    free: Vec<u32>,
    pre_of: Flat,
    lmcut: bound::Relaxed,
    /// The compiled action of each LM-cut operator.
    lm_action: Vec<u32>,
    // Scratch.
    init: Vec<u32>,
    h: Vec<u32>,
    unsat: Vec<u32>,
    sum: Vec<u32>,
    supporter: Vec<u32>,
    marked: Vec<bool>,
    in_plan: Vec<bool>,
    queue: Queue,
}

/// The priority queue of h_FF's Dijkstra over h_add costs, which only grow (an operator's
/// cost is at least that of the precondition that fired it): one bucket per cost up to
/// [`Queue::BUCKETS`], a heap past it. Entries of one cost come out by fact index, as from
/// a binary heap of (cost, fact), so estimates are the same as with one; this is faster
/// (a binary heap's pops were a third of the greedy search's time on blocksworld 45). The
/// bucket being taken is sorted once; a push at its own cost (only a cost-0 operator makes
/// one: the goal's) goes into its place among the entries not yet taken.
#[derive(Debug, Clone, Default)]
struct Queue {
    buckets: Vec<Vec<u32>>,
    /// The cost being taken, its entries sorted by fact, how many of them were taken, and
    /// the largest bucket in use.
    cur: usize,
    now: Vec<u32>,
    taken: usize,
    hi: usize,
    far: BinaryHeap<Reverse<(u32, u32)>>,
}

impl Queue {
    const BUCKETS: usize = 1 << 14;

    /// Empties the queue, then holds `facts` at cost 0.
    fn start(&mut self, facts: &[u32]) {
        for b in self.buckets.iter_mut().take(self.hi + 1) {
            b.clear();
        }
        self.cur = 0;
        self.hi = 0;
        self.far.clear();
        self.now.clear();
        self.now.extend_from_slice(facts);
        self.now.sort_unstable();
        self.taken = 0;
    }

    /// Adds fact f at cost c (never below the cost being taken).
    fn push(&mut self, c: u32, f: u32) {
        let k = c as usize;
        // Past the buckets (`cur` is then `usize::MAX`), everything goes to the heap.
        if k == self.cur {
            let rest = &self.now[self.taken..];
            let at = self.taken + rest.partition_point(|&x| x < f);
            self.now.insert(at, f);
        } else if k < Self::BUCKETS && self.cur != usize::MAX {
            if self.buckets.len() <= k {
                self.buckets.resize_with(k + 1, Vec::new);
            }
            self.buckets[k].push(f);
            self.hi = self.hi.max(k);
        } else {
            self.far.push(Reverse((c, f)));
        }
    }

    /// The entry of least cost, then least fact.
    fn pop(&mut self) -> Option<(u32, u32)> {
        loop {
            if let Some(&f) = self.now.get(self.taken) {
                self.taken += 1;
                return Some((self.cur as u32, f));
            }
            if self.cur < self.hi {
                self.cur += 1;
                std::mem::swap(&mut self.now, &mut self.buckets[self.cur]);
                self.buckets[self.cur].clear();
                self.now.sort_unstable();
                self.taken = 0;
                continue;
            }
            // Past the buckets: the heap (its costs are all above them).
            let Reverse((c, f)) = self.far.pop()?;
            self.cur = usize::MAX;
            return Some((c, f));
        }
    }
}

/// What h_FF says of a state.
#[derive(Debug, Clone, Default)]
pub struct Estimate {
    /// The relaxed plan's length in actions; `None`: a dead end (the goal is unreachable
    /// even ignoring deletes).
    pub h: Option<u32>,
    /// The relaxed plan's actions whose operator is applicable now (compiled indices).
    pub preferred: Vec<u32>,
}

impl Relaxation {
    pub fn new(c: &Compiled) -> Relaxation {
        let n = c.names.len();
        let mut neg: Vec<Option<u32>> = vec![None; n];
        let mut n_facts = n;
        {
            let mut mark = |p: &Prop| {
                let mut lits = Vec::new();
                p.literals(&mut lits);
                for (f, v) in lits {
                    if !v && neg[f as usize].is_none() {
                        neg[f as usize] = Some(n_facts as u32);
                        n_facts += 1;
                    }
                }
            };
            mark(&c.goal);
            for a in &c.actions {
                mark(&a.pre);
                for e in &a.effects {
                    mark(&e.cond);
                }
            }
        }
        let goal_fact = n_facts;
        n_facts += 1;
        let fact = |(f, v): (u32, bool)| -> u32 {
            if v {
                f
            } else {
                neg[f as usize].unwrap_or(u32::MAX)
            }
        };
        let facts = |c: &Clause| -> Vec<u32> { c.iter().map(|&l| fact(l)).collect() };
        let mut pre = Vec::new();
        let mut add = Vec::new();
        let mut action = Vec::new();
        let mut lm_ops = Vec::new();
        let mut lm_action = Vec::new();
        for (ai, a) in c.actions.iter().enumerate() {
            let effect_facts = |e: &crate::back::classical::Eff| -> Option<u32> {
                if e.add {
                    Some(e.fluent)
                } else {
                    neg[e.fluent as usize]
                }
            };
            let pre_clauses = clauses(&a.pre);
            // LM-cut: one operator per precondition clause, every add.
            let mut all: Vec<u32> = a.effects.iter().filter_map(effect_facts).collect();
            all.sort_unstable();
            all.dedup();
            for cl in &pre_clauses {
                lm_action.push(ai as u32);
                lm_ops.push((
                    facts(cl).into_iter().map(|f| f as usize).collect(),
                    all.iter().map(|&f| f as usize).collect(),
                ));
            }
            // h_FF: one operator per clause of the precondition and each effect condition.
            let mut conds: Vec<&Prop> = Vec::new();
            for e in &a.effects {
                if !conds.contains(&&e.cond) {
                    conds.push(&e.cond);
                }
            }
            for cond in conds {
                let mut adds: Vec<u32> = a
                    .effects
                    .iter()
                    .filter(|e| &e.cond == cond)
                    .filter_map(effect_facts)
                    .collect();
                adds.sort_unstable();
                adds.dedup();
                let cls = if *cond == Prop::True {
                    pre_clauses.clone()
                } else {
                    clauses(&Prop::and(vec![a.pre.clone(), cond.clone()]))
                };
                for cl in cls {
                    pre.push(facts(&cl));
                    add.push(adds.clone());
                    action.push(ai as u32);
                }
            }
        }
        let goal_clauses = clauses(&c.goal);
        for cl in &goal_clauses {
            pre.push(facts(cl));
            add.push(vec![goal_fact as u32]);
            action.push(u32::MAX);
        }
        let lm_goal: Vec<usize> = facts(&top_literals(&c.goal))
            .into_iter()
            .map(|f| f as usize)
            .collect();
        let lmcut = bound::Relaxed::new(goal_fact, lm_ops, lm_goal);
        let mut pre_of = vec![Vec::new(); n_facts];
        let mut free = Vec::new();
        for (o, ps) in pre.iter().enumerate() {
            if ps.is_empty() {
                free.push(o as u32);
            }
            for &p in ps {
                pre_of[p as usize].push(o as u32);
            }
        }
        let n_ops = pre.len();
        Relaxation {
            n,
            neg,
            n_facts,
            goal_fact,
            pre_len: pre.iter().map(|p| p.len() as u32).collect(),
            pre: Flat::from_lists(&pre),
            add: Flat::from_lists(&add),
            action,
            free,
            pre_of: Flat::from_lists(&pre_of),
            lmcut,
            lm_action,
            init: Vec::new(),
            h: vec![INF; n_facts],
            unsat: vec![0; n_ops],
            sum: vec![0; n_ops],
            supporter: vec![u32::MAX; n_facts],
            marked: vec![false; n_facts],
            in_plan: vec![false; c.actions.len()],
            queue: Queue::default(),
        }
    }

    /// The facts true in a state (bits over the compiled fluents).
    fn true_facts(&self, state: &[u64], out: &mut Vec<u32>) {
        out.clear();
        for f in 0..self.n {
            let on = state[f / 64] >> (f % 64) & 1 == 1;
            if on {
                out.push(f as u32);
            } else if let Some(nf) = self.neg[f] {
                out.push(nf);
            }
        }
    }

    /// h_FF of a state, with its preferred operators.
    pub fn ff(&mut self, state: &[u64]) -> Estimate {
        let mut init = std::mem::take(&mut self.init);
        self.true_facts(state, &mut init);
        let Relaxation {
            h,
            supporter,
            unsat,
            sum,
            pre_len,
            pre_of,
            add,
            action,
            free,
            queue,
            goal_fact,
            ..
        } = self;
        let goal_fact = *goal_fact as u32;
        h.fill(INF);
        supporter.fill(u32::MAX);
        unsat.copy_from_slice(pre_len);
        sum.fill(0);
        for &f in &init {
            h[f as usize] = 0;
        }
        queue.start(&init);
        // An operator fires once all its preconditions are reached: its adds cost the sum of
        // their costs, plus one for an action (a goal operator costs nothing).
        #[inline]
        fn fire(
            o: usize,
            d: u32,
            (h, supporter): (&mut [u32], &mut [u32]),
            queue: &mut Queue,
            add: &Flat,
            action: &[u32],
        ) {
            let c = d.saturating_add(u32::from(action[o] != u32::MAX));
            for &q in add.get(o) {
                let hq = &mut h[q as usize];
                if c < *hq {
                    *hq = c;
                    supporter[q as usize] = o as u32;
                    queue.push(c, q);
                }
            }
        }
        for &o in free.iter() {
            fire(o as usize, 0, (h, supporter), queue, add, action);
        }
        while let Some((d, f)) = queue.pop() {
            if f == goal_fact {
                break;
            }
            if d > h[f as usize] {
                continue;
            }
            for &o in pre_of.get(f as usize) {
                let o = o as usize;
                let s = sum[o].saturating_add(d);
                sum[o] = s;
                unsat[o] -= 1;
                if unsat[o] == 0 {
                    fire(o, s, (h, supporter), queue, add, action);
                }
            }
        }
        self.init = init;
        if self.h[self.goal_fact] == INF {
            return Estimate::default();
        }
        // The relaxed plan: best supporters back from the goal.
        self.marked.fill(false);
        self.in_plan.fill(false);
        let mut stack = vec![self.goal_fact as u32];
        self.marked[self.goal_fact] = true;
        let mut count = 0u32;
        let mut preferred = Vec::new();
        while let Some(q) = stack.pop() {
            if self.h[q as usize] == 0 && q as usize != self.goal_fact {
                continue;
            }
            let o = self.supporter[q as usize];
            if o == u32::MAX {
                continue;
            }
            let o = o as usize;
            let a = self.action[o];
            if a != u32::MAX && !self.in_plan[a as usize] {
                self.in_plan[a as usize] = true;
                count += 1;
                if self.pre.get(o).iter().all(|&p| self.h[p as usize] == 0) {
                    preferred.push(a);
                }
            }
            for &p in self.pre.get(o) {
                if !self.marked[p as usize] {
                    self.marked[p as usize] = true;
                    stack.push(p);
                }
            }
        }
        Estimate {
            h: Some(count),
            preferred,
        }
    }

    /// LM-cut of a state: an admissible estimate of the actions still needed (`None`: a
    /// dead end).
    pub fn lmcut(&self, state: &[u64]) -> Option<u32> {
        let mut init = Vec::new();
        self.true_facts(state, &mut init);
        let init: Vec<usize> = init.into_iter().map(|f| f as usize).collect();
        self.lmcut
            .lmcut(&init, None)
            .map(|h| u32::try_from(h).unwrap_or(INF - 1))
    }

    /// LM-cut of a state with its landmarks, each a sorted set of compiled actions of which
    /// every plan from the state runs one (`None`: a dead end). Once `halted` says so, the
    /// landmarks so far (a weaker bound: the caller stops instead of using it).
    pub fn lmcut_landmarks(
        &self,
        state: &[u64],
        halted: &dyn Fn() -> bool,
    ) -> Option<(u32, Vec<Vec<u32>>)> {
        let mut init = Vec::new();
        self.true_facts(state, &mut init);
        let init: Vec<usize> = init.into_iter().map(|f| f as usize).collect();
        let mut landmarks = Vec::new();
        let h = self.lmcut.lmcut_cuts(&init, halted, &mut |cut| {
            let mut l: Vec<u32> = cut
                .iter()
                .filter_map(|&o| self.lm_action.get(o).copied())
                .collect();
            l.sort_unstable();
            l.dedup();
            landmarks.push(l);
        })?;
        Some((u32::try_from(h).unwrap_or(INF - 1), landmarks))
    }

    /// How many facts and operators the relaxation has (for the bench).
    pub fn size(&self) -> (usize, usize) {
        (self.n_facts, self.pre.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bucket queue gives entries in the order a binary heap of (cost, fact) would,
    /// under the pushes Dijkstra makes (never below the cost taken), past the buckets too,
    /// and after a clear.
    #[test]
    fn the_bucket_queue_pops_like_a_heap() {
        let mut q = Queue::default();
        for round in 0..2u32 {
            q.start(&[]);
            let mut heap: BinaryHeap<Reverse<(u32, u32)>> = BinaryHeap::new();
            let mut seed = 12345u64 + u64::from(round);
            let mut next = || {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 33) as u32
            };
            for f in 0..50 {
                let c = next() % 4;
                q.push(c, f);
                heap.push(Reverse((c, f)));
            }
            let mut popped = 0;
            while let Some(Reverse((d, f))) = heap.pop() {
                assert_eq!(q.pop(), Some((d, f)), "round {round}, pop {popped}");
                popped += 1;
                // Pushes at or above the cost just taken, some far past the buckets.
                if popped < 400 {
                    for _ in 0..(next() % 3) {
                        let jump = if next() % 10 == 0 {
                            Queue::BUCKETS as u32
                        } else {
                            next() % 3
                        };
                        let (c, g) = (d + jump, next() % 1000);
                        q.push(c, g);
                        heap.push(Reverse((c, g)));
                    }
                }
            }
            assert_eq!(q.pop(), None);
            assert!(popped > 50);
        }
    }

    #[test]
    fn dnf_distributes_and_drops_contradictions() {
        let p = Prop::And(vec![
            Prop::Or(vec![Prop::Lit(0, true), Prop::Lit(1, true)]),
            Prop::Or(vec![Prop::Lit(0, false), Prop::Lit(2, true)]),
        ]);
        let d = dnf(&p, 16).expect("small");
        // (0 ∨ 1) ∧ (¬0 ∨ 2) = 0∧2 ∨ 1∧¬0 ∨ 1∧2 (0∧¬0 dropped).
        assert_eq!(d.len(), 3);
        assert!(d.contains(&vec![(0, true), (2, true)]));
        assert!(d.contains(&vec![(1, true), (0, false)]));
        assert!(d.contains(&vec![(1, true), (2, true)]));
        assert_eq!(dnf(&p, 2), None);
        assert_eq!(top_literals(&p), Vec::new());
    }
}
