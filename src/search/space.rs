//! States, successors and the table of states seen.
//!
//! A state is a bit set over the compiled fluents (monitors included), stored in one flat
//! arena; the table of seen states maps a state's hash to the first node with it and chains
//! the rest through the nodes, so that no state is stored twice.

use crate::back::classical::{Action, Compiled};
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

/// The state after `a` in `s` (effect conditions read before it; an add wins over a delete).
pub fn apply(a: &Action, s: &[u64], out: &mut Vec<u64>) {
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

    pub fn state(&self, id: u32) -> &[u64] {
        let i = id as usize * self.words;
        &self.arena[i..i + self.words]
    }

    /// The node holding state `s`, if it was seen; otherwise its hash, for [`Space::insert`].
    pub fn find(&self, s: &[u64]) -> Result<u32, Unseen> {
        let h = state_hash(s);
        let mut id = *self.table.get(&h).ok_or(Unseen(h))?;
        while id != NONE {
            if self.state(id) == s {
                return Ok(id);
            }
            id = self.nodes[id as usize].next;
        }
        Err(Unseen(h))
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

/// The initial state as bits.
pub fn initial(c: &Compiled, words: usize) -> Vec<u64> {
    let mut s = vec![0u64; words];
    for (f, &v) in c.init.iter().enumerate() {
        if v {
            s[f / 64] |= 1u64 << (f % 64);
        }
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
