//! Checks, plans and cores: the assumptions of each check (horizon, sound symmetry
//! literals, active constraints, lemmas in force), the plan of a model, deletion-minimised
//! unsat cores that blame constraints and lemmas apart, and lemmas behind activation
//! literals (added, retracted, kept across horizons).

use super::{Answer, Encoder, Expr, Outlet, Semantics, Var};

pub use crate::ground::{Lemma, Since};

/// The handle of a lemma added to an encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LemmaId(pub usize);

/// What an unsat core blames: a user constraint (index into `g.constraints`) or a lemma.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Blame {
    Constraint(usize),
    Lemma(LemmaId),
}

/// A minimal unsat core: constraints and lemmas, each in order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Core {
    pub constraints: Vec<usize>,
    pub lemmas: Vec<LemmaId>,
}

impl Core {
    pub fn is_empty(&self) -> bool {
        self.constraints.is_empty() && self.lemmas.is_empty()
    }
}

#[derive(Debug, Clone)]
pub(super) struct LemmaEntry {
    pub(super) lemma: Lemma,
    pub(super) var: Var,
    pub(super) active: bool,
    /// The objects it names (the action's, its fluents' and its history actions'
    /// arguments), sorted.
    pub(super) objects: Vec<crate::ir::ObjId>,
    /// Per history condition, its monitor at each state encoded so far.
    pub(super) monitors: Vec<Vec<Var>>,
}

impl<O: Outlet> Encoder<'_, O> {
    /// The symmetry literals that are sound to assume: every class's when `lemmas` is
    /// false (no lemma is assumed), else those of the classes no lemma in force names.
    pub(super) fn base_assumptions(&self, lemmas: bool) -> Vec<Var> {
        let mut out = Vec::with_capacity(self.symmetry_vars.len());
        for (ci, &v) in self.symmetry_vars.iter().enumerate() {
            let hit = lemmas
                && self
                    .lemmas
                    .iter()
                    .filter(|l| l.active)
                    .any(|l| l.objects.iter().any(|o| self.classes[ci].contains(o)));
            if !hit {
                out.push(v);
            }
        }
        out
    }

    /// The assumptions for checking horizon h: its literal, the sound symmetry literals, the
    /// active constraints' and the lemmas in force.
    pub fn assumptions(&mut self, h: usize) -> Vec<Var> {
        let hv = self.horizon(h);
        let mut v = vec![hv];
        v.extend(self.base_assumptions(true));
        v.extend(
            self.constraint_vars
                .iter()
                .zip(&self.active)
                .filter(|(_, a)| **a)
                .map(|(v, _)| *v),
        );
        v.extend(self.lemmas.iter().filter(|l| l.active).map(|l| l.var));
        v
    }

    /// Checks horizon h (encoding up to it first).
    pub fn check(&mut self, h: usize) -> Answer {
        let a = self.assumptions(h);
        self.out.check(&a)
    }

    /// Checks horizon h within a budget of solver conflicts (`Outlet::check_within`).
    pub fn check_within(&mut self, h: usize, conflicts: u32) -> Answer {
        let a = self.assumptions(h);
        self.out.check_within(&a, conflicts)
    }

    /// Whether the outlet honours conflict budgets.
    pub fn budgets(&self) -> bool {
        self.out.budgets()
    }

    /// Checks horizon h with no user constraint and no lemma: is the goal alone reachable?
    pub fn check_goal_only(&mut self, h: usize) -> Answer {
        let hv = self.horizon(h);
        let mut a = vec![hv];
        a.extend(self.base_assumptions(false));
        self.out.check(&a)
    }

    /// The plan of the last `Sat` at horizon h: the ground actions, step by step.
    pub fn plan(&mut self, h: usize) -> Vec<usize> {
        self.plan_steps(h).into_iter().flatten().collect()
    }

    /// The actions of each step of the last `Sat` at horizon h, in an order that is valid:
    /// the step order of the parallel encoding (∃-step: the fixed order; ∀-step: any, with
    /// the one action that touches what the constraints read last).
    pub fn plan_steps(&mut self, h: usize) -> Vec<Vec<usize>> {
        let inter = match self.semantics {
            Semantics::Sequential => None,
            Semantics::ForallStep | Semantics::ExistsStep => {
                Some(std::rc::Rc::clone(self.interference()))
            }
        };
        let mut out = Vec::new();
        for t in 0..h {
            let mut step: Vec<usize> = (0..self.g.actions.len())
                .filter(|&a| self.out.value(self.action_vars[t][a]))
                .collect();
            if let Some(i) = &inter {
                step.sort_by_key(|&a| i.position[a]);
            }
            out.push(step);
        }
        out
    }

    /// A minimal set of active constraints and lemmas in force that is unsatisfiable at
    /// horizon h with the goal (deletion-based: each member of the core is dropped in turn
    /// and kept only if the rest becomes satisfiable). `None` when h is satisfiable.
    pub fn minimal_core(&mut self, h: usize) -> Option<Core> {
        if self.check(h) != Answer::Unsat {
            return None;
        }
        let mut core = self.core_blame();
        let hv = self.horizon(h);
        let mut i = 0;
        while i < core.len() {
            let trial: Vec<Blame> = core
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, &k)| k)
                .collect();
            let mut a = vec![hv];
            // Symmetry breaking stays sound for the classes the trial's lemmas leave alone.
            a.extend(self.symmetry_for(&trial));
            a.extend(trial.iter().map(|&b| self.blame_var(b)));
            if self.out.check(&a) == Answer::Unsat {
                // Not needed: shrink to what this check blamed, within the trial set.
                let blamed = self.core_blame();
                core = trial.into_iter().filter(|k| blamed.contains(k)).collect();
                i = 0;
                continue;
            }
            i += 1;
        }
        let mut out = Core::default();
        for b in core {
            match b {
                Blame::Constraint(k) => out.constraints.push(k),
                Blame::Lemma(l) => out.lemmas.push(l),
            }
        }
        Some(out)
    }

    /// The symmetry literals that are sound with exactly these lemmas assumed.
    pub(super) fn symmetry_for(&self, blame: &[Blame]) -> Vec<Var> {
        self.symmetry_vars
            .iter()
            .enumerate()
            .filter(|(ci, _)| {
                !blame.iter().any(|b| match b {
                    Blame::Lemma(l) => self.lemmas[l.0]
                        .objects
                        .iter()
                        .any(|o| self.classes[*ci].contains(o)),
                    Blame::Constraint(_) => false,
                })
            })
            .map(|(_, &v)| v)
            .collect()
    }

    pub(super) fn blame_var(&self, b: Blame) -> Var {
        match b {
            Blame::Constraint(k) => self.constraint_vars[k],
            Blame::Lemma(l) => self.lemmas[l.0].var,
        }
    }

    /// The constraints and lemmas in the last unsat core, constraints first, each in order.
    pub(super) fn core_blame(&mut self) -> Vec<Blame> {
        let core = self.out.core();
        let mut v: Vec<Blame> = self
            .constraint_vars
            .iter()
            .enumerate()
            .filter(|(_, x)| core.contains(x))
            .map(|(i, _)| Blame::Constraint(i))
            .collect();
        v.extend(
            self.lemmas
                .iter()
                .enumerate()
                .filter(|(_, l)| l.active && core.contains(&l.var))
                .map(|(i, _)| Blame::Lemma(LemmaId(i))),
        );
        v
    }

    /// The constraints (indices into `g.constraints`) in the last unsat core.
    pub fn core_constraints(&mut self) -> Vec<usize> {
        self.core_blame()
            .into_iter()
            .filter_map(|b| match b {
                Blame::Constraint(k) => Some(k),
                Blame::Lemma(_) => None,
            })
            .collect()
    }

    /// Adds a lemma ("never this action in a state where these literals hold") behind an
    /// activation literal of its own (`lemma!N`): in force at every step encoded so far and
    /// every later one, until it is retracted. The handle names it in cores.
    pub fn add_lemma(&mut self, l: Lemma) -> LemmaId {
        let id = LemmaId(self.lemmas.len());
        let var = self.var(|| format!("lemma!{}", id.0));
        let mut objects: Vec<crate::ir::ObjId> = self.g.actions[l.action].args.clone();
        for &(f, _) in &l.state {
            objects.extend(self.g.fluents[f as usize].args.iter().copied());
        }
        for s in &l.since {
            for &a in &s.among {
                objects.extend(self.g.actions[a].args.iter().copied());
            }
        }
        objects.sort_unstable();
        objects.dedup();
        let monitors = vec![Vec::new(); l.since.len()];
        self.lemmas.push(LemmaEntry {
            lemma: l,
            var,
            active: true,
            objects,
            monitors,
        });
        self.out.comment(&format!("lemma {}", id.0));
        for t in 0..self.steps {
            self.assert_lemma(id.0, t);
        }
        id
    }

    /// Takes a lemma out of force (a failed motion query is no proof): it is no longer
    /// assumed, and its literal is asserted false so the solver may forget its clauses. A
    /// retracted lemma stays retracted; add it again for a new handle.
    pub fn retract_lemma(&mut self, id: LemmaId) {
        let Some(l) = self.lemmas.get_mut(id.0) else {
            return;
        };
        if !l.active {
            return;
        }
        l.active = false;
        let v = l.var;
        self.assert(&Expr::negate(Expr::Var(v)));
    }

    /// A lemma by its handle, and whether it is in force.
    pub fn lemma(&self, id: LemmaId) -> Option<(&Lemma, bool)> {
        self.lemmas.get(id.0).map(|l| (&l.lemma, l.active))
    }

    /// The classes (indices into those given to `set_symmetry`) whose symmetry breaking is
    /// assumed in checks now: those no lemma in force names.
    pub fn symmetry_in_force(&self) -> Vec<usize> {
        let on = self.base_assumptions(true);
        (0..self.symmetry_vars.len())
            .filter(|&ci| on.contains(&self.symmetry_vars[ci]))
            .collect()
    }

    /// The handles of the lemmas in force.
    pub fn lemmas_in_force(&self) -> Vec<LemmaId> {
        (0..self.lemmas.len())
            .filter(|&i| self.lemmas[i].active)
            .map(LemmaId)
            .collect()
    }

    pub(super) fn assert_lemma(&mut self, i: usize, t: usize) {
        for k in 0..self.lemmas[i].lemma.since.len() {
            self.monitor_upto(i, k, t);
        }
        let l = &self.lemmas[i];
        let a = l.lemma.action;
        let mut parts = vec![Expr::Var(self.action_vars[t][a])];
        for &(f, pos) in &l.lemma.state {
            let x = Expr::Var(self.fluent_vars[t][f as usize]);
            parts.push(if pos { x } else { Expr::negate(x) });
        }
        for (k, s) in l.lemma.since.iter().enumerate() {
            parts.push(Expr::Var(l.monitors[k][t]));
            // In a parallel step another action of `among` may come first: the lemma then
            // does not apply (it may only ever lose its grip, never block a good plan).
            if self.semantics.parallel() {
                for &m in s.among.iter().filter(|&&m| m != a) {
                    parts.push(Expr::negate(Expr::Var(self.action_vars[t][m])));
                }
            }
        }
        let e = Expr::implies(Expr::Var(l.var), Expr::negate(Expr::and(parts)));
        self.assert(&e);
    }

    /// Encodes lemma i's k-th history monitor up to state t: `h@0` is `or_none`; `h@t+1`
    /// holds iff a `last` action is taken at t and no other action of `among` is, or `h@t`
    /// holds and no action of `among` is taken at t. (In a parallel step holding a `last`
    /// and another `among` action, `h@t+1` is false: the order is not known.)
    fn monitor_upto(&mut self, i: usize, k: usize, t: usize) {
        while self.lemmas[i].monitors[k].len() <= t {
            let s = self.lemmas[i].monitors[k].len();
            let v = self.var(|| format!("lemma!{i}.since{k}@{s}"));
            let since = self.lemmas[i].lemma.since[k].clone();
            if s == 0 {
                let x = Expr::Var(v);
                self.assert(&if since.or_none { x } else { Expr::negate(x) });
            } else {
                let prev = Expr::Var(self.lemmas[i].monitors[k][s - 1]);
                let acts = &self.action_vars[s - 1];
                let last: Vec<Expr> = since.last.iter().map(|&a| Expr::Var(acts[a])).collect();
                let others: Vec<Expr> = since
                    .among
                    .iter()
                    .filter(|a| !since.last.contains(a))
                    .map(|&a| Expr::Var(acts[a]))
                    .collect();
                let all: Vec<Expr> = since.among.iter().map(|&a| Expr::Var(acts[a])).collect();
                let now = Expr::Var(v);
                // h@s ⇒ (a `last` action at s-1, or h@s-1), and no other action of `among`.
                let mut why = last.clone();
                why.push(prev.clone());
                self.assert(&Expr::implies(now.clone(), Expr::or(why)));
                for o in &others {
                    self.assert(&Expr::implies(now.clone(), Expr::negate(o.clone())));
                }
                // A `last` action alone sets it; h@s-1 with no `among` action keeps it.
                for l in &last {
                    let mut cond = vec![l.clone()];
                    cond.extend(others.iter().cloned().map(Expr::negate));
                    self.assert(&Expr::implies(Expr::and(cond), now.clone()));
                }
                let mut keep = vec![prev];
                keep.extend(all.into_iter().map(Expr::negate));
                self.assert(&Expr::implies(Expr::and(keep), now));
            }
            self.lemmas[i].monitors[k].push(v);
        }
    }
}
