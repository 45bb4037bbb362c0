//! Motion grounding for BlocksWorld on tables: a Franka Emika Panda arm picks blocks up with
//! top grasps and sets them on tables or blocks. Each plan step becomes a transit (RRT-Connect
//! in joint space, shortcut), a straight approach and a straight retreat (IK step by step);
//! a step that has no motion fails with its cause ([`Failure`]), which the TAMP loop turns into
//! a lemma.
//!
//! Imports `ir` only. Deterministic: every random draw comes from [`rng::Rng`] seeded by the
//! caller. What it returns, the `motion_check` module re-checks with its own kinematics and
//! exact shapes.

pub mod geometry;
pub mod grid;
pub mod ground;
pub mod ik;
pub mod panda;
pub mod rng;
pub mod rrt;
pub mod world;

pub use ground::{Budget, Failure, Grounder, Primitive, Stats};
pub use world::World;
