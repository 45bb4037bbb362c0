//! The TAMP loop (IDTMP's, as the CaStL paper extends it): solve the task with its
//! constraints, ground the plan's steps in motion in order, and on the first step that has
//! none, learn a lemma that blocks that action in that situation and ask the same incremental
//! search again, from the same horizon. Every plan it returns satisfies the constraints (the
//! plan validator says so) and its motions pass the independent motion check.
//!
//! ## Lemmas, sound and heuristic
//! A lemma says "never action `a` where these facts hold and this history holds". Each is
//! **sound** (the failure recurs wherever the lemma applies: it loses no motion-feasible plan)
//! or a **heuristic** (it may lose some), and says which and why (docs/motion.md has the
//! table). A failure fixed by objects still where they started is stated exactly with a
//! history monitor ("`green` has not moved since the start", [`crate::ground::Since`]); a
//! failure that rests on a choice the grounding made (where an earlier step put a block, a
//! sampled grasp or path) is first re-sampled: the whole plan is grounded again with fresh
//! seeds, a few times, before a heuristic lemma is learnt.
//!
//! ## Verdicts
//! When the lemmas and the constraints leave no task plan up to the bound, the loop reads the
//! minimal core: with no heuristic lemma in it the answer is [`Verdict::Infeasible`] (a proof,
//! to the bound); otherwise, while time is left and more sampling may help, it retracts the
//! heuristic lemmas, doubles the sampling budgets and searches again (probabilistically
//! complete as IDTMP's and PDDLStream's incremental sampling are); else
//! [`Verdict::NotFound`], naming the heuristic lemmas that were in force.
//!
//! Nothing here weakens the constraints: they are in the encoding throughout, and each task
//! plan is validated against them before it is grounded.

use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::encode::{Core, LemmaId};
use crate::ground::{Fact, FluentId, Grounded, Index, Lemma, Since};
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
    /// The history it also needs, in words ("`red` and `green` have not moved since the
    /// start").
    pub history: Vec<String>,
    /// Whether the lemma loses no motion-feasible plan.
    pub sound: bool,
    /// Why it is sound, or why it is only a heuristic.
    pub trust: String,
    /// The failure in words, with object names.
    pub cause: String,
    /// The scene when the step failed.
    pub scenery: Scenery,
    /// Whether it is still in force (heuristic lemmas are retracted when they rule out
    /// every plan and the sampling budget grows).
    pub in_force: bool,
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
    /// No task plan up to the bound survives the constraints and the sound lemmas: a proof
    /// to the bound. An empty `core.lemmas` means the constraints alone rule every plan out
    /// (there is no task plan at all).
    Infeasible {
        bound: usize,
        core: Core,
        constraint_names: Vec<String>,
    },
    /// No motion-feasible plan found within the limits. `heuristic` are the lemmas in force
    /// at the end that may have cut off a plan; `bound` is set when the lemmas and the
    /// constraints left no task plan up to it, `None` when the time ran out first.
    NotFound {
        bound: Option<usize>,
        heuristic: Vec<LemmaId>,
    },
    /// A given plan (`Options::plan`) whose step has no motion.
    MotionFailed { step: usize, why: String },
}

impl Verdict {
    /// The verdict's name in JSON and tables.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Solved { .. } => "solved",
            Verdict::Infeasible { .. } => "infeasible",
            Verdict::NotFound { .. } => "not-found",
            Verdict::MotionFailed { .. } => "motion-failed",
        }
    }
}

/// The loop's account.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub kind: Kind,
    pub verdict: Verdict,
    pub attempts: usize,
    /// How often the heuristic lemmas were retracted and the sampling budgets doubled.
    pub rounds: usize,
    /// Whole-plan groundings made again with fresh seeds before a lemma was learnt.
    pub resamples: usize,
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

/// What a failure tells the task planner: the lemma's state literals and history, and how
/// far to trust it.
#[derive(Debug, Clone, PartialEq)]
struct Form {
    /// Literals of the state before the step.
    state: Vec<(FluentId, bool)>,
    since: Vec<Since>,
    /// The history in words.
    history: Vec<String>,
    sound: bool,
    /// Why it is sound, or why it is a heuristic.
    trust: String,
}

impl Form {
    /// A sound lemma on the action alone: no facts, no history.
    fn sound(trust: impl Into<String>) -> Form {
        Form {
            state: Vec::new(),
            since: Vec::new(),
            history: Vec::new(),
            sound: true,
            trust: trust.into(),
        }
    }

    fn heuristic(facts: Vec<FluentId>, trust: impl Into<String>) -> Form {
        Form {
            state: facts.into_iter().map(|f| (f, true)).collect(),
            since: Vec::new(),
            history: Vec::new(),
            sound: false,
            trust: trust.into(),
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
    /// Whether another seed for the same step may succeed.
    fn sampled(&self, c: &Cause) -> bool;
    /// Whether the grounding draws random choices at all (then grounding a plan again with
    /// other seeds, or with larger budgets, may succeed where it failed).
    fn random(&self) -> bool;
    /// Sampling effort: level 0 is the budgets given, each level doubles them.
    fn set_level(&mut self, level: u32);
    /// The lemma a failure at the step after `prefix` (state `s` before it) supports.
    fn blame(&self, n: &Namer, c: &Cause, s: &[bool], prefix: &[usize]) -> Form;
    /// Lemmas known before any plan (a body out of the arm's reach): the action, the form
    /// and the cause.
    fn prior(&self, _: &Namer) -> Vec<(usize, Form, Cause)> {
        Vec::new()
    }
    /// "Exactly this situation": the facts a heuristic lemma falls back to.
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
            Loop::new(p, opts, deadline, Kind::Arm).run(&mut g)
        }
        Some(Kind::Base) => {
            let mut g = house::House::new(&p.task, &p.grounded, &p.scene, deadline);
            Loop::new(p, opts, deadline, Kind::Base).run(&mut g)
        }
        None => Err(Bug::NoMotion),
    }
}

/// The largest sampling level (budgets × 2^level).
const MAX_LEVEL: u32 = 6;
/// Whole-plan groundings with fresh seeds at level 0 before a heuristic lemma is learnt
/// (doubled at each level).
const RESAMPLES: usize = 2;

type Search<'g> = solve::HorizonSearch<'g, Box<dyn crate::encode::Outlet>>;

/// The loop's state between task plans.
struct Loop<'a> {
    p: &'a Prepared,
    opts: &'a Options,
    deadline: Option<Instant>,
    ix: Index<'a>,
    names: Namer<'a>,
    report: Report,
    level: u32,
}

impl<'a> Loop<'a> {
    fn new(p: &'a Prepared, opts: &'a Options, deadline: Option<Instant>, kind: Kind) -> Self {
        Loop {
            p,
            opts,
            deadline,
            ix: Index::new(&p.task, &p.grounded),
            names: Namer {
                task: &p.task,
                g: &p.grounded,
            },
            level: 0,
            report: Report {
                kind,
                verdict: Verdict::NotFound {
                    bound: None,
                    heuristic: Vec::new(),
                },
                attempts: 0,
                rounds: 0,
                resamples: 0,
                lemmas: Vec::new(),
                steps: Vec::new(),
                stats: motion::Stats::default(),
                task_time: Duration::ZERO,
                motion_time: Duration::ZERO,
                check_time: Duration::ZERO,
            },
        }
    }

    fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn run(mut self, grounding: &mut dyn Grounding) -> Result<Report, Bug> {
        let g = &self.p.grounded;
        let req = solve::Request {
            max_horizon: Some(self.opts.max_horizon),
            ..solve::Request::default()
        };
        let stop = Stop::at(self.deadline);
        let t0 = Instant::now();
        let Ok(mut search) = solve::incremental(g, self.opts.backend, &req, &stop) else {
            return Ok(self.report);
        };
        if self.opts.plan.is_none() {
            grounding.begin();
            for (a, form, cause) in grounding.prior(&self.names) {
                if let Some(lemma) = self.lemma_of(a, &form) {
                    self.add(lemma, form, cause, 0, &mut search, grounding);
                }
            }
        }
        let mut from = search.first_horizon();
        self.report.task_time += t0.elapsed();
        loop {
            let t0 = Instant::now();
            let outcome = match &self.opts.plan {
                Some(plan) => Outcome::Plan {
                    horizon: plan.len(),
                    actions: plan.clone(),
                },
                None => search.run(from, &mut |_| {}),
            };
            self.report.task_time += t0.elapsed();
            let (horizon, actions) = match outcome {
                Outcome::Plan { horizon, actions } => (horizon, actions),
                Outcome::NoPlan { bound, core, .. } => {
                    if self.no_plan(bound, core, &mut search, grounding) {
                        from = search.first_horizon();
                        continue;
                    }
                    break;
                }
                // (`Unsolvable` comes from the heuristic search, which the loop does not run.)
                Outcome::Timeout { .. } | Outcome::Unsolvable => {
                    self.not_found(None, &search);
                    break;
                }
            };
            self.report.attempts += 1;
            let text = self.validated(&actions)?;
            let st = states(g, &actions);
            let t0 = Instant::now();
            let failed = self.ground(&actions, &st, grounding);
            self.report.motion_time += t0.elapsed();
            let Some((i, cause, form)) = failed else {
                let t0 = Instant::now();
                let motions = grounding.finish(st.last().map_or(&[][..], Vec::as_slice));
                self.report.check_time += t0.elapsed();
                self.report.verdict = Verdict::Solved {
                    actions,
                    text,
                    motions: motions?,
                };
                break;
            };
            if self.opts.plan.is_some() {
                self.report.verdict = Verdict::MotionFailed {
                    step: i,
                    why: grounding.describe(&self.names, &cause),
                };
                break;
            }
            if self.expired() {
                self.not_found(None, &search);
                break;
            }
            self.learn(&actions, &st, (i, cause, form), &mut search, grounding)?;
            // The lemma removes plans; none shorter than this one appears.
            from = horizon;
        }
        self.report.stats = grounding.stats();
        Ok(self.report)
    }

    /// The plan's text, validated against the task and its constraints (a failure is a bug).
    fn validated(&self, actions: &[usize]) -> Result<String, Bug> {
        let g = &self.p.grounded;
        verify(self.p, actions).map(|v| v.text).map_err(|v| {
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
        })
    }

    /// Grounds every step in order, each sampled step up to `retries` more times; a failure
    /// that no sound lemma explains is grounded again from the start with fresh seeds (the
    /// earlier steps' placements and grasps re-sampled), `RESAMPLES × 2^level` times. The
    /// last pass's step results are kept; `None` when every step has a motion, else the
    /// failed step, its cause and the lemma form it supports. `st`: the plan's states.
    fn ground(
        &mut self,
        actions: &[usize],
        st: &[Vec<bool>],
        grounding: &mut dyn Grounding,
    ) -> Option<(usize, Cause, Form)> {
        let g = &self.p.grounded;
        let passes = if grounding.random() && self.opts.plan.is_none() {
            1 + (RESAMPLES << self.level)
        } else {
            1
        };
        let retries = self.opts.retries << self.level;
        let mut failed = None;
        for pass in 0..passes {
            grounding.begin();
            self.report.steps.clear();
            let mut broke = None;
            for (i, &a) in actions.iter().enumerate() {
                let mut tries = 0;
                let result = loop {
                    tries += 1;
                    let mut rng = if pass == 0 && self.level == 0 {
                        Rng::derive(self.opts.seed, &[i as u64, tries as u64])
                    } else {
                        let round = [i as u64, tries as u64, self.level as u64, pass as u64];
                        Rng::derive(self.opts.seed, &round)
                    };
                    grounding.save();
                    match grounding.step(i, a, &mut rng) {
                        Ok(()) => break Ok(()),
                        Err(c) => {
                            grounding.restore();
                            if !grounding.sampled(&c) || tries > retries || self.expired() {
                                break Err(c);
                            }
                        }
                    }
                };
                self.report.steps.push(StepResult {
                    step: i,
                    action: g.actions[a].name.clone(),
                    ok: result.is_ok(),
                    failure: result
                        .as_ref()
                        .err()
                        .map(|c| grounding.describe(&self.names, c)),
                    tries,
                });
                if let Err(c) = result {
                    broke = Some((i, c));
                    break;
                }
            }
            grounding.end_attempt();
            let (i, c) = broke?;
            let form = grounding.blame(&self.names, &c, &st[i], &actions[..i]);
            let last = form.sound || self.expired() || pass + 1 == passes;
            failed = Some((i, c, form));
            if last {
                break;
            }
            self.report.resamples += 1;
        }
        failed
    }

    /// The lemma "never action `a` where `form` holds", fixed facts decided; `None` when it
    /// never applies.
    fn lemma_of(&self, a: usize, form: &Form) -> Option<Lemma> {
        let lits: Vec<(Fact, bool)> = form
            .state
            .iter()
            .map(|&(x, v)| (Fact::Fluent(x), v))
            .collect();
        let mut lemma = self.ix.lemma(a, &lits)?;
        lemma.since = form.since.clone();
        Some(lemma)
    }

    /// Learns the lemma of the plan's failure at step `i` (`st`: the plan's states): the
    /// grounding's `form`, or, should that repeat a lemma in force, the whole arrangement
    /// as a heuristic.
    fn learn(
        &mut self,
        actions: &[usize],
        st: &[Vec<bool>],
        (i, cause, form): (usize, Cause, Form),
        search: &mut Search<'_>,
        grounding: &mut dyn Grounding,
    ) -> Result<(), Bug> {
        let (a, s) = (actions[i], &st[i]);
        let fresh = |l: &Lemma| {
            !search
                .encoder
                .lemmas_in_force()
                .iter()
                .any(|id| search.encoder.lemma(*id).is_some_and(|(x, _)| x == l))
        };
        let mut form = form;
        let mut lemma = self.lemma_of(a, &form).filter(fresh);
        if lemma.is_none() {
            form = Form::heuristic(
                grounding.whole(s),
                "the whole arrangement, since the first form repeated a lemma in force",
            );
            lemma = self.lemma_of(a, &form).filter(fresh);
        }
        let Some(lemma) = lemma else {
            return Err(Bug::RepeatedLemma(self.p.grounded.actions[a].name.clone()));
        };
        self.add(lemma, form, cause, i, search, grounding);
        Ok(())
    }

    /// Adds `lemma` (of `form`) to the search and the report.
    fn add(
        &mut self,
        lemma: Lemma,
        form: Form,
        cause: Cause,
        step: usize,
        search: &mut Search<'_>,
        grounding: &dyn Grounding,
    ) {
        let names = &self.names;
        let action = self.p.grounded.actions[lemma.action].name.clone();
        let id = search.encoder.add_lemma(lemma);
        self.report.lemmas.push(LemmaRecord {
            id,
            attempt: self.report.attempts,
            step,
            action,
            facts: form
                .state
                .iter()
                .map(|&(f, v)| {
                    if v {
                        names.fluent(f)
                    } else {
                        format!("(not {})", names.fluent(f))
                    }
                })
                .collect(),
            history: form.history,
            sound: form.sound,
            trust: form.trust,
            cause: grounding.describe(names, &cause),
            failure: cause,
            scenery: grounding.scenery(),
            in_force: true,
        });
    }

    /// The lemmas and the constraints leave no task plan up to `bound`. True: the heuristic
    /// lemmas were retracted and the budgets doubled, search again; false: the verdict is set.
    fn no_plan(
        &mut self,
        bound: usize,
        core: Core,
        search: &mut Search<'_>,
        grounding: &mut dyn Grounding,
    ) -> bool {
        let sound = |id: &LemmaId| self.report.lemmas.iter().any(|l| l.id == *id && l.sound);
        if core.lemmas.iter().all(sound) {
            let g = &self.p.grounded;
            let constraint_names = core
                .constraints
                .iter()
                .filter_map(|&i| g.constraints.get(i).map(|c| c.name.clone()))
                .collect();
            self.report.verdict = Verdict::Infeasible {
                bound,
                core,
                constraint_names,
            };
            return false;
        }
        if !grounding.random() || self.level >= MAX_LEVEL || self.expired() {
            self.not_found(Some(bound), search);
            return false;
        }
        for l in self
            .report
            .lemmas
            .iter_mut()
            .filter(|l| l.in_force && !l.sound)
        {
            search.encoder.retract_lemma(l.id);
            l.in_force = false;
        }
        self.level += 1;
        self.report.rounds += 1;
        grounding.set_level(self.level);
        true
    }

    fn not_found(&mut self, bound: Option<usize>, search: &Search<'_>) {
        let force = search.encoder.lemmas_in_force();
        let heuristic = self
            .report
            .lemmas
            .iter()
            .filter(|l| !l.sound && force.contains(&l.id))
            .map(|l| l.id)
            .collect();
        self.report.verdict = Verdict::NotFound { bound, heuristic };
    }
}
