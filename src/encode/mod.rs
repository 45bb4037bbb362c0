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

use crate::ground::{ConstraintPart, Grounded, Prop};
use crate::ir::spec::Reading;

/// A variable of the encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var(pub u32);

/// A Boolean expression over variables.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    True,
    False,
    Var(Var),
    Not(Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    Implies(Box<Expr>, Box<Expr>),
    Iff(Box<Expr>, Box<Expr>),
}

impl Expr {
    pub fn negate(e: Expr) -> Expr {
        match e {
            Expr::True => Expr::False,
            Expr::False => Expr::True,
            Expr::Not(x) => *x,
            x => Expr::Not(Box::new(x)),
        }
    }
    pub fn and(v: Vec<Expr>) -> Expr {
        let mut out = Vec::new();
        for e in v {
            match e {
                Expr::True => {}
                Expr::False => return Expr::False,
                Expr::And(xs) => out.extend(xs),
                x => out.push(x),
            }
        }
        match out.len() {
            0 => Expr::True,
            1 => out.pop().unwrap_or(Expr::True),
            _ => Expr::And(out),
        }
    }
    pub fn or(v: Vec<Expr>) -> Expr {
        let mut out = Vec::new();
        for e in v {
            match e {
                Expr::False => {}
                Expr::True => return Expr::True,
                Expr::Or(xs) => out.extend(xs),
                x => out.push(x),
            }
        }
        match out.len() {
            0 => Expr::False,
            1 => out.pop().unwrap_or(Expr::False),
            _ => Expr::Or(out),
        }
    }
    pub fn implies(a: Expr, b: Expr) -> Expr {
        match (&a, &b) {
            (Expr::False, _) | (_, Expr::True) => Expr::True,
            (Expr::True, _) => b,
            (_, Expr::False) => Expr::negate(a),
            _ => Expr::Implies(Box::new(a), Box::new(b)),
        }
    }
    pub fn iff(a: Expr, b: Expr) -> Expr {
        Expr::Iff(Box::new(a), Box::new(b))
    }
}

/// A solver's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    Sat,
    Unsat,
    Unknown,
}

/// Where the encoding goes: a text file, or a live solver.
pub trait Outlet {
    /// Declares a Boolean variable with a readable name.
    fn declare(&mut self, v: Var, name: &str);
    /// Asserts an expression (permanently).
    fn assert(&mut self, e: &Expr);
    /// Checks satisfiability under assumptions (activation literals).
    fn check(&mut self, assumptions: &[Var]) -> Answer;
    /// A variable's value in the last model (after `Sat`).
    fn value(&mut self, v: Var) -> bool;
    /// The assumptions of the last `Unsat` that are to blame.
    fn core(&mut self) -> Vec<Var>;
    /// A comment, for text outlets (others ignore it).
    fn comment(&mut self, _text: &str) {}
}

/// A boxed outlet is an outlet, so a caller can choose the backend at run time.
impl<O: Outlet + ?Sized> Outlet for Box<O> {
    fn declare(&mut self, v: Var, name: &str) {
        (**self).declare(v, name);
    }
    fn assert(&mut self, e: &Expr) {
        (**self).assert(e);
    }
    fn check(&mut self, assumptions: &[Var]) -> Answer {
        (**self).check(assumptions)
    }
    fn value(&mut self, v: Var) -> bool {
        (**self).value(v)
    }
    fn core(&mut self) -> Vec<Var> {
        (**self).core()
    }
    fn comment(&mut self, text: &str) {
        (**self).comment(text);
    }
}

pub use crate::ground::Lemma;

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
struct LemmaEntry {
    lemma: Lemma,
    var: Var,
    active: bool,
    /// The objects it names (the action's and its fluents' arguments), sorted.
    objects: Vec<crate::ir::ObjId>,
}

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
}

/// The static interference of the ∀-step encoding, as ordered chains: in each chain, no
/// `writer` may be followed by a `reader` it is not (checked in both orders).
#[derive(Debug, Default)]
struct Interference {
    chains: Vec<Chain>,
    /// Actions whose effects touch a fluent that a constraint reads.
    touching: Vec<usize>,
}

/// One chain: actions in index order, each a writer, a reader or both.
#[derive(Debug, Default)]
struct Chain {
    entries: Vec<(usize, bool, bool)>,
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
        let mut e = Encoder {
            g,
            out,
            names: Vec::new(),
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
            mutexes: crate::ground::mutex::mutexes(g),
            symmetry: Vec::new(),
            classes: Vec::new(),
            symmetry_vars: Vec::new(),
            used: Vec::new(),
        };
        e.out.comment(
            "castl: bounded planning, one Bool per fluent per state and per action per step",
        );
        for c in &g.constraints {
            let v = e.var(format!("constraint!{}", c.name));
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

    fn var(&mut self, name: String) -> Var {
        let v = Var(self.names.len() as u32);
        self.out.declare(v, &name);
        self.names.push(name);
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
        let first = self.names.len() as u32;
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
            let v = self.var(format!("{prefix}.{}", i - first));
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

    /// A ∀-step chain in both directions: seen@i holds when a writer came at or before
    /// position i; a reader at j may not follow a writer before it (`seen@j-1 ⇒ ¬reader`).
    fn chain(&mut self, acts: &[Var], chain: &Chain, prefix: &str) {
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
                    let n = self.var(format!("{prefix}{dir}.{pos}"));
                    self.assert(&Expr::implies(av, Expr::Var(n)));
                    if let Some(s) = seen {
                        self.assert(&Expr::implies(Expr::Var(s), Expr::Var(n)));
                    }
                    seen = Some(n);
                }
            }
        }
    }

    fn interference(&mut self) -> &std::rc::Rc<Interference> {
        if self.interference.is_none() {
            self.interference = Some(std::rc::Rc::new(interference(self.g)));
        }
        self.interference.as_ref().unwrap_or_else(|| unreachable!())
    }

    /// Switches to parallel (∀-step) plans; only before the first step.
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

    pub fn name(&self, v: Var) -> &str {
        &self.names[v.0 as usize]
    }

    /// The number of steps encoded so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    fn new_state(&mut self) {
        let t = self.fluent_vars.len();
        let vars: Vec<Var> = (0..self.g.fluents.len())
            .map(|f| self.var(format!("{}@{t}", self.g.fluent_names[f])))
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
            .map(|a| self.var(format!("{}@{t}", self.g.action_names[a])))
            .collect();
        self.action_vars.push(acts.clone());
        self.out
            .comment(&format!("step {t}: actions, effects, frame axioms"));
        // Effects and the explanations of every change.
        let nf = self.g.fluents.len();
        let mut add_causes: Vec<Vec<Expr>> = vec![Vec::new(); nf];
        let mut del_causes: Vec<Vec<Expr>> = vec![Vec::new(); nf];
        for (ai, a) in self.g.actions.iter().enumerate() {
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
        match self.semantics {
            Semantics::Sequential => self.at_most_one(&acts, &format!("amo!{t}")),
            Semantics::ForallStep => {
                let inter = std::rc::Rc::clone(self.interference());
                for (ci, chain) in inter.chains.iter().enumerate() {
                    self.chain(&acts, chain, &format!("chain!{t}.{ci}"));
                }
                let touching: Vec<Var> = inter.touching.iter().map(|&a| acts[a]).collect();
                self.at_most_one(&touching, &format!("amo!{t}"));
            }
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

    /// Constraint parts that hold at state t whatever the horizon.
    fn state_constraints(&mut self, t: usize) {
        for k in 0..self.g.constraints.len() {
            let c = &self.g.constraints[k];
            for (pi, part) in c.parts.iter().enumerate() {
                let mut out: Vec<Expr> = Vec::new();
                match part {
                    ConstraintPart::Always(f) => out.push(self.at(f, t)),
                    ConstraintPart::SometimeBefore(f, g) => {
                        // seen@t ⇔ seen@t-1 ∨ g@t;  f@t ⇒ seen@t-1 (strict)
                        let prev = self.monitors[k][pi].first().and_then(|m| m.last()).copied();
                        let seen = self.var(format!("seen!{}.{pi}@{t}", c.name));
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
                        let p = self.var(format!("held!{}.{pi}@{t}", c.name));
                        let q = self.var(format!("fell!{}.{pi}@{t}", c.name));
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
                                let seen = self.var(format!("latched!{}.{pi}.{mi}@{t}", c.name));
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
    fn step_constraints(&mut self, t: usize) {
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

    /// The literal that activates horizon `h` (the goal at h and the parts that depend on h).
    pub fn horizon(&mut self, h: usize) -> Var {
        while self.steps < h {
            self.add_step();
        }
        while self.horizon_vars.len() <= h {
            let hh = self.horizon_vars.len();
            let v = self.var(format!("horizon@{hh}"));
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

    /// The part of a constraint that depends on the final state H (which persists after it).
    fn horizon_part(&self, part: &ConstraintPart, h: usize) -> Expr {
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
                            Expr::or((i..=(i + n).min(h)).map(|j| at(g, j)).collect()),
                        )
                    })
                    .collect(),
            ),
            ConstraintPart::HoldDuring(a, b, f) => Expr::and((*a..*b).map(|i| at(f, i)).collect()),
            ConstraintPart::HoldAfter(n, f) => {
                Expr::and(((n + 1)..=(n + 1).max(h)).map(|i| at(f, i)).collect())
            }
            ConstraintPart::Always(_)
            | ConstraintPart::SometimeBefore(..)
            | ConstraintPart::AtMostOnce(_)
            | ConstraintPart::Implication(_) => Expr::True,
        }
    }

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
            .map(|ci| self.var(format!("symmetry!{ci}")))
            .collect();
        self.used = vec![Vec::new(); self.symmetry.len()];
        for t in 0..self.steps {
            self.symmetry_step(t);
        }
    }

    /// The symmetry-breaking clauses of step t: `used_k@t ⇒ used_k@t-1 ∨ (an action using
    /// member k at t)`, and `(an action using member k+1 at t) ⇒ used_k@t`, the latter under
    /// the class's activation literal.
    fn symmetry_step(&mut self, t: usize) {
        if self.symmetry_vars.is_empty() {
            return;
        }
        if t == 0 {
            self.out
                .comment("symmetry breaking: interchangeable objects used in order");
        }
        for p in 0..self.symmetry.len() {
            let s = self.symmetry_vars[self.symmetry[p].0];
            let u = self.var(format!("used!{p}@{t}"));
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

    /// The symmetry literals that are sound to assume: every class's when `lemmas` is
    /// false (no lemma is assumed), else those of the classes no lemma in force names.
    fn base_assumptions(&self, lemmas: bool) -> Vec<Var> {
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
    /// in a ∀-step plan, the one action that touches what the constraints read goes last.
    pub fn plan_steps(&mut self, h: usize) -> Vec<Vec<usize>> {
        let touching = match self.semantics {
            Semantics::Sequential => Vec::new(),
            Semantics::ForallStep => self.interference().touching.clone(),
        };
        let mut out = Vec::new();
        for t in 0..h {
            let mut step: Vec<usize> = (0..self.g.actions.len())
                .filter(|&a| self.out.value(self.action_vars[t][a]))
                .collect();
            step.sort_by_key(|a| touching.binary_search(a).is_ok());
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
    fn symmetry_for(&self, blame: &[Blame]) -> Vec<Var> {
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

    fn blame_var(&self, b: Blame) -> Var {
        match b {
            Blame::Constraint(k) => self.constraint_vars[k],
            Blame::Lemma(l) => self.lemmas[l.0].var,
        }
    }

    /// The constraints and lemmas in the last unsat core, constraints first, each in order.
    fn core_blame(&mut self) -> Vec<Blame> {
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
        let var = self.var(format!("lemma!{}", id.0));
        let mut objects: Vec<crate::ir::ObjId> = self.g.actions[l.action].args.clone();
        for &(f, _) in &l.state {
            objects.extend(self.g.fluents[f as usize].args.iter().copied());
        }
        objects.sort_unstable();
        objects.dedup();
        self.lemmas.push(LemmaEntry {
            lemma: l,
            var,
            active: true,
            objects,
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

    /// The handles of the lemmas in force.
    pub fn lemmas_in_force(&self) -> Vec<LemmaId> {
        (0..self.lemmas.len())
            .filter(|&i| self.lemmas[i].active)
            .map(LemmaId)
            .collect()
    }

    fn assert_lemma(&mut self, i: usize, t: usize) {
        let l = &self.lemmas[i];
        let mut parts = vec![Expr::Var(self.action_vars[t][l.lemma.action])];
        for &(f, pos) in &l.lemma.state {
            let x = Expr::Var(self.fluent_vars[t][f as usize]);
            parts.push(if pos { x } else { Expr::negate(x) });
        }
        let e = Expr::implies(Expr::Var(l.var), Expr::negate(Expr::and(parts)));
        self.assert(&e);
    }
}

/// The ∀-step interference of a ground task, as chains per fluent: deleters against the
/// actions that need it true, adders against those that need it false, adders against
/// deleters; an effect condition counts as needing both (any change alters the effect).
fn interference(g: &Grounded) -> Interference {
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
