//! Binary mutex invariants of a ground task (h², Haslum and Geffner 2000): pairs of fluents
//! that no reachable state holds together. The encoder asserts them at every step; they are
//! implied by the transition relation, so they change no answer, but they let the SAT solver
//! refute short horizons far sooner (as in Graphplan, Blackbox and SATPLAN). Parallel steps
//! also lean on them: two actions they keep out of one step get no interference clause
//! (`encode::parallel`).
//!
//! Sound on every action the grounder produces: only the top-level positive preconditions
//! count as required, a conditional add counts as an add, and a conditional delete as no
//! delete, so reachability is over-approximated and a pair reported mutex is truly never
//! reachable.

use super::{FluentId, Grounded, Prop};

/// Above this many fluents the pair table (n² bits) is not built and no mutex is reported.
pub const MAX_FLUENTS: usize = 6000;

/// The reachable pairs, one bit row per fluent (`rows[p]` holds q when {p, q} may hold
/// together; `rows[p]` holds p when p is reachable), so that the fluents compatible with a
/// whole precondition are a few word-wise ANDs.
struct Pairs {
    w: usize,
    rows: Vec<u64>,
}

impl Pairs {
    fn new(n: usize) -> Self {
        let w = n.div_ceil(64);
        Pairs {
            w,
            rows: vec![0; n * w],
        }
    }
    fn row(&self, p: usize) -> &[u64] {
        &self.rows[p * self.w..(p + 1) * self.w]
    }
    fn get(&self, a: usize, b: usize) -> bool {
        self.rows[a * self.w + b / 64] >> (b % 64) & 1 == 1
    }
    /// Marks {a, b}; true when it was new.
    fn set(&mut self, a: usize, b: usize) -> bool {
        if self.get(a, b) {
            return false;
        }
        self.rows[a * self.w + b / 64] |= 1 << (b % 64);
        self.rows[b * self.w + a / 64] |= 1 << (a % 64);
        true
    }
}

/// The mutex pairs (p < q) of a ground task, sorted; empty above [`MAX_FLUENTS`].
pub fn mutexes(g: &Grounded) -> Vec<(FluentId, FluentId)> {
    mutexes_until(g, None)
}

/// The same, stopping at `deadline` with none at all: a fixpoint cut short would claim
/// pairs unreachable that are not, and no invariant is always sound.
pub fn mutexes_until(
    g: &Grounded,
    deadline: Option<std::time::Instant>,
) -> Vec<(FluentId, FluentId)> {
    let n = g.fluents.len();
    if n > MAX_FLUENTS || n == 0 {
        return Vec::new();
    }
    struct Act {
        pre: Vec<usize>,
        adds: Vec<usize>,
        /// Fluents surely deleted (unconditional deletes the action does not also add).
        dels: Vec<usize>,
    }
    let acts: Vec<Act> = g
        .actions
        .iter()
        .map(|a| {
            let pre: Vec<usize> = a.pre.required().into_iter().map(|f| f as usize).collect();
            let adds: Vec<usize> = a.adds().into_iter().map(|f| f as usize).collect();
            let mut dels: Vec<usize> = a
                .effects
                .iter()
                .filter(|e| !e.add && e.cond == Prop::True)
                .map(|e| e.fluent as usize)
                .filter(|f| adds.binary_search(f).is_err())
                .collect();
            dels.sort_unstable();
            dels.dedup();
            Act { pre, adds, dels }
        })
        .collect();
    let mut pairs = Pairs::new(n);
    let w = pairs.w;
    let mut single = vec![0u64; w];
    let init: Vec<usize> = (0..n).filter(|&f| g.init[f]).collect();
    for &p in &init {
        single[p / 64] |= 1 << (p % 64);
        for &q in &init {
            pairs.set(p, q);
        }
    }
    let mut compatible = vec![0u64; w];
    let mut changed = true;
    while changed {
        changed = false;
        if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            return Vec::new();
        }
        for a in &acts {
            let ok = a
                .pre
                .iter()
                .all(|&p| a.pre.iter().all(|&q| pairs.get(p, q)));
            if !ok {
                continue;
            }
            for &p in &a.adds {
                single[p / 64] |= 1 << (p % 64);
                for &q in &a.adds {
                    changed |= pairs.set(p, q);
                }
            }
            // An added p with a q the action leaves alone: q must be reachable with the
            // whole precondition.
            compatible.copy_from_slice(&single);
            for &r in &a.pre {
                for (c, x) in compatible.iter_mut().zip(pairs.row(r)) {
                    *c &= x;
                }
            }
            for &d in &a.dels {
                compatible[d / 64] &= !(1 << (d % 64));
            }
            for &p in &a.adds {
                for (wi, &c) in compatible.iter().enumerate() {
                    let mut new = c & !pairs.rows[p * w + wi];
                    while new != 0 {
                        let q = wi * 64 + new.trailing_zeros() as usize;
                        new &= new - 1;
                        pairs.set(p, q);
                        changed = true;
                    }
                }
            }
        }
    }
    let mut out = Vec::new();
    for p in 0..n {
        if !pairs.get(p, p) {
            continue;
        }
        for q in p + 1..n {
            if pairs.get(q, q) && !pairs.get(p, q) {
                out.push((p as FluentId, q as FluentId));
            }
        }
    }
    out
}
