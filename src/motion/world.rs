//! The geometric state the planner tracks, and whether a configuration collides in it.

use super::geometry::{Obb, Sphere, point_segment, segment_segment};
use super::panda::{self, Config, Frames, HAND, HELD};
use crate::ir::ObjId;
use crate::ir::scene::{Body, BodyKind, Pose};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;

/// How deep two boxes may meet before it counts as a collision: resting contact.
pub const CONTACT: f64 = 1e-3;

/// A body of the scene as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Thing {
    pub kind: BodyKind,
    pub obb: Obb,
}

pub fn iso(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
    )
}

pub fn obb_of(b: &Body) -> Obb {
    Obb::new(
        iso(&b.pose),
        Vector3::new(b.size[0] / 2.0, b.size[1] / 2.0, b.size[2] / 2.0),
    )
}

/// What is held: the block, and its pose in the tool's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    pub block: ObjId,
    pub in_tcp: Isometry3<f64>,
    pub half: Vector3<f64>,
    /// The finger opening while holding it.
    pub opening: f64,
}

/// The world: every body where it stands now, the robot's base, and what the hand holds.
#[derive(Debug, Clone)]
pub struct World {
    pub base: Isometry3<f64>,
    pub things: BTreeMap<ObjId, Thing>,
    pub held: Option<Held>,
    /// Collision checks made (configurations tested), for the statistics.
    pub checks: std::cell::Cell<u64>,
}

/// The floor under everything but the base's own column.
fn floor() -> Obb {
    Obb::new(
        Isometry3::translation(0.0, 0.0, -0.5),
        Vector3::new(50.0, 50.0, 0.5),
    )
}

impl World {
    pub fn new(base: Isometry3<f64>, bodies: &BTreeMap<ObjId, Body>) -> Self {
        World {
            base,
            things: bodies
                .iter()
                .map(|(&o, b)| {
                    (
                        o,
                        Thing {
                            kind: b.kind,
                            obb: obb_of(b),
                        },
                    )
                })
                .collect(),
            held: None,
            checks: std::cell::Cell::new(0),
        }
    }

    /// The held block's box at a configuration's frames.
    pub fn held_box(&self, f: &Frames) -> Option<(ObjId, Obb)> {
        self.held
            .as_ref()
            .map(|h| (h.block, Obb::new(f.tcp * h.in_tcp, h.half)))
    }

    /// The first body a configuration hits (`None`: free), ignoring the bodies in `skip` for
    /// the held block (its support while it is lifted or set down), and the arm hitting itself
    /// (reported as the robot's own id, `None` inside `Some`).
    pub fn collides(
        &self,
        q: &Config,
        skip: &[ObjId],
        scratch: &mut Vec<(usize, Sphere)>,
    ) -> Option<Hit> {
        self.checks.set(self.checks.get() + 1);
        if !panda::within_limits(q) {
            return Some(Hit::Limits);
        }
        let f = panda::fk(&self.base, q);
        f.spheres(scratch);
        let opening = self.held.as_ref().map_or(panda::MAX_OPENING, |h| h.opening);
        let hand = f.hand_boxes(opening, panda::BOX_MARGIN);
        let held = self.held_box(&f);
        let fl = floor();
        // Each capsule's axis and cover radius, and where its spheres are in `scratch`
        // (pushed capsule by capsule, in order).
        let mut caps = [(
            0usize,
            nalgebra::Point3::origin(),
            nalgebra::Point3::origin(),
            0.0,
            0usize,
            0usize,
        ); panda::CAPSULES.len()];
        let mut at = 0;
        for (i, &(g, a, b, r)) in panda::CAPSULES.iter().enumerate() {
            let end = at + scratch[at..].iter().take_while(|(h, _)| *h == g).count();
            caps[i] = (g, f.point(a), f.point(b), r + panda::MARGIN, at, end);
            at = end;
        }
        // The arm and the hand against the world.
        for (&o, t) in &self.things {
            if held.as_ref().is_some_and(|(h, _)| *h == o) {
                continue;
            }
            let (c, r) = (t.obb.centre(), t.obb.radius());
            for &(_, p, q, rc, lo, hi) in &caps {
                if point_segment(&c, &p, &q) >= r + rc {
                    continue;
                }
                for (_, s) in &scratch[lo..hi] {
                    if t.obb.sphere_depth(&s.centre, s.radius) > 0.0 {
                        return Some(Hit::Body(o));
                    }
                }
            }
            if hand.iter().any(|b| b.overlaps(&t.obb, 0.0)) {
                return Some(Hit::Body(o));
            }
            if let Some((_, hb)) = &held {
                let tol = if skip.contains(&o) { CONTACT } else { -0.003 };
                if hb.overlaps(&t.obb, tol) {
                    return Some(Hit::Held(o));
                }
            }
        }
        for &(g, p, q, rc, _, _) in &caps {
            if g >= 2 && p.z.min(q.z) < rc {
                return Some(Hit::Floor);
            }
        }
        if hand.iter().any(|b| b.overlaps(&fl, 0.0)) {
            return Some(Hit::Floor);
        }
        if let Some((_, hb)) = &held
            && hb.overlaps(&fl, CONTACT)
        {
            return Some(Hit::Floor);
        }
        // The arm against itself: capsule pairs by their axes' distance (the covers' radii,
        // so at least as strict as the spheres), and the hand and the held block against the
        // spheres of the links they may meet.
        for (i, a) in caps.iter().enumerate() {
            for b in &caps[i + 1..] {
                if !panda::adjacent(a.0, b.0) && segment_segment(&a.1, &a.2, &b.1, &b.2) < a.3 + b.3
                {
                    return Some(Hit::Itself);
                }
            }
            let near = |o: &Obb| point_segment(&o.centre(), &a.1, &a.2) < o.radius() + a.3;
            if !panda::adjacent(a.0, HAND) {
                for h in hand.iter().filter(|h| near(h)) {
                    if scratch[a.4..a.5]
                        .iter()
                        .any(|(_, s)| h.sphere_depth(&s.centre, s.radius) > 0.0)
                    {
                        return Some(Hit::Itself);
                    }
                }
            }
            if let Some((_, hb)) = &held
                && !panda::adjacent(a.0, HELD)
                && near(hb)
                && scratch[a.4..a.5]
                    .iter()
                    .any(|(_, s)| hb.sphere_depth(&s.centre, s.radius) > 0.0)
            {
                return Some(Hit::Itself);
            }
        }
        None
    }
}

/// What a configuration hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hit {
    Limits,
    Body(ObjId),
    /// The held block hits a body.
    Held(ObjId),
    Floor,
    Itself,
}
