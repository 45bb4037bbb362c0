//! Back ends: IR out to text other tools read.

pub mod classical;
pub mod pddl;
pub mod pddl3;
pub mod sat;
pub mod smtlib;
#[cfg(feature = "z3")]
pub mod z3;
