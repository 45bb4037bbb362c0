//! States, successors and the table of states seen.
//!
//! A state is a bit set over the compiled fluents (monitors included), stored in one flat
//! arena; the table of seen states maps a state's hash to the first node with it and chains
//! the rest through the nodes, so that no state is stored twice.

use crate::back::classical::{Action, Clock, Compiled, Deadline};
use crate::ground::Prop;
use rustc_hash::FxHashMap;
use std::hash::{Hash, Hasher};

/// Whether fluent `f` is true in the bit set `s`.
pub fn bit(s: &[u64], f: usize) -> bool {
    s[f / 64] >> (f % 64) & 1 == 1
}

/// Whether `p` holds in the bit set `s`.
pub fn holds(p: &Prop, s: &[u64]) -> bool {
    match p {
        Prop::True => true,
        Prop::False => false,
        Prop::Lit(f, v) => bit(s, *f as usize) == *v,
        Prop::And(xs) => xs.iter().all(|x| holds(x, s)),
        Prop::Or(xs) => xs.iter().any(|x| holds(x, s)),
    }
}

/// The state after `a` in `s` (effect conditions read before it; an add wins over a
/// delete), with the clock of the constraints that count steps moved on: `false` when that
/// state breaks one of them, so that no plan goes through it.
pub fn step(c: &Compiled, a: &Action, s: &[u64], out: &mut Vec<u64>) -> bool {
    apply(a, s, out);
    c.clock.as_ref().is_none_or(|k| tick(k, s, out))
}

/// Whether `s` is a goal state: the goal and the monitors hold, and so does what the
/// step-counting constraints ask of a plan that ends here.
pub fn is_goal(c: &Compiled, s: &[u64]) -> bool {
    holds(&c.goal, s) && c.clock.as_ref().is_none_or(|k| may_end(k, s))
}

/// The `width`-bit number at bit `at` of `s`.
fn count(s: &[u64], at: usize, width: u32) -> u64 {
    (0..width as usize).fold(0, |n, i| n | u64::from(bit(s, at + i)) << i)
}

fn set_count(s: &mut [u64], at: usize, width: u32, n: u64) {
    for i in 0..width as usize {
        let (w, b) = ((at + i) / 64, (at + i) % 64);
        s[w] = s[w] & !(1u64 << b) | (n >> i & 1) << b;
    }
}

/// The step counter of `s`: its state's index, or `Clock::settled` once nothing reads it.
fn steps(k: &Clock, s: &[u64]) -> u64 {
    if k.width == 0 {
        k.settled
    } else {
        count(s, k.at, k.width)
    }
}

/// Moves the clock from `before` on to `after`, the state one action later (its fluents and
/// monitors already updated): whether `after` keeps every step-counting part.
fn tick(k: &Clock, before: &[u64], after: &mut [u64]) -> bool {
    let t = match steps(k, before) {
        t if t >= k.settled => k.settled,
        t => t + 1,
    };
    for p in &k.parts {
        if let Deadline::AlwaysWithin {
            waiting,
            age,
            width,
            ..
        } = p.deadline
        {
            // The states before this one in a row where it has waited.
            let run = if bit(after, waiting as usize) && bit(before, waiting as usize) {
                count(before, age, width) + 1
            } else {
                0
            };
            if !keeps(&p.deadline, t, after, run) {
                return false;
            }
            set_count(after, age, width, run);
        } else if !keeps(&p.deadline, t, after, 0) {
            return false;
        }
    }
    settle(k, t, after);
    true
}

/// Whether state `s`, the `t`-th, keeps `d` (`run`: for `always-within`, the states before
/// this one in a row where it has waited).
fn keeps(d: &Deadline, t: u64, s: &[u64], run: u64) -> bool {
    match d {
        Deadline::Within { k, held } => bit(s, *held as usize) || t < *k,
        Deadline::AlwaysWithin { k, waiting, .. } => !bit(s, *waiting as usize) || run < *k,
        Deadline::HoldDuring { from, to, phi } => t < *from || t >= *to || holds(phi, s),
        Deadline::HoldAfter { k, phi } => t <= *k || holds(phi, s),
    }
}

/// How many steps `s` is from the initial state at least: its step count while a part reads
/// it, else the longest run an `always-within` has waited (one state a step), else 0. A
/// state at least `n` steps in is on no plan shorter than `n`.
pub fn steps_taken(c: &Compiled, s: &[u64]) -> u64 {
    let Some(k) = &c.clock else { return 0 };
    let t = steps(k, s);
    if t < k.settled {
        return t;
    }
    k.parts
        .iter()
        .map(|p| match p.deadline {
            Deadline::AlwaysWithin { age, width, .. } => count(s, age, width),
            _ => 0,
        })
        .max()
        .unwrap_or(0)
}

/// Stores step count `t` in `s`, or `Clock::settled` when no part reads it any more.
fn settle(k: &Clock, t: u64, s: &mut [u64]) {
    let read = k.parts.iter().any(|p| match &p.deadline {
        Deadline::Within { held, .. } => !bit(s, *held as usize),
        Deadline::HoldDuring { to, .. } => t < *to,
        Deadline::HoldAfter { k, .. } => t <= *k,
        Deadline::AlwaysWithin { .. } => false,
    });
    set_count(s, k.at, k.width, if read { t } else { k.settled });
}

/// Whether a plan may end in `s`: its final state persists, so it must also keep the
/// intervals not yet begun (`hold-during` before its start, `hold-after` by its start).
fn may_end(k: &Clock, s: &[u64]) -> bool {
    let t = steps(k, s);
    k.parts.iter().all(|p| match &p.deadline {
        Deadline::HoldDuring { from, phi, .. } => t >= *from || holds(phi, s),
        Deadline::HoldAfter { k, phi } => t > *k || holds(phi, s),
        Deadline::Within { .. } | Deadline::AlwaysWithin { .. } => true,
    })
}

/// The state after `a` in `s`, without the clock (see [`step`]).
fn apply(a: &Action, s: &[u64], out: &mut Vec<u64>) {
    out.clear();
    out.extend_from_slice(s);
    // Conditions read `s`, never `out`: deletes first, then adds.
    for e in a.effects.iter().filter(|e| !e.add && holds(&e.cond, s)) {
        out[e.fluent as usize / 64] &= !(1u64 << (e.fluent % 64));
    }
    for e in a.effects.iter().filter(|e| e.add && holds(&e.cond, s)) {
        out[e.fluent as usize / 64] |= 1u64 << (e.fluent % 64);
    }
}

/// Finds the applicable actions fast: each action is filed under one positive literal of its
/// precondition's top level (its trigger), and only the actions of true triggers are tested.
#[derive(Debug, Clone)]
pub struct Successors {
    by_trigger: Vec<Vec<u32>>,
    always: Vec<u32>,
}

impl Successors {
    pub fn new(c: &Compiled) -> Successors {
        let mut by_trigger = vec![Vec::new(); c.names.len()];
        let mut always = Vec::new();
        for (i, a) in c.actions.iter().enumerate() {
            let trigger = match &a.pre {
                Prop::Lit(f, true) => Some(*f),
                Prop::And(xs) => xs.iter().find_map(|x| match x {
                    Prop::Lit(f, true) => Some(*f),
                    _ => None,
                }),
                _ => None,
            };
            match trigger {
                Some(f) => by_trigger[f as usize].push(i as u32),
                None => always.push(i as u32),
            }
        }
        Successors { by_trigger, always }
    }

    /// The actions applicable in `s`, in increasing order.
    pub fn applicable(&self, c: &Compiled, s: &[u64], out: &mut Vec<u32>) {
        out.clear();
        for &a in &self.always {
            if holds(&c.actions[a as usize].pre, s) {
                out.push(a);
            }
        }
        for (w, &word) in s.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let f = w * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if let Some(list) = self.by_trigger.get(f) {
                    for &a in list {
                        if holds(&c.actions[a as usize].pre, s) {
                            out.push(a);
                        }
                    }
                }
            }
        }
        out.sort_unstable();
    }
}

/// A node of the search: how it was reached.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    pub parent: u32,
    /// The compiled action from the parent (`u32::MAX` at the root).
    pub action: u32,
    pub g: u32,
    /// The next node with the same hash.
    next: u32,
}

pub const NONE: u32 = u32::MAX;

/// Every state seen, once.
#[derive(Debug, Default)]
pub struct Space {
    pub words: usize,
    /// The bits that are no part of a state's identity ([`Space::for_task`]; empty: none).
    mask: Vec<u64>,
    arena: Vec<u64>,
    pub nodes: Vec<Node>,
    table: FxHashMap<u64, u32>,
}

/// A state not held yet, by its hash: what a failed lookup gives and an insertion takes, so
/// that a state's words are hashed once between the two.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unseen(pub(super) u64);

impl Unseen {
    /// A state known not to be held (the first one), hashed.
    pub fn of(s: &[u64]) -> Unseen {
        Unseen(state_hash(s))
    }
}

/// The hash of a state's words (the key of a table of states).
pub fn state_hash(s: &[u64]) -> u64 {
    let mut h = rustc_hash::FxHasher::default();
    s.hash(&mut h);
    h.finish()
}

impl Space {
    pub fn new(n_fluents: usize) -> Space {
        Space {
            words: words(n_fluents),
            ..Space::default()
        }
    }

    /// A table for the states of `c`. When its step-counting constraints are all ones that
    /// a smaller step count never makes harder to keep (`Clock::fewer_steps_dominate`),
    /// states that differ in their step count alone are one state: the one reached in fewer
    /// steps is as good in every way, and a search keeps only it (A* reopens a node reached
    /// in fewer steps; [`Space::reached_sooner`] tells the lazy search, which does not).
    /// Otherwise every step count is a state of its own. An `always-within` age always is.
    pub fn for_task(c: &Compiled) -> Space {
        let mut space = Space::new(c.names.len());
        if let Some(k) = c
            .clock
            .as_ref()
            .filter(|k| k.width > 0 && k.fewer_steps_dominate())
        {
            space.mask = vec![0; space.words];
            set_count(&mut space.mask, k.at, k.width, u64::MAX);
        }
        space
    }

    pub fn state(&self, id: u32) -> &[u64] {
        let i = id as usize * self.words;
        &self.arena[i..i + self.words]
    }

    /// The hash of `s` without the masked bits: what [`Space::insert`] takes for a state
    /// known not to be held (the first one).
    pub fn unseen(&self, s: &[u64]) -> Unseen {
        if self.mask.is_empty() {
            return Unseen::of(s);
        }
        let mut h = rustc_hash::FxHasher::default();
        for (w, m) in s.iter().zip(&self.mask) {
            (w & !m).hash(&mut h);
        }
        Unseen(h.finish())
    }

    /// Whether `a` and `b` are one state (equal but for the masked bits).
    fn same(&self, a: &[u64], b: &[u64]) -> bool {
        if self.mask.is_empty() {
            return a == b;
        }
        let masked = a.iter().zip(b).zip(&self.mask);
        masked.into_iter().all(|((x, y), m)| (x ^ y) & !m == 0)
    }

    /// The node holding state `s`, if it was seen; otherwise its hash, for [`Space::insert`].
    pub fn find(&self, s: &[u64]) -> Result<u32, Unseen> {
        let at = self.unseen(s);
        let mut id = *self.table.get(&at.0).ok_or(at)?;
        while id != NONE {
            if self.same(self.state(id), s) {
                return Ok(id);
            }
            id = self.nodes[id as usize].next;
        }
        Err(at)
    }

    /// Whether node `id`, found for a state `g` steps from the root, was reached in more
    /// steps than that, where step counts are no part of a state: then a search that keeps
    /// the node as it is has left a better way to it aside.
    pub fn reached_sooner(&self, id: u32, g: u32) -> bool {
        !self.mask.is_empty() && g < self.nodes[id as usize].g
    }

    /// Node `id` now holds `s` (the same state but for the masked bits), reached from
    /// `parent` by `action` in `g` steps.
    pub fn reopen(&mut self, id: u32, s: &[u64], parent: u32, action: u32, g: u32) {
        // Unmasked, the state held is `s` already.
        if !self.mask.is_empty() {
            let i = id as usize * self.words;
            self.arena[i..i + self.words].copy_from_slice(s);
        }
        let n = &mut self.nodes[id as usize];
        (n.parent, n.action, n.g) = (parent, action, g);
    }

    /// Adds state `s`, which [`Space::find`] did not find (`at`).
    pub fn insert(&mut self, s: &[u64], at: Unseen, parent: u32, action: u32, g: u32) -> u32 {
        let id = self.nodes.len() as u32;
        let slot = self.table.entry(at.0).or_insert(NONE);
        let next = *slot;
        *slot = id;
        self.arena.extend_from_slice(s);
        self.nodes.push(Node {
            parent,
            action,
            g,
            next,
        });
        id
    }

    /// The compiled actions from the root to `id`.
    pub fn path(&self, mut id: u32) -> Vec<u32> {
        let mut out = Vec::new();
        while self.nodes[id as usize].action != NONE {
            out.push(self.nodes[id as usize].action);
            id = self.nodes[id as usize].parent;
        }
        out.reverse();
        out
    }

    /// Bytes held (states, nodes, table), for the bench.
    pub fn bytes(&self) -> usize {
        self.arena.len() * 8
            + self.nodes.len() * std::mem::size_of::<Node>()
            + self.table.len() * 16
    }
}

/// The 64-bit words of a state over `n_fluents` fluents (at least one).
pub fn words(n_fluents: usize) -> usize {
    n_fluents.div_ceil(64).max(1)
}

/// The initial state as bits (its step count 0, unless nothing reads it). Whether it
/// keeps the step-counting constraints is the compilation's to say: its goal is false
/// when it does not.
pub fn initial(c: &Compiled, words: usize) -> Vec<u64> {
    let mut s = vec![0u64; words];
    for (f, &v) in c.init.iter().enumerate() {
        if v {
            s[f / 64] |= 1u64 << (f % 64);
        }
    }
    if let Some(k) = &c.clock {
        settle(k, 0, &mut s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::back::classical::Eff;

    #[test]
    fn an_add_wins_over_a_delete_and_conditions_read_the_state_before() {
        // Deletes and adds fluent 0; adds 1 when 0 held before; deletes 2 when 1 held before.
        let a = Action {
            ground: 0,
            pre: Prop::True,
            effects: vec![
                Eff {
                    cond: Prop::True,
                    fluent: 0,
                    add: false,
                },
                Eff {
                    cond: Prop::True,
                    fluent: 0,
                    add: true,
                },
                Eff {
                    cond: Prop::Lit(0, true),
                    fluent: 1,
                    add: true,
                },
                Eff {
                    cond: Prop::Lit(1, true),
                    fluent: 2,
                    add: false,
                },
            ],
        };
        let mut out = Vec::new();
        apply(&a, &[0b101], &mut out);
        // f0 stays (the add wins), f1 appears (f0 held before), f2 stays (f1 did not hold).
        assert_eq!(out, vec![0b111]);
        let mut space = Space::new(3);
        let id = space.insert(&out, Unseen::of(&out), NONE, NONE, 0);
        assert_eq!(space.find(&[0b111]), Ok(id));
        let unseen = space.find(&[0b001]);
        assert_eq!(unseen, Err(Unseen::of(&[0b001])));
        let b = space.insert(&[0b001], unseen.expect_err("not held"), id, 7, 1);
        assert_eq!(space.path(b), vec![7]);
    }
}
