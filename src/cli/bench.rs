//! `castl bench validate`: times castl's validator on the longest plans of the corpus and, in
//! the same run, a peer's (unified-planning's sequential plan validator, when its Python
//! package is installed), so the two can be compared as a ratio on one machine.

use super::{EXIT_BAD_INPUT, EXIT_OK, Session};
use crate::front::{pddl, plan};
use crate::ir::Task;
use crate::ir::scene::Scene;
use crate::validate::{Options, validate};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The plans timed, relative to the corpus: the longest reference plans it has.
const CASES: &[(&str, &str, &str, &str)] = &[
    (
        "blocksworld ipc2023 hard p30",
        "01-blocksworld/ipc2023-learning/domain.pddl",
        "01-blocksworld/ipc2023-learning/testing/hard/p30.pddl",
        "01-blocksworld/ipc2023-learning/plans/testing/hard/p30.plan",
    ),
    (
        "blocksworld ipc2023 hard p20",
        "01-blocksworld/ipc2023-learning/domain.pddl",
        "01-blocksworld/ipc2023-learning/testing/hard/p20.pddl",
        "01-blocksworld/ipc2023-learning/plans/testing/hard/p20.plan",
    ),
    (
        "childsnack ipc2023 hard p30",
        "02-childsnack/ipc2023-learning/domain.pddl",
        "02-childsnack/ipc2023-learning/testing/hard/p30.pddl",
        "02-childsnack/ipc2023-learning/plans/testing/hard/p30.plan",
    ),
    (
        "blocksworld ipc2000 instance-35",
        "01-blocksworld/ipc2000-4ops-typed/domain.pddl",
        "01-blocksworld/ipc2000-4ops-typed/instances/instance-35.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/plans/instance-35.plan",
    ),
];

const PEER: &str = r#"
import sys, time
from unified_planning.io import PDDLReader
import unified_planning.shortcuts as up
from unified_planning.engines import SequentialPlanValidator
up.get_environment().credits_stream = None
d, p, pl, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
ts = []
for _ in range(runs):
    r = PDDLReader()
    pb = r.parse_problem(d, p)
    plan = r.parse_plan(pb, pl)
    t = time.perf_counter()
    res = SequentialPlanValidator().validate(pb, plan)
    ts.append(time.perf_counter() - t)
ts.sort()
print(res.status.name, ts[len(ts) // 2])
"#;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load(s: &mut Session, d: &Path, p: &Path) -> Option<Task> {
    let files: Vec<_> = [d, p].iter().filter_map(|f| s.load(f)).collect();
    pddl::parse(&s.map, &files, &mut s.diags).into_task()
}

/// Runs the benchmark; `python` is the interpreter with `unified-planning` (or none).
pub fn run(corpus: &Path, runs: usize, python: Option<&str>) -> u8 {
    let runs = runs.max(1);
    outln!(
        "castl bench validate: {runs} run(s) each, medians; corpus {}",
        corpus.display()
    );
    outln!(
        "{:<34} {:>6} {:>16} {:>14} {:>20} {:>8}",
        "plan",
        "steps",
        "castl parse+val",
        "castl validate",
        "unified-planning",
        "ratio"
    );
    for (name, d, p, pl) in CASES {
        let (d, p, pl): (PathBuf, PathBuf, PathBuf) =
            (corpus.join(d), corpus.join(p), corpus.join(pl));
        if !pl.is_file() {
            outln!("{name:<34} (not in this corpus)");
            continue;
        }
        let mut whole = Vec::new();
        let mut only = Vec::new();
        let mut steps = 0;
        let mut verdict = true;
        for _ in 0..runs {
            let t0 = Instant::now();
            let mut s = Session::new();
            let Some(task) = load(&mut s, &d, &p) else {
                s.print_diagnostics();
                return EXIT_BAD_INPUT;
            };
            let Some(f) = s.load(&pl) else {
                s.print_diagnostics();
                return EXIT_BAD_INPUT;
            };
            let Some(plan) = plan::parse(f, s.map.text(f), &task, &mut s.diags) else {
                s.print_diagnostics();
                return EXIT_BAD_INPUT;
            };
            let t1 = Instant::now();
            let v = validate(&task, None, &Scene::default(), &plan, Options::default());
            let t2 = Instant::now();
            whole.push((t2 - t0).as_secs_f64());
            only.push((t2 - t1).as_secs_f64());
            steps = v.steps;
            verdict &= v.valid;
        }
        let (w, o) = (median(whole), median(only));
        let peer = python.and_then(|py| {
            let out = std::process::Command::new(py)
                .arg("-c")
                .arg(PEER)
                .arg(&d)
                .arg(&p)
                .arg(&pl)
                .arg(runs.to_string())
                .output()
                .ok()?;
            let text = String::from_utf8_lossy(&out.stdout).to_string();
            let mut it = text.split_whitespace();
            let status = it.next()?.to_string();
            let secs: f64 = it.next()?.parse().ok()?;
            Some((status, secs))
        });
        let (peer_s, ratio) = match &peer {
            Some((st, secs)) => (
                format!(
                    "{:.1} ms {}",
                    secs * 1e3,
                    if st == "VALID" { "" } else { st.as_str() }
                ),
                format!("{:.0}x", secs / o),
            ),
            None => ("-".to_string(), "-".to_string()),
        };
        outln!(
            "{name:<34} {steps:>6} {:>13.2} ms {:>11.2} ms {:>20} {:>8}{}",
            w * 1e3,
            o * 1e3,
            peer_s.trim(),
            ratio,
            if verdict { "" } else { "  (castl: INVALID)" }
        );
    }
    if python.is_none() {
        outln!(
            "(no peer: pass --python PY for an interpreter with `pip install unified-planning`)"
        );
    }
    EXIT_OK
}

/// `castl bench solve`: grounding on growing blocksworld sizes, then ground / solve on IPC
/// instances and the ICAPS-2021 constraint problems, with horizon, variables and assertions.
pub fn run_solve(corpus: &Path, timeout: f64) -> u8 {
    use crate::ground::ground;
    println!(
        "castl bench solve: corpus {}, {timeout} s per task",
        corpus.display()
    );
    println!("\ngrounding (blocksworld, classical-domains-large-untyped)");
    println!(
        "{:<28} {:>8} {:>10} {:>10} {:>12} {:>14}",
        "problem", "blocks", "fluents", "actions", "ground", "per action"
    );
    let big = corpus.join("01-blocksworld/classical-domains-large-untyped");
    for (f, n) in [
        ("probBLOCKS-60-0.pddl", 60),
        ("probblocks-100-0.pddl", 100),
        ("probblocks-200-0.pddl", 200),
        ("probblocks-500-0.pddl", 500),
    ] {
        let mut s = Session::new();
        let Some(task) = load(&mut s, &big.join("domain.pddl"), &big.join(f)) else {
            println!("{f:<28} (not in this corpus)");
            continue;
        };
        let t = Instant::now();
        let g = ground(&task, None, &Scene::default(), &mut s.diags);
        let dt = t.elapsed().as_secs_f64();
        if let Some(g) = g {
            println!(
                "{f:<28} {n:>8} {:>10} {:>10} {:>9.1} ms {:>11.2} µs",
                g.fluents.len(),
                g.actions.len(),
                dt * 1e3,
                dt * 1e6 / g.actions.len().max(1) as f64
            );
        }
    }
    let mut tasks: Vec<(String, PathBuf, PathBuf)> = Vec::new();
    let typed = corpus.join("01-blocksworld/ipc2000-4ops-typed");
    for i in [4, 8, 10, 15, 20] {
        tasks.push((
            format!("blocksworld instance-{i}"),
            typed.join("domain.pddl"),
            typed.join(format!("instances/instance-{i}.pddl")),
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
        tasks.push((format!("icaps2021 {d} p01"), dom, dir.join("p01.pddl")));
    }
    println!("\nsolving (step-optimal, sequential; z3)");
    println!(
        "{:<28} {:>9} {:>9} {:>10} {:>8} {:>10} {:>12} {:>10}",
        "task", "fluents", "actions", "ground", "horizon", "vars", "assertions", "solve"
    );
    for (name, d, p) in tasks {
        let mut s = Session::new();
        let checked = super::check::load_checked(&mut s, &d, Some(&p), None, None);
        let (Some(task), Some(spec)) = (checked.parsed.into_task(), checked.spec) else {
            println!(
                "{name:<28} (not readable: {} errors)",
                s.diags.error_count()
            );
            continue;
        };
        let t = Instant::now();
        let Some(g) = ground(&task, Some(&spec), &Scene::default(), &mut s.diags) else {
            println!("{name:<28} (not groundable)");
            continue;
        };
        let tg = t.elapsed().as_secs_f64();
        let row = solve_row(&g, timeout);
        println!(
            "{name:<28} {:>9} {:>9} {:>7.1} ms {row}",
            g.fluents.len(),
            g.actions.len(),
            tg * 1e3
        );
    }
    EXIT_OK
}

#[cfg(feature = "z3")]
fn solve_row(g: &crate::ground::Grounded, timeout: f64) -> String {
    use crate::encode::Encoder;
    let t = Instant::now();
    let deadline = t + std::time::Duration::from_secs_f64(timeout);
    let ms = (timeout * 1000.0) as u32;
    let mut e = Encoder::new(g, crate::back::z3::Z3Outlet::new(Some(ms)));
    let outcome = super::solve::search(&mut e, 200, Some(deadline), &mut |_, _, _| {});
    let dt = t.elapsed().as_secs_f64();
    let h = match outcome {
        super::solve::Outcome::Plan { horizon, .. } => format!("{horizon}"),
        super::solve::Outcome::Timeout { reached } => format!(">{reached}"),
        super::solve::Outcome::NoPlan { bound, .. } => format!("none<={bound}"),
    };
    format!(
        "{h:>8} {:>10} {:>12} {:>8.2} s",
        e.size.vars, e.size.assertions, dt
    )
}

#[cfg(not(feature = "z3"))]
fn solve_row(_: &crate::ground::Grounded, _: f64) -> String {
    "(build with --features z3 to solve)".to_string()
}
