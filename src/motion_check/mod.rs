//! The independent motion check: replays returned arm motions with its own kinematics (the
//! URDF joint origins of franka_description, not the planner's Denavit–Hartenberg table), its
//! own exact shapes (parry3d's capsules and cuboids, in double precision) and a finer
//! resolution (2 mrad) than the planner's (10 mrad), as the plan validator re-checks plans.
//!
//! It checks joint limits; collisions of the arm, the hand, the fingers and the held block
//! with the scene and with the arm itself; that each grasp reaches its block (tool pointing
//! down, between the fingers, the fingers square to the faces and closed on them); that each
//! placement sets the block on its support; that segments join; and that the final block
//! poses match the symbolic final state. It shares no code with `motion`: imports `ir` only.

pub mod route;

use crate::ir::ObjId;
use crate::ir::scene::{BodyKind, Scene};
use crate::ir::trajectory::{Grip, Phase, StepMotion};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cuboid, Shape};
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// The interpolation step: the largest joint change between two tested configurations.
pub const RESOLUTION: f64 = 0.002;
const LOWER: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
const UPPER: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
const READY: [f64; 7] = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];
/// franka_description's panda_arm joints: origin xyz and rpy in the parent link's frame.
const JOINTS: [([f64; 3], [f64; 3]); 7] = [
    ([0.0, 0.0, 0.333], [0.0, 0.0, 0.0]),
    ([0.0, 0.0, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
    ([0.0, -0.316, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ([0.0825, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ([-0.0825, 0.384, 0.0], [-FRAC_PI_2, 0.0, 0.0]),
    ([0.0, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
    ([0.088, 0.0, 0.0], [FRAC_PI_2, 0.0, 0.0]),
];
const LINK8: f64 = 0.107;
const HAND_TCP: f64 = 0.1034;
const MAX_OPENING: f64 = 0.08;
/// Penetration allowed between a held or placed block and what it rests on.
const CONTACT: f64 = 1e-3;
/// Penetration allowed between the robot and the scene: none beyond rounding.
const TOUCH: f64 = 1e-5;

/// A motion the check rejects.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("step {step}: {why}")]
pub struct Rejected {
    pub step: usize,
    pub why: String,
}

fn urdf_joint(xyz: [f64; 3], rpy: [f64; 3], q: f64) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), r)
        * Isometry3::rotation(Vector3::z() * q)
}

struct Pose {
    /// The base, links 1..=7 and link 8 (the flange).
    frames: [Isometry3<f64>; 9],
    hand: Isometry3<f64>,
    tcp: Isometry3<f64>,
}

fn kinematics(base: &Isometry3<f64>, q: &[f64; 7]) -> Pose {
    let mut frames = [*base; 9];
    let mut t = *base;
    for (i, (xyz, rpy)) in JOINTS.iter().enumerate() {
        t *= urdf_joint(*xyz, *rpy, q[i]);
        frames[i + 1] = t;
    }
    frames[8] = t * Isometry3::translation(0.0, 0.0, LINK8);
    let hand = frames[8] * Isometry3::rotation(Vector3::z() * -FRAC_PI_4);
    let tcp = hand * Isometry3::translation(0.0, 0.0, HAND_TCP);
    Pose { frames, hand, tcp }
}

/// A shape placed in the world, with its group along the chain (0 base .. 6 flange, 7 hand,
/// 8 held block).
struct Part {
    group: usize,
    pos: Isometry3<f64>,
    shape: Box<dyn Shape>,
}

fn origin(i: &Isometry3<f64>) -> Point3<f64> {
    Point3::from(i.translation.vector)
}

fn capsule(group: usize, a: Point3<f64>, b: Point3<f64>, r: f64) -> Part {
    Part {
        group,
        pos: Isometry3::identity(),
        shape: Box::new(Capsule::new(a, b, r)),
    }
}

fn cuboid(group: usize, pos: Isometry3<f64>, half: [f64; 3]) -> Part {
    Part {
        group,
        pos,
        shape: Box::new(Cuboid::new(Vector3::new(half[0], half[1], half[2]))),
    }
}

fn robot_parts(p: &Pose, opening: f64) -> Vec<Part> {
    let f = &p.frames;
    let base = |z: f64| f[0] * Point3::new(0.0, 0.0, z);
    let mut v = vec![
        capsule(0, base(0.05), base(0.2), 0.09),
        capsule(1, base(0.2), origin(&f[1]), 0.07),
        capsule(2, origin(&f[1]), origin(&f[3]), 0.065),
        capsule(3, origin(&f[3]), origin(&f[4]), 0.065),
        capsule(4, origin(&f[4]), origin(&f[5]), 0.065),
        capsule(5, origin(&f[5]), origin(&f[7]), 0.06),
        capsule(6, origin(&f[7]), origin(&f[8]), 0.055),
        cuboid(
            7,
            p.hand * Isometry3::translation(0.0, 0.0, 0.032),
            [0.031, 0.102, 0.030],
        ),
    ];
    let y = opening / 2.0 + 0.006;
    for s in [1.0, -1.0] {
        v.push(cuboid(
            7,
            p.hand * Isometry3::translation(0.0, s * y, HAND_TCP - 0.019),
            [0.01, 0.006, 0.027],
        ));
    }
    v
}

fn checked_pair(a: usize, b: usize) -> bool {
    a.abs_diff(b) >= 3 && !(a.min(b) >= 5 && a.max(b) >= 7)
}

/// Penetration depth between two shapes (0 when apart or touching).
fn depth(p1: &Isometry3<f64>, s1: &dyn Shape, p2: &Isometry3<f64>, s2: &dyn Shape) -> f64 {
    match query::contact(p1, s1, p2, s2, 0.0) {
        Ok(Some(c)) => (-c.dist).max(0.0),
        Ok(None) => 0.0,
        // An unsupported pair would be a bug here: every pair is a capsule or a cuboid.
        Err(_) => f64::INFINITY,
    }
}

struct Block {
    pos: Isometry3<f64>,
    half: Vector3<f64>,
    kind: BodyKind,
}

impl Block {
    fn top(&self) -> f64 {
        self.pos.translation.z + self.half.z
    }
    fn bottom(&self) -> f64 {
        self.pos.translation.z - self.half.z
    }
    fn covers(&self, x: f64, y: f64) -> bool {
        let p = self
            .pos
            .inverse_transform_point(&Point3::new(x, y, self.pos.translation.z));
        p.x.abs() <= self.half.x + 1e-6 && p.y.abs() <= self.half.y + 1e-6
    }
}

struct Replay {
    base: Isometry3<f64>,
    bodies: BTreeMap<ObjId, Block>,
    held: Option<(ObjId, Isometry3<f64>)>,
    /// Object names by id, for messages.
    names: Vec<String>,
    tested: u64,
}

impl Replay {
    fn name(&self, o: ObjId) -> String {
        match self.names.get(o.0 as usize) {
            Some(n) => format!("`{n}`"),
            None => format!("object #{}", o.0),
        }
    }

    fn config(&mut self, q: &[f64; 7], opening: f64) -> Result<(), String> {
        self.tested += 1;
        for i in 0..7 {
            if q[i] < LOWER[i] - 1e-9 || q[i] > UPPER[i] + 1e-9 {
                return Err(format!(
                    "joint {} at {:.4} rad is outside its limits",
                    i + 1,
                    q[i]
                ));
            }
        }
        let pose = kinematics(&self.base, q);
        let mut parts = robot_parts(&pose, opening);
        if let Some((b, in_tcp)) = &self.held {
            let blk = &self.bodies[b];
            let h = blk.half;
            parts.push(cuboid(8, pose.tcp * in_tcp, [h.x, h.y, h.z]));
        }
        let floor = Cuboid::new(Vector3::new(50.0, 50.0, 0.5));
        let floor_at = Isometry3::translation(0.0, 0.0, -0.5);
        for part in &parts {
            let tol = if part.group == 8 { CONTACT } else { TOUCH };
            if part.group >= 2 && depth(&part.pos, &*part.shape, &floor_at, &floor) > tol {
                return Err(format!("body group {} goes through the floor", part.group));
            }
            for (&o, b) in &self.bodies {
                if self.held.as_ref().is_some_and(|(h, _)| *h == o) {
                    continue;
                }
                let c = Cuboid::new(b.half);
                if depth(&part.pos, &*part.shape, &b.pos, &c) > tol {
                    let what = if part.group == 8 {
                        "the held block"
                    } else {
                        "the arm"
                    };
                    return Err(format!(
                        "{what} (group {}) hits {}",
                        part.group,
                        self.name(o)
                    ));
                }
            }
        }
        for (i, a) in parts.iter().enumerate() {
            for b in &parts[i + 1..] {
                if checked_pair(a.group, b.group)
                    && depth(&a.pos, &*a.shape, &b.pos, &*b.shape) > TOUCH
                {
                    return Err(format!(
                        "the arm hits itself (groups {} and {})",
                        a.group, b.group
                    ));
                }
            }
        }
        Ok(())
    }

    fn segment(&mut self, from: &[f64; 7], to: &[f64; 7], opening: f64) -> Result<(), String> {
        let span = (0..7).map(|i| (to[i] - from[i]).abs()).fold(0.0, f64::max);
        let n = (span / RESOLUTION).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let q: [f64; 7] = std::array::from_fn(|i| from[i] + (to[i] - from[i]) * t);
            self.config(&q, opening)?;
        }
        Ok(())
    }

    fn support(&self, o: ObjId) -> Option<ObjId> {
        let b = &self.bodies[&o];
        let (x, y) = (b.pos.translation.x, b.pos.translation.y);
        self.bodies
            .iter()
            .find(|(s, t)| {
                **s != o
                    && t.kind != BodyKind::Obstacle
                    && (t.top() - b.bottom()).abs() <= 2e-3
                    && t.covers(x, y)
            })
            .map(|(s, _)| *s)
    }
}

/// The tool centre point's pose at `q`, by the URDF chain (for comparing kinematics).
pub fn tool_pose(base: &Isometry3<f64>, q: &[f64; 7]) -> Isometry3<f64> {
    kinematics(base, q).tcp
}

/// What one configuration hits in the scene's initial state, the hand open and empty
/// (`None`: free).
pub fn config_hits(scene: &Scene, q: &[f64; 7]) -> Option<String> {
    let mut r = replay(scene);
    r.config(q, MAX_OPENING).err()
}

fn base_of(scene: &Scene) -> Isometry3<f64> {
    scene.robot.as_ref().map_or(Isometry3::identity(), |r| {
        Isometry3::from_parts(
            Translation3::new(r.base.x, r.base.y, r.base.z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, r.base.yaw),
        )
    })
}

fn replay(scene: &Scene) -> Replay {
    let bodies = scene
        .bodies
        .iter()
        .map(|(&o, b)| {
            (
                o,
                Block {
                    pos: Isometry3::from_parts(
                        Translation3::new(b.pose.x, b.pose.y, b.pose.z),
                        UnitQuaternion::from_euler_angles(0.0, 0.0, b.pose.yaw),
                    ),
                    half: Vector3::new(b.size[0], b.size[1], b.size[2]) / 2.0,
                    kind: b.kind,
                },
            )
        })
        .collect();
    Replay {
        base: base_of(scene),
        bodies,
        held: None,
        names: Vec::new(),
        tested: 0,
    }
}

fn yaw_of(i: &Isometry3<f64>) -> f64 {
    i.rotation.euler_angles().2
}

/// Replays the motions from the scene's initial state; `finals` lists where each block must
/// stand at the end (`None`: in the hand); `names` are the objects' names by id, for messages.
pub fn check(
    scene: &Scene,
    motions: &[StepMotion],
    finals: &[(ObjId, Option<ObjId>)],
    names: &[String],
) -> Result<u64, Rejected> {
    let base = base_of(scene);
    let home = scene
        .robot
        .as_ref()
        .and_then(|r| r.home.as_ref())
        .filter(|h| h.len() == 7)
        .map_or(READY, |h| std::array::from_fn(|i| h[i]));
    let mut r = replay(scene);
    r.names = names.to_vec();
    let mut q = home;
    for m in motions {
        let err = |why: String| Rejected { step: m.step, why };
        let block = m.block;
        if !r.bodies.contains_key(&block) {
            return Err(err("the block has no geometry".into()));
        }
        for seg in &m.segments {
            let Some(first) = seg.waypoints.first() else {
                return Err(err(format!("an empty {} segment", seg.phase.name())));
            };
            let gap = (0..7).map(|i| (first[i] - q[i]).abs()).fold(0.0, f64::max);
            if gap > 1e-6 {
                return Err(err(format!(
                    "the {} segment starts {gap:.2e} rad away from where the arm is",
                    seg.phase.name()
                )));
            }
            if seg.opening < 0.0 || seg.opening > MAX_OPENING {
                return Err(err(format!(
                    "the fingers open {:.3} m, beyond the hand's range",
                    seg.opening
                )));
            }
            if seg.holding != r.held.as_ref().map(|h| h.0) {
                return Err(err(format!(
                    "the {} segment's held block is not the one in the hand",
                    seg.phase.name()
                )));
            }
            for w in seg.waypoints.windows(2) {
                r.segment(&w[0], &w[1], seg.opening)
                    .map_err(|e| err(format!("{} segment: {e}", seg.phase.name())))?;
            }
            if seg.waypoints.len() == 1 {
                r.config(first, seg.opening)
                    .map_err(|e| err(format!("{} segment: {e}", seg.phase.name())))?;
            }
            q = *seg.waypoints.last().unwrap_or(&q);
            if seg.phase != Phase::Approach {
                continue;
            }
            let pose = kinematics(&base, &q);
            let tcp = pose.tcp;
            let down = tcp * Vector3::z();
            if down.z > -(1.0f64.to_radians().cos()) {
                return Err(err(
                    "the tool does not point down at the grasp or placement".into(),
                ));
            }
            match m.grip {
                Grip::Pick => {
                    let b = &r.bodies[&block];
                    let c = b.pos.translation.vector;
                    let t = tcp.translation.vector;
                    if (t.x - c.x).hypot(t.y - c.y) > 2e-3 || t.z < b.bottom() || t.z > b.top() {
                        return Err(err(format!(
                            "the grasp misses the block: the tool is {:.1} mm from its axis at height {:.3} m",
                            1000.0 * (t.x - c.x).hypot(t.y - c.y),
                            t.z
                        )));
                    }
                    // The fingers close along the tool's y axis: square to a face.
                    let rel = yaw_of(&tcp) - yaw_of(&b.pos);
                    let k = (rel / FRAC_PI_2).round();
                    if (rel - k * FRAC_PI_2).abs() > 1f64.to_radians() {
                        return Err(err("the fingers are not square to the block's faces".into()));
                    }
                    let across = 2.0
                        * if (k as i64).rem_euclid(2) == 0 {
                            b.half.y
                        } else {
                            b.half.x
                        };
                    if seg.opening < across + 2e-3 {
                        return Err(err("the fingers approach narrower than the block".into()));
                    }
                    r.held = Some((block, tcp.inverse() * b.pos));
                }
                Grip::Place => {
                    let Some((h, in_tcp)) = r.held.take() else {
                        return Err(err("nothing in the hand to set down".into()));
                    };
                    let mut at = tcp * in_tcp;
                    let Some(onto) = m.onto else {
                        return Err(err("a placement without a support".into()));
                    };
                    let s = &r.bodies[&onto];
                    let (x, y) = (at.translation.x, at.translation.y);
                    let half = r.bodies[&h].half;
                    if (at.translation.z - half.z - s.top()).abs() > 2e-3 || !s.covers(x, y) {
                        return Err(err(format!("the block is not set on {}", r.name(onto))));
                    }
                    at.translation.z = s.top() + half.z;
                    if let Some(b) = r.bodies.get_mut(&h) {
                        b.pos = at;
                    }
                }
            }
        }
        // After a pick's retreat, the fingers hold the block they closed on.
        if m.grip == Grip::Pick {
            let b = &r.bodies[&block];
            let held_opening = m.segments.last().map_or(0.0, |s| s.opening);
            let across_a = 2.0 * b.half.x;
            let across_b = 2.0 * b.half.y;
            if (held_opening - across_a).abs() > 1e-3 && (held_opening - across_b).abs() > 1e-3 {
                return Err(err("the fingers do not close on the block".into()));
            }
        }
    }
    for &(b, want) in finals {
        let got = if r.held.as_ref().is_some_and(|h| h.0 == b) {
            None
        } else if r.bodies.contains_key(&b) {
            r.support(b)
        } else {
            continue;
        };
        if got != want {
            return Err(Rejected {
                step: motions.len(),
                why: format!(
                    "at the end {} stands on {}, the plan's final state says {}",
                    r.name(b),
                    got.map_or("nothing (in the hand)".into(), |o| r.name(o)),
                    want.map_or("nothing (in the hand)".into(), |o| r.name(o))
                ),
            });
        }
    }
    Ok(r.tested)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ready_pose_points_the_tool_down() {
        let p = kinematics(&Isometry3::identity(), &READY);
        assert!((p.tcp * Vector3::z()).z < -0.99);
    }
}
