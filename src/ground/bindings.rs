//! The bindings of a schema found during reachability: a table (one flat array) and a set
//! that deduplicates them (a bit per binding when few, packed keys otherwise).

use crate::ir::ObjId;
use rustc_hash::FxHashSet as HashSet;

/// The bindings of one schema found so far: a bit per binding when the schema's `n^k`
/// bindings are few (`DENSE_BINDINGS`), else packed into a `u64` when they fit (up to four
/// objects below 2^16, which is every task a SAT planner can take), else as vectors.
#[derive(Debug, Clone, Default)]
pub(super) struct BindingSet {
    pub(super) n: u64,
    pub(super) bits: Vec<u64>,
    pub(super) packed: HashSet<u64>,
    pub(super) other: HashSet<Vec<ObjId>>,
}

pub(super) const DENSE_BINDINGS: u64 = 1 << 24;

impl BindingSet {
    pub(super) fn new(n: u64, k: usize) -> BindingSet {
        let size = u32::try_from(k)
            .ok()
            .and_then(|k| n.checked_pow(k))
            .filter(|&s| s <= DENSE_BINDINGS);
        BindingSet {
            n,
            bits: size.map_or(Vec::new(), |s| vec![0; s.div_ceil(64).max(1) as usize]),
            ..BindingSet::default()
        }
    }

    pub(super) fn insert(&mut self, b: &[ObjId]) -> bool {
        if !self.bits.is_empty() && b.iter().all(|o| u64::from(o.0) < self.n) {
            let i = b.iter().fold(0u64, |i, o| i * self.n + u64::from(o.0)) as usize;
            let (w, m) = (i / 64, 1u64 << (i % 64));
            let new = self.bits[w] & m == 0;
            self.bits[w] |= m;
            return new;
        }
        match bindings_key(b) {
            Some(k) => self.packed.insert(k),
            None => self.other.insert(b.to_vec()),
        }
    }
}

/// A binding of up to four objects below 2^16 as a `u64` (16 bits each, `o + 1`): keys of
/// bindings of one length order as the bindings do.
pub(super) fn bindings_key(b: &[ObjId]) -> Option<u64> {
    (b.len() <= 4 && b.iter().all(|o| o.0 < 0xffff))
        .then(|| b.iter().fold(0u64, |k, o| k << 16 | u64::from(o.0 + 1)))
}

/// Bindings of one schema, `k` objects each, in one flat vector (no allocation per binding).
#[derive(Debug, Clone, Default)]
pub(super) struct BindingTable {
    pub(super) k: usize,
    pub(super) data: Vec<ObjId>,
    pub(super) len: usize,
}

impl BindingTable {
    pub(super) fn new(k: usize) -> BindingTable {
        BindingTable {
            k,
            ..BindingTable::default()
        }
    }
    pub(super) fn push(&mut self, b: &[ObjId]) {
        self.data.extend_from_slice(b);
        self.len += 1;
    }
    pub(super) fn get(&self, i: usize) -> &[ObjId] {
        &self.data[i * self.k..(i + 1) * self.k]
    }
    pub(super) fn clear(&mut self) {
        self.data.clear();
        self.len = 0;
    }
    /// The indices of the bindings, in the bindings' order.
    pub(super) fn order(&self) -> Vec<u32> {
        let keys: Option<Vec<(u64, u32)>> = (0..self.len)
            .map(|i| bindings_key(self.get(i)).map(|k| (k, i as u32)))
            .collect();
        match keys {
            Some(mut keys) => {
                keys.sort_unstable();
                keys.into_iter().map(|(_, i)| i).collect()
            }
            None => {
                let mut ix: Vec<u32> = (0..self.len as u32).collect();
                ix.sort_unstable_by(|&a, &b| self.get(a as usize).cmp(self.get(b as usize)));
                ix
            }
        }
    }
}
