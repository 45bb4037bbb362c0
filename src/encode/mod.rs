//! The planning encoder: one emitter that drives any [`Outlet`] (SMT-LIB text, a live Z3
//! session, ...), so that the text a user reads and the formula a solver solves cannot drift.
//!
//! Bounded planning, step by step: a Bool per ground fluent per state and per ground action
//! per step; the initial state at 0 (closed world); an action implies its precondition at t
//! and its effects at t+1 (conditional effects read at t; deletes before adds); explanatory
//! frame axioms; at most one action per step (a ladder, linear in the actions), so horizon H
//! is satisfiable exactly when a plan of at most H actions exists.
//!
//! Growing the horizon keeps every clause: what holds for all horizons is asserted at base
//! level; what belongs to one horizon H (the goal at H, `sometime` up to H, ...) is guarded
//! by an activation literal `horizon@H`. Each user constraint has its own activation literal,
//! named after its label, so a failed check's assumptions give an unsat core of constraints.
//! Lemmas ("never this action in a state where ...") are kept as templates and instantiated
//! for every step, old and new.

mod expr;
mod lemmas;
mod monitors;
mod parallel;
mod symmetry;

pub use expr::{Answer, Expr, Outlet, Var};
pub use lemmas::{Blame, Core, Lemma, LemmaId, Since};

use crate::ground::{GroundConstraint, Grounded, Prop};
use lemmas::LemmaEntry;
use parallel::Interference;

/// Counts of what was emitted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Size {
    pub vars: usize,
    pub assertions: usize,
}

/// The encoder of one ground task, up to a growing horizon, over one outlet.
pub struct Encoder<'g, O: Outlet> {
    pub g: &'g Grounded,
    pub out: O,
    names: Vec<String>,
    /// Variables made so far, and whether the outlet reads their names.
    count: u32,
    named: bool,
    /// fluent var at state t: fluent_vars[t][f]
    fluent_vars: Vec<Vec<Var>>,
    action_vars: Vec<Vec<Var>>,
    horizon_vars: Vec<Var>,
    /// One activation literal per user constraint (index into `g.constraints`).
    pub constraint_vars: Vec<Var>,
    /// Per constraint, per part: monitor variables by state (seen-ψ chains, at-most-once).
    monitors: Vec<Vec<Vec<Vec<Var>>>>,
    /// Every lemma added, with its activation literal and whether it is still in force.
    lemmas: Vec<LemmaEntry>,
    /// The states introduced so far (0..=steps).
    steps: usize,
    pub size: Size,
    /// Which hard constraints are active (soft ones never are).
    pub active: Vec<bool>,
    semantics: Semantics,
    interference: Option<std::rc::Rc<Interference>>,
    /// Some hard constraint counts steps (`within`, ...): then an empty step may only
    /// follow empty steps, so that state i is the state after i actions, as the validator
    /// reads it. Other constraints do not see repeated states, and get no such clauses.
    counts_steps: bool,
    /// The deadline of `new_until`, checked while a step is encoded, and whether it passed.
    deadline: Option<std::time::Instant>,
    expired: bool,
    /// Per step, "some action is taken at t" (only with `counts_steps`).
    busy: Vec<Var>,
    /// Pairs of fluents no reachable state holds together, asserted at every state.
    mutexes: Vec<(crate::ground::FluentId, crate::ground::FluentId)>,
    /// Symmetry breaking (see `set_symmetry`): per ordered pair of consecutive members of a
    /// class, the class and the actions that use the first and those that use the second.
    symmetry: Vec<(usize, Vec<usize>, Vec<usize>)>,
    /// The classes, and per class the activation literal of its symmetry-breaking clauses.
    classes: Vec<Vec<crate::ir::ObjId>>,
    symmetry_vars: Vec<Var>,
    /// Per pair, the "first member used by step t" variables.
    used: Vec<Vec<Var>>,
}

/// What a step may hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Semantics {
    /// At most one action per step: horizon H finds the shortest plan (step-optimal).
    #[default]
    Sequential,
    /// ∀-step parallel plans (Rintanen, Heljanko and Niemelä 2006): the actions of a step
    /// are pairwise non-interfering, so every order of them is valid. At most one of them
    /// touches a fluent that a user constraint reads, and it goes last, so the states a
    /// linearisation passes through repeat the step states as far as the constraints see.
    ForallStep,
    /// ∃-step parallel plans (the same paper): the actions of a step run in one fixed order
    /// of all actions, and none may falsify what a later one needs. Steps hold more actions
    /// than ∀-step ones; the touching actions come last in the order, one per step.
    ExistsStep,
}

impl Semantics {
    /// Whether a step may hold several actions.
    pub fn parallel(self) -> bool {
        self != Semantics::Sequential
    }
}

impl<O: Outlet> std::fmt::Debug for Encoder<'_, O> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Encoder")
            .field("steps", &self.steps)
            .field("size", &self.size)
            .finish()
    }
}

impl<'g, O: Outlet> Encoder<'g, O> {
    /// Starts an encoding: state 0 with the initial state, and the constraints' literals.
    pub fn new(g: &'g Grounded, out: O) -> Self {
        Self::new_until(g, out, None)
    }

    /// Checks the deadline of [`Encoder::new_until`]; once it has passed, `expired` stays set.
    fn past_deadline(&mut self) -> bool {
        if !self.expired
            && self
                .deadline
                .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.expired = true;
        }
        self.expired
    }

    /// Whether encoding stopped at the deadline given to [`Encoder::new_until`] (a step left
    /// half-encoded: check nothing more).
    pub fn expired(&self) -> bool {
        self.expired
    }

    /// The same, with the mutex analysis stopped at `deadline` (then with no invariants).
    pub fn new_until(g: &'g Grounded, out: O, deadline: Option<std::time::Instant>) -> Self {
        let named = out.wants_names();
        let mut e = Encoder {
            g,
            out,
            names: Vec::new(),
            count: 0,
            named,
            fluent_vars: Vec::new(),
            action_vars: Vec::new(),
            horizon_vars: Vec::new(),
            constraint_vars: Vec::new(),
            monitors: g
                .constraints
                .iter()
                .map(|c| vec![Vec::new(); c.parts.len()])
                .collect(),
            lemmas: Vec::new(),
            steps: 0,
            size: Size::default(),
            active: g.constraints.iter().map(|c| !c.soft).collect(),
            semantics: Semantics::Sequential,
            interference: None,
            counts_steps: g.constraints.iter().any(GroundConstraint::counts_steps),
            busy: Vec::new(),
            deadline,
            expired: false,
            mutexes: crate::ground::mutex::mutexes_until(g, deadline),
            symmetry: Vec::new(),
            classes: Vec::new(),
            symmetry_vars: Vec::new(),
            used: Vec::new(),
        };
        e.out.comment(
            "castl: bounded planning, one Bool per fluent per state and per action per step",
        );
        for c in &g.constraints {
            let v = e.var(|| format!("constraint!{}", c.name));
            e.constraint_vars.push(v);
        }
        e.new_state();
        let init: Vec<Expr> = g
            .init
            .iter()
            .enumerate()
            .map(|(f, &b)| {
                let x = Expr::Var(e.fluent_vars[0][f]);
                if b { x } else { Expr::negate(x) }
            })
            .collect();
        e.out.comment("initial state");
        e.assert(&Expr::and(init));
        e.state_constraints(0);
        e
    }

    /// A new variable; its name is made only when the outlet reads names.
    fn var(&mut self, name: impl FnOnce() -> String) -> Var {
        let v = Var(self.count);
        self.count += 1;
        if self.named {
            let name = name();
            self.out.declare(v, &name);
            self.names.push(name);
        } else {
            self.out.declare(v, "");
        }
        self.size.vars += 1;
        v
    }

    /// At most one of `vars`, through rustsat's ladder encoding (Gent and Nightingale 2004):
    /// its auxiliary variables become named variables of the encoding (`amo!3.0`, ...), so
    /// every outlet, text or live, gets the same clauses.
    fn at_most_one(&mut self, vars: &[Var], prefix: &str) {
        use rustsat::encodings::am1::Encode;
        if vars.len() < 2 {
            return;
        }
        let first = self.count;
        let mut vm =
            rustsat::instances::BasicVarManager::from_next_free(rustsat::types::Var::new(first));
        let mut cnf = rustsat::instances::Cnf::new();
        let mut enc = rustsat::encodings::am1::Ladder::from(
            vars.iter()
                .map(|v| rustsat::types::Lit::new(v.0, false))
                .collect::<Vec<_>>(),
        );
        // A `Cnf` grows without bound: the only error is running out of memory.
        if enc.encode(&mut cnf, &mut vm).is_err() {
            panic!("out of memory while encoding at-most-one");
        }
        let next = rustsat::instances::ManageVars::n_used(&vm);
        for i in first..next {
            let v = self.var(|| format!("{prefix}.{}", i - first));
            debug_assert_eq!(v.0, i);
        }
        for cl in cnf {
            let lits: Vec<Expr> = cl
                .iter()
                .map(|l| {
                    let x = Expr::Var(Var(l.vidx32()));
                    if l.is_neg() { Expr::negate(x) } else { x }
                })
                .collect();
            self.assert(&Expr::or(lits));
        }
    }

    /// Switches to parallel (∀-step or ∃-step) plans; only before the first step.
    pub fn set_semantics(&mut self, s: Semantics) {
        assert_eq!(
            self.steps, 0,
            "the semantics is fixed once a step is encoded"
        );
        self.semantics = s;
    }

    pub fn semantics(&self) -> Semantics {
        self.semantics
    }

    fn assert(&mut self, e: &Expr) {
        if *e != Expr::True {
            self.out.assert(e);
            self.size.assertions += 1;
        }
    }

    /// A variable's name (empty when the outlet reads no names, as the SAT solver).
    pub fn name(&self, v: Var) -> &str {
        self.names.get(v.0 as usize).map_or("", String::as_str)
    }

    /// The number of steps encoded so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    fn new_state(&mut self) {
        let t = self.fluent_vars.len();
        let vars: Vec<Var> = (0..self.g.fluents.len())
            .map(|f| {
                let g = self.g;
                self.var(|| format!("{}@{t}", g.fluent_names[f]))
            })
            .collect();
        if t > 0 && !self.mutexes.is_empty() {
            self.out.comment(&format!(
                "state {t}: mutex invariants (implied, for the solver)"
            ));
            let m = std::mem::take(&mut self.mutexes);
            for &(p, q) in &m {
                self.assert(&Expr::or(vec![
                    Expr::negate(Expr::Var(vars[p as usize])),
                    Expr::negate(Expr::Var(vars[q as usize])),
                ]));
            }
            self.mutexes = m;
        }
        self.fluent_vars.push(vars);
    }

    /// The expression of a ground formula at state t.
    pub fn at(&self, g: &Prop, t: usize) -> Expr {
        match g {
            Prop::True => Expr::True,
            Prop::False => Expr::False,
            Prop::Lit(f, pos) => {
                let x = Expr::Var(self.fluent_vars[t][*f as usize]);
                if *pos { x } else { Expr::negate(x) }
            }
            Prop::And(xs) => Expr::and(xs.iter().map(|x| self.at(x, t)).collect()),
            Prop::Or(xs) => Expr::or(xs.iter().map(|x| self.at(x, t)).collect()),
        }
    }

    fn guarded(&self, k: usize, e: Expr) -> Expr {
        Expr::implies(Expr::Var(self.constraint_vars[k]), e)
    }

    /// Adds step `steps` → `steps + 1`: action variables, transitions, frame axioms, the
    /// at-most-one ladder, base-level constraint parts and lemmas for the new step.
    pub fn add_step(&mut self) {
        let t = self.steps;
        self.new_state();
        let acts: Vec<Var> = (0..self.g.actions.len())
            .map(|a| {
                let g = self.g;
                self.var(|| format!("{}@{t}", g.action_names[a]))
            })
            .collect();
        self.action_vars.push(acts.clone());
        self.out
            .comment(&format!("step {t}: actions, effects, frame axioms"));
        // Effects and the explanations of every change.
        let nf = self.g.fluents.len();
        let mut add_causes: Vec<Vec<Expr>> = vec![Vec::new(); nf];
        let mut del_causes: Vec<Vec<Expr>> = vec![Vec::new(); nf];
        for (ai, a) in self.g.actions.iter().enumerate() {
            if ai % 16_384 == 16_383 && self.past_deadline() {
                return;
            }
            let av = Expr::Var(acts[ai]);
            let pre = self.at(&a.pre, t);
            self.assert(&Expr::implies(av.clone(), pre));
            for e in &a.effects {
                let cond = self.at(&e.cond, t);
                let fire = Expr::and(vec![av.clone(), cond]);
                let next = Expr::Var(self.fluent_vars[t + 1][e.fluent as usize]);
                if e.add {
                    self.assert(&Expr::implies(fire.clone(), next));
                    add_causes[e.fluent as usize].push(fire);
                } else {
                    // Deletes before adds: a delete holds unless the same action adds it too.
                    let adders: Vec<Expr> = a
                        .effects
                        .iter()
                        .filter(|x| x.add && x.fluent == e.fluent)
                        .map(|x| self.at(&x.cond, t))
                        .collect();
                    let fire_del = Expr::and(vec![fire, Expr::negate(Expr::or(adders))]);
                    self.assert(&Expr::implies(fire_del.clone(), Expr::negate(next)));
                    del_causes[e.fluent as usize].push(fire_del);
                }
            }
        }
        for f in 0..nf {
            if f % 16_384 == 16_383 && self.past_deadline() {
                return;
            }
            let (now, next) = (
                Expr::Var(self.fluent_vars[t][f]),
                Expr::Var(self.fluent_vars[t + 1][f]),
            );
            let became_true = Expr::and(vec![Expr::negate(now.clone()), next.clone()]);
            let became_false = Expr::and(vec![now, Expr::negate(next)]);
            let adds = std::mem::take(&mut add_causes[f]);
            let dels = std::mem::take(&mut del_causes[f]);
            self.assert(&Expr::implies(became_true, Expr::or(adds)));
            self.assert(&Expr::implies(became_false, Expr::or(dels)));
        }
        if self.past_deadline() {
            return;
        }
        match self.semantics {
            Semantics::Sequential => self.at_most_one(&acts, &format!("amo!{t}")),
            Semantics::ForallStep | Semantics::ExistsStep => {
                let inter = std::rc::Rc::clone(self.interference());
                for (ci, chain) in inter.chains.iter().enumerate() {
                    self.chain(&acts, chain, inter.both_ways, &format!("chain!{t}.{ci}"));
                }
                let touching: Vec<Var> = inter.touching.iter().map(|&a| acts[a]).collect();
                self.at_most_one(&touching, &format!("amo!{t}"));
            }
        }
        if self.counts_steps {
            self.busy_step(t, &acts);
        }
        self.steps += 1;
        self.symmetry_step(t);
        self.state_constraints(t + 1);
        self.step_constraints(t);
        for i in 0..self.lemmas.len() {
            if self.lemmas[i].active {
                self.assert_lemma(i, t);
            }
        }
    }

    /// Empty steps come last: `busy@t ⇒ some action at t`, and an action at t needs
    /// `busy@t-1`. A plan of k actions then takes steps 0..k-1 (its states are the ones the
    /// validator numbers), and longer horizons repeat the final state, which persists.
    fn busy_step(&mut self, t: usize, acts: &[Var]) {
        let b = self.var(|| format!("busy!{t}"));
        self.assert(&Expr::implies(
            Expr::Var(b),
            Expr::or(acts.iter().map(|&a| Expr::Var(a)).collect()),
        ));
        if let Some(&prev) = self.busy.last() {
            for &a in acts {
                self.assert(&Expr::implies(Expr::Var(a), Expr::Var(prev)));
            }
        }
        self.busy.push(b);
    }

    /// The literal that activates horizon `h` (the goal at h and the parts that depend on h).
    pub fn horizon(&mut self, h: usize) -> Var {
        while self.steps < h {
            self.add_step();
        }
        while self.horizon_vars.len() <= h {
            let hh = self.horizon_vars.len();
            let v = self.var(|| format!("horizon@{hh}"));
            self.horizon_vars.push(v);
            self.out.comment(&format!(
                "horizon {hh}: the goal and the parts that depend on the last state"
            ));
            let goal = self.at(&self.g.goal, hh);
            self.assert(&Expr::implies(Expr::Var(v), goal));
            for k in 0..self.g.constraints.len() {
                let parts = self.g.constraints[k].parts.clone();
                for part in &parts {
                    let e = self.horizon_part(part, hh);
                    let e = Expr::implies(Expr::Var(v), self.guarded(k, e));
                    self.assert(&e);
                }
            }
        }
        self.horizon_vars[h]
    }
}
