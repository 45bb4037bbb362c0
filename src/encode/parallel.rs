//! ∀-step parallel steps (Rintanen, Heljanko and Niemelä 2006): the static interference of
//! the ground task as chains per fluent, and the chain clauses of each step.

use super::{Encoder, Expr, Outlet, Var};
use crate::ground::Grounded;

/// The static interference of the ∀-step encoding, as ordered chains: in each chain, no
/// `writer` may be followed by a `reader` it is not (checked in both orders).
#[derive(Debug, Default)]
pub(super) struct Interference {
    pub(super) chains: Vec<Chain>,
    /// Actions whose effects touch a fluent that a constraint reads.
    pub(super) touching: Vec<usize>,
}

/// One chain: actions in index order, each a writer, a reader or both.
#[derive(Debug, Default)]
pub(super) struct Chain {
    pub(super) entries: Vec<(usize, bool, bool)>,
}

impl<O: Outlet> Encoder<'_, O> {
    /// A ∀-step chain in both directions: seen@i holds when a writer came at or before
    /// position i; a reader at j may not follow a writer before it (`seen@j-1 ⇒ ¬reader`).
    pub(super) fn chain(&mut self, acts: &[Var], chain: &Chain, prefix: &str) {
        for (dir, order) in [("f", false), ("b", true)] {
            let mut idx: Vec<usize> = (0..chain.entries.len()).collect();
            if order {
                idx.reverse();
            }
            let mut seen: Option<Var> = None;
            let last = idx.len().saturating_sub(1);
            for (pos, &i) in idx.iter().enumerate() {
                let (a, writes, reads) = chain.entries[i];
                let av = Expr::Var(acts[a]);
                if reads && let Some(s) = seen {
                    self.assert(&Expr::implies(Expr::Var(s), Expr::negate(av.clone())));
                }
                if pos == last {
                    break;
                }
                if writes {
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
            self.interference = Some(std::rc::Rc::new(interference(self.g)));
        }
        self.interference.as_ref().unwrap_or_else(|| unreachable!())
    }
}

/// The ∀-step interference of a ground task, as chains per fluent: deleters against the
/// actions that need it true, adders against those that need it false, adders against
/// deleters; an effect condition counts as needing both (any change alters the effect).
pub(super) fn interference(g: &Grounded) -> Interference {
    let nf = g.fluents.len();
    // Per fluent: (deleters, adders, needs-true, needs-false), as sorted action lists.
    let mut del: Vec<Vec<usize>> = vec![Vec::new(); nf];
    let mut add: Vec<Vec<usize>> = vec![Vec::new(); nf];
    let mut pos: Vec<Vec<usize>> = vec![Vec::new(); nf];
    let mut neg: Vec<Vec<usize>> = vec![Vec::new(); nf];
    let mut lits = Vec::new();
    for (ai, a) in g.actions.iter().enumerate() {
        lits.clear();
        a.pre.literals(&mut lits);
        for &(f, p) in &lits {
            let v = if p { &mut pos } else { &mut neg };
            v[f as usize].push(ai);
        }
        for e in &a.effects {
            let v = if e.add { &mut add } else { &mut del };
            v[e.fluent as usize].push(ai);
            lits.clear();
            e.cond.literals(&mut lits);
            for &(f, _) in &lits {
                pos[f as usize].push(ai);
                neg[f as usize].push(ai);
            }
        }
    }
    for v in [&mut del, &mut add, &mut pos, &mut neg] {
        for l in v.iter_mut() {
            l.dedup();
        }
    }
    let chain = |w: &[usize], r: &[usize]| -> Option<Chain> {
        if w.is_empty() || r.is_empty() || (w.len() == 1 && r.len() == 1 && w[0] == r[0]) {
            return None;
        }
        let mut entries: Vec<(usize, bool, bool)> = Vec::new();
        let (mut i, mut j) = (0, 0);
        while i < w.len() || j < r.len() {
            let (a, wr, rd) = match (w.get(i), r.get(j)) {
                (Some(&x), Some(&y)) if x == y => {
                    i += 1;
                    j += 1;
                    (x, true, true)
                }
                (Some(&x), Some(&y)) if x < y => {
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
            entries.push((a, wr, rd));
        }
        Some(Chain { entries })
    };
    let mut chains = Vec::new();
    for f in 0..nf {
        chains.extend(chain(&del[f], &pos[f]));
        chains.extend(chain(&add[f], &neg[f]));
        chains.extend(chain(&add[f], &del[f]));
    }
    // What the user constraints read.
    let mut read = vec![false; nf];
    for c in g.constraints.iter().filter(|c| !c.soft) {
        for part in &c.parts {
            lits.clear();
            part.formulas(&mut |f| f.literals(&mut lits));
            for &(f, _) in &lits {
                read[f as usize] = true;
            }
        }
    }
    let touching = g
        .actions
        .iter()
        .enumerate()
        .filter(|(_, a)| a.effects.iter().any(|e| read[e.fluent as usize]))
        .map(|(i, _)| i)
        .collect();
    Interference { chains, touching }
}
