//! Classical PDDL with the constraints compiled away, for any classical planner.
//!
//! Regression, without automata (Percassi and Gerevini 2019, "TCORE"; Bonassi et al. 2021),
//! on the ground task: every ground action becomes a 0-ary action, and each constraint
//! changes only the actions whose effects touch a fluent it reads.
//!
//! - `always φ`: φ must hold initially; an action touching φ gets the precondition R(φ, a),
//!   the regression of φ through its effects. Conjuncts the action does not touch are left
//!   out (they hold before it, so they hold after).
//! - `sometime φ`: a monitor set by `(when R(φ, a) ...)`, required in the goal.
//! - `at-most-once φ`: a monitor "φ has held"; an action may not make φ true again once it
//!   held and became false.
//! - `sometime-before φ ψ`: a monitor "ψ has held"; an action making φ true needs it.
//! - `sometime-after φ ψ`: a monitor "φ is waiting for ψ", which the goal requires false.
//! - `at end φ`: a goal. Implications: state-conditioned ones add the condition to the
//!   matching actions' preconditions, forbidden actions are dropped, latched ones read a
//!   monitor "φ has held", or φ itself where no action can undo it (no negative literal, no
//!   fluent of it that an action deletes: childsnack's `served`).
//! - The step-counting operators (`within`, `always-within`, `hold-during`, `hold-after`)
//!   need counters, which classical PDDL has not: printing rejects them (E0010). Held as
//!   data ([`lower`]) they become a [`Clock`] that castl's own search reads. Preferences
//!   (soft) are left out, and said so.
//!
//! An action whose new precondition is false is dropped. [`compile`] prints the result
//! ground: names are the ground actions' (`stack_b_a`), lower case, so that a plan maps back
//! one to one. [`compile_lifted`] (`castl compile --target pddl`'s default) keeps every schema
//! the constraints leave alone as the domain wrote it (`lifted.rs`).

mod lifted;
pub use lifted::compile_lifted;

use crate::ground::{ConstraintPart, FluentId, Grounded, Prop};
use crate::ir::spec::Reading;
use std::collections::BTreeMap;
use std::fmt::Write;

/// What to write.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Split actions on their conditional effects (for planners without `when`).
    pub no_conditional_effects: bool,
    /// Every action ground ([`compile`]), not lifted where it can be ([`compile_lifted`]).
    pub ground: bool,
}

/// A constraint part the compilation cannot express.
#[derive(Debug, Clone, PartialEq)]
pub struct Unsupported {
    /// Index into `Grounded::constraints`.
    pub constraint: usize,
    pub what: &'static str,
}

/// The compiled task.
#[derive(Debug, Clone)]
pub struct Classical {
    pub domain: String,
    pub problem: String,
    /// Per compiled action (in output order): its name and the ground action it stands for.
    pub actions: Vec<(String, usize)>,
    /// Counts, for benchmarks: actions, precondition literals, monitor fluents.
    pub stats: Stats,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub actions: usize,
    pub dropped: usize,
    pub monitors: usize,
    pub precondition_literals: usize,
    pub soft_left_out: usize,
    /// Schemas printed as the domain wrote them ([`compile_lifted`]; 0 when ground).
    pub lifted: usize,
}

/// One effect of a compiled action, over fluents and monitors (ids above the fluents).
#[derive(Debug, Clone, PartialEq)]
pub struct Eff {
    pub cond: Prop,
    pub fluent: FluentId,
    pub add: bool,
}

/// An action under construction: its precondition's conjuncts.
#[derive(Debug, Clone)]
struct Act {
    ground: usize,
    pre: Vec<Prop>,
    effects: Vec<Eff>,
}

/// A compiled action: the ground action it stands for, its whole precondition (the
/// original one and what the constraints add) and its effects (monitor updates included).
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    pub ground: usize,
    pub pre: Prop,
    pub effects: Vec<Eff>,
}

/// The ground task with its constraints compiled away, as data: what `--target pddl`
/// prints, and what castl's own heuristic search (`crate::search`) plans on. Fluents are the
/// ground task's, then the monitors (`fluents..names.len()`).
#[derive(Debug, Clone, PartialEq)]
pub struct Compiled {
    /// Every fluent's name, the monitors' last.
    pub names: Vec<String>,
    /// How many of them are the ground task's fluents.
    pub fluents: usize,
    pub init: Vec<bool>,
    /// The actions that can ever run, in ground order.
    pub actions: Vec<Action>,
    /// The goal and what the constraints require at the end; `Prop::False` when a
    /// constraint is violated in the initial state.
    pub goal: Prop,
    /// The constraints that count steps, which no monitor can hold (`None`: there are none).
    pub clock: Option<Clock>,
    pub stats: Stats,
}

/// The constraints that count steps (`within`, `always-within`, `hold-during`,
/// `hold-after`), for a searcher that counts: the state carries a step counter and one age
/// per `always-within`, as bits after the monitors (named fluents that no action, precondition
/// or goal names), and the searcher checks the deadlines as it steps (`search::space::step`).
/// The monitors still hold what a relaxation can read: `within k φ` is `sometime φ` (its
/// monitor in the goal) with a deadline, `always-within k φ ψ` is `sometime-after φ ψ`
/// (its monitor false in the goal) with a deadline, so heuristics see both. The semantics
/// are the validator's: states past the plan's end repeat its final state.
#[derive(Debug, Clone, PartialEq)]
pub struct Clock {
    /// The step counter's first bit in the state, and its width (0: no part reads it).
    pub at: usize,
    pub width: u32,
    /// The counter's value once every part that reads it is settled (`within` met,
    /// `hold-during` over, `hold-after` begun): above every step count a part compares with,
    /// so that states that differ only in a step count nobody reads any more are one state.
    pub settled: u64,
    pub parts: Vec<Timed>,
}

/// One step-counting part of a constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct Timed {
    /// Index into `Grounded::constraints`.
    pub constraint: usize,
    pub deadline: Deadline,
}

/// What a step-counting part requires, over the step counter `t` (the state's index).
#[derive(Debug, Clone, PartialEq)]
pub enum Deadline {
    /// `within k φ`: the monitor `held` ("φ has held") is true by state k.
    Within { k: u64, held: FluentId },
    /// `always-within k φ ψ`: the monitor `waiting` ("φ has held, ψ not since") is true in
    /// at most k states in a row (ψ holds within k states of every state where φ does);
    /// the run so far, less one, is the counter at bit `age`, `width` bits wide.
    AlwaysWithin {
        k: u64,
        waiting: FluentId,
        age: usize,
        width: u32,
    },
    /// `hold-during a b φ` (a < b): φ in states a to b − 1, and in the final state when the
    /// plan ends before state a.
    HoldDuring { from: u64, to: u64, phi: Prop },
    /// `hold-after k φ`: φ in every state after state k, and in the final state when the
    /// plan ends by state k.
    HoldAfter { k: u64, phi: Prop },
}

impl Deadline {
    fn what(&self) -> &'static str {
        match self {
            Deadline::Within { .. } => "within",
            Deadline::AlwaysWithin { .. } => "always-within",
            Deadline::HoldDuring { .. } => "hold-during",
            Deadline::HoldAfter { .. } => "hold-after",
        }
    }
}

impl Clock {
    /// Whether a state reached in fewer steps keeps every part whenever the same state
    /// reached in more does: true of `within` (more time left), `hold-after` (its interval
    /// begins later) and `always-within` (it reads no step count), not of `hold-during`.
    /// Then a search may hold the state reached in fewest steps for all the others.
    pub fn fewer_steps_dominate(&self) -> bool {
        self.parts
            .iter()
            .all(|p| !matches!(p.deadline, Deadline::HoldDuring { .. }))
    }
}

/// The bits that hold the numbers 0 to `max`.
fn bits_for(max: u64) -> u32 {
    u64::BITS - max.leading_zeros()
}

impl Compiled {
    /// The compiled task as a ground task of its own, without constraints: the monitors
    /// are fluents (with no atom: `args` empty, `pred` `u32::MAX`), and action i is compiled
    /// action i (`self.actions[i].ground` is its action in `g`, the task it was compiled
    /// from). A planner that plans on this needs no constraint of its own, as an external
    /// one on `--target pddl`'s output; object symmetry is not read from it (the monitors
    /// name objects the atoms do not show).
    pub fn as_task(&self, g: &Grounded) -> Grounded {
        debug_assert!(
            self.clock.is_none(),
            "a task with a clock has no classical form"
        );
        let mut fluents = g.fluents[..self.fluents].to_vec();
        fluents.resize(
            self.names.len(),
            crate::ir::GroundAtom {
                pred: crate::ir::PredId(u32::MAX),
                args: Vec::new(),
            },
        );
        let actions: Vec<crate::ground::GroundAction> = self
            .actions
            .iter()
            .map(|a| {
                let of = &g.actions[a.ground];
                crate::ground::GroundAction {
                    schema: of.schema,
                    args: of.args.clone(),
                    name: of.name.clone(),
                    pre: a.pre.clone(),
                    effects: a
                        .effects
                        .iter()
                        .map(|e| crate::ground::GroundEffect {
                            cond: e.cond.clone(),
                            fluent: e.fluent,
                            add: e.add,
                        })
                        .collect(),
                    cost: of.cost,
                }
            })
            .collect();
        Grounded {
            fluents,
            fluent_names: self.names.clone(),
            init: self.init.clone(),
            action_names: self
                .actions
                .iter()
                .map(|a| g.action_names[a.ground].clone())
                .collect(),
            actions,
            goal: self.goal.clone(),
            constraints: Vec::new(),
            stats: g.stats.clone(),
        }
    }
}

fn fluents_of(g: &Prop, out: &mut Vec<FluentId>) {
    let mut lits = Vec::new();
    g.literals(&mut lits);
    out.extend(lits.into_iter().map(|(f, _)| f));
}

fn eval(g: &Prop, state: &[bool]) -> bool {
    match g {
        Prop::True => true,
        Prop::False => false,
        Prop::Lit(f, p) => state[*f as usize] == *p,
        Prop::And(xs) => xs.iter().all(|x| eval(x, state)),
        Prop::Or(xs) => xs.iter().any(|x| eval(x, state)),
    }
}

/// The value of fluent f after the action, as a formula of the state before it (deletes
/// before adds: an add wins).
fn after(effects: &[Eff], f: FluentId) -> Option<Prop> {
    let adds: Vec<Prop> = effects
        .iter()
        .filter(|e| e.add && e.fluent == f)
        .map(|e| e.cond.clone())
        .collect();
    let dels: Vec<Prop> = effects
        .iter()
        .filter(|e| !e.add && e.fluent == f)
        .map(|e| e.cond.clone())
        .collect();
    if adds.is_empty() && dels.is_empty() {
        return None;
    }
    Some(Prop::or(vec![
        Prop::or(adds),
        Prop::and(vec![Prop::Lit(f, true), Prop::or(dels).negate()]),
    ]))
}

/// R(φ, a): φ after the action, read before it.
fn regress(g: &Prop, effects: &[Eff]) -> Prop {
    match g {
        Prop::True | Prop::False => g.clone(),
        Prop::Lit(f, p) => match after(effects, *f) {
            Some(x) => {
                if *p {
                    x
                } else {
                    x.negate()
                }
            }
            None => g.clone(),
        },
        Prop::And(xs) => Prop::and(xs.iter().map(|x| regress(x, effects)).collect()),
        Prop::Or(xs) => Prop::or(xs.iter().map(|x| regress(x, effects)).collect()),
    }
}

/// Whether every conjunct of `phi` is one of `goal`'s (nested conjunctions read flat).
fn implies(goal: &Prop, phi: &Prop) -> bool {
    fn conjuncts<'p>(p: &'p Prop, out: &mut Vec<&'p Prop>) {
        match p {
            Prop::And(xs) => xs.iter().for_each(|x| conjuncts(x, out)),
            Prop::True => {}
            x => out.push(x),
        }
    }
    let (mut have, mut need) = (Vec::new(), Vec::new());
    conjuncts(goal, &mut have);
    conjuncts(phi, &mut need);
    need.iter().all(|x| have.contains(x))
}

fn touches(effects: &[Eff], fl: &[FluentId]) -> bool {
    effects.iter().any(|e| fl.contains(&e.fluent))
}

/// Compiles the constraints of a ground task away and prints the result as PDDL.
pub fn compile(
    g: &Grounded,
    domain_name: &str,
    problem_name: &str,
    opts: Options,
) -> Result<Classical, Vec<Unsupported>> {
    let c = printable(lower(g))?;
    let kept = if opts.no_conditional_effects {
        split_conditional(c.actions)
    } else {
        c.actions
    };
    Ok(print(
        g,
        &c.names,
        c.fluents,
        &c.init,
        &kept,
        &c.goal,
        domain_name,
        problem_name,
        c.stats,
    ))
}

/// `c`, unless it has a clock, which classical PDDL cannot print: then one entry per
/// constraint that counts steps.
fn printable(c: Compiled) -> Result<Compiled, Vec<Unsupported>> {
    let Some(k) = &c.clock else { return Ok(c) };
    let mut bad: Vec<Unsupported> = k
        .parts
        .iter()
        .map(|p| Unsupported {
            constraint: p.constraint,
            what: p.deadline.what(),
        })
        .collect();
    bad.dedup_by(|a, b| a.constraint == b.constraint);
    Err(bad)
}

/// Compiles the constraints of a ground task away, into a classical task held as data; the
/// constraints that count steps go into its [`Clock`].
pub fn lower(g: &Grounded) -> Compiled {
    let nf = g.fluents.len();
    let mut names: Vec<String> = g.fluent_names.clone();
    let mut init: Vec<bool> = g.init.clone();
    let mut acts: Vec<Option<Act>> = g
        .actions
        .iter()
        .enumerate()
        .map(|(i, a)| {
            Some(Act {
                ground: i,
                pre: vec![a.pre.clone()],
                effects: a
                    .effects
                    .iter()
                    .map(|e| Eff {
                        cond: e.cond.clone(),
                        fluent: e.fluent,
                        add: e.add,
                    })
                    .collect(),
            })
        })
        .collect();
    let mut goal = vec![g.goal.clone()];
    let mut impossible = false;
    let mut stats = Stats::default();
    // The step-counting parts (constraint, deadline, tag), their counters placed after every
    // monitor (the tag names an age's bits).
    let mut timed: Vec<(usize, Deadline, String)> = Vec::new();
    let mut latched: BTreeMap<Prop, FluentId> = BTreeMap::new();
    // Monitor effects are computed from the original effects of each action, and added after
    // every constraint has been read (so one constraint's monitor never reads another's).
    let mut monitor_effects: Vec<Vec<Eff>> = vec![Vec::new(); acts.len()];
    let original: Vec<Vec<Eff>> = acts
        .iter()
        .map(|a| a.as_ref().map(|a| a.effects.clone()).unwrap_or_default())
        .collect();
    // "φ has held" is φ itself where φ cannot become false once true: it has no negative
    // literal, and no action deletes one of its fluents (childsnack's `served`). Read as a
    // precondition there, it needs no monitor, whose conditional setting LM-cut reads
    // weakly: on kitchen p01, `forbid serve_sandwich ... until` the young are served joined
    // their serves into one landmark (LM-cut 9 against 11, the LP 20 against the optimum
    // 21), and A* ran out of 60 s.
    let mut deleted = vec![false; g.fluents.len()];
    for e in original.iter().flatten().filter(|e| !e.add) {
        deleted[e.fluent as usize] = true;
    }
    let monotone = |phi: &Prop| {
        let mut lits = Vec::new();
        phi.literals(&mut lits);
        lits.iter().all(|&(f, pos)| pos && !deleted[f as usize])
    };
    let new_monitor = |names: &mut Vec<String>, init: &mut Vec<bool>, name: String, v: bool| {
        names.push(name);
        init.push(v);
        (names.len() - 1) as FluentId
    };
    for (ci, c) in g.constraints.iter().enumerate() {
        if c.soft {
            stats.soft_left_out += 1;
            continue;
        }
        for (pi, part) in c.parts.iter().enumerate() {
            let tag = format!("castl-{}-{pi}", crate::names::pddl_identifier(&c.name));
            match part {
                ConstraintPart::Always(phi) => {
                    if !eval(phi, &g.init) {
                        impossible = true;
                    }
                    let mut fl = Vec::new();
                    fluents_of(phi, &mut fl);
                    let conj: Vec<Prop> = match phi {
                        Prop::And(xs) => xs.clone(),
                        x => vec![x.clone()],
                    };
                    for (i, a) in acts.iter_mut().enumerate() {
                        let Some(a) = a else { continue };
                        if !touches(&original[i], &fl) {
                            continue;
                        }
                        for x in &conj {
                            let mut xf = Vec::new();
                            fluents_of(x, &mut xf);
                            if touches(&original[i], &xf) {
                                a.pre.push(regress(x, &original[i]));
                            }
                        }
                    }
                }
                ConstraintPart::AtEnd(phi) => goal.push(phi.clone()),
                ConstraintPart::Sometime(phi) | ConstraintPart::Within(_, phi) => {
                    // The goal's final state keeps `sometime φ` when the goal implies φ; a
                    // monitor for it in the goal would only blur the heuristics (LM-cut and
                    // the state equation read its setting as one more conditional goal).
                    let implied = implies(&g.goal, phi);
                    let n = match part {
                        ConstraintPart::Within(n, _) => Some(*n as u64),
                        _ => None,
                    };
                    if eval(phi, &g.init) || n.is_none() && implied {
                        continue;
                    }
                    if n == Some(0) {
                        impossible = true;
                        continue;
                    }
                    let m = new_monitor(&mut names, &mut init, format!("{tag}-sometime"), false);
                    stats.monitors += 1;
                    let mut fl = Vec::new();
                    fluents_of(phi, &mut fl);
                    for (i, eff) in original.iter().enumerate() {
                        if acts[i].is_some() && touches(eff, &fl) {
                            monitor_effects[i].push(Eff {
                                cond: regress(phi, eff),
                                fluent: m,
                                add: true,
                            });
                        }
                    }
                    // A `within` needs its monitor for the deadline; in the goal only when
                    // the goal does not imply φ (the step into a goal state sets it).
                    if !implied {
                        goal.push(Prop::Lit(m, true));
                    }
                    if let Some(k) = n {
                        let deadline = Deadline::Within { k, held: m };
                        timed.push((ci, deadline, tag));
                    }
                }
                ConstraintPart::AtMostOnce(phi) => {
                    let held = new_monitor(
                        &mut names,
                        &mut init,
                        format!("{tag}-held"),
                        eval(phi, &g.init),
                    );
                    stats.monitors += 1;
                    let mut fl = Vec::new();
                    fluents_of(phi, &mut fl);
                    for (i, eff) in original.iter().enumerate() {
                        let Some(a) = &mut acts[i] else { continue };
                        if !touches(eff, &fl) {
                            continue;
                        }
                        let r = regress(phi, eff);
                        a.pre.push(Prop::or(vec![
                            Prop::Lit(held, false),
                            phi.clone(),
                            r.clone().negate(),
                        ]));
                        monitor_effects[i].push(Eff {
                            cond: r,
                            fluent: held,
                            add: true,
                        });
                    }
                }
                ConstraintPart::SometimeBefore(phi, psi) => {
                    if eval(phi, &g.init) {
                        impossible = true;
                    }
                    let seen = new_monitor(
                        &mut names,
                        &mut init,
                        format!("{tag}-seen"),
                        eval(psi, &g.init),
                    );
                    stats.monitors += 1;
                    let (mut fp, mut fq) = (Vec::new(), Vec::new());
                    fluents_of(phi, &mut fp);
                    fluents_of(psi, &mut fq);
                    for (i, eff) in original.iter().enumerate() {
                        let Some(a) = &mut acts[i] else { continue };
                        if touches(eff, &fp) {
                            a.pre.push(Prop::or(vec![
                                regress(phi, eff).negate(),
                                Prop::Lit(seen, true),
                            ]));
                        }
                        if touches(eff, &fq) {
                            monitor_effects[i].push(Eff {
                                cond: regress(psi, eff),
                                fluent: seen,
                                add: true,
                            });
                        }
                    }
                }
                ConstraintPart::SometimeAfter(phi, psi)
                | ConstraintPart::AlwaysWithin(_, phi, psi) => {
                    let waiting = eval(phi, &g.init) && !eval(psi, &g.init);
                    let p = new_monitor(&mut names, &mut init, format!("{tag}-waiting"), waiting);
                    if let ConstraintPart::AlwaysWithin(n, ..) = part {
                        let k = *n as u64;
                        impossible |= k == 0 && waiting;
                        let deadline = Deadline::AlwaysWithin {
                            k,
                            waiting: p,
                            age: 0,
                            width: bits_for(k.saturating_sub(1)),
                        };
                        timed.push((ci, deadline, tag.clone()));
                    }
                    stats.monitors += 1;
                    let mut fl = Vec::new();
                    fluents_of(phi, &mut fl);
                    fluents_of(psi, &mut fl);
                    for (i, eff) in original.iter().enumerate() {
                        if acts[i].is_none() || !touches(eff, &fl) {
                            continue;
                        }
                        let (rp, rq) = (regress(phi, eff), regress(psi, eff));
                        monitor_effects[i].push(Eff {
                            cond: Prop::and(vec![rp, rq.clone().negate()]),
                            fluent: p,
                            add: true,
                        });
                        monitor_effects[i].push(Eff {
                            cond: rq,
                            fluent: p,
                            add: false,
                        });
                    }
                    goal.push(Prop::Lit(p, false));
                }
                ConstraintPart::Implication(matches) => {
                    for (ai, cond) in matches {
                        match cond {
                            None => {
                                if acts[*ai].take().is_some() {
                                    stats.dropped += 1;
                                }
                            }
                            Some((Reading::State, phi)) => {
                                if let Some(a) = &mut acts[*ai] {
                                    a.pre.push(phi.clone());
                                }
                            }
                            Some((Reading::Latched, phi)) if monotone(phi) => {
                                if let Some(a) = &mut acts[*ai] {
                                    a.pre.push(phi.clone());
                                }
                            }
                            Some((Reading::Latched, phi)) => {
                                let m = match latched.get(phi) {
                                    Some(&m) => m,
                                    None => {
                                        let m = new_monitor(
                                            &mut names,
                                            &mut init,
                                            format!("castl-held-{}", latched.len()),
                                            eval(phi, &g.init),
                                        );
                                        stats.monitors += 1;
                                        let mut fl = Vec::new();
                                        fluents_of(phi, &mut fl);
                                        for (i, eff) in original.iter().enumerate() {
                                            if touches(eff, &fl) {
                                                monitor_effects[i].push(Eff {
                                                    cond: regress(phi, eff),
                                                    fluent: m,
                                                    add: true,
                                                });
                                            }
                                        }
                                        latched.insert(phi.clone(), m);
                                        m
                                    }
                                };
                                if let Some(a) = &mut acts[*ai] {
                                    a.pre.push(Prop::Lit(m, true));
                                }
                            }
                        }
                    }
                }
                ConstraintPart::HoldDuring(a, b, phi) => {
                    let (from, to) = (*a as u64, *b as u64);
                    if from >= to {
                        continue; // an empty interval
                    }
                    impossible |= from == 0 && !eval(phi, &g.init);
                    let phi = phi.clone();
                    let deadline = Deadline::HoldDuring { from, to, phi };
                    timed.push((ci, deadline, tag));
                }
                ConstraintPart::HoldAfter(n, phi) => {
                    let deadline = Deadline::HoldAfter {
                        k: *n as u64,
                        phi: phi.clone(),
                    };
                    timed.push((ci, deadline, tag));
                }
            }
        }
    }
    let clock = (!timed.is_empty()).then(|| place_counters(timed, &mut names, &mut init));
    for (i, m) in monitor_effects.into_iter().enumerate() {
        if let Some(a) = &mut acts[i] {
            a.effects.extend(m);
        }
    }
    // Drop what can never run; simplify the rest.
    let mut kept: Vec<Action> = Vec::new();
    for a in acts.into_iter().flatten() {
        let pre = Prop::and(a.pre);
        if pre == Prop::False {
            stats.dropped += 1;
            continue;
        }
        let effects: Vec<Eff> = a
            .effects
            .into_iter()
            .filter(|e| e.cond != Prop::False)
            .collect();
        kept.push(Action {
            ground: a.ground,
            pre,
            effects,
        });
    }
    let goal = Prop::and(goal);
    let goal = if impossible { Prop::False } else { goal };
    Compiled {
        names,
        fluents: nf,
        init,
        actions: kept,
        goal,
        clock,
        stats,
    }
}

/// The clock of the step-counting parts: the step counter's bits, then each
/// `always-within`'s age, as fluents after the monitors (all false: every count starts at 0).
fn place_counters(
    timed: Vec<(usize, Deadline, String)>,
    names: &mut Vec<String>,
    init: &mut Vec<bool>,
) -> Clock {
    // A part that reads the step counter is settled once the counter passes what it compares
    // with (a `within` also once it is met, which its monitor shows).
    let settled = timed
        .iter()
        .map(|(_, d, _)| match *d {
            Deadline::Within { k, .. } => k,
            Deadline::HoldDuring { to, .. } => to,
            Deadline::HoldAfter { k, .. } => k.saturating_add(1),
            Deadline::AlwaysWithin { .. } => 0,
        })
        .max()
        .unwrap_or(0);
    let bits = |name: &str, width: u32, names: &mut Vec<String>, init: &mut Vec<bool>| {
        let at = names.len();
        for i in 0..width {
            names.push(format!("{name}-{i}"));
            init.push(false);
        }
        at
    };
    let width = bits_for(settled);
    let at = bits("castl-clock", width, names, init);
    let parts = timed
        .into_iter()
        .map(|(constraint, mut deadline, tag)| {
            if let Deadline::AlwaysWithin { age, width, .. } = &mut deadline {
                *age = bits(&format!("{tag}-age"), *width, names, init);
            }
            Timed {
                constraint,
                deadline,
            }
        })
        .collect();
    Clock {
        at,
        width,
        settled,
        parts,
    }
}

/// Conditional effects compiled out: one action per combination of its distinct effect
/// conditions, each with the combination in its precondition (2^k actions for k conditions).
fn split_conditional(acts: Vec<Action>) -> Vec<Action> {
    let mut out = Vec::new();
    for a in acts {
        let mut conds: Vec<Prop> = Vec::new();
        for e in &a.effects {
            if e.cond != Prop::True && !conds.contains(&e.cond) {
                conds.push(e.cond.clone());
            }
        }
        for bits in 0..(1u64 << conds.len().min(20)) {
            let mut pre = vec![a.pre.clone()];
            for (j, c) in conds.iter().enumerate() {
                pre.push(if bits >> j & 1 == 1 {
                    c.clone()
                } else {
                    c.clone().negate()
                });
            }
            let pre = Prop::and(pre);
            if pre == Prop::False {
                continue;
            }
            let effects = a
                .effects
                .iter()
                .filter(|e| match conds.iter().position(|c| *c == e.cond) {
                    Some(j) => bits >> j & 1 == 1,
                    None => true,
                })
                .map(|e| Eff {
                    cond: Prop::True,
                    ..e.clone()
                })
                .collect();
            out.push(Action {
                ground: a.ground,
                pre,
                effects,
            });
        }
    }
    out
}

struct Used {
    negative: bool,
    disjunctive: bool,
    conditional: bool,
}

fn write_g(out: &mut String, g: &Prop, names: &[String], used: &mut Used) {
    match g {
        Prop::True => out.push_str("(and)"),
        Prop::False => out.push_str("(or)"),
        Prop::Lit(f, true) => {
            let _ = write!(out, "({})", names[*f as usize]);
        }
        Prop::Lit(f, false) => {
            used.negative = true;
            let _ = write!(out, "(not ({}))", names[*f as usize]);
        }
        Prop::And(xs) | Prop::Or(xs) => {
            out.push_str(if matches!(g, Prop::And(_)) {
                "(and"
            } else {
                "(or"
            });
            if matches!(g, Prop::Or(_)) {
                used.disjunctive = true;
            }
            for x in xs {
                out.push(' ');
                write_g(out, x, names, used);
            }
            out.push(')');
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn print(
    g: &Grounded,
    fluent_names: &[String],
    nf: usize,
    init: &[bool],
    acts: &[Action],
    goal: &Prop,
    domain_name: &str,
    problem_name: &str,
    mut stats: Stats,
) -> Classical {
    let names = crate::names::pddl_unique(
        fluent_names
            .iter()
            .map(|n| crate::names::pddl_identifier(n)),
    );
    let impossible = names.len();
    let mut names = names;
    names.push("castl-impossible".into());
    let act_names = crate::names::pddl_unique(
        acts.iter()
            .map(|a| crate::names::pddl_identifier(&g.action_names[a.ground])),
    );
    let costs = g.actions.iter().any(|a| a.cost != 0.0);
    let mut used = Used {
        negative: false,
        disjunctive: false,
        conditional: false,
    };
    let mut body = String::new();
    for (a, name) in acts.iter().zip(&act_names) {
        let _ = writeln!(body, "  (:action {name}");
        body.push_str("    :parameters ()\n");
        let pre = &a.pre;
        if *pre != Prop::True {
            let mut lits = Vec::new();
            fluents_of(pre, &mut lits);
            stats.precondition_literals += lits.len();
            body.push_str("    :precondition ");
            write_g(&mut body, pre, &names, &mut used);
            body.push('\n');
        }
        body.push_str("    :effect (and");
        for e in &a.effects {
            body.push(' ');
            let lit = if e.add {
                format!("({})", names[e.fluent as usize])
            } else {
                format!("(not ({}))", names[e.fluent as usize])
            };
            if e.cond == Prop::True {
                body.push_str(&lit);
            } else {
                used.conditional = true;
                body.push_str("(when ");
                write_g(&mut body, &e.cond, &names, &mut used);
                let _ = write!(body, " {lit})");
            }
        }
        let cost = g.actions[a.ground].cost;
        if costs && cost != 0.0 {
            let _ = write!(
                body,
                " (increase (total-cost) {})",
                crate::ir::fmt_number(cost)
            );
        }
        body.push_str("))\n");
    }
    // The goal's negative literals (a `sometime-after` monitor) also need the requirement.
    let mut goal_text = String::new();
    let goal = if *goal == Prop::False {
        Prop::Lit(impossible as FluentId, true)
    } else {
        goal.clone()
    };
    write_g(&mut goal_text, &goal, &names, &mut used);
    let mut reqs = vec![":strips"];
    if used.negative {
        reqs.push(":negative-preconditions");
    }
    if used.disjunctive {
        reqs.push(":disjunctive-preconditions");
    }
    if used.conditional {
        reqs.push(":conditional-effects");
    }
    if costs {
        reqs.push(":action-costs");
    }
    let dname = format!("{}-castl", crate::names::pddl_identifier(domain_name));
    let mut domain = String::new();
    let _ = writeln!(
        domain,
        "; castl {}: the constraints of {} compiled away (ground, {} fluents, {} monitors)",
        env!("CARGO_PKG_VERSION"),
        domain_name,
        nf,
        stats.monitors
    );
    let _ = writeln!(domain, "(define (domain {dname})");
    let _ = writeln!(domain, "  (:requirements {})", reqs.join(" "));
    domain.push_str("  (:predicates");
    for n in &names {
        let _ = write!(domain, " ({n})");
    }
    domain.push_str(")\n");
    if costs {
        domain.push_str("  (:functions (total-cost))\n");
    }
    domain.push_str(&body);
    domain.push_str(")\n");
    let mut problem = String::new();
    let _ = writeln!(
        problem,
        "(define (problem {}-castl)\n  (:domain {dname})",
        crate::names::pddl_identifier(problem_name)
    );
    problem.push_str("  (:init");
    for (f, &b) in init.iter().enumerate() {
        if b {
            let _ = write!(problem, " ({})", names[f]);
        }
    }
    if costs {
        problem.push_str(" (= (total-cost) 0)");
    }
    problem.push_str(")\n  (:goal ");
    problem.push_str(&goal_text);
    problem.push_str(")\n");
    if costs {
        problem.push_str("  (:metric minimize (total-cost))\n");
    }
    problem.push_str(")\n");
    stats.actions = acts.len();
    Classical {
        domain,
        problem,
        actions: act_names
            .into_iter()
            .zip(acts.iter().map(|a| a.ground))
            .collect(),
        stats,
    }
}
