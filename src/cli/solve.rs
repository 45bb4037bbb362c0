//! `castl solve`: the shortest plan (or with `--satisficing` any plan, then shorter ones), by
//! the portfolio of `solve::run` (SAT over growing horizons, heuristic search), validated
//! before it is printed; or, when there is none within the bound, why.

use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, Session, TaskArgs};
use crate::diag::{Diagnostic, codes};
use crate::encode::Semantics;
use crate::front::spec::print::{statement_dsl, unlower_one};
use crate::pipeline::Prepared;
use crate::solve::{self, Event, Outcome, Progress, Side};
use crate::stop::Stop;
use std::io::IsTerminal;
use std::path::Path;

/// Exit code: castl found a plan its own validator rejects (a bug in castl).
pub const EXIT_INTERNAL: u8 = 3;

#[derive(Debug, Clone)]
pub struct SolveOptions {
    pub engine: solve::Engine,
    pub satisficing: bool,
    /// Parallel steps (`None`: sequential, or with `satisficing` the portfolio's default).
    pub parallel: Option<Semantics>,
    /// The SAT side's horizon schedule (`None`: the default for the kind of plan).
    pub horizons: Option<solve::Schedule>,
    /// Break the symmetry of interchangeable objects (`Encoder::set_symmetry`).
    pub symmetry: bool,
    /// `None`: the request's default ([`solve::Request::bound`]).
    pub max_horizon: Option<usize>,
    pub timeout: Option<f64>,
    /// The sides race by work, not by the clock (`--deterministic`).
    pub deterministic: bool,
}

pub fn run(t: &TaskArgs, opts: SolveOptions, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let stop = Stop::within(opts.timeout);
    let p = match super::prepare_until(&mut s, t, stop.deadline()) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let tty = std::io::stderr().is_terminal();
    let fd = crate::ir::FormulaDisplay::for_task(&p.task);
    let on = |ev: Event| {
        if tty {
            print_event(&fd, ev);
        }
    };
    let progress = |pr: Progress| match pr {
        Progress::Plan { steps, by, elapsed } if opts.satisficing => errln!(
            "plan: {steps} steps ({}, {:.2}s)",
            by.name(opts.engine),
            elapsed.as_secs_f64()
        ),
        Progress::Plan { .. } => {}
    };
    let req = solve::Request {
        want: match (opts.satisficing, stop.deadline()) {
            (false, _) => solve::Want::Optimal,
            (true, None) => solve::Want::AnyPlan,
            (true, Some(_)) => solve::Want::Improving,
        },
        engine: opts.engine,
        semantics: opts.parallel.unwrap_or(Semantics::Sequential),
        schedule: opts.horizons,
        symmetry: opts.symmetry,
        max_horizon: opts.max_horizon,
        deterministic: opts.deterministic,
        events: Some(&on),
        progress: Some(&progress),
    };
    let answer = match solve::solve(&p, &req, &stop) {
        Ok(a) => a,
        Err(e) => return refused(&mut s, e),
    };
    if let (true, Some(st)) = (tty, answer.search) {
        errln!(
            "heuristic search: {} expanded, {} evaluated, {} generated",
            st.expanded,
            st.evaluated,
            st.generated
        );
    }
    s.print_diagnostics();
    if let (Outcome::Timeout { .. }, Some(st)) = (&answer.outcome, answer.search)
        && st.full
    {
        errln!(
            "note: A* stopped when its states filled {} GiB, before the time limit",
            crate::search::A_STAR_BYTES >> 30
        );
    }
    let code = report(&mut s, &p, &opts, answer, output);
    // The process ends here: its memory goes back at exit, without freeing it piece by piece.
    std::mem::forget(p);
    code
}

/// A request `solve` refused, or a plan castl's own validator rejected: the message, and
/// the exit code.
fn refused(s: &mut Session, e: solve::SolveError) -> u8 {
    match e {
        solve::SolveError::Unsupported(bad) => {
            for d in bad {
                s.diags.push(d);
            }
            s.print_diagnostics();
            EXIT_BAD_INPUT
        }
        solve::SolveError::NoBackend(e) => {
            s.diags.push(Diagnostic::error_nowhere(codes::NO_BACKEND, e.to_string()).with_help(
                "rebuild with `cargo build --features z3` (needs the system libz3: `apt-get install libz3-dev`)",
            ));
            s.print_diagnostics();
            EXIT_BAD_INPUT
        }
        solve::SolveError::Rejected { verdict, .. } => {
            super::print_rejected(&verdict, super::PlanFrom::Castl)
        }
    }
}

/// A horizon search event, on a terminal.
fn print_event(fd: &crate::ir::FormulaDisplay, ev: Event) {
    match ev {
        Event::Classes(classes) if !classes.is_empty() => {
            let names: Vec<String> = classes
                .iter()
                .map(|c| {
                    let v: Vec<&str> = c.iter().map(|&o| fd.object_name(o)).collect();
                    format!("{{{}}}", v.join(" "))
                })
                .collect();
            errln!(
                "interchangeable objects, used in order: {}",
                names.join(" ")
            );
        }
        Event::Classes(_) | Event::Bound(Some(0)) => {}
        Event::Bound(Some(n)) => {
            errln!(
                "lower bound (LM-cut, operator counting): {n} steps; shorter horizons are skipped"
            )
        }
        Event::Bound(None) => {
            errln!(
                "lower bound (LM-cut, operator counting): the goal is unreachable even ignoring deletes"
            )
        }
        Event::Horizon {
            horizon,
            answer,
            size,
            elapsed,
        } => errln!(
            "horizon {horizon:>3}: {:<7} {} vars, {} assertions, {:.2}s",
            format!("{answer:?}").to_lowercase(),
            size.vars,
            size.assertions,
            elapsed.as_secs_f64()
        ),
    }
}

/// Prints an outcome and gives the exit code.
fn report(
    s: &mut Session,
    p: &Prepared,
    opts: &SolveOptions,
    answer: solve::Answer,
    output: Option<&Path>,
) -> u8 {
    let (by, shortest) = (answer.by, answer.shortest);
    match answer.outcome {
        Outcome::Plan { horizon, actions } => {
            let who = by.map_or("castl", |b| b.name(opts.engine));
            let how = if opts.satisficing {
                let proof = if shortest { ", proved shortest" } else { "" };
                format!("{who}, {} steps (satisficing{proof})", actions.len())
            } else if opts.parallel.is_some() {
                format!(
                    "{who}, {horizon} parallel steps (shortest in parallel steps, not necessarily in actions)"
                )
            } else {
                format!("{who}, horizon {horizon} (step-optimal)")
            };
            let trailer = format!(
                "; castl: {how}, {} fluents, {} ground actions, validated: Plan valid\n",
                p.grounded.fluents.len(),
                p.grounded.actions.len()
            );
            match &answer.plan {
                Some(vp) => super::print_plan(s, vp, &trailer, output),
                None => {
                    super::print_verified(s, p, &actions, &trailer, output, super::PlanFrom::Castl)
                }
            }
        }
        Outcome::Unsolvable => {
            errln!(
                "no plan of any length satisfies the goal and the constraints: the heuristic search saw every reachable state"
            );
            EXIT_NEGATIVE
        }
        Outcome::Timeout { reached: 0 } if opts.satisficing => {
            errln!("no plan found: the time limit ran out");
            EXIT_NEGATIVE
        }
        Outcome::Timeout { reached } => {
            errln!(
                "no plan found: the time limit ran out after horizon {reached} (no plan of {reached} steps or fewer exists)"
            );
            EXIT_NEGATIVE
        }
        Outcome::NoPlan {
            bound,
            goal_reachable,
            core,
            lower_bound,
        } => {
            errln!("no plan of at most {bound} steps satisfies the goal and the constraints");
            match goal_reachable {
                Some(false) => {
                    errln!(
                        "  the goal alone is not reachable within {bound} steps either: try a larger --max-horizon"
                    );
                    if let Some(n) = lower_bound.filter(|&n| n > bound) {
                        errln!("  (by the LM-cut bound, every plan takes at least {n} steps)");
                    }
                }
                Some(true) => {
                    errln!(
                        "  the goal alone is reachable within {bound} steps; these constraints together rule every plan out:"
                    );
                    print_core(s, p, &core.constraints);
                }
                None if by == Some(Side::Heuristic) => errln!(
                    "  (the heuristic search pruned every longer plan; --backend sat also says which constraints rule plans out)"
                ),
                None => {
                    errln!("  (whether the goal alone is reachable is unknown: the solver gave up)")
                }
            }
            EXIT_NEGATIVE
        }
    }
}

/// The constraints of a core, each with its place and its text.
fn print_core(s: &Session, p: &Prepared, core: &[usize]) {
    for &k in core {
        let gc = &p.grounded.constraints[k];
        let c = &p.spec.constraints[gc.index];
        let place = c
            .loc
            .0
            .map(|sp| format!("{}: ", s.map.locate(sp)))
            .unwrap_or_default();
        errln!("    {place}{}", statement_dsl(&unlower_one(&p.task, c)));
    }
}
