//! Binary mutex invariants of a ground task (h², Haslum and Geffner 2000): pairs of fluents
//! that no reachable state holds together. The encoder asserts them at every step; they are
//! implied by the transition relation, so they change no answer, but they let the SAT solver
//! refute short horizons far sooner (as in Graphplan, Blackbox and SATPLAN).
//!
//! Sound on every action the grounder produces: only the top-level positive preconditions
//! count as required, a conditional add counts as an add, and a conditional delete as no
//! delete, so reachability is over-approximated and a pair reported mutex is truly never
//! reachable.

use super::{FluentId, G, Grounded};

/// Above this many fluents the pair table (n² bits) is not built and no mutex is reported.
pub const MAX_FLUENTS: usize = 6000;

struct Pairs {
    n: usize,
    bits: Vec<u64>,
}

impl Pairs {
    fn new(n: usize) -> Self {
        Pairs {
            n,
            bits: vec![0; (n * n).div_ceil(64)],
        }
    }
    fn get(&self, a: usize, b: usize) -> bool {
        let i = a * self.n + b;
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }
    /// Marks {a, b}; true when it was new.
    fn set(&mut self, a: usize, b: usize) -> bool {
        if self.get(a, b) {
            return false;
        }
        for (x, y) in [(a, b), (b, a)] {
            let i = x * self.n + y;
            self.bits[i / 64] |= 1 << (i % 64);
        }
        true
    }
}

fn required(g: &G, out: &mut Vec<usize>) {
    match g {
        G::Lit(f, true) => out.push(*f as usize),
        G::And(xs) => xs.iter().for_each(|x| required(x, out)),
        _ => {}
    }
}

/// The mutex pairs (p < q) of a ground task, sorted; empty above [`MAX_FLUENTS`].
pub fn mutexes(g: &Grounded) -> Vec<(FluentId, FluentId)> {
    let n = g.fluents.len();
    if n > MAX_FLUENTS || n == 0 {
        return Vec::new();
    }
    struct Act {
        pre: Vec<usize>,
        adds: Vec<usize>,
        /// Fluents surely deleted (unconditional deletes the action does not also add).
        dels: Vec<bool>,
    }
    let acts: Vec<Act> = g
        .actions
        .iter()
        .map(|a| {
            let mut pre = Vec::new();
            required(&a.pre, &mut pre);
            pre.sort_unstable();
            pre.dedup();
            let mut adds: Vec<usize> = a
                .effects
                .iter()
                .filter(|e| e.add)
                .map(|e| e.fluent as usize)
                .collect();
            adds.sort_unstable();
            adds.dedup();
            let mut dels = vec![false; n];
            for e in a.effects.iter().filter(|e| !e.add && e.cond == G::True) {
                dels[e.fluent as usize] = true;
            }
            for &p in &adds {
                dels[p] = false;
            }
            Act { pre, adds, dels }
        })
        .collect();
    let mut pairs = Pairs::new(n);
    let mut single = vec![false; n];
    for (f, &b) in g.init.iter().enumerate() {
        single[f] = b;
    }
    for p in 0..n {
        for q in p..n {
            if g.init[p] && g.init[q] {
                pairs.set(p, q);
            }
        }
    }
    let mut changed = true;
    while changed {
        changed = false;
        for a in &acts {
            let ok = a
                .pre
                .iter()
                .all(|&p| a.pre.iter().all(|&q| pairs.get(p, q)));
            if !ok {
                continue;
            }
            for &p in &a.adds {
                single[p] = true;
                for &q in &a.adds {
                    changed |= pairs.set(p, q);
                }
            }
            // An added p with a q the action leaves alone: q must be reachable with the
            // whole precondition.
            for (q, _) in single.iter().enumerate().filter(|&(q, &s)| s && !a.dels[q]) {
                if !a.pre.iter().all(|&r| pairs.get(q, r)) {
                    continue;
                }
                for &p in &a.adds {
                    changed |= pairs.set(p, q);
                }
            }
        }
    }
    let mut out = Vec::new();
    for p in 0..n {
        if !single[p] {
            continue;
        }
        for (q, _) in single.iter().enumerate().skip(p + 1).filter(|(_, s)| **s) {
            if !pairs.get(p, q) {
                out.push((p as FluentId, q as FluentId));
            }
        }
    }
    out
}
