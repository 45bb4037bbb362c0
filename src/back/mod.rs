//! Back ends: IR out to text other tools read.

pub mod pddl;
