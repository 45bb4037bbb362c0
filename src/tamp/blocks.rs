//! The BlocksWorld-on-tables grounding: each step a pick or a placement of the Panda arm
//! (`motion`), its failures turned into lemma facts, the result re-checked by `motion_check`.

use super::{Bug, Cause, Form, Grounding, Motions, Namer, Scenery, Snapshot};
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ground::{FluentId, Grounded, Since};
use crate::ir::scene::{BodyKind, Scene};
use crate::ir::trajectory::StepMotion;
use crate::ir::{ObjId, Task};
use crate::motion::rng::Rng;
use crate::motion::{self, Budget, Failure, Grounder, Primitive};
use std::collections::BTreeMap;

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

pub(super) const MOTION_ACTIONS: &[&str] = &["pick-up", "unstack", "put-down", "stack"];

/// Checks that the task and its scene can be grounded in motion: the domain's actions are
/// the four castl moves, every block and table has geometry, and the geometry agrees with
/// `:init`. Errors are located in the scene or the problem.
pub fn check_blocks(task: &Task, scene: &Scene, scene_file: Span, diags: &mut Diagnostics) -> bool {
    let before = diags.error_count();
    super::actions_have_motion(
        task,
        scene_file,
        &|name, arity| MOTION_ACTIONS.contains(&name) && arity == 2,
        &|name| {
            format!(
                "`{name}` has no motion: castl tamp grounds pick-up, put-down, stack and unstack, each with two parameters"
            )
        },
        "use the blocksworld-tables domain (domains/blocksworld-tables/domain.pddl), or `castl solve` for the task alone",
        diags,
    );
    super::objects_have_geometry(
        task,
        scene_file,
        &[("block", "block"), ("table", "table")],
        &|o| scene.bodies.get(&o).map(|b| (b.kind.name(), b.span)),
        &|kind| {
            format!(
                "give it a `\"geometry\": {{\"kind\": \"{kind}\", \"pose\": [x, y, z], \"size\": [dx, dy, dz]}}` entry (castl gen blocksworld writes whole scenes)"
            )
        },
        diags,
    );
    if diags.error_count() > before {
        return false;
    }
    // The geometry's supports against :init.
    let world = motion::World::new(base_of(scene), &scene.bodies);
    let mut g = Grounder::new(world, home_of(scene), Budget::default());
    // The arm must start free.
    let robot_span = scene.robot.as_ref().map_or(scene_file, |r| r.span);
    if let Some(h) = scene.robot.as_ref().and_then(|r| r.home.as_ref())
        && h.len() != motion::panda::DOF
    {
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
            .with_help("give seven angles in radians, or leave `home` out for Franka's ready pose"),
        );
        return false;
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

pub(super) fn describe(n: &Namer, f: &Failure) -> String {
    match f {
        Failure::GraspBlocked { block, by } => format!(
            "every top grasp of `{}` puts the fingers into {}",
            n.obj(*block),
            n.list(by)
        ),
        Failure::TooWide { block } => {
            format!("`{}` is wider than the hand opens", n.obj(*block))
        }
        Failure::Unreachable { block } => format!(
            "no collision-free arm configuration reaches the grasp or placement of `{}`",
            n.obj(*block)
        ),
        Failure::NoPlacement { onto, by } => format!(
            "no free spot on `{}`: every sample meets {}",
            n.obj(*onto),
            n.list(by)
        ),
        Failure::PlaceBlocked { onto, by } => format!(
            "setting the block on `{}` puts it or the fingers into {}",
            n.obj(*onto),
            n.list(by)
        ),
        Failure::NoPath { iterations } => {
            format!("RRT-Connect found no path within {iterations} iterations")
        }
        Failure::OutOfReach { body, mm } => format!(
            "`{}` is out of the arm's reach: its nearest point is {:.3} m from the shoulder, and the Panda reaches {:.3} m at most",
            n.obj(*body),
            *mm as f64 / 1000.0,
            motion::panda::reach_bound()
        ),
        Failure::Inconsistent(why) => why.clone(),
    }
}

/// The fluents that place a block in state `s`: `(on-table b t)`, `(on b c)` or `(holding b)`.
fn place_facts(task: &Task, g: &Grounded, s: &[bool], block: ObjId) -> Vec<FluentId> {
    let preds: Vec<_> = ["on-table", "on", "holding"]
        .iter()
        .filter_map(|p| task.domain.find_pred(p))
        .collect();
    g.fluents
        .iter()
        .enumerate()
        .filter(|(i, a)| s[*i] && preds.contains(&a.pred) && a.args.first() == Some(&block))
        .map(|(i, _)| i as FluentId)
        .collect()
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

/// The arm's grounding of a plan.
pub(super) struct Blocks<'a> {
    task: &'a Task,
    g: &'a Grounded,
    scene: &'a Scene,
    budget: Budget,
    /// Budgets × 2^level.
    level: u32,
    /// Per body, the ground actions that pick it up and those that place a block on it, in
    /// action order.
    picks: BTreeMap<ObjId, Vec<usize>>,
    places: BTreeMap<ObjId, Vec<usize>>,
    grounder: Grounder,
    saved: Option<Grounder>,
    motions: Vec<StepMotion>,
    poses: Vec<Snapshot>,
    stats: motion::Stats,
}

impl<'a> Blocks<'a> {
    pub(super) fn new(task: &'a Task, g: &'a Grounded, scene: &'a Scene, budget: Budget) -> Self {
        let grounder = Grounder::new(
            motion::World::new(base_of(scene), &scene.bodies),
            home_of(scene),
            budget,
        );
        let (mut picks, mut places) = (BTreeMap::new(), BTreeMap::new());
        for a in 0..g.actions.len() {
            match primitive(task, g, a) {
                Some(Primitive::Pick { block }) => picks.entry(block).or_insert_with(Vec::new),
                Some(Primitive::Place { onto, .. }) => places.entry(onto).or_insert_with(Vec::new),
                None => continue,
            }
            .push(a);
        }
        Blocks {
            task,
            g,
            scene,
            budget,
            level: 0,
            picks,
            places,
            grounder,
            saved: None,
            motions: Vec::new(),
            poses: Vec::new(),
            stats: motion::Stats::default(),
        }
    }
}

impl Blocks<'_> {
    /// The ground actions that lift `block` (`pick-up block ?t`, `unstack block ?c`).
    fn movers(&self, block: ObjId) -> &[usize] {
        self.picks.get(&block).map_or(&[], Vec::as_slice)
    }

    fn movable(&self, o: ObjId) -> bool {
        self.scene
            .bodies
            .get(&o)
            .is_some_and(|b| b.kind == BodyKind::Block)
    }

    /// The sound form of a failure fixed by the poses of `fixed` (blocks; tables and
    /// obstacles never move), if none of them has moved in `prefix`: "never this action
    /// while these blocks have not moved since the start".
    fn unmoved(&self, n: &Namer, fixed: &[ObjId], prefix: &[usize], why: &str) -> Option<Form> {
        let mut blocks: Vec<ObjId> = fixed.iter().copied().filter(|&o| self.movable(o)).collect();
        blocks.sort();
        blocks.dedup();
        let movers: Vec<usize> = blocks
            .iter()
            .flat_map(|&b| self.movers(b).iter().copied())
            .collect();
        if prefix.iter().any(|a| movers.contains(a)) {
            return None;
        }
        let history = if blocks.is_empty() {
            Vec::new()
        } else {
            let verb = if blocks.len() == 1 { "has" } else { "have" };
            vec![format!(
                "{} {verb} not moved since the start",
                n.list(&blocks)
            )]
        };
        Some(Form {
            state: Vec::new(),
            since: if blocks.is_empty() {
                Vec::new()
            } else {
                vec![Since::none_of(movers)]
            },
            history,
            sound: true,
            trust: why.to_string(),
        })
    }
}

impl Blocks<'_> {
    /// How far the nearest point of `body`'s box, stretched `up` metres above its top, is
    /// from the shoulder.
    fn distance(&self, body: ObjId, up: f64) -> Option<f64> {
        let b = self.scene.bodies.get(&body)?;
        let (sx, sy, sz) = (b.size[0] / 2.0, b.size[1] / 2.0, b.size[2] / 2.0 + up / 2.0);
        let centre = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(b.pose.x, b.pose.y, b.pose.z + up / 2.0),
            nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), b.pose.yaw),
        );
        let s = centre.inverse_transform_point(&motion::panda::shoulder(&base_of(self.scene)));
        let d = nalgebra::Vector3::new(
            (s.x.abs() - sx).max(0.0),
            (s.y.abs() - sy).max(0.0),
            (s.z.abs() - sz).max(0.0),
        );
        Some(d.norm())
    }
}

impl Grounding for Blocks<'_> {
    fn prior(&self, n: &Namer) -> Vec<(usize, Form, Cause)> {
        let reach = motion::panda::reach_bound();
        let tallest = self
            .scene
            .bodies
            .values()
            .filter(|b| b.kind == BodyKind::Block)
            .map(|b| b.size[2])
            .fold(0.0, f64::max);
        let mut out = Vec::new();
        for (&o, b) in &self.scene.bodies {
            // A pick needs the block's own box; a placement on it, the space above it.
            let far = |up: f64| self.distance(o, up).filter(|&d| d > reach);
            let pick = if b.kind == BodyKind::Block {
                far(0.0)
            } else {
                None
            };
            let place = if b.kind == BodyKind::Obstacle {
                None
            } else {
                far(tallest)
            };
            let picks = self.movers(o).iter().map(|&a| (a, pick));
            let places = self
                .places
                .get(&o)
                .into_iter()
                .flatten()
                .map(|&a| (a, place));
            let mut uses: Vec<(usize, Option<f64>)> = picks.chain(places).collect();
            uses.sort_by_key(|&(a, _)| a);
            for (a, d) in uses {
                let Some(d) = d else { continue };
                let cause = Cause::Arm(Failure::OutOfReach {
                    body: o,
                    mm: (d * 1000.0).floor() as u32,
                });
                // A block out of reach stays so while it has not moved; a table always.
                let form = if b.kind == BodyKind::Block {
                    let why = "beyond the arm's reach bound, for any joint values, while it stands where it started";
                    self.unmoved(n, &[o], &[], why)
                        .unwrap_or_else(|| Form::heuristic(Vec::new(), why))
                } else {
                    Form::sound("beyond the arm's reach bound, for any joint values")
                };
                out.push((a, form, cause));
            }
        }
        out
    }
    fn begin(&mut self) {
        let k = 1usize << self.level;
        let budget = Budget {
            rrt_iterations: self.budget.rrt_iterations * k,
            ik_restarts: self.budget.ik_restarts * k,
            placement_samples: self.budget.placement_samples * k,
            ..self.budget
        };
        self.grounder = Grounder::new(
            motion::World::new(base_of(self.scene), &self.scene.bodies),
            home_of(self.scene),
            budget,
        );
        self.motions.clear();
        self.poses = vec![snapshot(&self.grounder.world)];
    }
    fn save(&mut self) {
        self.saved = Some(self.grounder.clone());
    }
    fn restore(&mut self) {
        if let Some(s) = self.saved.take() {
            let stats = self.grounder.stats;
            self.grounder = s;
            self.grounder.stats = stats;
        }
    }
    fn step(&mut self, i: usize, action: usize, rng: &mut Rng) -> Result<(), Cause> {
        let Some(prim) = primitive(self.task, self.g, action) else {
            return Err(Cause::Arm(Failure::Inconsistent(format!(
                "{} has no motion",
                self.g.actions[action].name
            ))));
        };
        let m = self.grounder.step(i, prim, rng).map_err(Cause::Arm)?;
        self.motions.push(m);
        self.poses.push(snapshot(&self.grounder.world));
        Ok(())
    }
    fn sampled(&self, c: &Cause) -> bool {
        matches!(
            c,
            Cause::Arm(
                Failure::NoPath { .. } | Failure::Unreachable { .. } | Failure::NoPlacement { .. }
            )
        )
    }
    fn random(&self) -> bool {
        true
    }
    fn set_level(&mut self, level: u32) {
        self.level = level;
    }
    fn blame(&self, n: &Namer, c: &Cause, s: &[bool], prefix: &[usize]) -> Form {
        let (task, g) = (self.task, self.g);
        let of = |os: &[ObjId]| -> Vec<FluentId> {
            os.iter()
                .filter(|&&o| self.movable(o))
                .flat_map(|&o| place_facts(task, g, s, o))
                .collect()
        };
        let Cause::Arm(f) = c else {
            return Form::heuristic(self.whole(s), "not an arm failure");
        };
        match f {
            Failure::TooWide { .. } => Form::sound("sizes never change"),
            Failure::GraspBlocked { block, by } => {
                let mut fixed = by.clone();
                fixed.push(*block);
                self.unmoved(
                    n,
                    &fixed,
                    prefix,
                    "every grasp is blocked by bodies that stand where they started: the same poses block it again",
                )
                .unwrap_or_else(|| {
                    let v = of(by);
                    let facts = if v.is_empty() {
                        place_facts(task, g, s, *block)
                    } else {
                        v
                    };
                    Form::heuristic(
                        facts,
                        "a blocker or the block stands where the plan put it: another placement may free the grasp",
                    )
                })
            }
            Failure::PlaceBlocked { onto, by } => {
                let mut fixed = by.clone();
                fixed.push(*onto);
                self.unmoved(
                    n,
                    &fixed,
                    prefix,
                    "every placement on the block below meets bodies that stand where they started",
                )
                .unwrap_or_else(|| {
                    let mut v = of(by);
                    v.extend(place_facts(task, g, s, *onto));
                    Form::heuristic(
                        v,
                        "a blocker or the block below stands where the plan put it",
                    )
                })
            }
            Failure::NoPlacement { by, .. } => Form::heuristic(
                of(by),
                "the free spots were sampled: more samples may find one",
            ),
            Failure::Unreachable { .. } => Form::heuristic(
                self.whole(s),
                "inverse kinematics was sampled: more restarts may reach it",
            ),
            Failure::NoPath { .. } => Form::heuristic(
                self.whole(s),
                "RRT-Connect's budget ran out: a larger one may find a path",
            ),
            Failure::Inconsistent(_) => {
                Form::heuristic(self.whole(s), "the plan and the world disagree")
            }
            Failure::OutOfReach { .. } => {
                Form::sound("beyond the arm's reach bound, for any joint values")
            }
        }
    }
    fn whole(&self, s: &[bool]) -> Vec<FluentId> {
        let preds: Vec<_> = ["on-table", "on"]
            .iter()
            .filter_map(|p| self.task.domain.find_pred(p))
            .collect();
        (0..self.g.fluents.len())
            .filter(|&f| s[f] && preds.contains(&self.g.fluents[f].pred))
            .map(|f| f as FluentId)
            .collect()
    }
    fn describe(&self, n: &Namer, c: &Cause) -> String {
        match c {
            Cause::Arm(f) => describe(n, f),
            Cause::Base(_) => String::new(),
        }
    }
    fn scenery(&self) -> Scenery {
        Scenery::Arm(self.poses.last().cloned().unwrap_or_default())
    }
    fn stats(&self) -> motion::Stats {
        let mut s = self.stats;
        s.queries += self.grounder.stats.queries;
        s.collision_checks += self.grounder.stats.collision_checks;
        s.ik_calls += self.grounder.stats.ik_calls;
        s
    }
    fn end_attempt(&mut self) {
        let s = self.stats();
        self.stats = s;
        self.grounder.stats = motion::Stats::default();
    }
    fn finish(&mut self, last: &[bool]) -> Result<Motions, Bug> {
        let finals = final_supports(self.task, self.g, last);
        let names: Vec<String> = self.task.objects().map(|(_, o)| o.name.clone()).collect();
        crate::motion_check::check(self.scene, &self.motions, &finals, &names).map_err(|e| {
            Bug::BadMotion {
                step: e.step,
                why: e.why,
            }
        })?;
        Ok(Motions::Arm {
            motions: std::mem::take(&mut self.motions),
            poses: std::mem::take(&mut self.poses),
        })
    }
}
