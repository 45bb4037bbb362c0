//! Running a task end to end and judging the result: solve it (with motion where the domain
//! has it), validate, and, for the evaluation, validate the plan against a ground truth that
//! is not the one it was solved for. `castl run` and `castl bench table` both start here.

pub mod recall;
pub mod robust;
pub mod table;

use crate::back::pddl::print_problem;
use crate::diag::{Diagnostics, FileId, Span};
use crate::ir::GroundAtom;
use crate::pipeline::{self, Input, Prepared, Sources, TaskInputs};
use crate::solve::{self, Outcome};
use crate::stop::Stop;
use crate::tamp::{self, Verdict};
use std::collections::HashSet;
use std::time::Instant;

/// What a run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// A plan was found (and, with motion, every step grounded and checked).
    pub solved: bool,
    /// A task plan was found, whatever became of its motions.
    pub logic: bool,
    /// Whether the domain was grounded in motion.
    pub motion: bool,
    /// The plan's steps, `(action args)`, in order (the last one tried when motion failed).
    pub plan: Vec<String>,
    /// The plan as IPC text with its cost line, when solved.
    pub text: String,
    /// One line per fact of the account (the tamp summary, or the validation line).
    pub summary: String,
    /// Why there is no plan, when there is none.
    pub failure: Option<String>,
    pub task_seconds: f64,
    pub motion_seconds: f64,
}

/// A failure of castl itself (its plan fails its own check), or input it cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error("internal error: {0}; this is a bug in castl, please report it")]
    Bug(String),
    #[error("the task's world cannot be grounded in motion (see the diagnostics)")]
    World,
}

/// Whether `p` is grounded in motion: a domain castl has motion for, with geometry or a map.
pub fn has_motion(p: &Prepared) -> bool {
    tamp::kind(&p.task).is_some() && (!p.scene.bodies.is_empty() || p.scene.map.is_some())
}

/// Whether `plan` (steps as `(action args)`) is a valid plan of `truth`: its goal, its
/// constraints, checked by the independent validator. A step `truth` has no action for is
/// not valid.
pub fn meets(truth: &Prepared, plan: &[String]) -> bool {
    let Some(actions) = action_ids(truth, plan) else {
        return false;
    };
    pipeline::verify(truth, &actions).is_ok()
}

/// The ground actions of `p` that a plan's steps name, in order (`None`: a step names none).
fn action_ids(p: &Prepared, plan: &[String]) -> Option<Vec<usize>> {
    let index: std::collections::HashMap<&str, usize> = p
        .grounded
        .actions
        .iter()
        .enumerate()
        .map(|(k, a)| (a.name.as_str(), k))
        .collect();
    plan.iter()
        .map(|n| index.get(n.as_str()).copied())
        .collect()
}

/// Solves `p` (with the TAMP loop when it has motion) within `stop`.
pub fn execute(
    p: &Prepared,
    seed: u64,
    stop: &Stop,
    diags: &mut Diagnostics,
) -> Result<Run, RunError> {
    if has_motion(p) {
        return ground(p, seed, stop, None, diags);
    }
    solve_task(p, stop)
}

/// The task alone (no motion, whatever the domain), within `stop`.
pub fn solve_task(p: &Prepared, stop: &Stop) -> Result<Run, RunError> {
    let t0 = Instant::now();
    // `castl solve --satisficing`'s portfolio, first plan only: greedy search with h_FF on
    // the compiled task beside ∃-step parallel SAT (sequential SAT when a constraint counts
    // steps). The sides race by work, so that a trial's record does not depend on the
    // machine's load. The time is the only bound.
    let req = solve::Request {
        want: solve::Want::AnyPlan,
        deterministic: true,
        ..solve::Request::default()
    };
    let answer = solve::solve(p, &req, stop).map_err(|e| RunError::Bug(e.to_string()))?;
    let outcome = answer.outcome;
    let verified = answer.plan;
    let task_seconds = t0.elapsed().as_secs_f64();
    let none = |why: String| Run {
        solved: false,
        logic: false,
        motion: false,
        plan: Vec::new(),
        text: String::new(),
        summary: why.clone(),
        failure: Some(why),
        task_seconds,
        motion_seconds: 0.0,
    };
    Ok(match outcome {
        Outcome::Plan { actions, .. } => {
            let v =
                verified.ok_or_else(|| RunError::Bug("a plan without its validation".into()))?;
            Run {
                solved: true,
                logic: true,
                motion: false,
                plan: steps(p, &actions),
                text: v.text,
                summary: "validated: Plan valid".into(),
                failure: None,
                task_seconds,
                motion_seconds: 0.0,
            }
        }
        Outcome::NoPlan { bound, .. } => {
            none(format!("no plan of up to {bound} steps satisfies the task"))
        }
        Outcome::Unsolvable => none("no plan of any length satisfies the task".into()),
        Outcome::Timeout { .. } => none("no plan found: the time limit ran out".into()),
    })
}

fn steps(p: &Prepared, actions: &[usize]) -> Vec<String> {
    actions
        .iter()
        .map(|&a| p.grounded.actions[a].name.clone())
        .collect()
}

/// The TAMP loop on `p` (or, with `plan`, that plan's motions only), after checking its world.
fn ground(
    p: &Prepared,
    seed: u64,
    stop: &Stop,
    plan: Option<Vec<usize>>,
    diags: &mut Diagnostics,
) -> Result<Run, RunError> {
    if !tamp::check_world(&p.task, &p.scene, Span::new(FileId(0), 0, 0), diags) {
        return Err(RunError::World);
    }
    let opts = tamp::Options {
        seed,
        plan,
        ..tamp::Options::default()
    };
    tamp_run(p, &opts, stop)
}

fn tamp_run(p: &Prepared, opts: &tamp::Options, stop: &Stop) -> Result<Run, RunError> {
    let r = tamp::tamp_within(p, opts, stop).map_err(|b| RunError::Bug(b.to_string()))?;
    let summary = tamp::picture::summary(&r);
    let last: Vec<String> = r.steps.iter().map(|s| s.action.clone()).collect();
    let (solved, logic, plan, text, failure) = match &r.verdict {
        Verdict::Solved { actions, text, .. } => {
            (true, true, steps(p, actions), text.clone(), None)
        }
        Verdict::MotionFailed { .. } => (
            false,
            true,
            last,
            String::new(),
            summary.lines().next().map(str::to_string),
        ),
        // Every task plan the loop tried had a motion failure (it added lemmas), or there
        // was no task plan at all.
        Verdict::Infeasible { .. } | Verdict::NotFound { .. } => (
            false,
            !r.lemmas.is_empty(),
            last,
            String::new(),
            summary.lines().next().map(str::to_string),
        ),
    };
    Ok(Run {
        solved,
        logic,
        motion: true,
        plan,
        text,
        summary,
        failure,
        task_seconds: r.task_time.as_secs_f64(),
        motion_seconds: (r.motion_time + r.check_time).as_secs_f64(),
    })
}

/// The Subtask baseline: solves each sub-problem (the same objects, one sub-goal each) from
/// the state the previous plan reached, joins the plans, and grounds the joined plan in
/// motion where the domain has it (one pass: the baseline has no lemmas to learn from).
/// `whole` is the task with the last sub-goal as its goal and the first initial state.
pub fn execute_subtasks(
    domain: &Input,
    scene: Option<&Input>,
    subproblems: &[String],
    whole: &str,
    seed: u64,
    stop: &Stop,
    diags: &mut Diagnostics,
) -> Result<Run, RunError> {
    let mut state: Option<Vec<GroundAtom>> = None;
    let mut joined: Vec<String> = Vec::new();
    let mut task_seconds = 0.0;
    for (i, sub) in subproblems.iter().enumerate() {
        // The sub-problem from the state reached so far.
        let mut text = sub.clone();
        if let Some(init) = state.take() {
            let mut src = Sources::new();
            let checked = pipeline::check(
                &mut src,
                &TaskInputs {
                    domain: domain.clone(),
                    problem: Some(Input::text("subproblem.pddl", sub.clone())),
                    spec: None,
                    scene: None,
                },
            );
            let Some(mut task) = checked.task() else {
                return Err(RunError::Bug(format!(
                    "sub-problem {} does not load",
                    i + 1
                )));
            };
            task.problem.init = init;
            text = print_problem(&task.domain, &task.problem);
        }
        let inputs = TaskInputs {
            domain: domain.clone(),
            problem: Some(Input::text(format!("subproblem-{}.pddl", i + 1), text)),
            spec: None,
            scene: None,
        };
        let mut src = Sources::new();
        let Some(p) = pipeline::prepare_within(&mut src, &inputs, stop) else {
            return Err(RunError::Bug(format!(
                "sub-problem {} does not prepare",
                i + 1
            )));
        };
        let r = execute(&p, seed, stop, diags)?;
        task_seconds += r.task_seconds;
        if !r.solved {
            let why = format!(
                "sub-goal {} of {}: {}",
                i + 1,
                subproblems.len(),
                r.failure.unwrap_or_default()
            );
            return Ok(Run {
                summary: why.clone(),
                failure: Some(why),
                plan: joined,
                task_seconds,
                ..r
            });
        }
        // The state after the sub-plan: the facts the grounding keeps as fluents, as the
        // plan leaves them, and every other fact of the initial state.
        let g = &p.grounded;
        let mut s = g.init.clone();
        for k in action_ids(&p, &r.plan).unwrap_or_default() {
            g.actions[k].apply(&mut s);
        }
        let fluent: HashSet<&GroundAtom> = g.fluents.iter().collect();
        let mut init: Vec<GroundAtom> = p
            .task
            .problem
            .init
            .iter()
            .filter(|a| !fluent.contains(a))
            .cloned()
            .collect();
        init.extend(
            g.fluents
                .iter()
                .zip(&s)
                .filter(|(_, on)| **on)
                .map(|(a, _)| a.clone()),
        );
        state = Some(init);
        joined.extend(r.plan);
    }
    // The joined plan on the whole task.
    let inputs = TaskInputs {
        domain: domain.clone(),
        problem: Some(Input::text("whole.pddl", whole.to_string())),
        spec: None,
        scene: scene.cloned(),
    };
    let mut src = Sources::new();
    let Some(p) = pipeline::prepare_within(&mut src, &inputs, stop) else {
        return Err(RunError::Bug("the whole task does not prepare".into()));
    };
    let Some(actions) = action_ids(&p, &joined) else {
        return Err(RunError::Bug(
            "a sub-plan's step is not an action of the whole task".into(),
        ));
    };
    let Ok(v) = pipeline::verify(&p, &actions) else {
        return Ok(Run {
            solved: false,
            logic: false,
            motion: false,
            plan: joined,
            text: String::new(),
            summary: "the joined sub-plans do not reach the last sub-goal".into(),
            failure: Some("the joined sub-plans do not reach the last sub-goal".into()),
            task_seconds,
            motion_seconds: 0.0,
        });
    };
    if !has_motion(&p) {
        return Ok(Run {
            solved: true,
            logic: true,
            motion: false,
            plan: joined,
            text: v.text,
            summary: format!(
                "validated: Plan valid ({} sub-goals solved in turn)",
                subproblems.len()
            ),
            failure: None,
            task_seconds,
            motion_seconds: 0.0,
        });
    }
    let r = ground(&p, seed, stop, Some(actions), diags)?;
    Ok(Run {
        task_seconds: task_seconds + r.task_seconds,
        plan: joined,
        ..r
    })
}
