//! `castl solve`: the shortest plan, by bounded planning with growing horizons, validated
//! before it is printed; or, when there is none within the bound, why.

use super::plan_task::{Prepared, prepare};
use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Session, TaskArgs, write_output};
use crate::back::spec::{statement_dsl, unlower_one};
use crate::diag::{Diagnostic, codes};
use crate::encode::{Answer, Encoder, Outlet, Semantics};
use crate::ir::{ObjId, fmt_number};
use crate::validate::{Options, validate};
use std::fmt::Write;
use std::io::IsTerminal;
use std::path::Path;
use std::time::{Duration, Instant};

/// Exit code: castl found a plan its own validator rejects (a bug in castl).
pub const EXIT_INTERNAL: u8 = 3;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// The embedded SAT solver (CaDiCaL), incremental under assumptions.
    Sat,
    /// Z3, in-process and incremental (cargo feature `z3`).
    Z3,
}

#[derive(Debug, Clone)]
pub struct SolveOptions {
    pub backend: Backend,
    pub parallel: bool,
    /// Break the symmetry of interchangeable objects (`Encoder::set_symmetry`).
    pub symmetry: bool,
    pub max_horizon: usize,
    pub timeout: Option<f64>,
}

pub fn run(t: &TaskArgs, opts: SolveOptions, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let p = match prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    if opts.parallel {
        let step_counting: Vec<usize> = p
            .grounded
            .constraints
            .iter()
            .filter(|c| !c.soft && c.parts.iter().any(|k| k.counts_steps()))
            .map(|c| c.index)
            .collect();
        if !step_counting.is_empty() {
            for k in step_counting {
                let c = &p.spec.constraints[k];
                let msg = "unsupported with --parallel: a constraint that counts steps (`within`, `always-within`, `hold-during`, `hold-after`)";
                let d = match c.loc.0 {
                    Some(sp) => Diagnostic::error(codes::UNSUPPORTED, sp, msg)
                        .with_label("counts steps, and a parallel step holds several actions"),
                    None => Diagnostic::error_nowhere(codes::UNSUPPORTED, msg),
                };
                s.diags
                    .push(d.with_help("solve without --parallel for step-counting constraints"));
            }
            s.print_diagnostics();
            return EXIT_BAD_INPUT;
        }
    }
    let deadline = opts
        .timeout
        .map(|t| Instant::now() + Duration::from_secs_f64(t));
    match opts.backend {
        Backend::Sat => solve_with(
            &mut s,
            &p,
            crate::back::sat::SatOutlet::new(deadline),
            &opts,
            output,
        ),
        Backend::Z3 => {
            #[cfg(feature = "z3")]
            {
                let ms = opts.timeout.map(|t| (t * 1000.0) as u32);
                solve_with(
                    &mut s,
                    &p,
                    crate::back::z3::Z3Outlet::new(ms),
                    &opts,
                    output,
                )
            }
            #[cfg(not(feature = "z3"))]
            {
                let _ = (&p, output);
                s.diags.push(
                    Diagnostic::error_nowhere(codes::NO_BACKEND, "this castl was built without the Z3 backend")
                        .with_help("rebuild with `cargo build --features z3` (needs the system libz3: `apt-get install libz3-dev`)"),
                );
                s.print_diagnostics();
                EXIT_BAD_INPUT
            }
        }
    }
}

/// The outcome of a search.
#[derive(Debug)]
pub enum Outcome {
    Plan {
        horizon: usize,
        actions: Vec<usize>,
    },
    /// No plan up to the bound; whether the goal alone is reachable, and the core.
    NoPlan {
        bound: usize,
        goal_reachable: Option<bool>,
        core: Vec<usize>,
    },
    Timeout {
        reached: usize,
    },
}

/// Readies an encoder for the search as `castl solve` does: breaks the symmetry of
/// interchangeable objects (when asked) and, for sequential plans, bounds every plan's
/// length from below by LM-cut (`None`: no plan exists). Gives the classes and the bound
/// (0 for parallel plans, whose steps it does not bound; a partial bound at the deadline).
pub fn prime<O: Outlet>(
    e: &mut Encoder<'_, O>,
    symmetry: bool,
    deadline: Option<Instant>,
) -> (Vec<Vec<ObjId>>, Option<usize>) {
    let classes = if symmetry {
        crate::ground::symmetry::classes(e.g)
    } else {
        Vec::new()
    };
    e.set_symmetry(&classes);
    let lb = match e.semantics() {
        Semantics::Sequential => crate::ground::bound::lower_bound_until(e.g, deadline),
        Semantics::ForallStep => Some(0),
    };
    (classes, lb)
}

/// Grows the horizon from `from` (a lower bound on every plan's length: no shorter horizon
/// is checked) until a plan appears, the bound is reached or time runs out.
pub fn search<O: Outlet>(
    e: &mut Encoder<'_, O>,
    from: usize,
    max: usize,
    deadline: Option<Instant>,
    progress: &mut dyn FnMut(usize, Answer, &Encoder<'_, O>),
) -> Outcome {
    if from > max {
        // The bound holds for the goal alone: no need to encode anything to say so.
        return Outcome::NoPlan {
            bound: max,
            goal_reachable: Some(false),
            core: Vec::new(),
        };
    }
    for h in from..=max {
        // Steps are added one by one so that a deadline also stops a long first encoding
        // (the search may start at a large bound).
        while e.steps() < h {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Outcome::Timeout {
                    reached: h.saturating_sub(1),
                };
            }
            e.add_step();
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Outcome::Timeout {
                reached: h.saturating_sub(1),
            };
        }
        let a = e.check(h);
        progress(h, a, e);
        match a {
            Answer::Sat => {
                return Outcome::Plan {
                    horizon: h,
                    actions: e.plan(h),
                };
            }
            Answer::Unsat => {}
            Answer::Unknown => {
                return Outcome::Timeout {
                    reached: h.saturating_sub(1),
                };
            }
        }
    }
    // Why: a minimal core at the bound, and whether the goal alone is reachable there.
    let core = e.minimal_core(max).unwrap_or_default();
    let goal = match e.check_goal_only(max) {
        Answer::Sat => Some(true),
        Answer::Unsat => Some(false),
        Answer::Unknown => None,
    };
    Outcome::NoPlan {
        bound: max,
        goal_reachable: goal,
        core,
    }
}

fn solve_with<O: Outlet>(
    s: &mut Session,
    p: &Prepared,
    outlet: O,
    opts: &SolveOptions,
    output: Option<&Path>,
) -> u8 {
    let start = Instant::now();
    let deadline = opts.timeout.map(|t| start + Duration::from_secs_f64(t));
    let tty = std::io::stderr().is_terminal();
    let mut e = Encoder::new(&p.grounded, outlet);
    if opts.parallel {
        e.set_semantics(Semantics::ForallStep);
    }
    let (classes, lb) = prime(&mut e, opts.symmetry, deadline);
    if tty {
        if !classes.is_empty() {
            let fd = crate::ir::FormulaDisplay::for_task(&p.task);
            let names: Vec<String> = classes
                .iter()
                .map(|c| {
                    let v: Vec<&str> = c.iter().map(|&o| fd.object_name(o)).collect();
                    format!("{{{}}}", v.join(" "))
                })
                .collect();
            eprintln!(
                "interchangeable objects, used in order: {}",
                names.join(" ")
            );
        }
        match lb {
            Some(0) => {}
            Some(n) => eprintln!("lower bound (LM-cut): {n} steps; shorter horizons are skipped"),
            None => {
                eprintln!("lower bound (LM-cut): the goal is unreachable even ignoring deletes")
            }
        }
    }
    let mut progress = |h: usize, a: Answer, e: &Encoder<'_, O>| {
        if tty {
            eprintln!(
                "horizon {h:>3}: {:<7} {} vars, {} assertions, {:.2}s",
                format!("{a:?}").to_lowercase(),
                e.size.vars,
                e.size.assertions,
                start.elapsed().as_secs_f64()
            );
        }
    };
    let from = lb.unwrap_or(usize::MAX).min(opts.max_horizon + 1);
    let outcome = search(&mut e, from, opts.max_horizon, deadline, &mut progress);
    s.print_diagnostics();
    match outcome {
        Outcome::Plan { horizon, actions } => {
            let g = &p.grounded;
            let plan = super::plan_task::plan_of(p, &actions);
            let v = validate(&p.task, Some(&p.spec), &p.scene, &plan, Options::default());
            if !v.valid {
                eprintln!(
                    "internal error: castl found a plan that its own validator rejects; this is a bug in castl, please report it"
                );
                for f in &v.failures {
                    eprintln!("  step {:?} {:?}: {}", f.step, f.action, f.message);
                }
                return EXIT_INTERNAL;
            }
            let mut text = String::new();
            for st in &plan.steps {
                let _ = writeln!(text, "{}", st.text);
            }
            let cost = if v.unit_cost {
                format!("{} (unit cost)", fmt_number(v.cost))
            } else {
                fmt_number(v.cost)
            };
            let _ = writeln!(text, "; cost = {cost}");
            let how = if opts.parallel {
                format!(
                    "{horizon} parallel steps (shortest in parallel steps, not necessarily in actions)"
                )
            } else {
                format!("horizon {horizon} (step-optimal)")
            };
            let _ = writeln!(
                text,
                "; castl: {how}, {} fluents, {} ground actions, validated: Plan valid",
                g.fluents.len(),
                g.actions.len()
            );
            if write_output(output, &text, s) {
                if output.is_some() {
                    eprintln!("Plan valid: {} steps, cost {cost}", v.steps);
                }
                EXIT_OK
            } else {
                s.print_diagnostics();
                EXIT_BAD_INPUT
            }
        }
        Outcome::Timeout { reached } => {
            eprintln!(
                "no plan found: the time limit ran out after horizon {reached} (no plan of {reached} steps or fewer exists)"
            );
            EXIT_NEGATIVE
        }
        Outcome::NoPlan {
            bound,
            goal_reachable,
            core,
        } => {
            eprintln!("no plan of at most {bound} steps satisfies the goal and the constraints");
            match goal_reachable {
                Some(false) => {
                    eprintln!(
                        "  the goal alone is not reachable within {bound} steps either: try a larger --max-horizon"
                    );
                    if let Some(n) = lb.filter(|&n| n > bound) {
                        eprintln!("  (by the LM-cut bound, every plan takes at least {n} steps)");
                    }
                }
                Some(true) => {
                    eprintln!(
                        "  the goal alone is reachable within {bound} steps; these constraints together rule every plan out:"
                    );
                    for k in core {
                        let gc = &p.grounded.constraints[k];
                        let c = &p.spec.constraints[gc.index];
                        let place = c
                            .loc
                            .0
                            .map(|sp| format!("{}: ", s.map.locate(sp)))
                            .unwrap_or_default();
                        eprintln!("    {place}{}", statement_dsl(&unlower_one(&p.task, c)));
                    }
                }
                None => eprintln!(
                    "  (whether the goal alone is reachable is unknown: the solver gave up)"
                ),
            }
            EXIT_NEGATIVE
        }
    }
}
