//! Lex-leader symmetry breaking on first use over classes of interchangeable objects, one
//! activation literal per class.

use super::{Encoder, Expr, Outlet};

impl<O: Outlet> Encoder<'_, O> {
    /// Breaks the symmetry of interchangeable objects (`ground::symmetry::classes`): within
    /// a class, in order, an action may use a member only at or after the first step that
    /// uses the member before it. Every plan has a renaming of its objects that does this,
    /// with the same steps, so no horizon changes its answer; refuting one gets far cheaper.
    /// Each class's clauses sit behind an activation literal of its own (`symmetry!N`),
    /// assumed only while no lemma in force names one of its members: a lemma that names
    /// particular objects can break their symmetry, and only theirs.
    pub fn set_symmetry(&mut self, classes: &[Vec<crate::ir::ObjId>]) {
        if !self.symmetry_vars.is_empty() || classes.is_empty() {
            return;
        }
        let mut member: rustc_hash::FxHashMap<crate::ir::ObjId, (usize, usize)> =
            Default::default();
        for (ci, c) in classes.iter().enumerate() {
            for (k, &o) in c.iter().enumerate() {
                member.insert(o, (ci, k));
            }
        }
        let mut per: Vec<Vec<Vec<usize>>> =
            classes.iter().map(|c| vec![Vec::new(); c.len()]).collect();
        for (ai, a) in self.g.actions.iter().enumerate() {
            let mut seen: Vec<(usize, usize)> = a
                .args
                .iter()
                .filter_map(|o| member.get(o).copied())
                .collect();
            seen.sort_unstable();
            seen.dedup();
            for (ci, k) in seen {
                per[ci][k].push(ai);
            }
        }
        for (ci, c) in per.into_iter().enumerate() {
            for w in c.windows(2) {
                self.symmetry.push((ci, w[0].clone(), w[1].clone()));
            }
        }
        self.classes = classes.to_vec();
        self.symmetry_vars = (0..classes.len())
            .map(|ci| self.var(|| format!("symmetry!{ci}")))
            .collect();
        self.used = vec![Vec::new(); self.symmetry.len()];
        for t in 0..self.steps {
            self.symmetry_step(t);
        }
    }

    /// The symmetry-breaking clauses of step t: `used_k@t ⇒ used_k@t-1 ∨ (an action using
    /// member k at t)`, and `(an action using member k+1 at t) ⇒ used_k@t`, the latter under
    /// the class's activation literal.
    pub(super) fn symmetry_step(&mut self, t: usize) {
        if self.symmetry_vars.is_empty() {
            return;
        }
        if t == 0 {
            self.out
                .comment("symmetry breaking: interchangeable objects used in order");
        }
        for p in 0..self.symmetry.len() {
            let s = self.symmetry_vars[self.symmetry[p].0];
            let u = self.var(|| format!("used!{p}@{t}"));
            let mut why: Vec<Expr> = self.symmetry[p]
                .1
                .iter()
                .map(|&a| Expr::Var(self.action_vars[t][a]))
                .collect();
            if let Some(&prev) = self.used[p].last() {
                why.push(Expr::Var(prev));
            }
            self.assert(&Expr::implies(Expr::Var(u), Expr::or(why)));
            for i in 0..self.symmetry[p].2.len() {
                let a = self.action_vars[t][self.symmetry[p].2[i]];
                self.assert(&Expr::or(vec![
                    Expr::negate(Expr::Var(s)),
                    Expr::negate(Expr::Var(a)),
                    Expr::Var(u),
                ]));
            }
            self.used[p].push(u);
        }
    }
}
