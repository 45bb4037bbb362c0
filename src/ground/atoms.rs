//! Ground atoms as keys: a dense array for predicates with few possible atoms, packed
//! order-preserving `u64` keys for the others, a hash map of vectors for the rest.

use crate::ir::{GroundAtom, Task};
use rustc_hash::FxHashMap as HashMap;

/// Where a predicate's atoms sit in a dense array: the predicates of arity at most three whose
/// atoms over all `n` objects number at most `DENSE_PRED` (and, together, at most
/// `DENSE_TOTAL`) get the slots `base + a0 * n^(k-1) + ... + ak`.
#[derive(Debug)]
pub(super) struct Shape {
    pub(super) n: u64,
    pub(super) base: Vec<Option<(usize, usize)>>,
    pub(super) total: usize,
}

pub(super) const DENSE_PRED: u64 = 1 << 21;
pub(super) const DENSE_TOTAL: usize = 1 << 23;

impl Shape {
    pub(super) fn new(task: &Task) -> Shape {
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

    pub(super) fn slot(&self, a: &GroundAtom) -> Option<usize> {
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
pub(super) struct AtomMap {
    pub(super) shape: std::rc::Rc<Shape>,
    pub(super) dense: Vec<u32>,
    pub(super) packed: HashMap<u64, u32>,
    pub(super) other: HashMap<GroundAtom, u32>,
}

/// An atom of at most three objects as `pred, a0 + 1, a1 + 1, a2 + 1` in 16 bits each, absent
/// arguments 0. Distinct atoms get distinct keys, and keys order as the atoms do (predicate,
/// then arguments lexicographically, a prefix first), so fluents are sorted by key.
pub(super) fn pack(a: &GroundAtom) -> Option<u64> {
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
    pub(super) fn new(shape: &std::rc::Rc<Shape>) -> AtomMap {
        AtomMap {
            shape: shape.clone(),
            dense: vec![0; shape.total],
            packed: HashMap::default(),
            other: HashMap::default(),
        }
    }
    pub(super) fn get(&self, a: &GroundAtom) -> Option<u32> {
        if let Some(i) = self.shape.slot(a) {
            return self.dense[i].checked_sub(1);
        }
        match pack(a) {
            Some(k) => self.packed.get(&k).copied(),
            None => self.other.get(a).copied(),
        }
    }
    pub(super) fn contains(&self, a: &GroundAtom) -> bool {
        self.get(a).is_some()
    }
    /// Inserts (`v` below `u32::MAX`); true when the atom was not there.
    pub(super) fn insert(&mut self, a: &GroundAtom, v: u32) -> bool {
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

pub(super) type AtomSet = AtomMap;
