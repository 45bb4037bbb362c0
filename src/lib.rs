//! castl: compiles task constraints for planning to solver input, plans, and checks plans
//! and motions.
//!
//! The pipeline is the module tree (ARCHITECTURE.md has the code map and the invariants):
//!
//! - [`front`]: text to IR (PDDL, the constraint spec in its DSL and JSON forms, scenes,
//!   plan files); [`ir`]: the typed task, spec, scene, plan and trajectory IR; [`diag`]: the
//!   diagnostics of every phase; [`names`]: naming rules of every target.
//! - [`check`]: the spec checker; [`validate`]: the independent plan validator.
//! - [`ground`]: grounding, reachability, mutexes, symmetry and lower bounds; [`encode`]:
//!   the bounded-planning encoder; [`back`]: SMT-LIB, SAT, Z3, PDDL, PDDL3 and classical
//!   output.
//! - [`search`]: the heuristic search; [`solve`]: planning's front door (the horizon search
//!   and the portfolio); [`stop`]: deadlines, cancellation and races by work.
//! - [`pipeline`]: files to a prepared task and plans through the validator; [`external`]:
//!   external planners.
//! - [`motion`]: the Panda arm and grid paths; [`motion_check`]: the independent motion
//!   check; [`tamp`]: the TAMP loop; [`generate`]: seeded environments.
//! - [`llm`]: the LLM front end; [`evaluate`]: tasks end to end and the paper's tables;
//!   [`cli`]: the `castl` command, the only module that prints.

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
