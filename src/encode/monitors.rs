//! Constraints, state by state: `always` at every state, monitor chains for
//! `sometime-before`, `at-most-once` and latched implications, implications on each step's
//! actions, and the parts that depend on the last state (under `horizon@H`).

use super::{Encoder, Expr, Outlet};
use crate::ground::{ConstraintPart, Prop};
use crate::ir::spec::Reading;

impl<O: Outlet> Encoder<'_, O> {
    /// Constraint parts that hold at state t whatever the horizon.
    pub(super) fn state_constraints(&mut self, t: usize) {
        for k in 0..self.g.constraints.len() {
            let c = &self.g.constraints[k];
            for (pi, part) in c.parts.iter().enumerate() {
                let mut out: Vec<Expr> = Vec::new();
                match part {
                    ConstraintPart::Always(f) => out.push(self.at(f, t)),
                    ConstraintPart::SometimeBefore(f, g) => {
                        // seen@t ⇔ seen@t-1 ∨ g@t;  f@t ⇒ seen@t-1 (strict)
                        let prev = self.monitors[k][pi].first().and_then(|m| m.last()).copied();
                        let seen = self.var(|| format!("seen!{}.{pi}@{t}", c.name));
                        let gt = self.at(g, t);
                        let prev_e = prev.map_or(Expr::False, Expr::Var);
                        out.push(Expr::iff(
                            Expr::Var(seen),
                            Expr::or(vec![prev_e.clone(), gt]),
                        ));
                        out.push(Expr::implies(self.at(f, t), prev_e));
                        if self.monitors[k][pi].is_empty() {
                            self.monitors[k][pi].push(Vec::new());
                        }
                        self.monitors[k][pi][0].push(seen);
                    }
                    ConstraintPart::AtMostOnce(f) => {
                        // p@t: f held at or before t; q@t: f held and then failed by t; never q ∧ f.
                        if self.monitors[k][pi].is_empty() {
                            self.monitors[k][pi] = vec![Vec::new(), Vec::new()];
                        }
                        let pp = self.monitors[k][pi][0].last().copied();
                        let qp = self.monitors[k][pi][1].last().copied();
                        let p = self.var(|| format!("held!{}.{pi}@{t}", c.name));
                        let q = self.var(|| format!("fell!{}.{pi}@{t}", c.name));
                        let ft = self.at(f, t);
                        out.push(Expr::iff(
                            Expr::Var(p),
                            Expr::or(vec![pp.map_or(Expr::False, Expr::Var), ft.clone()]),
                        ));
                        let fell = Expr::and(vec![
                            pp.map_or(Expr::False, Expr::Var),
                            Expr::negate(ft.clone()),
                        ]);
                        out.push(Expr::iff(
                            Expr::Var(q),
                            Expr::or(vec![qp.map_or(Expr::False, Expr::Var), fell]),
                        ));
                        out.push(Expr::negate(Expr::and(vec![Expr::Var(q), ft])));
                        self.monitors[k][pi][0].push(p);
                        self.monitors[k][pi][1].push(q);
                    }
                    ConstraintPart::Implication(matches) => {
                        // Latched conditions: a seen-chain per match.
                        let matches = matches.clone();
                        if self.monitors[k][pi].is_empty() {
                            self.monitors[k][pi] = vec![Vec::new(); matches.len()];
                        }
                        for (mi, (_, cond)) in matches.iter().enumerate() {
                            if let Some((Reading::Latched, f)) = cond {
                                let prev = self.monitors[k][pi][mi].last().copied();
                                let seen = self.var(|| format!("latched!{}.{pi}.{mi}@{t}", c.name));
                                let ft = self.at(f, t);
                                out.push(Expr::iff(
                                    Expr::Var(seen),
                                    Expr::or(vec![prev.map_or(Expr::False, Expr::Var), ft]),
                                ));
                                self.monitors[k][pi][mi].push(seen);
                            }
                        }
                    }
                    _ => {}
                }
                for e in out {
                    let g = self.guarded(k, e);
                    self.assert(&g);
                }
            }
        }
    }

    /// Implications for the actions of step t (taken in state t).
    pub(super) fn step_constraints(&mut self, t: usize) {
        for k in 0..self.g.constraints.len() {
            for (pi, part) in self.g.constraints[k].parts.iter().enumerate() {
                let ConstraintPart::Implication(matches) = part else {
                    continue;
                };
                for (mi, (ai, cond)) in matches.iter().enumerate() {
                    let a = Expr::Var(self.action_vars[t][*ai]);
                    let e = match cond {
                        None => Expr::negate(a),
                        Some((Reading::State, f)) => Expr::implies(a, self.at(f, t)),
                        Some((Reading::Latched, _)) => {
                            Expr::implies(a, Expr::Var(self.monitors[k][pi][mi][t]))
                        }
                    };
                    let g = self.guarded(k, e);
                    self.assert(&g);
                }
            }
        }
    }

    /// The part of a constraint that depends on the final state H (which persists after it).
    pub(super) fn horizon_part(&self, part: &ConstraintPart, h: usize) -> Expr {
        let at = |f: &Prop, i: usize| self.at(f, i.min(h));
        match part {
            ConstraintPart::AtEnd(f) => at(f, h),
            ConstraintPart::Sometime(f) => Expr::or((0..=h).map(|i| at(f, i)).collect()),
            ConstraintPart::SometimeAfter(f, g) => Expr::and(
                (0..=h)
                    .map(|i| Expr::implies(at(f, i), Expr::or((i..=h).map(|j| at(g, j)).collect())))
                    .collect(),
            ),
            ConstraintPart::Within(n, f) => Expr::or((0..=(*n).min(h)).map(|i| at(f, i)).collect()),
            ConstraintPart::AlwaysWithin(n, f, g) => Expr::and(
                (0..=h)
                    .map(|i| {
                        Expr::implies(
                            at(f, i),
                            Expr::or(
                                (i..=i.saturating_add(*n).min(h))
                                    .map(|j| at(g, j))
                                    .collect(),
                            ),
                        )
                    })
                    .collect(),
            ),
            // States a..b, the last state persisting: the distinct ones, so that the size
            // follows the horizon, not the bound.
            ConstraintPart::HoldDuring(a, b, f) if a < b => {
                Expr::and(((*a).min(h)..=(*b - 1).min(h)).map(|i| at(f, i)).collect())
            }
            ConstraintPart::HoldDuring(..) => Expr::True,
            ConstraintPart::HoldAfter(n, f) => {
                Expr::and((n.saturating_add(1).min(h)..=h).map(|i| at(f, i)).collect())
            }
            ConstraintPart::Always(_)
            | ConstraintPart::SometimeBefore(..)
            | ConstraintPart::AtMostOnce(_)
            | ConstraintPart::Implication(_) => Expr::True,
        }
    }
}
