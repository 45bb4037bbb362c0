//! Grounding a task plan's grasps and placements in arm motions, in order, tracking where
//! every block stands.

use super::geometry::Obb;
use super::ik;
use super::panda::{self, Config};
use super::rng::Rng;
use super::rrt;
use super::world::{Held, Hit, World};
use crate::ir::ObjId;
use crate::ir::scene::BodyKind;
use crate::ir::trajectory::{Grip, Phase, Segment, StepMotion};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

/// Free space left between each finger and the block's face when the hand opens to grasp.
pub const CLEARANCE: f64 = 0.008;
/// How high above a grasp or a placement the pre-pose is.
pub const LIFT: f64 = 0.10;
/// The Cartesian step of an approach or a retreat.
const STRAIGHT_STEP: f64 = 0.005;
/// How close a placed block may stand to another (so that it stays graspable).
pub const SPACING: f64 = 0.035;

/// How far below a block's top a top grasp closes the fingers, for a block `height` tall.
pub fn grasp_depth(height: f64) -> f64 {
    (0.45 * height).min(0.018)
}

/// A motion request: what a plan step asks of the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    Pick { block: ObjId },
    Place { block: ObjId, onto: ObjId },
}

/// Why a step has no motion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// Every top grasp has the fingers or the hand in these bodies.
    GraspBlocked { block: ObjId, by: Vec<ObjId> },
    /// The block is wider than the hand opens, every way round.
    TooWide { block: ObjId },
    /// Grasps or placements are free, but the arm reaches none of them without collision.
    Unreachable { block: ObjId },
    /// No free spot on the table: these bodies stand in the way of every sample.
    NoPlacement { onto: ObjId, by: Vec<ObjId> },
    /// Setting the block on `onto` puts the fingers or the block into these bodies.
    PlaceBlocked { onto: ObjId, by: Vec<ObjId> },
    /// RRT-Connect found no path to the pre-pose within its budget.
    NoPath { iterations: usize },
    /// Every point of the body (or of the space above it where a block would stand) is
    /// farther from the shoulder than the arm can reach ([`super::panda::reach_bound`]);
    /// `mm`: the nearest point's distance in millimetres.
    OutOfReach { body: ObjId, mm: u32 },
    /// The step does not fit the geometry (a block not where the plan needs it, nothing in the
    /// hand): the plan and the world disagree.
    Inconsistent(String),
}

/// Budgets.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    pub rrt_iterations: usize,
    pub ik_restarts: usize,
    pub placement_samples: usize,
    pub shortcut_rounds: usize,
    pub deadline: Option<Instant>,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            rrt_iterations: 3000,
            ik_restarts: 8,
            placement_samples: 48,
            shortcut_rounds: 60,
            deadline: None,
        }
    }
}

/// Counters for the summary.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    pub queries: usize,
    pub collision_checks: u64,
    pub ik_calls: usize,
}

/// The arm and the world as the plan goes.
#[derive(Debug, Clone)]
pub struct Grounder {
    pub world: World,
    pub q: Config,
    pub stats: Stats,
    budget: Budget,
    scratch: Vec<(usize, super::geometry::Sphere)>,
}

fn top_of(o: &Obb) -> f64 {
    // Boxes turn about z only: the top is the centre plus the half height.
    o.pose.translation.z + o.half.z
}

fn yaw_of(o: &Obb) -> f64 {
    let (_, _, yaw) = o.pose.rotation.euler_angles();
    yaw
}

fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    }
    if a < -PI {
        a += 2.0 * PI;
    }
    a
}

impl Grounder {
    pub fn new(world: World, home: Config, budget: Budget) -> Self {
        Grounder {
            world,
            q: home,
            stats: Stats::default(),
            budget,
            scratch: Vec::new(),
        }
    }

    fn free(&mut self, q: &Config, skip: &[ObjId]) -> bool {
        self.world.collides(q, skip, &mut self.scratch).is_none()
    }

    /// The hit, for messages and tests.
    pub fn hit(&mut self, q: &Config) -> Option<Hit> {
        self.world.collides(q, &[], &mut self.scratch)
    }

    /// What a block stands on now (a table or a block), if anything.
    pub fn support_of(&self, block: ObjId) -> Option<ObjId> {
        self.support(block)
    }

    /// The bodies under a block's centre whose top meets its bottom.
    fn support(&self, block: ObjId) -> Option<ObjId> {
        let b = &self.world.things.get(&block)?.obb;
        let bottom = b.pose.translation.z - b.half.z;
        let c = b.centre();
        self.world
            .things
            .iter()
            .filter(|(o, t)| **o != block && t.kind != BodyKind::Obstacle)
            .find(|(_, t)| {
                let p = t.obb.pose.inverse_transform_point(&c);
                (top_of(&t.obb) - bottom).abs() < 2e-3
                    && p.x.abs() <= t.obb.half.x + 1e-6
                    && p.y.abs() <= t.obb.half.y + 1e-6
            })
            .map(|(o, _)| *o)
    }

    /// The bodies the hand's boxes hit with the tool at `tcp`, the fingers `opening` apart,
    /// `ignore` aside.
    fn hand_hits(&self, tcp: &Isometry3<f64>, opening: f64, ignore: &[ObjId]) -> Vec<ObjId> {
        let boxes = panda::hand_boxes_at(&panda::hand_of_tcp(tcp), opening, panda::BOX_MARGIN);
        self.world
            .things
            .iter()
            .filter(|(o, t)| !ignore.contains(o) && boxes.iter().any(|b| b.overlaps(&t.obb, 0.0)))
            .map(|(o, _)| *o)
            .collect()
    }

    fn check_deadline(&self) -> Result<(), Failure> {
        if self.budget.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(Failure::NoPath { iterations: 0 });
        }
        Ok(())
    }

    /// A straight line of tool poses from `from` to `to`, solved by IK from `seed` step by
    /// step; every configuration free (`skip` as for [`World::collides`]).
    fn straight(
        &mut self,
        seed: &Config,
        from: &Isometry3<f64>,
        to: &Isometry3<f64>,
        skip: &[ObjId],
    ) -> Option<Vec<Config>> {
        let d = (to.translation.vector - from.translation.vector).norm();
        let n = (d / STRAIGHT_STEP).ceil().max(1.0) as usize;
        let mut q = *seed;
        let mut out = vec![q];
        for k in 1..=n {
            let t = k as f64 / n as f64;
            let p = from.translation.vector.lerp(&to.translation.vector, t);
            let target = Isometry3::from_parts(Translation3::from(p), to.rotation);
            self.stats.ik_calls += 1;
            q = ik::descend(&self.world.base, &q, &target, 60)?;
            if !self.free(&q, skip) {
                return None;
            }
            out.push(q);
        }
        Some(out)
    }

    /// An IK solution for the tool pose, free, from the current configuration or restarts.
    fn reach(&mut self, target: &Isometry3<f64>, rng: &mut Rng) -> Option<Config> {
        self.stats.ik_calls += 1;
        let base = self.world.base;
        let q0 = self.q;
        let restarts = self.budget.ik_restarts;
        let world = &self.world;
        let scratch = &mut self.scratch;
        ik::solve(&base, &q0, target, restarts, rng, &mut |q| {
            world.collides(q, &[], scratch).is_none()
        })
    }

    /// RRT-Connect from the current configuration to `goal`, shortcut.
    fn transit(&mut self, goal: &Config, rng: &mut Rng) -> Result<Vec<Config>, Failure> {
        self.check_deadline()?;
        self.stats.queries += 1;
        let start = self.q;
        let iters = self.budget.rrt_iterations;
        let rounds = self.budget.shortcut_rounds;
        let world = &self.world;
        let scratch = &mut self.scratch;
        let mut free = |q: &Config| world.collides(q, &[], scratch).is_none();
        let mut path = rrt::connect(&start, goal, iters, rng, &mut free)
            .map_err(|_| Failure::NoPath { iterations: iters })?;
        rrt::shortcut(&mut path, rounds, rng, &mut free);
        Ok(path)
    }

    /// Grounds one step; on success the world and the arm move on.
    pub fn step(
        &mut self,
        index: usize,
        p: Primitive,
        rng: &mut Rng,
    ) -> Result<StepMotion, Failure> {
        let checks0 = self.world.checks.get();
        let r = match p {
            Primitive::Pick { block } => self.pick(index, block, rng),
            Primitive::Place { block, onto } => self.place(index, block, onto, rng),
        };
        self.stats.collision_checks += self.world.checks.get() - checks0;
        r
    }

    fn pick(&mut self, index: usize, block: ObjId, rng: &mut Rng) -> Result<StepMotion, Failure> {
        if self.world.held.is_some() {
            return Err(Failure::Inconsistent("the hand is not empty".into()));
        }
        let Some(t) = self.world.things.get(&block) else {
            return Err(Failure::Inconsistent("the block has no geometry".into()));
        };
        if t.kind != BodyKind::Block {
            return Err(Failure::Inconsistent("only blocks are grasped".into()));
        }
        let obb = t.obb;
        let support = self.support(block);
        let (c, top, yaw) = (obb.centre(), top_of(&obb), yaw_of(&obb));
        let depth = grasp_depth(2.0 * obb.half.z);
        let mut blocked: Vec<ObjId> = Vec::new();
        let mut grasps = Vec::new();
        for k in 0..4 {
            let theta = wrap(yaw + k as f64 * FRAC_PI_2);
            let across = 2.0 * if k % 2 == 0 { obb.half.y } else { obb.half.x };
            let opening = across + 2.0 * CLEARANCE;
            if opening > panda::MAX_OPENING {
                continue;
            }
            let tcp = panda::top_grasp(c.x, c.y, top - depth, theta);
            let hits = self.hand_hits(&tcp, opening, &[block]);
            if hits.is_empty() {
                grasps.push((tcp, across, opening));
            }
            for h in hits {
                if !blocked.contains(&h) {
                    blocked.push(h);
                }
            }
        }
        if grasps.is_empty() {
            blocked.sort();
            return Err(if blocked.is_empty() {
                Failure::TooWide { block }
            } else {
                Failure::GraspBlocked { block, by: blocked }
            });
        }
        for (tcp, across, opening) in grasps {
            let pre = Isometry3::translation(0.0, 0.0, LIFT) * tcp;
            let Some(q_pre) = self.reach(&pre, rng) else {
                continue;
            };
            let Some(down) = self.straight(&q_pre, &pre, &tcp, &[]) else {
                continue;
            };
            let q_grasp = *down.last().unwrap_or(&q_pre);
            // Hold it, and lift it back to the pre-pose.
            let held = Held {
                block,
                in_tcp: tcp.inverse() * obb.pose,
                half: obb.half,
                opening: across,
            };
            let before = self.world.held.replace(held);
            let skip: Vec<ObjId> = support.into_iter().collect();
            let up = self.straight(&q_grasp, &tcp, &pre, &skip);
            self.world.held = before;
            let Some(up) = up else { continue };
            let transit = self.transit(&q_pre, rng)?;
            self.world.held = Some(Held {
                block,
                in_tcp: tcp.inverse() * obb.pose,
                half: obb.half,
                opening: across,
            });
            self.q = *up.last().unwrap_or(&q_grasp);
            return Ok(StepMotion {
                step: index,
                grip: Grip::Pick,
                block,
                onto: support,
                segments: vec![
                    Segment {
                        phase: Phase::Transit,
                        opening,
                        holding: None,
                        waypoints: transit,
                    },
                    Segment {
                        phase: Phase::Approach,
                        opening,
                        holding: None,
                        waypoints: down,
                    },
                    Segment {
                        phase: Phase::Retreat,
                        opening: across,
                        holding: Some(block),
                        waypoints: up,
                    },
                ],
            });
        }
        Err(Failure::Unreachable { block })
    }

    fn place(
        &mut self,
        index: usize,
        block: ObjId,
        onto: ObjId,
        rng: &mut Rng,
    ) -> Result<StepMotion, Failure> {
        let Some(held) = self.world.held.clone().filter(|h| h.block == block) else {
            return Err(Failure::Inconsistent("the block is not in the hand".into()));
        };
        let Some(target) = self.world.things.get(&onto).cloned() else {
            return Err(Failure::Inconsistent("the support has no geometry".into()));
        };
        let open = held.opening + 2.0 * CLEARANCE;
        let h = held.half;
        // Candidate tool poses, each with the block's resulting pose.
        let mut candidates: Vec<Isometry3<f64>> = Vec::new();
        let mut blocked: Vec<ObjId> = Vec::new();
        let top = top_of(&target.obb);
        let tool_for = |block_pose: &Isometry3<f64>| block_pose * held.in_tcp.inverse();
        let block_at = |x: f64, y: f64, yaw: f64| {
            Isometry3::from_parts(
                Translation3::new(x, y, top + h.z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            )
        };
        let samples = match target.kind {
            BodyKind::Table => self.budget.placement_samples,
            _ => 4,
        };
        for k in 0..samples {
            let pose = if target.kind == BodyKind::Table {
                let m = h.x.hypot(h.y) + 0.01;
                let (hx, hy) = (target.obb.half.x - m, target.obb.half.y - m);
                if hx <= 0.0 || hy <= 0.0 {
                    break;
                }
                let local = nalgebra::Point3::new(rng.range(-hx, hx), rng.range(-hy, hy), 0.0);
                let w = target.obb.pose * local;
                block_at(w.x, w.y, rng.range(-PI, PI))
            } else {
                let c = target.obb.centre();
                block_at(c.x, c.y, wrap(yaw_of(&target.obb) + k as f64 * FRAC_PI_2))
            };
            let spaced = Obb::new(pose, h).inflated(if target.kind == BodyKind::Table {
                SPACING
            } else {
                0.0
            });
            let mut hits: Vec<ObjId> = self
                .world
                .things
                .iter()
                .filter(|(o, t)| **o != block && **o != onto && spaced.overlaps(&t.obb, 0.0))
                .map(|(o, _)| *o)
                .collect();
            let tcp = tool_for(&pose);
            for o in self.hand_hits(&tcp, open, &[block, onto]) {
                if !hits.contains(&o) {
                    hits.push(o);
                }
            }
            if hits.is_empty() {
                candidates.push(tcp);
            }
            for o in hits {
                if !blocked.contains(&o) {
                    blocked.push(o);
                }
            }
        }
        if candidates.is_empty() {
            blocked.sort();
            return Err(if target.kind == BodyKind::Table {
                Failure::NoPlacement { onto, by: blocked }
            } else {
                Failure::PlaceBlocked { onto, by: blocked }
            });
        }
        for tcp in candidates {
            let pre = Isometry3::translation(0.0, 0.0, LIFT) * tcp;
            let Some(q_pre) = self.reach(&pre, rng) else {
                continue;
            };
            let Some(down) = self.straight(&q_pre, &pre, &tcp, &[onto]) else {
                continue;
            };
            let q_place = *down.last().unwrap_or(&q_pre);
            // Let go, and retreat with the fingers open.
            let saved = self.world.clone_state();
            self.world.held = None;
            if let Some(t) = self.world.things.get_mut(&block) {
                t.obb.pose = tcp * held.in_tcp;
            }
            let up = self.straight(&q_place, &tcp, &pre, &[]);
            let up = match up {
                Some(up) => up,
                None => {
                    self.world.restore_state(saved);
                    continue;
                }
            };
            self.world.restore_state(saved);
            let transit = self.transit(&q_pre, rng)?;
            self.world.held = None;
            if let Some(t) = self.world.things.get_mut(&block) {
                t.obb.pose = tcp * held.in_tcp;
                // Resting exactly on the support.
                t.obb.pose.translation.z = top + h.z;
            }
            self.q = *up.last().unwrap_or(&q_place);
            return Ok(StepMotion {
                step: index,
                grip: Grip::Place,
                block,
                onto: Some(onto),
                segments: vec![
                    Segment {
                        phase: Phase::Transit,
                        opening: held.opening,
                        holding: Some(block),
                        waypoints: transit,
                    },
                    Segment {
                        phase: Phase::Approach,
                        opening: held.opening,
                        holding: Some(block),
                        waypoints: down,
                    },
                    Segment {
                        phase: Phase::Retreat,
                        opening: open,
                        holding: None,
                        waypoints: up,
                    },
                ],
            });
        }
        Err(Failure::Unreachable { block })
    }
}

impl World {
    fn clone_state(
        &self,
    ) -> (
        Option<Held>,
        std::collections::BTreeMap<ObjId, super::world::Thing>,
    ) {
        (self.held.clone(), self.things.clone())
    }
    fn restore_state(
        &mut self,
        s: (
            Option<Held>,
            std::collections::BTreeMap<ObjId, super::world::Thing>,
        ),
    ) {
        self.held = s.0;
        self.things = s.1;
    }
}
