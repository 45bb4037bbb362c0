//! Greedy action elimination (Fink and Yang 1992; Nakhost and Müller 2010): a plan found by
//! a greedy search or at a long SAT horizon often holds detours (pick a block up, put it
//! down). Each action in turn is dropped, with every later action that then no longer
//! applies; the cut is kept when the goal (and what the compiled constraints require at the
//! end) still holds. On the compiled task the monitors are fluents, so a cut that breaks a
//! constraint breaks a precondition or the goal, and is not kept.

use super::Control;
use super::space::{
    NONE, Successors, Unseen, holds, initial, is_goal, state_hash, step, steps_taken,
};
use crate::back::classical::Compiled;
use rustc_hash::FxHashMap;

/// `plan` (ground action indices) with redundant actions removed, or `None` when it does
/// not run on the compiled task to the goal (then it is not castl's to shorten). Stops
/// early, keeping what was cut so far, when `ctl` halts.
pub fn shorten(c: &Compiled, plan: &[usize], ctl: &Control) -> Option<Vec<usize>> {
    let mut steps = compiled_steps(c, plan)?;
    let words = super::space::words(c.names.len());
    let mut next = Vec::with_capacity(words);
    trace(c, &steps, words, |_| {})?;
    // `before`: the state before steps[i].
    let mut before = initial(c, words);
    let mut trial = Vec::with_capacity(words);
    let mut kept: Vec<u32> = Vec::with_capacity(steps.len());
    let mut i = 0;
    while i < steps.len() {
        if ctl.halted() {
            break;
        }
        trial.clear();
        trial.extend_from_slice(&before);
        kept.clear();
        for &b in &steps[i + 1..] {
            let a = &c.actions[b as usize];
            if holds(&a.pre, &trial) && step(c, a, &trial, &mut next) {
                std::mem::swap(&mut trial, &mut next);
                kept.push(b);
            }
        }
        if is_goal(c, &trial) {
            steps.truncate(i);
            steps.extend_from_slice(&kept);
            continue;
        }
        // The plan runs (`trace` above): each of its states keeps the clock.
        step(c, &c.actions[steps[i] as usize], &before, &mut next);
        std::mem::swap(&mut before, &mut next);
        i += 1;
    }
    Some(
        steps
            .into_iter()
            .map(|a| c.actions[a as usize].ground)
            .collect(),
    )
}

/// Plan neighbourhood graph search (Nakhost and Müller 2010): the states of `plan` and every
/// state within a few actions of them, breadth first from all of them at once until
/// `budget` states are held; then the shortest path from the initial state to a goal state
/// through those states alone. It is never longer than `plan` (whose states are all held),
/// and is shorter when a detour of the plan has a shortcut near it. `None` when the plan
/// does not run on the compiled task or `ctl` halts.
pub fn neighbourhood(
    c: &Compiled,
    plan: &[usize],
    budget: usize,
    ctl: &Control,
) -> Option<Neighbourhood> {
    neighbourhood_with(c, &Successors::new(c), plan, budget, ctl)
}

/// What [`neighbourhood`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Neighbourhood {
    /// The shortest plan through the neighbourhood (ground action indices).
    pub plan: Vec<usize>,
    /// Whether the neighbourhood closed before the budget: it holds every state reachable
    /// from the initial one (which is among the plan's; with a clock, every one fewer steps
    /// in than the plan is long), so `plan` is a shortest plan.
    pub whole: bool,
    /// The states it held.
    pub states: usize,
}

/// [`neighbourhood`] with the successor index of `c` already built (the search has one).
pub(super) fn neighbourhood_with(
    c: &Compiled,
    succ: &Successors,
    plan: &[usize],
    budget: usize,
    ctl: &Control,
) -> Option<Neighbourhood> {
    use std::collections::VecDeque;
    let steps = compiled_steps(c, plan)?;
    // Room for the whole neighbourhood at once (up to the search's own cap): grown by
    // doubling, the nodes and the table would hold up to twice what they use, and three
    // times while a vector is copied.
    let room = budget.min(super::neighbourhood_states(c)) + plan.len() + 1;
    let words = super::space::words(c.names.len());
    let mut v = Held::new(c, words, room);
    let mut s = Vec::with_capacity(words);
    let mut next = Vec::with_capacity(words);
    let mut queue: VecDeque<u32> = VecDeque::with_capacity(room);
    // Every state of the plan, the initial one first (node 0).
    trace(c, &steps, words, |s| {
        if let Err(at) = v.find(s) {
            queue.push_back(v.insert_root(s, at));
        }
    })?;
    let root = 0;
    // Grow the neighbourhood breadth first from the plan's states.
    let mut apps = Vec::new();
    let mut tick = 0u32;
    let mut whole = true;
    'grow: while let Some(id) = queue.pop_front() {
        tick = tick.wrapping_add(1);
        if tick.is_multiple_of(256) && ctl.halted() {
            return None;
        }
        v.expand(id, &mut s);
        succ.applicable(c, &s, &mut apps);
        for (k, &a) in apps.iter().enumerate() {
            // A state may have a million successors (a schema with three free parameters
            // over 115 objects): the clock is read within an expansion too.
            if k % 1024 == 1023 && ctl.halted() {
                return None;
            }
            // A state the clock shows to be as many steps in as the plan is on no shorter
            // plan: without this, a clock that counts up to a large deadline (or an
            // `always-within` run) makes every step count a state of its own.
            if !step(c, &c.actions[a as usize], &s, &mut next)
                || steps_taken(c, &next) >= steps.len() as u64
            {
                continue;
            }
            if let Err(at) = v.find(&next) {
                queue.push_back(v.insert(at, id, a));
                if v.len() >= budget {
                    whole = false;
                    break 'grow;
                }
            }
        }
    }
    // Breadth first from the initial state through the neighbourhood alone.
    let n = v.len();
    let mut parent: Vec<(u32, u32)> = vec![(NONE, NONE); n];
    let mut seen = vec![false; n];
    seen[root as usize] = true;
    queue.clear();
    queue.push_back(root);
    while let Some(id) = queue.pop_front() {
        tick = tick.wrapping_add(1);
        if tick.is_multiple_of(256) && ctl.halted() {
            return None;
        }
        v.expand(id, &mut s);
        if is_goal(c, &s) {
            let mut out = Vec::new();
            let mut at = id;
            while parent[at as usize].0 != NONE {
                let (p, a) = parent[at as usize];
                out.push(c.actions[a as usize].ground);
                at = p;
            }
            out.reverse();
            return Some(Neighbourhood {
                plan: out,
                whole,
                states: n,
            });
        }
        succ.applicable(c, &s, &mut apps);
        for (k, &a) in apps.iter().enumerate() {
            if k % 1024 == 1023 && ctl.halted() {
                return None;
            }
            if !step(c, &c.actions[a as usize], &s, &mut next) {
                continue;
            }
            if let Ok(w) = v.find(&next)
                && !seen[w as usize]
            {
                seen[w as usize] = true;
                parent[w as usize] = (id, a);
                queue.push_back(w);
            }
        }
    }
    // Not reached: the plan's own states lead to the goal.
    None
}

/// The states of a plan neighbourhood, each held as the way to it: a state of the plan in
/// full, any other as the node it was reached from and the action, made again by replaying
/// those actions from the plan's state. Around a plan every state is a few actions from it,
/// so a replay is short, and a state costs its link (12 bytes) and its slot in the table
/// instead of its words as well: on blocksworld instance-30 (16 words a state) about 60
/// bytes instead of 190, on instance-60 (58 words) 60 instead of 520.
///
/// The state a node was reached from is kept after the node is made again (`memo`): the
/// breadth-first queue takes the states reached from one node one after the other, so each
/// is one action from the memo, and so are the successors most often found held again
/// (the state an inverse action leads back to, a sibling).
struct Held<'c> {
    c: &'c Compiled,
    words: usize,
    /// The plan's states, in full, one after the other.
    roots: Vec<u64>,
    links: Vec<Link>,
    /// A state's hash to the last node with it; the others are chained through `Link::next`.
    table: FxHashMap<u64, u32>,
    /// The node whose state `memo` is (`NONE`: none).
    memo_id: u32,
    memo: Vec<u64>,
    /// Replay scratch: the actions back to a known state, a state, and a state compared.
    path: Vec<u32>,
    other: Vec<u64>,
    probe: Vec<u64>,
}

#[derive(Debug, Clone, Copy)]
struct Link {
    /// The node this state was reached from (`NONE` for a state of the plan).
    from: u32,
    /// The compiled action from `from`, or for a state of the plan its place in `roots`.
    action: u32,
    /// The next node with the same hash.
    next: u32,
}

impl<'c> Held<'c> {
    fn new(c: &'c Compiled, words: usize, room: usize) -> Held<'c> {
        Held {
            c,
            words,
            roots: Vec::new(),
            links: Vec::with_capacity(room),
            table: FxHashMap::with_capacity_and_hasher(room, Default::default()),
            memo_id: NONE,
            memo: Vec::with_capacity(words),
            path: Vec::new(),
            other: Vec::with_capacity(words),
            probe: Vec::with_capacity(words),
        }
    }

    fn len(&self) -> usize {
        self.links.len()
    }

    /// The state of node `id`, replayed into `out` from the memo or from the plan's state.
    fn replay(&mut self, id: u32, out: &mut Vec<u64>) {
        self.path.clear();
        let mut at = id;
        out.clear();
        loop {
            if at == self.memo_id {
                out.extend_from_slice(&self.memo);
                break;
            }
            let l = self.links[at as usize];
            if l.from == NONE {
                let r = l.action as usize * self.words;
                out.extend_from_slice(&self.roots[r..r + self.words]);
                break;
            }
            self.path.push(l.action);
            at = l.from;
        }
        // Every link is a step that kept the clock (only those are held).
        for &a in self.path.iter().rev() {
            step(self.c, &self.c.actions[a as usize], out, &mut self.other);
            std::mem::swap(out, &mut self.other);
        }
    }

    /// The state of node `id` into `out`, to expand it: the state it was reached from
    /// becomes the memo.
    fn expand(&mut self, id: u32, out: &mut Vec<u64>) {
        let from = self.links[id as usize].from;
        if from == NONE {
            return self.replay(id, out);
        }
        if from != self.memo_id {
            // Replayed into the scratch (the replay may start from the memo), then swapped in.
            let mut fresh = std::mem::take(&mut self.probe);
            self.replay(from, &mut fresh);
            std::mem::swap(&mut self.memo, &mut fresh);
            self.probe = fresh;
            self.memo_id = from;
        }
        let a = self.links[id as usize].action;
        step(self.c, &self.c.actions[a as usize], &self.memo, out);
    }

    /// The node holding state `s`, if it is held; otherwise its hash, for [`Held::insert`].
    fn find(&mut self, s: &[u64]) -> Result<u32, Unseen> {
        // The state an inverse action of the last expanded one leads back to: no replay.
        if self.memo_id != NONE && self.memo == s {
            return Ok(self.memo_id);
        }
        let h = state_hash(s);
        let Some(&first) = self.table.get(&h) else {
            return Err(Unseen(h));
        };
        let mut probe = std::mem::take(&mut self.probe);
        let mut found = Err(Unseen(h));
        let mut id = first;
        while id != NONE {
            self.replay(id, &mut probe);
            if probe == s {
                found = Ok(id);
                break;
            }
            id = self.links[id as usize].next;
        }
        self.probe = probe;
        found
    }

    /// Holds the state [`Held::find`] did not find (`at`), reached from node `from` by
    /// compiled action `action` (`NONE`, and its place in `roots`, for a state of the plan).
    fn insert(&mut self, at: Unseen, from: u32, action: u32) -> u32 {
        let id = self.links.len() as u32;
        let slot = self.table.entry(at.0).or_insert(NONE);
        let next = *slot;
        *slot = id;
        self.links.push(Link { from, action, next });
        id
    }

    /// Holds a state of the plan that [`Held::find`] did not find (`at`), in full.
    fn insert_root(&mut self, s: &[u64], at: Unseen) -> u32 {
        let r = (self.roots.len() / self.words) as u32;
        self.roots.extend_from_slice(s);
        self.insert(at, NONE, r)
    }
}

/// Runs compiled steps from the initial state, showing `visit` every state on the way
/// (the initial one first); the final state, or `None` when a precondition or the goal
/// fails.
fn trace(
    c: &Compiled,
    steps: &[u32],
    words: usize,
    mut visit: impl FnMut(&[u64]),
) -> Option<Vec<u64>> {
    let mut s = initial(c, words);
    let mut next = Vec::with_capacity(words);
    visit(&s);
    for &a in steps {
        let a = &c.actions[a as usize];
        if !holds(&a.pre, &s) || !step(c, a, &s, &mut next) {
            return None;
        }
        std::mem::swap(&mut s, &mut next);
        visit(&s);
    }
    is_goal(c, &s).then_some(s)
}

/// Whether `plan` (ground action indices) runs on `c` to its goal.
pub(super) fn runs(c: &Compiled, plan: &[usize]) -> bool {
    compiled_steps(c, plan)
        .and_then(|steps| trace(c, &steps, super::space::words(c.names.len()), |_| {}))
        .is_some()
}

/// The compiled actions of a plan of ground actions (`None`: one of them was compiled away).
fn compiled_steps(c: &Compiled, plan: &[usize]) -> Option<Vec<u32>> {
    let top = c.actions.iter().map(|a| a.ground + 1).max().unwrap_or(0);
    let mut of_ground = vec![NONE; top];
    for (i, a) in c.actions.iter().enumerate() {
        of_ground[a.ground] = i as u32;
    }
    plan.iter()
        .map(|&g| of_ground.get(g).copied().filter(|&i| i != NONE))
        .collect()
}
