//! `castl bench solve`: castl's search (SAT, parallel, Z3) against Fast Downward's.

use super::super::{EXIT_OK, Session};
use super::ground::ground_table;
use super::*;
use crate::ir::Task;
use crate::ir::scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `castl bench solve`: grounding on growing blocksworld sizes, then ground / solve on IPC
/// instances and the ICAPS-2021 constraint problems, with horizon, variables and assertions.
/// A solver's result on one task: seconds and plan length (or why there is none).
#[derive(Debug, Clone)]
enum Run {
    Plan { secs: f64, len: usize, steps: usize },
    Failed(String),
}

impl Run {
    fn cell(&self) -> String {
        match self {
            Run::Plan { secs, len, .. } => format!("{secs:>7.2} s {len:>4}"),
            Run::Failed(why) => format!("{why:>14}"),
        }
    }
    fn secs(&self) -> Option<f64> {
        match self {
            Run::Plan { secs, .. } => Some(*secs),
            Run::Failed(_) => None,
        }
    }
}

/// castl on a ground task with one outlet and semantics, as `castl solve` runs it.
fn castl_run<O: crate::encode::Outlet>(
    g: &crate::ground::Grounded,
    outlet: O,
    sem: crate::encode::Semantics,
    timeout: f64,
    t0: Instant,
) -> Run {
    use crate::solve::{Options, Outcome, solve};
    let opts = Options {
        semantics: sem,
        symmetry: true,
        max_horizon: 200,
        deadline: Some(t0 + std::time::Duration::from_secs_f64(timeout)),
    };
    match solve(g, outlet, &opts, &mut |_| {}) {
        Outcome::Plan { horizon, actions } => Run::Plan {
            secs: t0.elapsed().as_secs_f64(),
            len: actions.len(),
            steps: horizon,
        },
        Outcome::Timeout { reached } => Run::Failed(format!(">{timeout}s (h{reached})")),
        Outcome::NoPlan { .. } | Outcome::Unsolvable => Run::Failed("no plan".into()),
    }
}

/// Fast Downward (from `pip install up-fast-downward`) on a PDDL pair, with a time limit.
fn fd_run(fd: &Path, python: &str, alias: &str, d: &Path, p: &Path, timeout: f64) -> Run {
    let (secs, status, plan) = match fd_process(
        python,
        fd,
        &["--alias", alias],
        d,
        p,
        timeout,
        "fd",
        |dir| std::fs::read_to_string(dir.join("sas_plan")).ok(),
    ) {
        Ok(x) => x,
        Err(why) => return Run::Failed(why.into()),
    };
    match (status, plan) {
        (None, _) => Run::Failed(format!(">{timeout}s")),
        (Some(_), Some(text)) => {
            let len = text
                .lines()
                .filter(|l| l.trim_start().starts_with('('))
                .count();
            Run::Plan {
                secs,
                len,
                steps: len,
            }
        }
        (Some(st), None) => Run::Failed(format!("exit {}", st.code().unwrap_or(-1))),
    }
}

pub fn run_solve(corpus: &Path, timeout: f64, python: Option<&str>) -> u8 {
    use crate::back::sat::SatOutlet;
    use crate::encode::Semantics;
    use crate::ground::ground;
    outln!(
        "castl bench solve: corpus {}, {timeout} s per task and solver",
        corpus.display()
    );
    ground_table(corpus, 1, None);
    let fd = python.and_then(|py| crate::external::fd_script(py).map(|f| (py, f)));
    if python.is_some() && fd.is_none() {
        outln!("\n(the interpreter has no up_fast_downward: pip install up-fast-downward)");
    }
    let mut tasks: Vec<(String, PathBuf, PathBuf, bool)> = Vec::new();
    let typed = corpus.join("01-blocksworld/ipc2000-4ops-typed");
    for i in [4, 8, 10, 15, 20, 25, 30, 35] {
        tasks.push((
            format!("blocksworld instance-{i}"),
            typed.join("domain.pddl"),
            typed.join(format!("instances/instance-{i}.pddl")),
            false,
        ));
    }
    let icaps = corpus.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
    for d in ["openstacks", "rovers", "storage", "tpp", "trucks"] {
        let dir = icaps.join(d);
        let dom = if dir.join("domain-p01.pddl").is_file() {
            dir.join("domain-p01.pddl")
        } else {
            dir.join("domain.pddl")
        };
        tasks.push((
            format!("icaps2021 {d} p01"),
            dom,
            dir.join("p01.pddl"),
            true,
        ));
    }
    outln!(
        "\nsolving: time (s) and plan length. castl sat and z3: sequential, step-optimal; sat par: \
∀-step parallel (steps in brackets); FD opt: seq-opt-lmcut (optimal); FD lama: lama-first \
(satisficing). FD's time is the whole planner run (translate, preprocess, search, Python start)."
    );
    outln!(
        "{:<26} {:>6} {:>7} {:>14} {:>19} {:>14} {:>14} {:>14} {:>9}",
        "task",
        "fluent",
        "action",
        "castl sat",
        "castl sat par",
        "castl z3",
        "FD opt",
        "FD lama",
        "FDopt/sat"
    );
    for (name, d, p, constrained) in tasks {
        let mut s = Session::new();
        let checked = crate::pipeline::check(
            &mut s,
            &crate::pipeline::TaskInputs::files(&d, Some(&p), None, None),
        );
        let (Some(task), Some(spec)) = (checked.parsed.into_task(), checked.spec) else {
            outln!(
                "{name:<26} (not readable: {} errors)",
                s.diags.error_count()
            );
            continue;
        };
        let t0 = Instant::now();
        let Some(g) = ground(&task, Some(&spec), &Scene::default(), &mut s.diags) else {
            outln!("{name:<26} (not groundable)");
            continue;
        };
        let sat = castl_run(&g, SatOutlet::new(None), Semantics::Sequential, timeout, t0);
        let t1 = Instant::now();
        let g1 = ground(&task, Some(&spec), &Scene::default(), &mut s.diags);
        let par = match &g1 {
            Some(g1) => castl_run(g1, SatOutlet::new(None), Semantics::ForallStep, timeout, t1),
            None => Run::Failed("-".into()),
        };
        let par_cell = match &par {
            Run::Plan { steps, .. } => format!("{} [{steps:>3}]", par.cell()),
            r => format!("{:>19}", r.cell()),
        };
        let z3 = z3_run(&task, &spec, timeout);
        // FD reads no PDDL3 constraints: constrained tasks go through castl's compile-away
        // (its time, about a millisecond, is not counted).
        let compiled = if constrained {
            compiled_files(&g, &task)
        } else {
            Some((d.clone(), p.clone()))
        };
        let (opt, lama) = match (&fd, &compiled) {
            (None, _) => (Run::Failed("-".into()), Run::Failed("-".into())),
            (Some(_), None) => (Run::Failed("no compile".into()), Run::Failed("-".into())),
            (Some((py, fd)), Some((cd, cp))) => (
                fd_run(fd, py, "seq-opt-lmcut", cd, cp, timeout),
                fd_run(fd, py, "lama-first", cd, cp, timeout),
            ),
        };
        let ratio = match (opt.secs(), sat.secs()) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:>8.1}x", a / b),
            _ => format!("{:>9}", "-"),
        };
        outln!(
            "{name:<26} {:>6} {:>7} {} {par_cell} {} {} {} {ratio}",
            g.fluents.len(),
            g.actions.len(),
            sat.cell(),
            z3.cell(),
            opt.cell(),
            lama.cell()
        );
    }
    if fd.is_none() {
        outln!(
            "\n(no Fast Downward: pass --python PY for an interpreter with `pip install up-fast-downward`)"
        );
    }
    EXIT_OK
}

/// The task compiled to classical PDDL, in a temporary directory.
pub(super) fn compiled_files(
    g: &crate::ground::Grounded,
    task: &Task,
) -> Option<(PathBuf, PathBuf)> {
    use crate::back::classical::{Options, compile};
    let c = compile(g, &task.domain.name, &task.problem.name, Options::default()).ok()?;
    let dir = std::env::temp_dir().join(format!("castl-bench-cl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    std::fs::write(dir.join("domain.pddl"), &c.domain).ok()?;
    std::fs::write(dir.join("problem.pddl"), &c.problem).ok()?;
    Some((dir.join("domain.pddl"), dir.join("problem.pddl")))
}

#[cfg(feature = "z3")]
fn z3_run(task: &Task, spec: &crate::ir::spec::Spec, timeout: f64) -> Run {
    let t0 = Instant::now();
    let ms = (timeout * 1000.0) as u32;
    let Some(g) = crate::ground::ground(
        task,
        Some(spec),
        &Scene::default(),
        &mut crate::diag::Diagnostics::new(),
    ) else {
        return Run::Failed("-".into());
    };
    castl_run(
        &g,
        crate::back::z3::Z3Outlet::new(Some(ms)),
        crate::encode::Semantics::Sequential,
        timeout,
        t0,
    )
}

#[cfg(not(feature = "z3"))]
fn z3_run(_: &Task, _: &crate::ir::spec::Spec, _: f64) -> Run {
    Run::Failed("(no z3 build)".into())
}
