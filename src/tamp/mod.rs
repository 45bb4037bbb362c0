//! The TAMP loop (IDTMP's, as the CaStL paper extends it): solve the task with its
//! constraints, ground the plan's steps in arm motions in order, and on the first step that has
//! no motion, add a lemma that blocks that action in that situation and ask the same
//! incremental search again, from the same horizon. Every plan it returns satisfies the
//! constraints (the plan validator says so) and its motions pass the independent motion check.
//!
//! ## Lemmas and how far to trust them
//! A lemma says "never action `a` in a state where these facts hold". The facts come from the
//! failure's cause, read off the symbolic state before the step:
//! - **grasp blocked** by neighbours: the facts that place each movable blocker where it
//!   stands (`on-table n t` or `on n m`). Sound while the blockers stay where they are; a plan
//!   that lifts a blocker and sets it back on the same table elsewhere is also ruled out, so
//!   the lemma is a heuristic there (it may lose plans, never admits a bad one: every plan is
//!   grounded again before it is returned). Blocked only by tables and obstacles, the lemma
//!   keeps the block's own place: sound, since the block moves only by this action.
//! - **too wide** for the gripper: no facts. Sound: sizes never change.
//! - **no free placement** on a table: the places of the bodies that took every sampled spot.
//!   A heuristic (sampling may miss a spot; `--retries` samples again first).
//! - **placement blocked** on a block: the places of the blockers and of the block below.
//! - **unreachable** and **no path**: sampled again up to `retries` times with fresh seeds;
//!   then the whole placement of the blocks (every `on`, `on-table` fact that holds): "never
//!   this action in exactly this arrangement". Sound for the arrangement's geometry as far as
//!   the sampling budget goes.
//!
//! Nothing here weakens the constraints: they are in the encoding throughout, and each task
//! plan is validated against them before it is grounded.

use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::encode::{Core, LemmaId};
use crate::ground::{Fact, FluentId, Grounded, Index};
use crate::ir::scene::Scene;
use crate::ir::trajectory::{Route, StepMotion};
use crate::ir::{ObjId, Task};
use crate::motion::rng::Rng;
use crate::motion::{self, Budget};
use crate::pipeline::{Prepared, verify};
use crate::solve::{self, Backend, Outcome};
use crate::stop::Stop;
use std::time::{Duration, Instant};

mod blocks;
mod house;
mod house_picture;
pub mod picture;

pub use blocks::{base_of, home_of, primitive};
pub use house::{BaseState, errand};

/// How to run the loop.
#[derive(Debug, Clone)]
pub struct Options {
    pub seed: u64,
    /// The whole loop's time limit (the paper gives its solver 60 s).
    pub timeout: Option<f64>,
    /// Motion attempts with fresh seeds before a sampling failure becomes a lemma.
    pub retries: usize,
    /// The longest task plan tried.
    pub max_horizon: usize,
    pub backend: Backend,
    pub budget: Budget,
    /// Ground this task plan (ground action indices) and nothing else: no search, no lemmas
    /// (for plans made elsewhere, such as the Subtask baseline's joined sub-plans).
    pub plan: Option<Vec<usize>>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            seed: 0,
            timeout: Some(60.0),
            retries: 2,
            max_horizon: 60,
            backend: Backend::Sat,
            budget: Budget::default(),
            plan: None,
        }
    }
}

/// Which motion a domain is grounded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// BlocksWorld on tables: a Panda arm (`pick-up`, `put-down`, `stack`, `unstack`).
    Arm,
    /// HouseChip: a mobile base on a 2-D map (`move`, `pick-up`, `unlock`, `visit`).
    Base,
}

/// The kind of motion for a domain, by its actions' names (`None`: castl has no motion for it).
pub fn kind(task: &Task) -> Option<Kind> {
    let names: Vec<&str> = task
        .domain
        .actions
        .iter()
        .map(|a| a.name.as_str())
        .collect();
    if names.contains(&"move") && names.contains(&"visit") {
        Some(Kind::Base)
    } else if names.iter().any(|n| blocks::MOTION_ACTIONS.contains(n)) {
        Some(Kind::Arm)
    } else {
        None
    }
}

/// Why a step has no motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Cause {
    Arm(motion::Failure),
    Base(motion::grid::NoRoute),
}

/// What the scene looked like when a step failed, for its picture.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenery {
    /// Where every body stood.
    Arm(Snapshot),
    /// Where the robot stood and which doors were open.
    Base(house::BaseState),
}

/// A lemma the loop added, with its cause.
#[derive(Debug, Clone, PartialEq)]
pub struct LemmaRecord {
    pub id: LemmaId,
    /// The task-plan attempt (1-based) whose step failed.
    pub attempt: usize,
    pub step: usize,
    /// `(pick-up red table0)`.
    pub action: String,
    /// The facts under which the action is blocked, as atoms.
    pub facts: Vec<String>,
    pub failure: Cause,
    /// The failure in words, with object names.
    pub cause: String,
    /// The scene when the step failed.
    pub scenery: Scenery,
}

/// Where every body stands: the pose of each box's centre.
pub type Snapshot = std::collections::BTreeMap<ObjId, crate::ir::scene::Pose>;

/// One step's motion result in the last plan tried.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    pub step: usize,
    pub action: String,
    pub ok: bool,
    pub failure: Option<String>,
    pub tries: usize,
}

/// The motions of a solved plan.
#[derive(Debug, Clone, PartialEq)]
pub enum Motions {
    Arm {
        motions: Vec<StepMotion>,
        /// Where the bodies stand before each step, and at the end.
        poses: Vec<Snapshot>,
    },
    Base {
        routes: Vec<Route>,
        /// The robot's state before each step, and at the end.
        states: Vec<house::BaseState>,
    },
}

impl Motions {
    pub fn len(&self) -> usize {
        match self {
            Motions::Arm { motions, .. } => motions.len(),
            Motions::Base { routes, .. } => routes.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// A plan whose every step has a motion, checked.
    Solved {
        actions: Vec<usize>,
        text: String,
        motions: Motions,
    },
    /// No task plan up to the bound survives the lemmas and the constraints.
    NoPlan {
        bound: usize,
        core: Core,
        constraint_names: Vec<String>,
    },
    Timeout,
    /// A given plan (`Options::plan`) whose step has no motion.
    MotionFailed {
        step: usize,
        why: String,
    },
}

/// The loop's account.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub kind: Kind,
    pub verdict: Verdict,
    pub attempts: usize,
    pub lemmas: Vec<LemmaRecord>,
    /// The motion results of the last plan tried.
    pub steps: Vec<StepResult>,
    pub stats: motion::Stats,
    pub task_time: Duration,
    pub motion_time: Duration,
    pub check_time: Duration,
}

/// A failure castl should never produce: its own plan or motion fails its own check.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Bug {
    #[error("the task plan {0} fails validation: {1}")]
    InvalidPlan(String, String),
    #[error("the motion of step {step} fails the independent motion check: {why}")]
    BadMotion { step: usize, why: String },
    #[error("the search produced the same lemma twice ({0}): the lemma did not hold")]
    RepeatedLemma(String),
    #[error("castl has no motion for this domain")]
    NoMotion,
}

/// Checks that the task and its scene can be grounded in motion (the domain's actions, the
/// geometry, its agreement with `:init`). Errors are located in the scene or the problem.
pub fn check_world(task: &Task, scene: &Scene, scene_file: Span, diags: &mut Diagnostics) -> bool {
    match kind(task) {
        Some(Kind::Base) => house::check_house(task, scene, scene_file, diags),
        _ => blocks::check_blocks(task, scene, scene_file, diags),
    }
}

/// Errors for the domain's actions that have no motion: `ok(name, arity)` says which have;
/// `what` is the message for one that has not, `help` the way out.
fn actions_have_motion(
    task: &Task,
    scene_file: Span,
    ok: &dyn Fn(&str, usize) -> bool,
    what: &dyn Fn(&str) -> String,
    help: &str,
    diags: &mut Diagnostics,
) {
    for (i, a) in task.domain.actions.iter().enumerate() {
        if ok(&a.name, a.params.len()) {
            continue;
        }
        let span = task
            .domain
            .spans
            .actions
            .get(i)
            .copied()
            .unwrap_or(scene_file);
        diags.push(
            Diagnostic::error(codes::UNSUPPORTED, span, what(&a.name))
                .with_label("no motion for this action")
                .with_help(help),
        );
    }
}

/// Errors for objects of the `kinds`' PDDL types (the first that matches) without geometry
/// of the paired kind: `found(o)` gives the kind and span of an object's geometry entry,
/// `help(kind)` says how to add one.
fn objects_have_geometry(
    task: &Task,
    scene_file: Span,
    kinds: &[(&str, &str)],
    found: &dyn Fn(ObjId) -> Option<(&'static str, Span)>,
    help: &dyn Fn(&str) -> String,
    diags: &mut Diagnostics,
) {
    for (o, obj) in task.objects() {
        let is = |t: &str| {
            task.domain
                .find_type(t)
                .is_some_and(|t| obj.ty.0.iter().any(|&x| task.domain.is_subtype(x, t)))
        };
        let Some(&(ty, want)) = kinds.iter().find(|(t, _)| is(t)) else {
            continue;
        };
        let span = task
            .problem
            .spans
            .objects
            .get(o.0 as usize)
            .copied()
            .unwrap_or(scene_file);
        match found(o) {
            None => diags.push(
                Diagnostic::error(
                    codes::GEOMETRY,
                    span,
                    format!("the {ty} `{}` has no geometry in the scene", obj.name),
                )
                .with_label("declared here")
                .with_secondary(scene_file, "the scene")
                .with_help(help(want)),
            ),
            Some((kind, at)) if kind != want => diags.push(
                Diagnostic::error(
                    codes::GEOMETRY,
                    at,
                    format!(
                        "`{}` is a {ty} in the problem but a {kind} in the scene",
                        obj.name
                    ),
                )
                .with_label("wrong kind")
                .with_help(format!("write `\"kind\": \"{want}\"`")),
            ),
            Some(_) => {}
        }
    }
}

/// A domain's motion grounding, step by step, as the loop drives it.
trait Grounding {
    /// Back to the initial world, for a new task plan.
    fn begin(&mut self);
    fn save(&mut self);
    /// Back to the last `save`.
    fn restore(&mut self);
    fn step(&mut self, i: usize, action: usize, rng: &mut Rng) -> Result<(), Cause>;
    /// Whether another seed may succeed.
    fn sampled(&self, c: &Cause) -> bool;
    /// The lemma's facts for a failure in state `s`; `None`: use [`Grounding::whole`].
    fn facts(&self, c: &Cause, s: &[bool]) -> Option<Vec<FluentId>>;
    /// "Exactly this situation": the facts a lemma falls back to.
    fn whole(&self, s: &[bool]) -> Vec<FluentId>;
    fn describe(&self, n: &Namer, c: &Cause) -> String;
    fn scenery(&self) -> Scenery;
    fn stats(&self) -> motion::Stats;
    /// Folds this attempt's counters into the totals.
    fn end_attempt(&mut self);
    /// The motions of the whole plan, passed by the independent check; `last` is the plan's
    /// final symbolic state.
    fn finish(&mut self, last: &[bool]) -> Result<Motions, Bug>;
}

/// The symbolic states along a plan: `states[i]` holds before step i.
fn states(g: &Grounded, actions: &[usize]) -> Vec<Vec<bool>> {
    let mut s = g.init.clone();
    let mut out = vec![s.clone()];
    for &a in actions {
        g.actions[a].apply(&mut s);
        out.push(s.clone());
    }
    out
}

/// Names of objects and fluents, for messages.
#[derive(Debug)]
pub struct Namer<'a> {
    task: &'a Task,
    g: &'a Grounded,
}

impl Namer<'_> {
    pub fn obj(&self, o: ObjId) -> &str {
        &self.task.object(o).name
    }
    pub fn fluent(&self, f: FluentId) -> String {
        let a = &self.g.fluents[f as usize];
        let mut s = format!("({}", self.task.domain.pred(a.pred).name);
        for &x in &a.args {
            s.push(' ');
            s.push_str(self.obj(x));
        }
        s.push(')');
        s
    }
    pub fn list(&self, os: &[ObjId]) -> String {
        os.iter()
            .map(|&o| format!("`{}`", self.obj(o)))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Runs the loop on a prepared task (its spec and scene with geometry), within
/// `opts.timeout` from now.
pub fn tamp(p: &Prepared, opts: &Options) -> Result<Report, Bug> {
    tamp_within(p, opts, &Stop::within(opts.timeout))
}

/// Runs the loop within `stop` (whose deadline may have started before grounding);
/// `opts.timeout` is not read.
pub fn tamp_within(p: &Prepared, opts: &Options, stop: &Stop) -> Result<Report, Bug> {
    let deadline = stop.deadline();
    let budget = Budget {
        deadline,
        ..opts.budget
    };
    match kind(&p.task) {
        Some(Kind::Arm) => {
            let mut g = blocks::Blocks::new(&p.task, &p.grounded, &p.scene, budget);
            run(p, opts, deadline, Kind::Arm, &mut g)
        }
        Some(Kind::Base) => {
            let mut g = house::House::new(&p.task, &p.grounded, &p.scene, deadline);
            run(p, opts, deadline, Kind::Base, &mut g)
        }
        None => Err(Bug::NoMotion),
    }
}

fn run(
    p: &Prepared,
    opts: &Options,
    deadline: Option<Instant>,
    kind: Kind,
    grounding: &mut dyn Grounding,
) -> Result<Report, Bug> {
    let g = &p.grounded;
    let task = &p.task;
    let ix = Index::new(task, g);
    let names = Namer { task, g };
    let req = solve::Request {
        max_horizon: Some(opts.max_horizon),
        ..solve::Request::default()
    };
    let stop = Stop::at(deadline);
    let mut report = Report {
        kind,
        verdict: Verdict::Timeout,
        attempts: 0,
        lemmas: Vec::new(),
        steps: Vec::new(),
        stats: motion::Stats::default(),
        task_time: Duration::ZERO,
        motion_time: Duration::ZERO,
        check_time: Duration::ZERO,
    };
    let expired = || deadline.is_some_and(|d| Instant::now() >= d);
    let t0 = Instant::now();
    let Ok(mut search) = solve::incremental(g, opts.backend, &req, &stop) else {
        return Ok(report);
    };
    let mut from = search.first_horizon();
    report.task_time += t0.elapsed();
    loop {
        let t0 = Instant::now();
        let outcome = match &opts.plan {
            Some(plan) => Outcome::Plan {
                horizon: plan.len(),
                actions: plan.clone(),
            },
            None => search.run(from, &mut |_| {}),
        };
        report.task_time += t0.elapsed();
        let (horizon, actions) = match outcome {
            Outcome::Plan { horizon, actions } => (horizon, actions),
            Outcome::NoPlan { bound, core, .. } => {
                let constraint_names = core
                    .constraints
                    .iter()
                    .filter_map(|&i| g.constraints.get(i).map(|c| c.name.clone()))
                    .collect();
                report.verdict = Verdict::NoPlan {
                    bound,
                    core,
                    constraint_names,
                };
                report.stats = grounding.stats();
                return Ok(report);
            }
            // (`Unsolvable` comes from the heuristic search, which the loop does not run.)
            Outcome::Timeout { .. } | Outcome::Unsolvable => {
                report.stats = grounding.stats();
                return Ok(report);
            }
        };
        report.attempts += 1;
        let verified = verify(p, &actions).map_err(|v| {
            let plan: Vec<&str> = actions
                .iter()
                .map(|&a| g.actions[a].name.as_str())
                .collect();
            Bug::InvalidPlan(
                plan.join(" "),
                v.failures
                    .first()
                    .map(|f| f.message.clone())
                    .unwrap_or_default(),
            )
        })?;
        // Ground every step in order.
        let t0 = Instant::now();
        grounding.begin();
        let mut failed: Option<(usize, Cause)> = None;
        report.steps.clear();
        for (i, &a) in actions.iter().enumerate() {
            let mut tries = 0;
            let result = loop {
                tries += 1;
                let mut rng = Rng::derive(opts.seed, &[i as u64, tries as u64]);
                grounding.save();
                match grounding.step(i, a, &mut rng) {
                    Ok(()) => break Ok(()),
                    Err(c) => {
                        grounding.restore();
                        if !grounding.sampled(&c) || tries > opts.retries || expired() {
                            break Err(c);
                        }
                    }
                }
            };
            report.steps.push(StepResult {
                step: i,
                action: g.actions[a].name.clone(),
                ok: result.is_ok(),
                failure: result.as_ref().err().map(|c| grounding.describe(&names, c)),
                tries,
            });
            if let Err(c) = result {
                failed = Some((i, c));
                break;
            }
        }
        grounding.end_attempt();
        report.motion_time += t0.elapsed();
        if expired() && failed.is_some() {
            report.stats = grounding.stats();
            return Ok(report);
        }
        let Some((i, cause)) = failed else {
            let t0 = Instant::now();
            let last = states(g, &actions).pop().unwrap_or_default();
            let motions = grounding.finish(&last);
            report.check_time += t0.elapsed();
            report.stats = grounding.stats();
            report.verdict = Verdict::Solved {
                actions,
                text: verified.text,
                motions: motions?,
            };
            return Ok(report);
        };
        if opts.plan.is_some() {
            report.stats = grounding.stats();
            report.verdict = Verdict::MotionFailed {
                step: i,
                why: grounding.describe(&names, &cause),
            };
            return Ok(report);
        }
        // Block the failed action in its situation.
        let st = states(g, &actions);
        let s = &st[i];
        let a = actions[i];
        let literals = |fs: &[FluentId]| -> Vec<(Fact, bool)> {
            fs.iter().map(|&f| (Fact::Fluent(f), true)).collect()
        };
        let exists =
            |l: &crate::ground::Lemma,
             search: &solve::HorizonSearch<'_, Box<dyn crate::encode::Outlet>>| {
                search
                    .encoder
                    .lemmas_in_force()
                    .iter()
                    .any(|id| search.encoder.lemma(*id).is_some_and(|(x, _)| x == l))
            };
        let mut facts = grounding
            .facts(&cause, s)
            .unwrap_or_else(|| grounding.whole(s));
        facts.sort_unstable();
        facts.dedup();
        let mut lemma = ix.lemma(a, &literals(&facts));
        if lemma.as_ref().is_none_or(|l| exists(l, &search)) {
            facts = grounding.whole(s);
            lemma = ix.lemma(a, &literals(&facts));
        }
        let Some(lemma) = lemma.filter(|l| !exists(l, &search)) else {
            return Err(Bug::RepeatedLemma(g.actions[a].name.clone()));
        };
        let id = search.encoder.add_lemma(lemma);
        report.lemmas.push(LemmaRecord {
            id,
            attempt: report.attempts,
            step: i,
            action: g.actions[a].name.clone(),
            facts: facts.iter().map(|&f| names.fluent(f)).collect(),
            cause: grounding.describe(&names, &cause),
            failure: cause,
            scenery: grounding.scenery(),
        });
        // The lemma removes plans; none shorter than this one appears.
        from = horizon;
    }
}
