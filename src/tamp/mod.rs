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
use crate::ir::scene::{BodyKind, Scene};
use crate::ir::trajectory::StepMotion;
use crate::ir::{ObjId, Task};
use crate::motion::rng::Rng;
use crate::motion::{self, Budget, Failure, Grounder, Primitive};
use crate::pipeline::{Prepared, verify};
use crate::solve::{self, Backend, Outcome, Search};
use std::time::{Duration, Instant};

pub mod picture;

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
}

impl Default for Options {
    fn default() -> Self {
        Options {
            seed: 0,
            timeout: Some(60.0),
            retries: 2,
            max_horizon: 24,
            backend: Backend::Sat,
            budget: Budget::default(),
        }
    }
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
    pub failure: Failure,
    /// The failure in words, with object names.
    pub cause: String,
    /// Where every body stood when the step failed.
    pub poses: Snapshot,
}

/// Where every body stands: the pose of each box's centre.
pub type Snapshot = std::collections::BTreeMap<ObjId, crate::ir::scene::Pose>;

fn snapshot(w: &motion::World) -> Snapshot {
    w.things
        .iter()
        .map(|(&o, t)| {
            let p = t.obb.pose.translation.vector;
            let (_, _, yaw) = t.obb.pose.rotation.euler_angles();
            (
                o,
                crate::ir::scene::Pose {
                    x: p.x,
                    y: p.y,
                    z: p.z,
                    yaw,
                },
            )
        })
        .collect()
}

/// One step's motion result in the last plan tried.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResult {
    pub step: usize,
    pub action: String,
    pub ok: bool,
    pub failure: Option<String>,
    pub tries: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// A plan whose every step has a motion, checked.
    Solved {
        actions: Vec<usize>,
        text: String,
        motions: Vec<StepMotion>,
        /// Where the bodies stand before each step, and at the end.
        poses: Vec<Snapshot>,
    },
    /// No task plan up to the bound survives the lemmas and the constraints.
    NoPlan {
        bound: usize,
        core: Core,
        constraint_names: Vec<String>,
    },
    Timeout,
}

/// The loop's account.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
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
}

/// The motion primitive of a ground action, by the blocksworld-tables domain's action names.
pub fn primitive(task: &Task, g: &Grounded, action: usize) -> Option<Primitive> {
    let a = &g.actions[action];
    let name = task.domain.action(a.schema).name.as_str();
    let (x, y) = (*a.args.first()?, *a.args.get(1)?);
    match name {
        "pick-up" | "unstack" => Some(Primitive::Pick { block: x }),
        "put-down" | "stack" => Some(Primitive::Place { block: x, onto: y }),
        _ => None,
    }
}

const MOTION_ACTIONS: &[&str] = &["pick-up", "unstack", "put-down", "stack"];

/// Checks that the task and its scene can be grounded in motion: the domain's actions are
/// the four castl moves, every block and table has geometry, and the geometry agrees with
/// `:init`. Errors are located in the scene or the problem.
pub fn check_world(task: &Task, scene: &Scene, scene_file: Span, diags: &mut Diagnostics) -> bool {
    let before = diags.error_count();
    for (i, a) in task.domain.actions.iter().enumerate() {
        if !MOTION_ACTIONS.contains(&a.name.as_str()) || a.params.len() != 2 {
            let span = task
                .domain
                .spans
                .actions
                .get(i)
                .copied()
                .unwrap_or(scene_file);
            diags.push(
                Diagnostic::error(
                    codes::UNSUPPORTED,
                    span,
                    format!("`{}` has no motion: castl tamp grounds pick-up, put-down, stack and unstack, each with two parameters", a.name),
                )
                .with_label("no motion for this action")
                .with_help("use the blocksworld-tables domain (domains/blocksworld-tables/domain.pddl), or `castl solve` for the task alone"),
            );
        }
    }
    let block_t = task.domain.find_type("block");
    let table_t = task.domain.find_type("table");
    for (o, obj) in task.objects() {
        let is = |t: Option<crate::ir::TypeId>| {
            t.is_some_and(|t| obj.ty.0.iter().any(|&x| task.domain.is_subtype(x, t)))
        };
        let want = if is(block_t) {
            BodyKind::Block
        } else if is(table_t) {
            BodyKind::Table
        } else {
            continue;
        };
        let span = task
            .problem
            .spans
            .objects
            .get(o.0 as usize)
            .copied()
            .unwrap_or(scene_file);
        match scene.bodies.get(&o) {
            None => diags.push(
                Diagnostic::error(
                    codes::GEOMETRY,
                    span,
                    format!("`{}` has no geometry in the scene", obj.name),
                )
                .with_label("declared here")
                .with_secondary(scene_file, "the scene")
                .with_help(format!(
                    "give it a `\"geometry\": {{\"kind\": \"{}\", \"pose\": [x, y, z], \"size\": [dx, dy, dz]}}` entry (castl gen blocksworld writes whole scenes)",
                    want.name()
                )),
            ),
            Some(b) if b.kind != want => diags.push(
                Diagnostic::error(
                    codes::GEOMETRY,
                    b.span,
                    format!("`{}` is a {} in the problem but a {} in the scene", obj.name, want.name(), b.kind.name()),
                )
                .with_label("wrong kind")
                .with_help(format!("write `\"kind\": \"{}\"`", want.name())),
            ),
            Some(_) => {}
        }
    }
    if diags.error_count() > before {
        return false;
    }
    // The geometry's supports against :init.
    let world = motion::World::new(base_of(scene), &scene.bodies);
    let mut g = Grounder::new(world, home_of(scene), Budget::default());
    // The arm must start free.
    let robot_span = scene.robot.as_ref().map_or(scene_file, |r| r.span);
    if let Some(h) = scene.robot.as_ref().and_then(|r| r.home.as_ref()) {
        if h.len() != motion::panda::DOF {
            diags.push(
                Diagnostic::error(
                    codes::GEOMETRY,
                    robot_span,
                    format!(
                        "the robot's home configuration has {} joint angles; the Panda has 7",
                        h.len()
                    ),
                )
                .with_label("wrong length")
                .with_help(
                    "give seven angles in radians, or leave `home` out for Franka's ready pose",
                ),
            );
            return false;
        }
    }
    if let Some(hit) = g.hit(&home_of(scene)) {
        let what = match hit {
            motion::world::Hit::Limits => "is outside the joint limits".to_string(),
            motion::world::Hit::Body(o) | motion::world::Hit::Held(o) => {
                format!("puts the arm into `{}`", task.object(o).name)
            }
            motion::world::Hit::Floor => "puts the arm into the floor".to_string(),
            motion::world::Hit::Itself => "makes the arm hit itself".to_string(),
        };
        diags.push(
            Diagnostic::error(
                codes::GEOMETRY,
                robot_span,
                format!("the robot's home configuration {what}"),
            )
            .with_label("the arm starts here")
            .with_help(
                "move the robot's base or the bodies apart, or give a free `home` configuration",
            ),
        );
        return false;
    }
    let on_table = task.domain.find_pred("on-table");
    let on = task.domain.find_pred("on");
    let holding = task.domain.find_pred("holding");
    for (&o, b) in &scene.bodies {
        if b.kind != BodyKind::Block {
            continue;
        }
        let name = &task.object(o).name;
        let held = task
            .problem
            .init
            .iter()
            .any(|a| Some(a.pred) == holding && a.args == [o]);
        let said: Vec<ObjId> = task
            .problem
            .init
            .iter()
            .filter(|a| {
                (Some(a.pred) == on_table || Some(a.pred) == on) && a.args.first() == Some(&o)
            })
            .filter_map(|a| a.args.get(1).copied())
            .collect();
        let found = g.support_of(o);
        let ok = !held && said.len() == 1 && Some(said[0]) == found;
        if !ok {
            let stands = found.map_or("on nothing".to_string(), |s| {
                format!("on `{}`", task.object(s).name)
            });
            let init = match (held, said.as_slice()) {
                (true, _) => "is held".to_string(),
                (_, []) => "stands nowhere".to_string(),
                (_, [s]) => format!("stands on `{}`", task.object(*s).name),
                _ => "stands in two places".to_string(),
            };
            diags.push(
                Diagnostic::error(
                    codes::SCENE_STATE,
                    b.span,
                    format!("in the scene `{name}` stands {stands}, but in the problem's :init it {init}"),
                )
                .with_label("disagrees with :init")
                .with_help("make the scene and `:init` agree (castl tamp starts with the hand empty)"),
            );
        }
    }
    diags.error_count() == before
}

pub fn base_of(scene: &Scene) -> nalgebra::Isometry3<f64> {
    scene
        .robot
        .as_ref()
        .map_or(nalgebra::Isometry3::identity(), |r| {
            motion::world::iso(&r.base)
        })
}

pub fn home_of(scene: &Scene) -> motion::panda::Config {
    scene
        .robot
        .as_ref()
        .and_then(|r| r.home.as_ref())
        .filter(|h| h.len() == motion::panda::DOF)
        .map_or(motion::panda::READY, |h| std::array::from_fn(|i| h[i]))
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

struct Namer<'a> {
    task: &'a Task,
    g: &'a Grounded,
}

impl Namer<'_> {
    fn obj(&self, o: ObjId) -> &str {
        &self.task.object(o).name
    }
    fn fluent(&self, f: FluentId) -> String {
        let a = &self.g.fluents[f as usize];
        let mut s = format!("({}", self.task.domain.pred(a.pred).name);
        for &x in &a.args {
            s.push(' ');
            s.push_str(self.obj(x));
        }
        s.push(')');
        s
    }
    fn list(&self, os: &[ObjId]) -> String {
        os.iter()
            .map(|&o| format!("`{}`", self.obj(o)))
            .collect::<Vec<_>>()
            .join(", ")
    }
    fn failure(&self, f: &Failure) -> String {
        match f {
            Failure::GraspBlocked { block, by } => format!(
                "every top grasp of `{}` puts the fingers into {}",
                self.obj(*block),
                self.list(by)
            ),
            Failure::TooWide { block } => {
                format!("`{}` is wider than the hand opens", self.obj(*block))
            }
            Failure::Unreachable { block } => format!(
                "no collision-free arm configuration reaches the grasp or placement of `{}`",
                self.obj(*block)
            ),
            Failure::NoPlacement { onto, by } => format!(
                "no free spot on `{}`: every sample meets {}",
                self.obj(*onto),
                self.list(by)
            ),
            Failure::PlaceBlocked { onto, by } => format!(
                "setting the block on `{}` puts it or the fingers into {}",
                self.obj(*onto),
                self.list(by)
            ),
            Failure::NoPath { iterations } => {
                format!("RRT-Connect found no path within {iterations} iterations")
            }
            Failure::Inconsistent(why) => why.clone(),
        }
    }
}

/// The fluents that place a block in state `s`: `(on-table b t)`, `(on b c)` or `(holding b)`.
fn place_facts(ix: &Index, task: &Task, g: &Grounded, s: &[bool], block: ObjId) -> Vec<FluentId> {
    let preds: Vec<_> = ["on-table", "on", "holding"]
        .iter()
        .filter_map(|p| task.domain.find_pred(p))
        .collect();
    let _ = ix;
    g.fluents
        .iter()
        .enumerate()
        .filter(|(i, a)| s[*i] && preds.contains(&a.pred) && a.args.first() == Some(&block))
        .map(|(i, _)| i as FluentId)
        .collect()
}

/// Runs the loop on a prepared task (its spec and scene with geometry).
pub fn tamp(p: &Prepared, opts: &Options) -> Result<Report, Bug> {
    let start = Instant::now();
    let deadline = opts
        .timeout
        .map(|s| start + Duration::from_secs_f64(s.clamp(0.0, 1e7)));
    let g = &p.grounded;
    let task = &p.task;
    let ix = Index::new(task, g);
    let names = Namer { task, g };
    let search_opts = solve::Options {
        max_horizon: opts.max_horizon,
        deadline,
        ..solve::Options::default()
    };
    let mut report = Report {
        verdict: Verdict::Timeout,
        attempts: 0,
        lemmas: Vec::new(),
        steps: Vec::new(),
        stats: motion::Stats::default(),
        task_time: Duration::ZERO,
        motion_time: Duration::ZERO,
        check_time: Duration::ZERO,
    };
    let Ok(outlet) = solve::outlet(opts.backend, deadline) else {
        return Ok(report);
    };
    let t0 = Instant::now();
    let mut search = Search::new(g, outlet, &search_opts, &mut |_| {});
    let mut from = search.first_horizon();
    report.task_time += t0.elapsed();
    let base = base_of(&p.scene);
    let home = home_of(&p.scene);
    let budget = Budget {
        deadline,
        ..opts.budget
    };
    loop {
        let t0 = Instant::now();
        let outcome = search.run(from, &mut |_| {});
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
                return Ok(report);
            }
            Outcome::Timeout { .. } => return Ok(report),
        };
        report.attempts += 1;
        let plan_text = || {
            actions
                .iter()
                .map(|&a| g.actions[a].name.clone())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let verified = verify(p, &actions).map_err(|v| {
            Bug::InvalidPlan(
                plan_text(),
                v.failures
                    .first()
                    .map(|f| format!("{f:?}"))
                    .unwrap_or_default(),
            )
        })?;
        // Ground every step in order.
        let t0 = Instant::now();
        let world = motion::World::new(base, &p.scene.bodies);
        let mut grounder = Grounder::new(world, home, budget);
        let mut motions = Vec::new();
        let mut poses = vec![snapshot(&grounder.world)];
        let mut failed: Option<(usize, Failure)> = None;
        report.steps.clear();
        for (i, &a) in actions.iter().enumerate() {
            let Some(prim) = primitive(task, g, a) else {
                failed = Some((
                    i,
                    Failure::Inconsistent(format!("{} has no motion", g.actions[a].name)),
                ));
                break;
            };
            let mut tries = 0;
            let result = loop {
                tries += 1;
                let mut rng = Rng::derive(opts.seed, &[i as u64, tries as u64]);
                let saved = grounder.clone();
                match grounder.step(i, prim, &mut rng) {
                    Ok(m) => break Ok(m),
                    Err(f) => {
                        let sampled = matches!(
                            f,
                            Failure::NoPath { .. }
                                | Failure::Unreachable { .. }
                                | Failure::NoPlacement { .. }
                        );
                        let stats = grounder.stats;
                        grounder = saved;
                        grounder.stats = stats;
                        let expired = deadline.is_some_and(|d| Instant::now() >= d);
                        if !sampled || tries > opts.retries || expired {
                            break Err(f);
                        }
                    }
                }
            };
            report.steps.push(StepResult {
                step: i,
                action: g.actions[a].name.clone(),
                ok: result.is_ok(),
                failure: result.as_ref().err().map(|f| names.failure(f)),
                tries,
            });
            match result {
                Ok(m) => {
                    motions.push(m);
                    poses.push(snapshot(&grounder.world));
                }
                Err(f) => {
                    failed = Some((i, f));
                    break;
                }
            }
        }
        report.stats.queries += grounder.stats.queries;
        report.stats.collision_checks += grounder.stats.collision_checks;
        report.stats.ik_calls += grounder.stats.ik_calls;
        report.motion_time += t0.elapsed();
        if deadline.is_some_and(|d| Instant::now() >= d) && failed.is_some() {
            return Ok(report);
        }
        let Some((i, failure)) = failed else {
            // Check the motions with the independent checker.
            let t0 = Instant::now();
            let st = states(g, &actions);
            let last = st.last().cloned().unwrap_or_default();
            let finals = final_supports(task, g, &last);
            let names: Vec<String> = task.objects().map(|(_, o)| o.name.clone()).collect();
            let checked = crate::motion_check::check(&p.scene, &motions, &finals, &names);
            report.check_time += t0.elapsed();
            if let Err(e) = checked {
                return Err(Bug::BadMotion {
                    step: e.step,
                    why: e.why,
                });
            }
            report.verdict = Verdict::Solved {
                actions,
                text: verified.text,
                motions,
                poses,
            };
            return Ok(report);
        };
        // Block the failed action in its situation.
        let st = states(g, &actions);
        let s = &st[i];
        let a = actions[i];
        let prim = primitive(task, g, a);
        let movable = |o: &ObjId| {
            p.scene
                .bodies
                .get(o)
                .is_some_and(|b| b.kind == BodyKind::Block)
        };
        let whole = || -> Vec<FluentId> {
            let preds: Vec<_> = ["on-table", "on"]
                .iter()
                .filter_map(|p| task.domain.find_pred(p))
                .collect();
            (0..g.fluents.len())
                .filter(|&f| s[f] && preds.contains(&g.fluents[f].pred))
                .map(|f| f as FluentId)
                .collect()
        };
        let mut facts: Vec<FluentId> = match (&failure, prim) {
            (Failure::GraspBlocked { block, by }, _) => {
                let mut v: Vec<FluentId> = by
                    .iter()
                    .filter(|o| movable(o))
                    .flat_map(|&o| place_facts(&ix, task, g, s, o))
                    .collect();
                if v.is_empty() {
                    v = place_facts(&ix, task, g, s, *block);
                }
                v
            }
            (Failure::TooWide { .. }, _) => Vec::new(),
            (Failure::NoPlacement { by, .. }, _) => by
                .iter()
                .filter(|o| movable(o))
                .flat_map(|&o| place_facts(&ix, task, g, s, o))
                .collect(),
            (Failure::PlaceBlocked { onto, by }, _) => {
                let mut v: Vec<FluentId> = by
                    .iter()
                    .filter(|o| movable(o))
                    .flat_map(|&o| place_facts(&ix, task, g, s, o))
                    .collect();
                v.extend(place_facts(&ix, task, g, s, *onto));
                v
            }
            _ => whole(),
        };
        facts.sort_unstable();
        facts.dedup();
        let mut lemma = ix.lemma(
            a,
            &facts
                .iter()
                .map(|&f| (Fact::Fluent(f), true))
                .collect::<Vec<_>>(),
        );
        let exists = |l: &crate::ground::Lemma,
                      search: &Search<'_, Box<dyn crate::encode::Outlet>>| {
            search
                .encoder
                .lemmas_in_force()
                .iter()
                .any(|id| search.encoder.lemma(*id).is_some_and(|(x, _)| x == l))
        };
        if lemma.as_ref().is_none_or(|l| exists(l, &search)) {
            facts = whole();
            lemma = ix.lemma(
                a,
                &facts
                    .iter()
                    .map(|&f| (Fact::Fluent(f), true))
                    .collect::<Vec<_>>(),
            );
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
            cause: names.failure(&failure),
            failure,
            poses: poses.last().cloned().unwrap_or_default(),
        });
        // The lemma removes plans; none shorter than this one appears.
        from = horizon;
    }
}

/// Where each block stands in a state: `(block, Some(support))`, `None` when held.
fn final_supports(task: &Task, g: &Grounded, s: &[bool]) -> Vec<(ObjId, Option<ObjId>)> {
    let on_table = task.domain.find_pred("on-table");
    let on = task.domain.find_pred("on");
    let holding = task.domain.find_pred("holding");
    let mut out = Vec::new();
    for (i, a) in g.fluents.iter().enumerate() {
        if !s[i] {
            continue;
        }
        if Some(a.pred) == on_table || Some(a.pred) == on {
            out.push((a.args[0], Some(a.args[1])));
        } else if Some(a.pred) == holding {
            out.push((a.args[0], None));
        }
    }
    out.sort();
    out
}
