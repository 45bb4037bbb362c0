//! The independent plan validator: simulates a plan over the task IR and checks every
//! constraint over the whole state sequence, the initial state included.
//!
//! **Independence**: this module imports the IR (and the plan's parsed steps) only. It shares
//! no code with grounding, the encoders or the checker's evaluator, so that it can be the
//! oracle the others are tested against. Semantics, as PDDL defines them:
//! - preconditions hold in the current state (types of the arguments checked too);
//! - effects: conditions of `when` are evaluated in the state before the action, `forall`
//!   effects range over typed objects, deletes come before adds (an atom both added and
//!   deleted is true after), action costs (`increase (total-cost) e`) are summed;
//! - derived predicates are recomputed in every state as a stratified fixpoint;
//! - PDDL 1.2 `:vars` take the first binding (in object order) that satisfies the precondition;
//! - constraints are decided on the states s0 … sn, the final state persisting after the
//!   plan's end for the step-timed operators (docs/constraints.md gives each one's meaning);
//! - preferences (goal, precondition and constraint ones) are reported, never enforced.

mod eval;

use crate::ir::plan::Plan;
use crate::ir::scene::Scene;
use crate::ir::spec::{Body, Reading, Spec};
use crate::ir::{Formula, FormulaDisplay, NumExpr, ObjId, Task, Term};
use eval::{Env, Evaluator, State};
use std::collections::HashMap;

/// What went wrong, in the order VAL would meet it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// An argument whose object is not of the parameter's type.
    Type,
    /// A precondition false in the state where the action is taken.
    Precondition,
    /// An action cost that cannot be computed (an undefined numeric fluent).
    Cost,
    /// A trajectory constraint or an implication violated.
    Constraint,
    /// A goal literal false in the final state.
    Goal,
}

impl FailureKind {
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::Type => "type",
            FailureKind::Precondition => "precondition",
            FailureKind::Cost => "cost",
            FailureKind::Constraint => "constraint",
            FailureKind::Goal => "goal",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub kind: FailureKind,
    /// The 1-based index of the failing action; 0 for a constraint violated in the initial
    /// state; `None` for an unmet goal.
    pub step: Option<usize>,
    /// The action as written, `(stack c b)`.
    pub action: Option<String>,
    /// The false literal, instantiated: `(clear b)`, `(not (holding a))`.
    pub literal: Option<String>,
    /// The index of the violated constraint in the spec, with the binding of its prefix and
    /// pattern variables.
    pub constraint: Option<(usize, Vec<(String, ObjId)>)>,
    pub message: String,
    pub hint: Option<String>,
}

/// A preference and whether the plan satisfied it.
#[derive(Debug, Clone, PartialEq)]
pub struct PreferenceResult {
    pub name: String,
    /// Where it stands: `goal`, `precondition` or `constraint`.
    pub place: &'static str,
    /// For precondition preferences: how many steps violated it; otherwise 0 or 1.
    pub violations: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub valid: bool,
    pub steps: usize,
    /// The summed action costs; the number of steps when the domain has no costs.
    pub cost: f64,
    pub unit_cost: bool,
    pub failures: Vec<Failure>,
    pub preferences: Vec<PreferenceResult>,
}

#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Report every violation instead of stopping at the first failure (simulation goes on
    /// past a failed precondition, applying the action's effects).
    pub all: bool,
}

/// One ground instance of a constraint: its index, the binding of its prefix, and the truth
/// of its formulas in each state so far.
struct Instance {
    index: usize,
    env: Env,
    /// For trajectory operators: the truth of each formula in each state so far.
    traces: Vec<Vec<bool>>,
    /// For implications: the ground matches of the pattern (prefix and pattern variables
    /// bound), and for each whether the condition has held in some state so far (latched).
    matches: Vec<Env>,
    seen: Vec<bool>,
    violation: Option<Failure>,
    /// Whether an implication was broken (for soft ones, which report instead of fail).
    broken: bool,
}

/// Validates a plan. `spec` holds the problem's PDDL3 constraints and a spec's, if any.
pub fn validate(
    task: &Task,
    spec: Option<&Spec>,
    scene: &Scene,
    plan: &Plan,
    opts: Options,
) -> Verdict {
    let ev = Evaluator::new(task, scene);
    let fd = FormulaDisplay::for_task(task);
    let mut failures: Vec<Failure> = Vec::new();
    let mut cost = 0.0;
    let unit_cost = task.domain.find_func("total-cost").is_none();
    let numeric: HashMap<(u32, Vec<ObjId>), f64> = task
        .problem
        .numeric_init
        .iter()
        .map(|n| ((n.func.0, n.args.clone()), n.value))
        .collect();
    let mut pre_prefs: Vec<(String, usize)> = Vec::new();

    // Ground constraint instances.
    let empty = Spec {
        constraints: Vec::new(),
    };
    let spec = spec.unwrap_or(&empty);
    let mut instances: Vec<Instance> = Vec::new();
    for (i, c) in spec.constraints.iter().enumerate() {
        let Some(prefix) = ev.read_prefix(c) else {
            continue;
        };
        for env in ev.prefix_bindings(&prefix) {
            let (n, matches) = match &c.body {
                Body::Implication { params, filter, .. } => {
                    let init = ev.initial_state();
                    let all = ev.bindings(params, &env);
                    let m: Vec<Env> = match filter {
                        Some(f) => all.into_iter().filter(|b| ev.sholds(f, b, &init)).collect(),
                        None => all,
                    };
                    (0, m)
                }
                b => (b.formulas().len(), Vec::new()),
            };
            let seen = vec![false; matches.len()];
            instances.push(Instance {
                index: i,
                env,
                traces: vec![Vec::new(); n],
                matches,
                seen,
                violation: None,
                broken: false,
            });
        }
    }

    let mut state = ev.initial_state();
    record(&ev, spec, &mut instances, &state);
    let mut stopped = false;
    for (k, step) in plan.steps.iter().enumerate() {
        let n = k + 1;
        let action = task.domain.action(step.action);
        // Types of the arguments.
        let mut env: Env = Vec::new();
        for (p, &o) in action.params.iter().zip(&step.args) {
            if !task.is_instance(o, &p.ty) {
                failures.push(Failure {
                    kind: FailureKind::Type,
                    step: Some(n),
                    action: Some(step.text.clone()),
                    literal: None,
                    constraint: None,
                    message: format!(
                        "`{}` is of type `{}`, but `{}` of `{}` must be `{}`",
                        fd.object_name(o),
                        task.domain.spec_name(&task.object(o).ty),
                        p.name,
                        action.name,
                        task.domain.spec_name(&p.ty)
                    ),
                    hint: Some(format!(
                        "use an object of type `{}`",
                        task.domain.spec_name(&p.ty)
                    )),
                });
            }
            env.push((p.name.clone(), o));
        }
        // PDDL 1.2 `:vars`: the first binding that satisfies the precondition.
        if !action.vars.is_empty() {
            let q = crate::ir::spec::Quant {
                params: action.vars.clone(),
                filter: None,
            };
            let choices = ev.bindings(&q.params, &env);
            if let Some(b) = choices
                .iter()
                .find(|b| ev.holds(&action.precondition, b, &state))
                .or(choices.first())
            {
                env = b.clone();
            }
        }
        if failures
            .iter()
            .any(|f| f.kind == FailureKind::Type && f.step == Some(n))
            && !opts.all
        {
            stopped = true;
            break;
        }
        // Implications are judged in the state where the action is taken.
        for inst in instances.iter_mut() {
            check_implication(&ev, spec, inst, step, n, &state);
        }
        if !ev.holds(&action.precondition, &env, &state) {
            let (literal, hint) = ev.explain_false(&action.precondition, &env, &state, n);
            failures.push(Failure {
                kind: FailureKind::Precondition,
                step: Some(n),
                action: Some(step.text.clone()),
                literal: Some(literal.clone()),
                constraint: None,
                message: format!("the precondition {literal} of {} is false", step.text),
                hint: Some(hint),
            });
            if !opts.all {
                stopped = true;
                break;
            }
        }
        for (name, binders, body) in preferences_in(&action.precondition) {
            let violated = preference_violations(&ev, &binders, body, &env, &state);
            match pre_prefs.iter_mut().find(|(p, _)| *p == name) {
                Some(e) => e.1 += violated,
                None => pre_prefs.push((name, violated)),
            }
        }
        // Effects, from the state before.
        let mut adds = Vec::new();
        let mut dels = Vec::new();
        let mut costs = Vec::new();
        ev.effects(
            &action.effect,
            &env,
            &state,
            &mut adds,
            &mut dels,
            &mut costs,
        );
        for e in costs {
            match eval_cost(&e, &env, &numeric) {
                Some(x) => cost += x,
                None => failures.push(Failure {
                    kind: FailureKind::Cost,
                    step: Some(n),
                    action: Some(step.text.clone()),
                    literal: None,
                    constraint: None,
                    message: format!(
                        "the cost {} of {} uses a numeric fluent the problem does not define",
                        fd.num_expr(&e),
                        step.text
                    ),
                    hint: Some("give it a value in `:init`: `(= (f ...) N)`".to_string()),
                }),
            }
        }
        ev.apply(&mut state, adds, &dels);
        record(&ev, spec, &mut instances, &state);
    }
    if unit_cost {
        cost = plan.steps.len() as f64;
    }
    // Implication violations were recorded as they happened.
    for inst in &mut instances {
        if let Some(f) = inst.violation.take()
            && !spec.constraints[inst.index].soft
        {
            failures.push(f);
        }
    }
    // Constraints over the whole sequence (only if the plan ran to its end).
    let mut prefs: Vec<PreferenceResult> = Vec::new();
    if !stopped {
        let n = plan.steps.len();
        for inst in &instances {
            let c = &spec.constraints[inst.index];
            if matches!(c.body, Body::Implication { .. }) {
                continue;
            }
            if let Some((step, why)) = decide(&c.body, &inst.traces, n) {
                if c.soft {
                    continue;
                }
                failures.push(Failure {
                    kind: FailureKind::Constraint,
                    step: Some(step),
                    action: (step > 0).then(|| plan.steps[step - 1].text.clone()),
                    literal: None,
                    constraint: Some((inst.index, inst.env.clone())),
                    message: why,
                    hint: Some(constraint_hint(&c.body, step)),
                });
            }
        }
        // Goal.
        if !ev.holds(&task.problem.goal, &Vec::new(), &state) {
            for lit in ev.unmet_goals(&task.problem.goal, &state) {
                failures.push(Failure {
                    kind: FailureKind::Goal,
                    step: None,
                    action: None,
                    literal: Some(lit.clone()),
                    constraint: None,
                    message: format!("the goal {lit} is false at the end of the plan"),
                    hint: Some(format!("make {lit} true by the end")),
                });
            }
        }
        // Preferences: goal ones, constraint ones, precondition ones.
        for (name, binders, body) in preferences_in(&task.problem.goal) {
            let violations = preference_violations(&ev, &binders, body, &Vec::new(), &state);
            match prefs
                .iter_mut()
                .find(|p| p.name == name && p.place == "goal")
            {
                Some(p) => p.violations += violations,
                None => prefs.push(PreferenceResult {
                    name,
                    place: "goal",
                    violations,
                }),
            }
        }
        let mut soft: Vec<(String, usize)> = Vec::new();
        for inst in &instances {
            let c = &spec.constraints[inst.index];
            if !c.soft {
                continue;
            }
            let violated = match &c.body {
                Body::Implication { .. } => inst.broken,
                b => decide(b, &inst.traces, n).is_some(),
            };
            let name = c
                .label
                .clone()
                .unwrap_or_else(|| format!("constraint-{}", inst.index + 1));
            match soft.iter_mut().find(|(p, _)| *p == name) {
                Some(e) => e.1 += violated as usize,
                None => soft.push((name, violated as usize)),
            }
        }
        prefs.extend(soft.into_iter().map(|(name, violations)| PreferenceResult {
            name,
            place: "constraint",
            violations,
        }));
        prefs.extend(
            pre_prefs
                .into_iter()
                .map(|(name, violations)| PreferenceResult {
                    name,
                    place: "precondition",
                    violations,
                }),
        );
    }
    // The first failure first: by step (goals last), then by kind.
    failures.sort_by_key(|f| (f.step.unwrap_or(usize::MAX), f.kind as u8));
    if !opts.all {
        failures.truncate(1);
    }
    Verdict {
        valid: failures.is_empty(),
        steps: plan.steps.len(),
        cost,
        unit_cost,
        failures,
        preferences: prefs,
    }
}

/// Pushes the truth of each instance's formulas in `state` (and, for latched implications,
/// notes which ground matches have seen their condition hold).
fn record(ev: &Evaluator<'_>, spec: &Spec, instances: &mut [Instance], state: &State) {
    for inst in instances.iter_mut() {
        let c = &spec.constraints[inst.index];
        match &c.body {
            Body::Implication {
                condition: Some((Reading::Latched, f)),
                ..
            } => {
                for (m, seen) in inst.matches.iter().zip(inst.seen.iter_mut()) {
                    if !*seen && ev.sholds(f, m, state) {
                        *seen = true;
                    }
                }
            }
            Body::Implication { .. } => {}
            b => {
                for (t, f) in inst.traces.iter_mut().zip(b.formulas()) {
                    t.push(ev.sholds(f, &inst.env, state));
                }
            }
        }
    }
}

/// Whether step `n`, taken in `state`, breaks an implication instance.
fn check_implication(
    ev: &Evaluator<'_>,
    spec: &Spec,
    inst: &mut Instance,
    step: &crate::ir::plan::Step,
    n: usize,
    state: &State,
) {
    let c = &spec.constraints[inst.index];
    let Body::Implication {
        action,
        args,
        params,
        condition,
        ..
    } = &c.body
    else {
        return;
    };
    if *action != step.action || (inst.violation.is_some() && !c.soft) {
        return;
    }
    // Match the pattern: fixed objects equal, variables bound consistently.
    let mut env = inst.env.clone();
    for (t, &o) in args.iter().zip(&step.args) {
        match t {
            Term::Obj(x) if *x != o => return,
            Term::Obj(_) => {}
            Term::Var(v) => match env.iter().rev().find(|(n, _)| n == v) {
                Some((_, b)) if *b != o => return,
                Some(_) => {}
                None => {
                    if params.iter().any(|p| &p.name == v) {
                        env.push((v.clone(), o));
                    }
                }
            },
        }
    }
    // The pattern's filter: the step must be one of the ground matches.
    let Some(j) = inst.matches.iter().position(|m| *m == env) else {
        return;
    };
    let ok = match condition {
        None => false,
        Some((Reading::State, f)) => ev.sholds(f, &env, state),
        Some((Reading::Latched, _)) => inst.seen[j],
    };
    if ok {
        return;
    }
    inst.broken = true;
    if inst.violation.is_some() {
        return;
    }
    let what = match condition {
        None => "is forbidden".to_string(),
        Some((Reading::State, _)) => "is taken in a state where its condition is false".to_string(),
        Some((Reading::Latched, _)) => "is taken before its condition has ever held".to_string(),
    };
    inst.violation = Some(Failure {
        kind: FailureKind::Constraint,
        step: Some(n),
        action: Some(step.text.clone()),
        literal: None,
        constraint: Some((inst.index, env.clone())),
        message: format!("{} {what}", step.text),
        hint: Some(match condition {
            None => format!("remove step {n} or replace it with another action"),
            Some((Reading::State, _)) => {
                format!("make the condition true in the state before step {n}")
            }
            Some((Reading::Latched, _)) => {
                format!("make the condition true at some point before step {n}")
            }
        }),
    });
}

/// The value of state `i` with the final state persisting after the plan's end.
fn at(trace: &[bool], i: usize) -> bool {
    trace.get(i).or(trace.last()).copied().unwrap_or(false)
}

// The loops walk two parallel traces by state index; indexing reads clearest here.
#[allow(clippy::needless_range_loop)]
/// Decides a trajectory constraint on its traces (states 0..=n). `Some((step, why))` when it
/// is violated, `step` being the state where the violation shows.
fn decide(body: &Body, traces: &[Vec<bool>], n: usize) -> Option<(usize, String)> {
    let t = &traces[0];
    let first = |p: &dyn Fn(usize) -> bool| (0..=n).find(|&i| p(i));
    let steps = |x: u64| usize::try_from(x).unwrap_or(usize::MAX);
    match body {
        Body::Always(_) => first(&|i| !t[i]).map(|i| {
            (
                i,
                format!("the formula is false in state {i}{}", state_note(i)),
            )
        }),
        Body::Never(_) => first(&|i| t[i]).map(|i| {
            (
                i,
                format!("the formula is true in state {i}{}", state_note(i)),
            )
        }),
        Body::Goal(_) | Body::AtEnd(_) => {
            (!t[n]).then(|| (n, "the formula is false at the end of the plan".to_string()))
        }
        Body::Sometime(_) => (!t.iter().any(|&b| b))
            .then(|| (n, "the formula is true in no state of the plan".to_string())),
        Body::AtMostOnce(_) => {
            let mut runs = 0;
            for i in 0..=n {
                if t[i] && (i == 0 || !t[i - 1]) {
                    runs += 1;
                    if runs == 2 {
                        return Some((
                            i,
                            format!("the formula becomes true a second time in state {i}"),
                        ));
                    }
                }
            }
            None
        }
        Body::SometimeBefore(_, _) => {
            let u = &traces[1];
            let mut seen = false;
            for i in 0..=n {
                if t[i] && !seen {
                    return Some((
                        i,
                        format!(
                            "the first formula is true in state {i}, but the second was true in no earlier state"
                        ),
                    ));
                }
                seen |= u[i];
            }
            None
        }
        Body::SometimeAfter(_, _) => {
            let u = &traces[1];
            for i in 0..=n {
                if t[i] && !(i..=n).any(|j| u[j]) {
                    return Some((
                        i,
                        format!(
                            "the first formula is true in state {i}, but the second is true in no state from then on"
                        ),
                    ));
                }
            }
            None
        }
        Body::Within(k, _) => {
            let k = steps(*k);
            // States past the plan's end repeat the final one.
            let upto = k.min(n);
            (!(0..=upto).any(|i| at(t, i))).then(|| {
                (
                    upto.min(n),
                    format!("the formula is true in none of the states 0 to {k}"),
                )
            })
        }
        Body::AlwaysWithin(k, _, _) => {
            let u = &traces[1];
            let k = steps(*k);
            for i in 0..=n {
                if t[i] && !(i..=i.saturating_add(k).min(n)).any(|j| at(u, j)) {
                    return Some((
                        i,
                        format!(
                            "the first formula is true in state {i}, but the second is true in none of the states {i} to {}",
                            i.saturating_add(k)
                        ),
                    ));
                }
            }
            None
        }
        Body::HoldDuring(a, b, _) => {
            let (a, b) = (steps(*a), steps(*b));
            // States past the plan's end repeat the final one: from a, up to the first of
            // them (or a itself when a is past the end).
            let hi = b.min(n.saturating_add(1).max(a.saturating_add(1)));
            (a..hi).find(|&i| !at(t, i)).map(|i| {
                (
                    i.min(n),
                    format!(
                        "the formula is false in state {i}, inside the interval {a} to {}",
                        b.saturating_sub(1)
                    ),
                )
            })
        }
        Body::HoldAfter(k, _) => {
            let k = steps(*k);
            // States k+1 .. n, and the final state, which persists after the plan's end.
            let from = k.saturating_add(1);
            (from..=n.max(from)).find(|&i| !at(t, i)).map(|i| {
                (
                    i.min(n),
                    format!("the formula is false in state {i}, after state {k}"),
                )
            })
        }
        Body::Implication { .. } => None,
    }
}

fn state_note(i: usize) -> &'static str {
    if i == 0 { " (the initial state)" } else { "" }
}

fn constraint_hint(body: &Body, step: usize) -> String {
    match body {
        Body::Always(_) if step == 0 => {
            "the constraint is false in the initial state: no plan can satisfy it".to_string()
        }
        Body::Always(_) => {
            format!("avoid step {step}, or order the steps so the formula stays true")
        }
        Body::Never(_) => format!("avoid reaching the state after step {step}"),
        Body::Sometime(_) | Body::Within(..) => "add steps that make the formula true".to_string(),
        Body::SometimeBefore(..) => format!("make the second formula true before step {step}"),
        Body::SometimeAfter(..) => format!("make the second formula true at or after step {step}"),
        Body::AtMostOnce(_) => {
            format!("keep the formula true from its first time on, or false from step {step} on")
        }
        _ => "reorder or change the plan's steps".to_string(),
    }
}

/// Named preferences in a formula (goal or precondition), with the `forall` binders above
/// each and its body. A preference under `forall` stands for one preference per binding,
/// all with its name (PDDL3), so each violated binding counts once.
fn preferences_in(f: &Formula) -> Vec<(String, Vec<crate::ir::Param>, &Formula)> {
    let mut out = Vec::new();
    fn walk<'f>(
        f: &'f Formula,
        binders: &mut Vec<crate::ir::Param>,
        out: &mut Vec<(String, Vec<crate::ir::Param>, &'f Formula)>,
    ) {
        match f {
            Formula::Preference(name, body) => out.push((
                name.clone().unwrap_or_else(|| "anonymous".to_string()),
                binders.clone(),
                body,
            )),
            Formula::And(xs) => xs.iter().for_each(|x| walk(x, binders, out)),
            Formula::Forall(ps, x) => {
                let n = binders.len();
                binders.extend(ps.iter().cloned());
                walk(x, binders, out);
                binders.truncate(n);
            }
            _ => {}
        }
    }
    walk(f, &mut Vec::new(), &mut out);
    out
}

/// How many bindings of a preference's binders (under `env`) violate its body in `state`.
fn preference_violations(
    ev: &Evaluator,
    binders: &[crate::ir::Param],
    body: &Formula,
    env: &Env,
    state: &State,
) -> usize {
    ev.bindings(binders, env)
        .iter()
        .filter(|b| !ev.holds(body, b, state))
        .count()
}

fn eval_cost(e: &NumExpr, env: &Env, numeric: &HashMap<(u32, Vec<ObjId>), f64>) -> Option<f64> {
    let r = |x: &NumExpr| eval_cost(x, env, numeric);
    Some(match e {
        NumExpr::Number(x) => *x,
        NumExpr::Fluent(f, args) => {
            let objs: Option<Vec<ObjId>> = args
                .iter()
                .map(|t| match t {
                    Term::Obj(o) => Some(*o),
                    Term::Var(v) => env.iter().rev().find(|(n, _)| n == v).map(|(_, o)| *o),
                })
                .collect();
            *numeric.get(&(f.0, objs?))?
        }
        NumExpr::Add(xs) => xs.iter().map(r).sum::<Option<f64>>()?,
        NumExpr::Mul(xs) => xs.iter().map(r).product::<Option<f64>>()?,
        NumExpr::Sub(a, b) => r(a)? - r(b)?,
        NumExpr::Div(a, b) => r(a)? / r(b)?,
        NumExpr::Neg(a) => -r(a)?,
        NumExpr::IsViolated(_) | NumExpr::TotalTime => return None,
    })
}
