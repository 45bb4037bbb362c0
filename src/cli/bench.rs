//! `castl bench validate`: times castl's validator on the longest plans of the corpus and, in
//! the same run, a peer's (unified-planning's sequential plan validator, when its Python
//! package is installed), so the two can be compared as a ratio on one machine.

use super::{EXIT_BAD_INPUT, EXIT_OK, Session};
use crate::front::{pddl, plan};
use crate::ir::Task;
use crate::ir::scene::Scene;
use crate::validate::{Options, validate};
use std::os::unix::process::CommandExt;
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
    pddl::parse(&s.src.map, &files, &mut s.src.diags).into_task()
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
            let Some(plan) = plan::parse(f, s.src.map.text(f), &task, &mut s.src.diags) else {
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

/// `castl bench ground`: castl's grounder on growing blocksworld sizes, and FD's translator
/// on the same files in the same run.
pub fn run_ground(corpus: &Path, runs: usize, python: Option<&str>) -> u8 {
    outln!(
        "castl bench ground: corpus {}, median of {runs} runs",
        corpus.display()
    );
    let fd = python.and_then(|py| crate::external::fd_script(py).map(|f| (py, f)));
    if python.is_some() && fd.is_none() {
        outln!("(the interpreter has no up_fast_downward: pip install up-fast-downward)");
    }
    ground_table(
        corpus,
        runs.max(1),
        fd.as_ref().map(|(py, f)| (*py, f.as_path())),
    );
    if fd.is_none() {
        outln!(
            "\n(no Fast Downward: pass --python PY for an interpreter with `pip install up-fast-downward`)"
        );
    }
    EXIT_OK
}

/// Grounding on growing blocksworld sizes: castl in process (parsing not counted); FD's
/// translator, when given, as a whole process (Python start-up, parsing, grounding, writing
/// its SAS+ output).
fn ground_table(corpus: &Path, runs: usize, fd: Option<(&str, &Path)>) {
    use crate::ground::ground;
    outln!("\ngrounding (blocksworld, classical-domains-large-untyped)");
    outln!(
        "{:<26} {:>6} {:>9} {:>9} {:>11} {:>10} {:>14} {:>9}",
        "problem",
        "blocks",
        "fluents",
        "actions",
        "castl",
        "per action",
        "FD translate",
        "FD/castl"
    );
    let big = corpus.join("01-blocksworld/classical-domains-large-untyped");
    for (f, n) in [
        ("probBLOCKS-60-0.pddl", 60),
        ("probblocks-100-0.pddl", 100),
        ("probblocks-200-0.pddl", 200),
        ("probblocks-500-0.pddl", 500),
    ] {
        let mut s = Session::new();
        let (d, p) = (big.join("domain.pddl"), big.join(f));
        let Some(task) = load(&mut s, &d, &p) else {
            outln!("{f:<26} (not in this corpus)");
            continue;
        };
        let mut ts = Vec::new();
        let mut size = None;
        for _ in 0..runs {
            let t = Instant::now();
            let g = ground(&task, None, &Scene::default(), &mut s.diags);
            ts.push(t.elapsed().as_secs_f64());
            size = g.map(|g| (g.fluents.len(), g.actions.len()));
        }
        let Some((fluents, actions)) = size else {
            outln!("{f:<26} (not groundable)");
            continue;
        };
        let dt = median(ts);
        // FD's translator takes minutes on the largest file: it runs once when a run takes
        // over ten seconds.
        let peer = fd.map(|(py, script)| {
            let mut ts = Vec::new();
            while ts.len() < runs {
                let x = fd_translate(py, script, &d, &p)?;
                ts.push(x);
                if x > 10.0 {
                    break;
                }
            }
            Some(median(ts))
        });
        let (fd_cell, ratio) = match peer {
            Some(Some(x)) => (format!("{:>12.1} ms", x * 1e3), format!("{:>8.1}x", x / dt)),
            Some(None) => (format!("{:>14}", "failed"), format!("{:>9}", "-")),
            None => (format!("{:>14}", "-"), format!("{:>9}", "-")),
        };
        outln!(
            "{f:<26} {n:>6} {fluents:>9} {actions:>9} {:>8.1} ms {:>7.2} µs {fd_cell} {ratio}",
            dt * 1e3,
            dt * 1e6 / actions.max(1) as f64
        );
    }
}

/// FD's translator (`fast-downward.py --translate`) on a PDDL pair, without a time limit: its
/// wall time, or `None` when it fails.
fn fd_translate(python: &str, fd: &Path, d: &Path, p: &Path) -> Option<f64> {
    let (secs, status, wrote) = fd_process(
        python,
        fd,
        &["--translate"],
        d,
        p,
        f64::INFINITY,
        "tr",
        |dir| dir.join("output.sas").is_file(),
    )
    .ok()?;
    (status?.success() && wrote).then_some(secs)
}

/// Fast Downward with some options on a PDDL pair, in a directory of its own (it writes its
/// output there: give it absolute paths) and its own process group, killed whole past the
/// time limit. Gives the wall time, the exit status (`None`: timed out) and what `read`
/// makes of the directory before it is removed.
#[allow(clippy::too_many_arguments)]
fn fd_process<T>(
    python: &str,
    fd: &Path,
    opts: &[&str],
    d: &Path,
    p: &Path,
    timeout: f64,
    tag: &str,
    read: impl FnOnce(&Path) -> T,
) -> Result<(f64, Option<std::process::ExitStatus>, T), &'static str> {
    use std::process::{Command, Stdio};
    let dir = std::env::temp_dir().join(format!("castl-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|_| "no temp dir")?;
    let (Ok(d), Ok(p)) = (std::fs::canonicalize(d), std::fs::canonicalize(p)) else {
        return Err("no such file");
    };
    let t0 = Instant::now();
    let mut child = Command::new(python)
        .arg(fd)
        .args(opts)
        .arg(&d)
        .arg(&p)
        .current_dir(&dir)
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|_| "cannot run")?;
    let (status, secs) = crate::external::wait_limited(
        &mut child,
        t0,
        Some(std::time::Duration::from_secs_f64(timeout.min(1e9))),
    );
    let out = read(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    Ok((secs, status, out))
}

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
        Outcome::NoPlan { .. } => Run::Failed("no plan".into()),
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
fn compiled_files(g: &crate::ground::Grounded, task: &Task) -> Option<(PathBuf, PathBuf)> {
    use crate::back::classical::{Options, compile};
    let c = compile(g, &task.domain.name, &task.problem.name, Options::default()).ok()?;
    let dir = std::env::temp_dir().join(format!("castl-bench-cl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    std::fs::write(dir.join("domain.pddl"), &c.domain).ok()?;
    std::fs::write(dir.join("problem.pddl"), &c.problem).ok()?;
    Some((dir.join("domain.pddl"), dir.join("problem.pddl")))
}

const UP_COMPILE: &str = r#"
import sys, time
from unified_planning.io import PDDLReader, PDDLWriter
import unified_planning.shortcuts as up
from unified_planning.engines.compilers import TrajectoryConstraintsRemover
from unified_planning.engines import CompilationKind
up.get_environment().credits_stream = None
d, p = sys.argv[1], sys.argv[2]
try:
    pb = PDDLReader().parse_problem(d, p)
except Exception as e:
    print("unreadable", type(e).__name__); sys.exit(0)
t = time.perf_counter()
res = TrajectoryConstraintsRemover().compile(pb, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)
w = PDDLWriter(res.problem)
text = w.get_domain() + w.get_problem()
dt = time.perf_counter() - t
print("ok", len(res.problem.actions), len(text.encode()), dt)
"#;

/// `castl bench compile`: castl's compile-away against unified-planning's
/// `TrajectoryConstraintsRemover` on the ICAPS-2021 problems, in one run.
pub fn run_compile(corpus: &Path, python: Option<&str>) -> u8 {
    use crate::back::classical::{Options, compile};
    outln!(
        "castl bench compile: constraints compiled away, corpus {}. Times exclude parsing; castl's includes grounding.",
        corpus.display()
    );
    outln!(
        "{:<22} {:>9} {:>8} {:>9} {:>10} {:>12} {:>9} {:>10} {:>10} {:>8}",
        "task",
        "castl",
        "actions",
        "pre lits",
        "bytes",
        "UP",
        "actions",
        "bytes",
        "time ratio",
        "size"
    );
    let icaps = corpus.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
    for d in ["openstacks", "rovers", "storage", "tpp", "trucks"] {
        for pn in ["p01", "p02", "p03"] {
            let dir = icaps.join(d);
            let dom = if dir.join(format!("domain-{pn}.pddl")).is_file() {
                dir.join(format!("domain-{pn}.pddl"))
            } else {
                dir.join("domain.pddl")
            };
            let prob = dir.join(format!("{pn}.pddl"));
            let name = format!("{d} {pn}");
            let mut s = Session::new();
            let checked = crate::pipeline::check(
                &mut s,
                &crate::pipeline::TaskInputs::files(&dom, Some(&prob), None, None),
            );
            let (Some(task), Some(spec)) = (checked.parsed.into_task(), checked.spec) else {
                outln!("{name:<22} (not in this corpus)");
                continue;
            };
            let runs = 5;
            let mut times = Vec::new();
            let mut out = None;
            for _ in 0..runs {
                let t = Instant::now();
                let g = crate::ground::ground(&task, Some(&spec), &Scene::default(), &mut s.diags);
                let c = g.and_then(|g| {
                    compile(
                        &g,
                        &task.domain.name,
                        &task.problem.name,
                        Options::default(),
                    )
                    .ok()
                });
                times.push(t.elapsed().as_secs_f64());
                out = c;
            }
            let Some(c) = out else {
                outln!("{name:<22} (castl cannot compile it)");
                continue;
            };
            let ct = median(times);
            let bytes = c.domain.len() + c.problem.len();
            let peer = python.and_then(|py| {
                let o = std::process::Command::new(py)
                    .args(["-c", UP_COMPILE])
                    .arg(&dom)
                    .arg(&prob)
                    .output()
                    .ok()?;
                let text = String::from_utf8_lossy(&o.stdout).into_owned();
                let w: Vec<&str> = text.split_whitespace().collect();
                match w.as_slice() {
                    ["ok", a, b, t] => Some(Ok((
                        a.parse::<usize>().ok()?,
                        b.parse::<usize>().ok()?,
                        t.parse::<f64>().ok()?,
                    ))),
                    ["unreadable", why] => Some(Err(format!("unreadable ({why})"))),
                    _ => Some(Err("failed".into())),
                }
            });
            let peer_cols = match peer {
                Some(Ok((a, b, t))) => format!(
                    "{:>9.1} ms {a:>9} {b:>10} {:>9.0}x {:>7.2}x",
                    t * 1e3,
                    t / ct,
                    b as f64 / bytes as f64
                ),
                Some(Err(why)) => format!("{why:>34}"),
                None => format!("{:>34}", "(no --python)"),
            };
            outln!(
                "{name:<22} {:>6.2} ms {:>8} {:>9} {bytes:>10} {peer_cols}",
                ct * 1e3,
                c.stats.actions,
                c.stats.precondition_literals,
            );
        }
    }
    EXIT_OK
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
