//! `castl plan --planner fd|CMD`: compiles the constraints away, runs an external classical
//! planner on the result (`crate::external`), maps its plan back to the original actions and
//! validates it against the original task and constraints before printing it.

use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, Session, TaskArgs};
use crate::external::{self, PlanError, Planner};
use std::path::Path;

/// Exit code: the planner's plan fails validation against the original task.
pub const EXIT_INVALID_PLAN: u8 = 3;
/// Exit code: the planner crashed, could not be run, or answered nothing castl can read.
pub const EXIT_PLANNER_FAILED: u8 = 4;
/// Exit code: the planner ran out of time.
pub const EXIT_TIMEOUT: u8 = 5;
/// Exit code: stopped by SIGINT or SIGTERM (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub planner: String,
    pub planner_args: Option<String>,
    pub python: String,
    pub timeout: Option<f64>,
    pub keep: bool,
    /// The task ground (`compile --ground`), not lifted.
    pub ground: bool,
}

pub fn run(t: &TaskArgs, opts: &PlanOptions, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let p = match super::prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let Some(c) = super::compile::classical(
        &mut s,
        &p,
        crate::back::classical::Options {
            no_conditional_effects: false,
            ground: opts.ground,
        },
    ) else {
        return EXIT_BAD_INPUT;
    };
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let dir = std::env::temp_dir().join(format!("castl-plan-{}-{nanos}", std::process::id()));
    let planner = Planner::from_name(&opts.planner, &opts.python, opts.planner_args.clone());
    // Ctrl-C or a TERM stops the planner's whole group, and the directory is still removed.
    external::stop_on_signals();
    let code = match external::run(&c, &planner, &dir, opts.timeout) {
        Ok(plan) => {
            let trailer = format!(
                "; castl: planner `{}` in {:.2} s on the compiled task ({} actions, {} monitor fluents), validated: Plan valid\n",
                opts.planner, plan.secs, c.stats.actions, c.stats.monitors
            );
            super::print_verified(
                &mut s,
                &p,
                &plan.actions,
                &trailer,
                output,
                super::PlanFrom::Planner,
            )
        }
        Err(e) => {
            let code = match &e {
                e if e.is_verdict() => EXIT_NEGATIVE,
                PlanError::CannotWrite { .. } => EXIT_BAD_INPUT,
                PlanError::Timeout { .. } => EXIT_TIMEOUT,
                PlanError::Interrupted => EXIT_INTERRUPTED,
                _ => EXIT_PLANNER_FAILED,
            };
            match code {
                EXIT_NEGATIVE | EXIT_TIMEOUT => errln!("no plan: {e}"),
                EXIT_BAD_INPUT => errln!("error[E0901]: {e}"),
                _ => errln!("error: {e}"),
            }
            code
        }
    };
    if opts.keep {
        errln!("kept {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
    code
}
