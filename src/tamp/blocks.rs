//! The BlocksWorld-on-tables grounding: each step a pick or a placement of the Panda arm
//! (`motion`), its failures turned into lemma facts, the result re-checked by `motion_check`.

use super::{Bug, Cause, Grounding, Motions, Namer, Scenery, Snapshot};
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ground::{FluentId, Grounded};
use crate::ir::scene::{BodyKind, Scene};
use crate::ir::trajectory::StepMotion;
use crate::ir::{ObjId, Task};
use crate::motion::rng::Rng;
use crate::motion::{self, Budget, Failure, Grounder, Primitive};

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
        Blocks {
            task,
            g,
            scene,
            budget,
            grounder,
            saved: None,
            motions: Vec::new(),
            poses: Vec::new(),
            stats: motion::Stats::default(),
        }
    }
}

impl Grounding for Blocks<'_> {
    fn begin(&mut self) {
        self.grounder = Grounder::new(
            motion::World::new(base_of(self.scene), &self.scene.bodies),
            home_of(self.scene),
            self.budget,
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
    fn facts(&self, c: &Cause, s: &[bool]) -> Option<Vec<FluentId>> {
        let (task, g) = (self.task, self.g);
        let movable = |o: &ObjId| {
            self.scene
                .bodies
                .get(o)
                .is_some_and(|b| b.kind == BodyKind::Block)
        };
        let of = |os: &[ObjId]| -> Vec<FluentId> {
            os.iter()
                .filter(|o| movable(o))
                .flat_map(|&o| place_facts(task, g, s, o))
                .collect()
        };
        let Cause::Arm(f) = c else { return None };
        Some(match f {
            Failure::GraspBlocked { block, by } => {
                let v = of(by);
                if v.is_empty() {
                    place_facts(task, g, s, *block)
                } else {
                    v
                }
            }
            Failure::TooWide { .. } => Vec::new(),
            Failure::NoPlacement { by, .. } => of(by),
            Failure::PlaceBlocked { onto, by } => {
                let mut v = of(by);
                v.extend(place_facts(task, g, s, *onto));
                v
            }
            _ => return None,
        })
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
