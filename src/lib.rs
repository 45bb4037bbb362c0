//! castl: compiles task constraints for planning to solver input, and checks plans.
//!
//! The pipeline is the module tree: [`front`] (text to IR) → [`ir`] → [`back`] (IR to text);
//! [`diag`] carries the diagnostics of every phase, and [`cli`] is the `castl` command.
//! See ARCHITECTURE.md for the code map and the invariants.

pub mod back;
pub mod check;
pub mod cli;
pub mod diag;
pub mod encode;
pub mod evaluate;
pub mod external;
pub mod front;
pub mod generate;
pub mod ground;
pub mod ir;
pub mod llm;
pub mod motion;
pub mod motion_check;
pub mod names;
pub mod pipeline;
pub mod search;
pub mod solve;
pub mod stop;
pub mod tamp;
pub mod validate;
