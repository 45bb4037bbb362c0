//! The Franka Emika Panda: kinematics, joint limits and the planner's collision model.
//!
//! Kinematics: the modified Denavit–Hartenberg parameters (Craig's convention) and joint limits
//! that Franka publishes in its robot documentation ("Robot and interface specifications",
//! frankaemika.github.io/docs/control_parameters.html): link offsets a = 0.0825, 0.088 m,
//! d = 0.333, 0.316, 0.384, 0.107 (flange) m, the hand rotated −45° about the flange's axis and
//! its tool centre point 0.1034 m beyond the flange. The independent checker
//! (`motion_check`) computes the same chain from the URDF joint origins of
//! franka_description instead, so a slip in either shows as a disagreement.
//!
//! Collision model: capsules along the kinematic chain (radius 6.5 cm for the arm, 5.5–9 cm for
//! the flange and base), the hand as a box of 6.2 × 20.4 × 6 cm and each finger as a box of
//! 2 × 1.2 × 5.4 cm. These are castl's own coarse shells, not fitted to Franka's meshes. The
//! planner covers each capsule with spheres grown by [`MARGIN`] and the boxes grown by
//! [`BOX_MARGIN`], so that what it accepts the checker's exact capsules and boxes accept too.

use super::geometry::{Obb, Sphere};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

pub const DOF: usize = 7;
pub type Config = [f64; DOF];

pub const LOWER: Config = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
pub const UPPER: Config = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Franka's "ready" pose: the default home configuration.
pub const READY: Config = [
    0.0,
    -FRAC_PI_4,
    0.0,
    -3.0 * FRAC_PI_4,
    0.0,
    FRAC_PI_2,
    FRAC_PI_4,
];

/// (a_{i-1}, d_i, alpha_{i-1}) per joint, metres and radians.
const DH: [(f64, f64, f64); DOF] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -FRAC_PI_2),
    (0.0, 0.316, FRAC_PI_2),
    (0.0825, 0.0, FRAC_PI_2),
    (-0.0825, 0.384, -FRAC_PI_2),
    (0.0, 0.0, FRAC_PI_2),
    (0.088, 0.0, FRAC_PI_2),
];
const FLANGE: f64 = 0.107;
const HAND_YAW: f64 = -FRAC_PI_4;
/// The tool centre point, between the finger pads, from the hand's origin.
pub const TCP: f64 = 0.1034;
/// The widest the fingers open (the gap between the pads).
pub const MAX_OPENING: f64 = 0.08;
/// How far the sphere cover reaches beyond the capsules it covers.
pub const MARGIN: f64 = 0.01;
/// How far the planner grows the hand's and fingers' boxes.
pub const BOX_MARGIN: f64 = 0.004;

/// The arm's capsules: (segment start, segment end, radius), by body group; points are
/// named by frame: `Base(z)` on the base's axis, `Joint(i)` the origin of link i's frame
/// (1..=7), `Flange`.
#[derive(Debug, Clone, Copy)]
pub enum At {
    Base(f64),
    Joint(usize),
    Flange,
}
pub const CAPSULES: &[(usize, At, At, f64)] = &[
    (0, At::Base(0.05), At::Base(0.2), 0.09),
    (1, At::Base(0.2), At::Joint(1), 0.07),
    (2, At::Joint(1), At::Joint(3), 0.065),
    (3, At::Joint(3), At::Joint(4), 0.065),
    (4, At::Joint(4), At::Joint(5), 0.065),
    (5, At::Joint(5), At::Joint(7), 0.06),
    (6, At::Joint(7), At::Flange, 0.055),
];
/// The hand's group; the held block is group `HAND + 1`.
pub const HAND: usize = 7;
pub const HELD: usize = 8;
/// Group pairs never checked against each other: neighbours along the chain.
pub fn adjacent(a: usize, b: usize) -> bool {
    a.abs_diff(b) < 3 || (a.min(b) >= 5 && a.max(b) >= HAND)
}

/// The hand's box, in the hand's frame: (centre, half extents).
pub const HAND_BOX: ([f64; 3], [f64; 3]) = ([0.0, 0.0, 0.032], [0.031, 0.102, 0.030]);
/// A finger's half extents; its centre sits `FINGER_Z` along the hand's axis, and
/// `opening / 2 + half thickness` to either side.
pub const FINGER_HALF: [f64; 3] = [0.01, 0.006, 0.027];
pub const FINGER_Z: f64 = TCP - 0.019;

/// Every frame of a configuration, in the world.
#[derive(Debug, Clone)]
pub struct Frames {
    pub base: Isometry3<f64>,
    /// Link 1..=7 at 0..7.
    pub links: [Isometry3<f64>; DOF],
    pub flange: Isometry3<f64>,
    pub hand: Isometry3<f64>,
    /// The tool centre point: z along the approach, y along the fingers' travel.
    pub tcp: Isometry3<f64>,
}

fn rot_x(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
}
fn rot_z(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
}

/// The shoulder: where joints 1 and 2 meet, on the base's axis.
pub fn shoulder(base: &Isometry3<f64>) -> Point3<f64> {
    base * Point3::new(0.0, 0.0, DH[0].1)
}

/// An upper bound on how far the tool centre point can be from the [`shoulder`], for any
/// joint values: the chain from joint 2 on is three pieces whose two offsets are at right
/// angles to each other (joint 2 to 4: d3 along z3 and a3 along x3; joint 4 to 5: a4 along x4
/// and d5 along z5; joint 5 to the tool: a6 along x6 and the flange and tool along z7), so
/// by the triangle inequality it is the sum of their lengths (0.947 m; the real arm reaches
/// about 0.855 m to the flange). A point farther than this is out of reach: a proof, not a
/// sample.
pub fn reach_bound() -> f64 {
    let (d3, a3) = (DH[2].1, DH[3].0);
    let (a4, d5) = (DH[4].0, DH[4].1);
    let a6 = DH[6].0;
    d3.hypot(a3) + a4.hypot(d5) + a6.hypot(FLANGE + TCP)
}

/// Forward kinematics from the base's pose.
pub fn fk(base: &Isometry3<f64>, q: &Config) -> Frames {
    let mut t = *base;
    let mut links = [Isometry3::identity(); DOF];
    for (i, &(a, d, alpha)) in DH.iter().enumerate() {
        let step = Isometry3::from_parts(Translation3::identity(), rot_x(alpha))
            * Isometry3::from_parts(Translation3::new(a, 0.0, 0.0), UnitQuaternion::identity())
            * Isometry3::from_parts(Translation3::identity(), rot_z(q[i]))
            * Isometry3::from_parts(Translation3::new(0.0, 0.0, d), UnitQuaternion::identity());
        t *= step;
        links[i] = t;
    }
    let flange = t * Isometry3::translation(0.0, 0.0, FLANGE);
    let hand = flange * Isometry3::from_parts(Translation3::identity(), rot_z(HAND_YAW));
    let tcp = hand * Isometry3::translation(0.0, 0.0, TCP);
    Frames {
        base: *base,
        links,
        flange,
        hand,
        tcp,
    }
}

impl Frames {
    pub fn point(&self, at: At) -> Point3<f64> {
        match at {
            At::Base(z) => self.base * Point3::new(0.0, 0.0, z),
            At::Joint(i) => Point3::from(self.links[i - 1].translation.vector),
            At::Flange => Point3::from(self.flange.translation.vector),
        }
    }
    /// The joint axes (world z of each link frame) and origins, for the Jacobian.
    pub fn axes(&self) -> [(Vector3<f64>, Point3<f64>); DOF] {
        let mut out = [(Vector3::zeros(), Point3::origin()); DOF];
        for (i, l) in self.links.iter().enumerate() {
            out[i] = (l * Vector3::z(), Point3::from(l.translation.vector));
        }
        out
    }
    /// The planner's spheres, by group, covering the capsules grown by [`MARGIN`].
    pub fn spheres(&self, out: &mut Vec<(usize, Sphere)>) {
        out.clear();
        for &(g, a, b, r) in CAPSULES {
            let (p, q) = (self.point(a), self.point(b));
            let len = (q - p).norm();
            // Spheres of radius r + m, at spacing s ≤ 2m along the axis, hold the capsule of
            // radius r: between two centres the cover's radius is sqrt((r+m)² - (s/2)²) ≥ r.
            let s = MARGIN * 1.9;
            let n = (len / s).ceil().max(1.0) as usize;
            for k in 0..=n {
                let c = p + (q - p) * (k as f64 / n as f64);
                out.push((
                    g,
                    Sphere {
                        centre: c,
                        radius: r + MARGIN,
                    },
                ));
            }
        }
    }
    /// The hand's box and the fingers' boxes at this opening, grown by `m`.
    pub fn hand_boxes(&self, opening: f64, m: f64) -> [Obb; 3] {
        hand_boxes_at(&self.hand, opening, m)
    }
}

/// The hand's frame for a tool pose.
pub fn hand_of_tcp(tcp: &Isometry3<f64>) -> Isometry3<f64> {
    tcp * Isometry3::translation(0.0, 0.0, -TCP)
}

/// The hand's box and the fingers' boxes at a hand pose and opening, grown by `m`.
pub fn hand_boxes_at(hand_pose: &Isometry3<f64>, opening: f64, m: f64) -> [Obb; 3] {
    {
        let this_hand = *hand_pose;
        let (c, h) = HAND_BOX;
        let hand = Obb::new(
            this_hand * Isometry3::translation(c[0], c[1], c[2]),
            Vector3::new(h[0], h[1], h[2]),
        )
        .inflated(m);
        let y = opening / 2.0 + FINGER_HALF[1];
        let half = Vector3::new(FINGER_HALF[0], FINGER_HALF[1], FINGER_HALF[2]);
        let f1 = Obb::new(this_hand * Isometry3::translation(0.0, y, FINGER_Z), half).inflated(m);
        let f2 = Obb::new(this_hand * Isometry3::translation(0.0, -y, FINGER_Z), half).inflated(m);
        [hand, f1, f2]
    }
}

/// The tool pose of a top grasp: the tool's axis pointing down, the fingers closing along the
/// horizontal direction at `yaw + 90°`.
pub fn top_grasp(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), rot_z(yaw) * rot_x(PI))
}

pub fn within_limits(q: &Config) -> bool {
    (0..DOF).all(|i| q[i] >= LOWER[i] - 1e-9 && q[i] <= UPPER[i] + 1e-9)
}

pub fn clamp(q: &mut Config) {
    for i in 0..DOF {
        q[i] = q[i].clamp(LOWER[i], UPPER[i]);
    }
}
