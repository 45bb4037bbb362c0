//! Back ends: IR out to text other tools read.

pub mod pddl;
#[cfg(feature = "z3")]
pub mod z3;
