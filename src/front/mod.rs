//! Front ends: text in, IR out. One folder per input language.

pub mod pddl;
pub mod plan;
pub mod scene;
pub mod spec;
