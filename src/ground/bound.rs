//! A lower bound on the length of every plan of a ground task: the LM-cut heuristic
//! (Helmert and Domshlak 2009) with unit costs, on the delete relaxation. The sequential
//! search starts at this horizon, since no shorter horizon can have a plan; on childsnack the
//! bound is the optimum, and refuting the horizons below it (which needs counting, which
//! SAT solvers do badly) was what made those tasks out of reach.
//!
//! The relaxation keeps, of each precondition, the positive fluents of its top-level
//! conjunction, and counts every add (conditional or not); of the goal, its positive
//! top-level fluents. Dropping conditions and adding effects only makes plans easier, and
//! constraints and lemmas only remove plans, so the bound holds for every plan of the task
//! under any spec.

use super::{FluentId, Grounded, Prop};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Above this many actions no bound is computed (0 is returned): such tasks are beyond a
/// SAT planner's horizon, and each LM-cut round walks every action.
pub const MAX_ACTIONS: usize = 200_000;

const INF: u32 = u32::MAX;

/// The bound: `Some(0)` when none is computed, `None` when even the relaxation cannot
/// reach the goal (no plan of any length exists).
pub fn lower_bound(g: &Grounded) -> Option<usize> {
    lower_bound_until(g, None)
}

/// The bound, stopping at the deadline with what the rounds so far found (each LM-cut round
/// adds an admissible part, so any prefix of them is a bound too).
pub fn lower_bound_until(g: &Grounded, deadline: Option<std::time::Instant>) -> Option<usize> {
    if g.goal == Prop::False {
        // Grounding found a goal atom unreachable.
        return None;
    }
    if g.actions.len() > MAX_ACTIONS {
        return Some(0);
    }
    let nf = g.fluents.len();
    let ops = g
        .actions
        .iter()
        .map(|a| {
            let pre = a.pre.required().into_iter().map(|f| f as usize).collect();
            let add = a.adds().into_iter().map(|f| f as usize).collect();
            (pre, add)
        })
        .collect();
    let goal = g.goal.required().into_iter().map(|f| f as usize).collect();
    let init: Vec<usize> = (0..nf).filter(|&f| g.init[f]).collect();
    let n = g.actions.len();
    let mut landmarks: Vec<Vec<u32>> = Vec::new();
    let lm = Relaxed::new(nf, ops, goal).lmcut_cuts(&init, &until(deadline), &mut |cut| {
        // Operator i is action i; the last one, the goal's, costs nothing and is never cut.
        landmarks.push(cut.iter().filter(|&&o| o < n).map(|&o| o as u32).collect());
    })?;
    match counting(g, &landmarks, deadline) {
        Counted::Bound(n) => Some(lm.max(n)),
        Counted::Infeasible => None,
        Counted::Unknown => Some(lm),
    }
}

/// Above this many actions the state equation is not solved (its LP grows with them).
pub const MAX_LP_ACTIONS: usize = 20_000;

/// What the state equation says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counted {
    /// Every plan has at least this many actions.
    Bound(usize),
    /// No count of actions reaches the goal: no plan exists.
    Infeasible,
    /// Not solved (too large, out of time, or the solver gave up).
    Unknown,
}

/// The state-equation bound (Bonet 2013; the operator-counting view of Pommerening et al.
/// 2014): an LP over how often each action runs, minimising their number, where each fluent
/// the goal needs or some action certainly consumes must end at least where the goal wants
/// it. An action *may produce* f when it adds f (conditionally or not) without requiring it;
/// it *certainly consumes* f when it requires f and deletes it unconditionally with no add
/// of f. A real plan changes f by at most +1 per producer and exactly −1 per certain consumer,
/// so `init(f) + Σ producers − Σ certain consumers ≥ goal(f)` holds for every plan, and the
/// LP optimum is a bound. It counts what LM-cut cannot: childsnack's sandwiches, one per child
/// (LM-cut 11 against an optimum of 21).
pub fn state_equation(g: &Grounded, deadline: Option<std::time::Instant>) -> Counted {
    counting(g, &[], deadline)
}

/// The state equation with landmarks (sets of actions of which every plan runs one) as
/// further constraints: operator counting, which with LM-cut's landmarks is the optimum on
/// childsnack instances 1 to 5 (the state equation alone is 3 short: it does not see that
/// serving at a table needs a tray moved there).
fn counting(g: &Grounded, landmarks: &[Vec<u32>], deadline: Option<std::time::Instant>) -> Counted {
    if g.goal == Prop::False {
        return Counted::Infeasible;
    }
    if g.actions.len() > MAX_LP_ACTIONS || g.actions.is_empty() {
        return Counted::Unknown;
    }
    let actions = g.actions.iter().map(|a| {
        let effects = a.effects.iter();
        (
            a.pre.required(),
            effects
                .map(|e| (e.fluent, e.add, e.cond == Prop::True))
                .collect(),
        )
    });
    let se = StateEquation::new(g.fluents.len(), actions, &g.goal.required());
    let left = match deadline {
        Some(d) => d.saturating_duration_since(std::time::Instant::now()),
        None => std::time::Duration::from_secs(5),
    };
    se.bound(
        |f| g.init[f],
        landmarks,
        left.min(std::time::Duration::from_secs(5)),
    )
}

/// The state equation as a skeleton built once and solved from any state, with any extra
/// landmark constraints: castl's A* asks it state by state (the right-hand sides and the
/// landmarks are all that change).
#[derive(Debug, Clone)]
pub struct StateEquation {
    rows: Vec<Row>,
    /// The actions that produce something some row counts. An action that only consumes is
    /// 0 at every optimum unless a landmark names it, so it gets a column only then.
    producer: Vec<bool>,
    /// What first-achiever landmarks read ([`StateEquation::first_achievers`]): each action's
    /// required fluents, its unconditional adds and the required fluents it deletes
    /// unconditionally (the values it moves a fluent away from), and each fluent's adders
    /// (conditional or not).
    pre: Flat,
    sure_adds: Flat,
    moves_from: Flat,
    adders: Flat,
    /// For reachability from a state ([`StateEquation::reachable`]): each action's adds
    /// (conditional or not), and each fluent's requirers.
    adds: Flat,
    requirers: Flat,
    /// Whether [`StateEquation::bound`] adds first-achiever landmarks (by default it does).
    firsts: bool,
}

/// A kept fluent's row: the fluent, whether the goal wants it, and its terms (action,
/// coefficient).
type Row = (usize, bool, Vec<(u32, f64)>);

/// An action as the state equation reads it: the fluents its precondition requires (the
/// positive literals of its top-level conjunction), and its effects as (fluent, add,
/// unconditional).
pub type Counts = (Vec<FluentId>, Vec<(FluentId, bool, bool)>);

impl StateEquation {
    /// The equation of `n` fluents, the actions, and the fluents the goal requires.
    pub fn new(
        n: usize,
        actions: impl IntoIterator<Item = Counts>,
        goal: &[FluentId],
    ) -> StateEquation {
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        let mut consumed = vec![false; n];
        let mut count = 0;
        let (mut pres, mut sure_adds, mut moves_from) =
            (Flat::default(), Flat::default(), Flat::default());
        let mut adders: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut requirers: Vec<Vec<u32>> = vec![Vec::new(); n];
        let mut adds = Flat::default();
        for (i, (pre, effects)) in actions.into_iter().enumerate() {
            count = i + 1;
            let mut add: Vec<FluentId> = effects.iter().filter(|e| e.1).map(|e| e.0).collect();
            add.sort_unstable();
            add.dedup();
            for &f in &add {
                adders[f as usize].push(i as u32);
            }
            adds.push(add.iter().copied());
            for &f in &pre {
                requirers[f as usize].push(i as u32);
            }
            sure_adds.push(effects.iter().filter(|e| e.1 && e.2).map(|e| e.0));
            moves_from.push(pre.iter().copied().filter(|&f| {
                effects.iter().any(|&(x, a, u)| x == f && !a && u)
                    && !effects.iter().any(|&(x, a, _)| a && x == f)
            }));
            let mut touched: Vec<(FluentId, f64)> = Vec::new();
            for &(f, add, unconditional) in &effects {
                if add {
                    if !pre.contains(&f) && !touched.iter().any(|&(x, _)| x == f) {
                        touched.push((f, 1.0));
                    }
                } else if unconditional
                    && pre.contains(&f)
                    && !effects.iter().any(|&(x, a, _)| a && x == f)
                    && !touched.iter().any(|&(x, _)| x == f)
                {
                    touched.push((f, -1.0));
                    consumed[f as usize] = true;
                }
            }
            for (f, c) in touched {
                rows[f as usize].push((i as u32, c));
            }
            pres.push(pre);
        }
        let mut wanted = vec![false; n];
        for &f in goal {
            wanted[f as usize] = true;
        }
        let mut producer = vec![false; count];
        let rows: Vec<_> = (0..n)
            .filter(|&f| wanted[f] || consumed[f])
            .map(|f| {
                for &(i, c) in &rows[f] {
                    producer[i as usize] |= c > 0.0;
                }
                (f, wanted[f], std::mem::take(&mut rows[f]))
            })
            .collect();
        StateEquation {
            rows,
            producer,
            pre: pres,
            sure_adds,
            moves_from,
            adders: Flat::from_lists(&adders),
            adds,
            requirers: Flat::from_lists(&requirers),
            firsts: true,
        }
    }

    /// Whether `bound` adds first-achiever landmarks to the ones it is given: A* turns them
    /// off where they say nothing more at the start, since finding them costs time at every
    /// state (IPC-2014 childsnack: a fifth more per LP).
    pub fn set_first_achievers(&mut self, on: bool) {
        self.firsts = on;
    }

    /// The first-achiever landmark of a landmark `l` from the state where `holds` says which
    /// fluents are true, when it says more than `l` (LAMA's landmarks are read for their
    /// first achievers the same way; Richter and Westphal 2010):
    ///
    /// - F₀ is the fluents that `l`'s actions add unconditionally and that are false now.
    ///   Every action of `l` must add one (else `None`), so some fluent of F₀ becomes true
    ///   in every plan.
    /// - F grows from F₀ by the fluents, false now, that an adder of one of F's fluents
    ///   moves away from (requires and deletes: the values a fluent comes from).
    /// - F is false now and some fluent of it becomes true in every plan, so the action that
    ///   first makes one true requires none of F: every plan runs one of the actions that
    ///   add a fluent of F and require none.
    ///
    /// This is what sees a round trip: serving at table 1 needs a tray there, a tray gets to
    /// a table first from the kitchen (F is the tray at any table), and the state equation
    /// alone lets a tray go table 1 → 2 → 1 without ever leaving the kitchen.
    fn first_achievers(&self, holds: &dyn Fn(usize) -> bool, l: &[u32]) -> Option<Vec<u32>> {
        let mut in_f = vec![false; self.adders.len()];
        let mut queue: Vec<FluentId> = Vec::new();
        for &a in l {
            let mut any = false;
            for &f in self.sure_adds.get(a as usize) {
                if !holds(f as usize) {
                    any = true;
                    if !in_f[f as usize] {
                        in_f[f as usize] = true;
                        queue.push(f);
                    }
                }
            }
            if !any {
                return None; // an action of l may add nothing new: no fluent landmark
            }
        }
        while let Some(f) = queue.pop() {
            for &a in self.adders.get(f as usize) {
                for &p in self.moves_from.get(a as usize) {
                    if !in_f[p as usize] && !holds(p as usize) {
                        in_f[p as usize] = true;
                        queue.push(p);
                    }
                }
            }
        }
        let mut first: Vec<u32> = Vec::new();
        for (f, _) in in_f.iter().enumerate().filter(|&(_, &x)| x) {
            for &a in self.adders.get(f) {
                if !self.pre.get(a as usize).iter().any(|&p| in_f[p as usize]) {
                    first.push(a);
                }
            }
        }
        first.sort_unstable();
        first.dedup();
        let mut sorted = l.to_vec();
        sorted.sort_unstable();
        (first != sorted).then_some(first)
    }

    /// The first-achiever landmarks that `bound` adds to `landmarks` from the state where
    /// `holds` says which fluents are true: each landmark's ([`StateEquation::first_achievers`]),
    /// once each, without those that hold all of some landmark's actions (such a one says
    /// nothing that landmark does not).
    pub fn first_achiever_landmarks(
        &self,
        holds: &dyn Fn(usize) -> bool,
        landmarks: &[Vec<u32>],
    ) -> Vec<Vec<u32>> {
        let mut firsts: Vec<Vec<u32>> = landmarks
            .iter()
            .filter_map(|l| self.first_achievers(holds, l))
            .collect();
        firsts.sort_unstable();
        firsts.dedup();
        firsts.retain(|f| {
            !landmarks
                .iter()
                .any(|l| l.iter().all(|a| f.binary_search(a).is_ok()))
        });
        firsts
    }

    /// The actions that may run from the state where `holds` says which fluents are true, by
    /// relaxed reachability (every add counts, no delete does: an over-approximation, so an
    /// action left out can never run from there).
    fn reachable(&self, holds: &dyn Fn(usize) -> bool) -> Vec<bool> {
        let mut reached: Vec<bool> = (0..self.adders.len()).map(holds).collect();
        let mut queue: Vec<usize> = (0..reached.len()).filter(|&f| reached[f]).collect();
        let mut missing: Vec<u32> = (0..self.pre.len())
            .map(|a| self.pre.get(a).len() as u32)
            .collect();
        let mut on = vec![false; missing.len()];
        // The actions with every required fluent reached, their adds reached in turn.
        let mut ready: Vec<usize> = (0..missing.len()).filter(|&a| missing[a] == 0).collect();
        loop {
            while let Some(a) = ready.pop() {
                on[a] = true;
                for &g in self.adds.get(a) {
                    if !reached[g as usize] {
                        reached[g as usize] = true;
                        queue.push(g as usize);
                    }
                }
            }
            let Some(f) = queue.pop() else { break };
            for &a in self.requirers.get(f) {
                let m = &mut missing[a as usize];
                *m -= 1;
                if *m == 0 {
                    ready.push(a as usize);
                }
            }
        }
        on
    }

    /// The bound from the state where `holds(f)` says which fluents are true, with
    /// `landmarks` (sets of actions of which every plan from there uses one), solved within
    /// `time`.
    pub fn bound(
        &self,
        holds: impl Fn(usize) -> bool,
        landmarks: &[Vec<u32>],
        time: std::time::Duration,
    ) -> Counted {
        use microlp::{ComparisonOp, OptimizationDirection, Problem};
        let mut lp = Problem::new(OptimizationDirection::Minimize);
        // An action that can never run from here (relaxed reachability) gets no column: the
        // bound can only rise, and stays admissible. On IPC-2014 childsnack most ground
        // actions use a bread, a filling or a sandwich name already used up; their consumed
        // rows forced them to 0, so the estimates are the same, and the LP is a third.
        let reach = self.reachable(&holds);
        let dead = |a: usize| !reach[a];
        let mut var: Vec<Option<microlp::Variable>> = self
            .producer
            .iter()
            .enumerate()
            .map(|(a, &p)| (p && !dead(a)).then(|| lp.add_var(1.0, (0.0, f64::INFINITY))))
            .collect();
        let firsts = if self.firsts {
            self.first_achiever_landmarks(&holds, landmarks)
        } else {
            Vec::new()
        };
        for l in landmarks.iter().chain(&firsts) {
            for &a in l {
                if var[a as usize].is_none() && !dead(a as usize) {
                    var[a as usize] = Some(lp.add_var(1.0, (0.0, f64::INFINITY)));
                }
            }
        }
        let mut any = false;
        let mut terms = Vec::new();
        for (f, wanted, row) in &self.rows {
            let need = f64::from(u8::from(*wanted)) - f64::from(u8::from(holds(*f)));
            terms.clear();
            terms.extend(
                row.iter()
                    .filter_map(|&(i, c)| var[i as usize].map(|v| (v, c))),
            );
            if terms.iter().all(|&(_, c)| c > 0.0) && need <= 0.0 {
                continue; // x = 0 meets it
            }
            if terms.is_empty() {
                return Counted::Infeasible; // nothing can make it true
            }
            lp.add_constraint(terms.as_slice(), ComparisonOp::Ge, need);
            any = true;
        }
        for l in landmarks.iter().chain(&firsts) {
            terms.clear();
            terms.extend(l.iter().filter_map(|&a| var[a as usize].map(|v| (v, 1.0))));
            if terms.is_empty() {
                return Counted::Infeasible; // every action of the landmark can never run
            }
            lp.add_constraint(terms.as_slice(), ComparisonOp::Ge, 1.0);
            any = true;
        }
        if !any {
            return Counted::Bound(0);
        }
        lp.set_time_limit(time);
        match lp.solve() {
            Ok(out) if out.is_optimal() => match out.solution() {
                // An optimum within the solver's tolerance: round up what is clearly above an
                // integer, never what is only noise above one.
                Some(s) => Counted::Bound((s.objective() - 1e-3).ceil().max(0.0) as usize),
                None => Counted::Unknown,
            },
            Err(microlp::Error::Infeasible) => Counted::Infeasible,
            _ => Counted::Unknown,
        }
    }
}

/// Lists of ids in one buffer: list i is `items[start[i]..start[i + 1]]`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Flat {
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Flat {
    pub(crate) fn from_lists(lists: &[Vec<u32>]) -> Flat {
        let mut f = Flat {
            start: Vec::with_capacity(lists.len() + 1),
            items: Vec::with_capacity(lists.iter().map(Vec::len).sum()),
        };
        for l in lists {
            f.push(l.iter().copied());
        }
        f
    }

    /// Appends a list.
    pub(crate) fn push(&mut self, items: impl IntoIterator<Item = u32>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        self.items.extend(items);
        self.start.push(self.items.len() as u32);
    }

    pub(crate) fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    #[inline]
    pub(crate) fn get(&self, i: usize) -> &[u32] {
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// A delete-relaxed task with unit-cost operators over facts `0..n`, on which LM-cut is
/// computed from any set of true facts (castl's A* evaluates it state by state). Inside,
/// two facts are added: the goal fact, reached at no cost from the goal's facts, and an
/// always-true fact that stands as the precondition of operators without one.
#[derive(Debug, Clone)]
pub struct Relaxed {
    n_facts: usize,
    goal: usize,
    always: usize,
    pre: Vec<Vec<usize>>,
    add: Vec<Vec<usize>>,
    cost: Vec<u32>,
    /// The operators with each fact as a precondition.
    pre_of: Vec<Vec<usize>>,
    achievers: Vec<Vec<usize>>,
}

impl Relaxed {
    /// Operators as (precondition facts, added facts), each of cost 1, and the goal's facts.
    pub fn new(n: usize, ops: Vec<(Vec<usize>, Vec<usize>)>, goal_facts: Vec<usize>) -> Relaxed {
        let (goal, always) = (n, n + 1);
        let mut pre = Vec::with_capacity(ops.len() + 1);
        let mut add = Vec::with_capacity(ops.len() + 1);
        let mut cost = Vec::with_capacity(ops.len() + 1);
        let nonempty = |v: Vec<usize>| if v.is_empty() { vec![always] } else { v };
        for (p, a) in ops {
            pre.push(nonempty(p));
            add.push(a);
            cost.push(1);
        }
        pre.push(nonempty(goal_facts));
        add.push(vec![goal]);
        cost.push(0);
        let n_facts = n + 2;
        let mut pre_of = vec![Vec::new(); n_facts];
        for (a, ps) in pre.iter().enumerate() {
            for &p in ps {
                pre_of[p].push(a);
            }
        }
        let mut achievers: Vec<Vec<usize>> = vec![Vec::new(); n_facts];
        for (a, qs) in add.iter().enumerate() {
            for &q in qs {
                achievers[q].push(a);
            }
        }
        Relaxed {
            n_facts,
            goal,
            always,
            pre,
            add,
            cost,
            pre_of,
            achievers,
        }
    }

    /// h^max of every fact under `cost`, and each reached operator's precondition choice
    /// (a precondition of maximal h^max).
    fn hmax(&self, init: &[usize], cost: &[u32], h: &mut [u32], pcf: &mut [usize]) {
        h.fill(INF);
        pcf.fill(usize::MAX);
        let mut unsat: Vec<usize> = self.pre.iter().map(Vec::len).collect();
        let mut heap = BinaryHeap::new();
        for &f in init.iter().chain([&self.always]) {
            if h[f] != 0 {
                h[f] = 0;
                heap.push(Reverse((0u32, f)));
            }
        }
        while let Some(Reverse((d, f))) = heap.pop() {
            if d > h[f] {
                continue;
            }
            for &a in &self.pre_of[f] {
                unsat[a] -= 1;
                if unsat[a] > 0 {
                    continue;
                }
                // Facts leave the heap in order of h^max: the last precondition is a
                // maximal one.
                pcf[a] = f;
                let nd = d + cost[a];
                for &q in &self.add[a] {
                    if nd < h[q] {
                        h[q] = nd;
                        heap.push(Reverse((nd, q)));
                    }
                }
            }
        }
    }

    /// LM-cut from the facts `init` (true), stopping at the deadline with what the rounds
    /// so far found: `None` when the goal is unreachable even ignoring deletes.
    pub fn lmcut(&self, init: &[usize], deadline: Option<std::time::Instant>) -> Option<usize> {
        self.lmcut_cuts(init, &until(deadline), &mut |_| {})
    }

    /// LM-cut, telling `cut` each landmark it finds: a set of operators of which every
    /// relaxed plan, and so every plan, uses one (the operator-counting constraint
    /// `Σ count ≥ 1` of Pommerening et al. 2014). `halted` is asked before each round (one
    /// h_max over every operator; the 500-block blocksworld's initial state takes hundreds,
    /// tens of seconds in all): once it says so, the rounds so far are the answer, still a
    /// lower bound.
    pub fn lmcut_cuts(
        &self,
        init: &[usize],
        halted: &dyn Fn() -> bool,
        on_cut: &mut dyn FnMut(&[usize]),
    ) -> Option<usize> {
        let n_ops = self.pre.len();
        let mut cost = self.cost.clone();
        let mut h = vec![INF; self.n_facts];
        let mut pcf = vec![usize::MAX; n_ops];
        let mut init: Vec<usize> = init.to_vec();
        init.push(self.always);
        let mut total = 0usize;
        let mut zone = vec![false; self.n_facts];
        let mut reached = vec![false; self.n_facts];
        let mut in_cut = vec![false; n_ops];
        let mut by_pcf: Vec<Vec<usize>> = vec![Vec::new(); self.n_facts];
        loop {
            if total > 0 && halted() {
                return Some(total);
            }
            self.hmax(&init, &cost, &mut h, &mut pcf);
            match h[self.goal] {
                INF => return None,
                0 => return Some(total),
                _ => {}
            }
            // The goal zone: facts from which the goal is reached by zero-cost operators
            // in the justification graph.
            zone.fill(false);
            zone[self.goal] = true;
            let mut stack = vec![self.goal];
            while let Some(q) = stack.pop() {
                for &a in &self.achievers[q] {
                    let p = pcf[a];
                    if p != usize::MAX && cost[a] == 0 && !zone[p] {
                        zone[p] = true;
                        stack.push(p);
                    }
                }
            }
            // From the initial facts, without entering the zone: the operators that step
            // into it are the cut.
            for v in &mut by_pcf {
                v.clear();
            }
            for (a, &p) in pcf.iter().enumerate() {
                if p != usize::MAX {
                    by_pcf[p].push(a);
                }
            }
            reached.fill(false);
            in_cut.fill(false);
            let mut stack: Vec<usize> = init.clone();
            for &f in &init {
                reached[f] = true;
            }
            let mut cut = Vec::new();
            while let Some(p) = stack.pop() {
                for &a in &by_pcf[p] {
                    for &q in &self.add[a] {
                        if zone[q] {
                            if !in_cut[a] {
                                in_cut[a] = true;
                                cut.push(a);
                            }
                        } else if !reached[q] {
                            reached[q] = true;
                            stack.push(q);
                        }
                    }
                }
            }
            let m = cut.iter().map(|&a| cost[a]).min().unwrap_or(0);
            if m == 0 {
                // Cannot happen (a zero-cost operator into the zone would have put its
                // precondition in the zone); stop rather than loop.
                return Some(total);
            }
            total += m as usize;
            on_cut(&cut);
            for a in cut {
                cost[a] -= m;
            }
        }
    }
}

/// Whether `deadline` has passed, as a question LM-cut can ask (never, without one).
fn until(deadline: Option<std::time::Instant>) -> impl Fn() -> bool {
    move || deadline.is_some_and(|d| std::time::Instant::now() >= d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::{GroundAction, GroundEffect};
    use crate::ir::{ActionId, GroundAtom, PredId};

    /// A chain task: fluent i+1 needs fluent i; the goal is the last and the first of two
    /// independent chains, so the bound is the sum of both lengths.
    fn chains(a: usize, b: usize) -> Grounded {
        let n = a + b + 2;
        let fluents: Vec<GroundAtom> = (0..n)
            .map(|i| GroundAtom {
                pred: PredId(i as u32),
                args: vec![],
            })
            .collect();
        let mut init = vec![false; n];
        init[0] = true;
        init[a + 1] = true;
        let mut actions = Vec::new();
        let step = |from: usize, to: usize| GroundAction {
            schema: ActionId(0),
            args: vec![],
            name: format!("(go{from})"),
            pre: Prop::Lit(from as u32, true),
            effects: vec![
                GroundEffect {
                    cond: Prop::True,
                    fluent: to as u32,
                    add: true,
                },
                GroundEffect {
                    cond: Prop::True,
                    fluent: from as u32,
                    add: false,
                },
            ],
            cost: 1.0,
        };
        for i in 0..a {
            actions.push(step(i, i + 1));
        }
        for i in a + 1..a + 1 + b {
            actions.push(step(i, i + 1));
        }
        Grounded {
            fluent_names: (0..n).map(|i| format!("f{i}")).collect(),
            fluents,
            init,
            action_names: actions.iter().map(|x| x.name.clone()).collect(),
            actions,
            goal: Prop::And(vec![
                Prop::Lit(a as u32, true),
                Prop::Lit((n - 1) as u32, true),
            ]),
            constraints: vec![],
            stats: Default::default(),
        }
    }

    #[test]
    fn independent_chains_add_up() {
        // h^max alone would say max(3, 5) = 5; LM-cut finds all 8 landmarks.
        assert_eq!(lower_bound(&chains(3, 5)), Some(8));
        assert_eq!(lower_bound(&chains(0, 2)), Some(2));
    }

    #[test]
    fn a_deadline_gives_a_partial_bound() {
        // One round past the deadline: a bound, not the whole sum.
        let lb = lower_bound_until(&chains(3, 5), Some(std::time::Instant::now()));
        assert_eq!(lb, Some(1));
    }

    #[test]
    fn the_state_equation_counts_each_chain_step() {
        // Each step consumes the fluent before it: 3 + 5 actions, as LM-cut says.
        assert_eq!(state_equation(&chains(3, 5), None), Counted::Bound(8));
        let mut g = chains(2, 2);
        g.actions.truncate(1);
        assert_eq!(state_equation(&g, None), Counted::Infeasible);
    }

    #[test]
    fn an_action_that_can_never_run_from_a_state_gets_no_column_there() {
        // Fluents: goal 0, key 1 (no action adds it), m 2, pass 3. `open` needs the pass (and
        // keeps it) and reaches the goal; `cut` needs the key and gives the pass; `make`
        // gives m, which `use` spends for the goal. Without the key or the pass, `open` can
        // never run: 2 actions, where its column alone would say 1 (the LP counts no pass).
        let (goal, key, m, pass) = (0u32, 1u32, 2u32, 3u32);
        let se = StateEquation::new(
            4,
            vec![
                (vec![pass], vec![(goal, true, true)]),
                (vec![], vec![(m, true, true)]),
                (vec![m], vec![(goal, true, true), (m, false, true)]),
                (vec![key], vec![(pass, true, true)]),
            ],
            &[goal],
        );
        let second = std::time::Duration::from_secs(1);
        assert_eq!(se.bound(|_| false, &[], second), Counted::Bound(2));
        for given in [key, pass] {
            let holds = |f: usize| f == given as usize;
            assert_eq!(se.bound(holds, &[], second), Counted::Bound(1), "{given}");
        }
        // A landmark of actions that can never run leaves no plan.
        assert_eq!(se.bound(|_| false, &[vec![0]], second), Counted::Infeasible);
        assert_eq!(
            se.bound(|_| false, &[vec![0, 3]], second),
            Counted::Infeasible
        );
    }

    #[test]
    fn landmarks_and_counts_together_say_more_than_either() {
        // Fluents: token, at, served1, served2. `make` gives a token, `move` gives `at`; each
        // `serve` needs `at` (kept) and a token (used up). The state equation counts two
        // makes and two serves (4) but not the move; LM-cut sees one make, the move and both
        // serves (4); operator counting sees all 5 the plan needs.
        let (token, at) = (0u32, 1u32);
        let eff = |fluent: u32, add: bool| GroundEffect {
            cond: Prop::True,
            fluent,
            add,
        };
        let act = |name: &str, pre: Prop, effects: Vec<GroundEffect>| GroundAction {
            schema: ActionId(0),
            args: vec![],
            name: name.into(),
            pre,
            effects,
            cost: 1.0,
        };
        let serve = |name: &str, goal: u32| {
            act(
                name,
                Prop::And(vec![Prop::Lit(token, true), Prop::Lit(at, true)]),
                vec![eff(goal, true), eff(token, false)],
            )
        };
        let actions = vec![
            act("make", Prop::True, vec![eff(token, true)]),
            act("move", Prop::True, vec![eff(at, true)]),
            serve("serve1", 2),
            serve("serve2", 3),
        ];
        let g = Grounded {
            fluent_names: (0..4).map(|i| format!("f{i}")).collect(),
            fluents: (0..4)
                .map(|i| GroundAtom {
                    pred: PredId(i),
                    args: vec![],
                })
                .collect(),
            init: vec![false; 4],
            action_names: actions.iter().map(|x| x.name.clone()).collect(),
            actions,
            goal: Prop::And(vec![Prop::Lit(2, true), Prop::Lit(3, true)]),
            constraints: vec![],
            stats: Default::default(),
        };
        assert_eq!(state_equation(&g, None), Counted::Bound(4));
        assert_eq!(lower_bound(&g), Some(5));
    }

    #[test]
    fn a_round_trip_is_counted_from_where_it_starts() {
        // A tray at the kitchen (fluent 0) serves at tables 1 and 2 (fluents 1, 2; `serve`
        // needs the tray there and keeps it) and must end at the kitchen: 5 actions (out,
        // serve, across, serve, back). LM-cut sees 4 (in the relaxation the tray never
        // leaves). The state equation with its landmarks lets the tray go 1 → 2 → 1 and
        // never leave the kitchen (4 as well); a tray at a table got there first from the
        // kitchen, so a move out of the kitchen is a landmark, and a way back follows.
        let eff = |fluent: u32, add: bool| GroundEffect {
            cond: Prop::True,
            fluent,
            add,
        };
        let act = |name: String, pre: u32, effects: Vec<GroundEffect>| GroundAction {
            schema: ActionId(0),
            args: vec![],
            name,
            pre: Prop::Lit(pre, true),
            effects,
            cost: 1.0,
        };
        let mut actions = Vec::new();
        for p in 0..3u32 {
            for q in (0..3u32).filter(|&q| q != p) {
                actions.push(act(
                    format!("move{p}{q}"),
                    p,
                    vec![eff(p, false), eff(q, true)],
                ));
            }
        }
        actions.push(act("serve1".into(), 1, vec![eff(3, true)]));
        actions.push(act("serve2".into(), 2, vec![eff(4, true)]));
        let mut init = vec![false; 5];
        init[0] = true;
        let g = Grounded {
            fluent_names: (0..5).map(|i| format!("f{i}")).collect(),
            fluents: (0..5)
                .map(|i| GroundAtom {
                    pred: PredId(i),
                    args: vec![],
                })
                .collect(),
            init,
            action_names: actions.iter().map(|x| x.name.clone()).collect(),
            actions,
            goal: Prop::And(vec![
                Prop::Lit(0, true),
                Prop::Lit(3, true),
                Prop::Lit(4, true),
            ]),
            constraints: vec![],
            stats: Default::default(),
        };
        assert_eq!(lower_bound(&g), Some(5));
        // Actions: move01 move02 move10 move12 move20 move21 serve1 serve2.
        let se = StateEquation::new(
            5,
            g.actions.iter().map(|a| {
                (
                    a.pre.required(),
                    a.effects.iter().map(|e| (e.fluent, e.add, true)).collect(),
                )
            }),
            &g.goal.required(),
        );
        let at = |s: &'static [usize]| move |f: usize| s.contains(&f);
        // The moves into table 1 (move01, move21): first from the kitchen.
        assert_eq!(se.first_achievers(&at(&[0]), &[0, 5]), Some(vec![0, 1]));
        // With the tray at table 2, the first move into table 1 or the kitchen leaves it.
        assert_eq!(se.first_achievers(&at(&[2]), &[0, 5]), Some(vec![4, 5]));
        // A landmark whose actions may add nothing new has no first achievers.
        assert_eq!(se.first_achievers(&at(&[0, 3]), &[6]), None);
        // LM-cut's landmarks, and what the LP makes of them with and without.
        let ops: Vec<(Vec<usize>, Vec<usize>)> = g
            .actions
            .iter()
            .map(|a| {
                let pre = a.pre.required().into_iter().map(|f| f as usize).collect();
                (pre, a.adds().into_iter().map(|f| f as usize).collect())
            })
            .collect();
        let relaxed = Relaxed::new(5, ops, vec![0, 3, 4]);
        let mut landmarks: Vec<Vec<u32>> = Vec::new();
        let lm = relaxed.lmcut_cuts(&[0], &|| false, &mut |cut| {
            landmarks.push(cut.iter().filter(|&&o| o < 8).map(|&o| o as u32).collect())
        });
        assert_eq!(lm, Some(4));
        // Asked to stop after its first round, LM-cut answers with that round's cut: less,
        // and still a lower bound.
        let asked = std::cell::Cell::new(0);
        let halted = || {
            asked.set(asked.get() + 1);
            true
        };
        let mut cuts = 0;
        let cut_short = relaxed.lmcut_cuts(&[0], &halted, &mut |_| cuts += 1);
        assert_eq!((cut_short, cuts, asked.get()), (Some(1), 1, 1));
        let time = std::time::Duration::from_secs(5);
        let mut se = se;
        se.set_first_achievers(false);
        assert_eq!(se.bound(at(&[0]), &landmarks, time), Counted::Bound(4));
        se.set_first_achievers(true);
        assert_eq!(se.bound(at(&[0]), &landmarks, time), Counted::Bound(5));
    }

    #[test]
    fn an_unreachable_goal_has_no_bound() {
        let mut g = chains(2, 2);
        g.actions.truncate(1);
        assert_eq!(lower_bound(&g), None);
    }
}
