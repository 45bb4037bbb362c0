//! `castl bench solve`: castl's search (SAT, parallel, Z3) against Fast Downward's.

use super::super::{EXIT_OK, Session};
use super::ground::ground_table;
use super::*;
use crate::ir::Task;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `castl bench solve`: grounding on growing blocksworld sizes, then ground / solve on IPC
/// instances and the ICAPS-2021 constraint problems, with horizon, variables and assertions.
/// A solver's result on one task: seconds and plan length (or why there is none).
#[derive(Debug, Clone)]
enum Run {
    Plan { secs: f64, len: usize },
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
            Run::Plan { secs, len }
        }
        (Some(st), None) => Run::Failed(format!("exit {}", st.code().unwrap_or(-1))),
    }
}

/// Madagascar (`M`, Rintanen's SAT planner, built by hand) on a PDDL pair: its first plan.
fn madagascar_run(m: &Path, d: &Path, p: &Path, timeout: f64) -> Run {
    let ran = super::madagascar_command(m, d, p, timeout, "mg")
        .and_then(|(cmd, dir)| super::run_peer(cmd, &dir, timeout, super::madagascar_plan_len));
    let (secs, status, len) = match ran {
        Ok(x) => x,
        Err(why) => return Run::Failed(why.into()),
    };
    match (status, len) {
        (None, _) => Run::Failed(format!(">{timeout}s")),
        (Some(_), Some(len)) => Run::Plan { secs, len },
        (Some(st), None) => Run::Failed(format!("exit {}", st.code().unwrap_or(-1))),
    }
}

/// `castl solve --satisficing --timeout` on a ground task: every better plan as it came
/// (seconds from `t0`, which counts grounding, and length), and when the run ended on a
/// proof that its plan is shortest (`None`: at the time limit).
fn anytime_run(
    g: &crate::ground::Grounded,
    timeout: f64,
    t0: Instant,
) -> (Vec<(f64, usize)>, Option<f64>) {
    use crate::solve::{Progress, Request, Want, run};
    let stop = crate::stop::Stop::at(Some(t0 + std::time::Duration::from_secs_f64(timeout)));
    let plans = std::sync::Mutex::new(Vec::new());
    let progress = |p: Progress| {
        let Progress::Plan { steps, .. } = p;
        let mut v = plans.lock().unwrap_or_else(|e| e.into_inner());
        v.push((t0.elapsed().as_secs_f64(), steps));
    };
    let req = Request {
        want: Want::Improving,
        progress: Some(&progress),
        ..Request::default()
    };
    let answered = run(g, &req, &stop);
    let proved = answered
        .is_ok_and(|a| a.shortest)
        .then(|| t0.elapsed().as_secs_f64());
    (
        plans.into_inner().unwrap_or_else(|e| e.into_inner()),
        proved,
    )
}

/// The shortest of `plans` (time, length) found by `secs` (plus a 5 % allowance for the
/// noise of timing two processes).
fn best_by(plans: &[(f64, usize)], secs: f64) -> Option<usize> {
    plans
        .iter()
        .filter(|(t, _)| *t <= secs * 1.05)
        .map(|&(_, l)| l)
        .min()
}

/// castl's best plan at a peer's time against the peer's plan: the cell, and whether
/// castl's is no longer (`None`: the peer had no plan).
fn at_peer(plans: &[(f64, usize)], peer: &Run) -> (String, Option<bool>) {
    match peer {
        Run::Plan { secs, len } => match best_by(plans, *secs) {
            Some(l) => (format!("{l:>6}"), Some(l <= *len)),
            None => (format!("{:>6}", "none"), Some(false)),
        },
        Run::Failed(_) => (format!("{:>6}", "-"), None),
    }
}

/// castl's `solve::run` on a ground task, as `castl solve` runs it (grounding counted from
/// `t0`): the run and who answered.
fn engine_run(
    g: &crate::ground::Grounded,
    engine: crate::solve::Engine,
    want: crate::solve::Want,
    timeout: f64,
    t0: Instant,
) -> (Run, Option<crate::solve::Side>) {
    use crate::solve::{Outcome, Request, run};
    let stop = crate::stop::Stop::at(Some(t0 + std::time::Duration::from_secs_f64(timeout)));
    let req = Request {
        want,
        engine,
        ..Request::default()
    };
    let Ok(a) = run(g, &req, &stop) else {
        return (Run::Failed("(no z3 build)".into()), None);
    };
    let r = match a.outcome {
        Outcome::Plan { actions, .. } => Run::Plan {
            secs: t0.elapsed().as_secs_f64(),
            len: actions.len(),
        },
        Outcome::Timeout { reached } => Run::Failed(format!(">{timeout}s (h{reached})")),
        Outcome::NoPlan { .. } | Outcome::Unsolvable => Run::Failed("no plan".into()),
    };
    (r, a.by)
}

/// A task of the bench: its name, files, whether FD needs castl's compilation (PDDL3
/// constraints), and which tables it belongs to.
struct BenchTask {
    name: String,
    domain: PathBuf,
    problem: PathBuf,
    scene: Option<PathBuf>,
    spec: Option<PathBuf>,
    constrained: bool,
    optimal: bool,
    satisficing: bool,
}

fn bench_tasks(corpus: &Path, repo: &Path) -> Vec<BenchTask> {
    let mut tasks = Vec::new();
    let mut push = |name: String, d: PathBuf, p: PathBuf, constrained, optimal, satisficing| {
        tasks.push(BenchTask {
            name,
            domain: d,
            problem: p,
            scene: None,
            spec: None,
            constrained,
            optimal,
            satisficing,
        })
    };
    let typed = corpus.join("01-blocksworld/ipc2000-4ops-typed");
    for i in [10, 20, 30, 35, 40, 45, 50, 60, 70, 80] {
        push(
            format!("blocksworld instance-{i}"),
            typed.join("domain.pddl"),
            typed.join(format!("instances/instance-{i}.pddl")),
            false,
            i <= 45,
            true,
        );
    }
    let l23 = corpus.join("01-blocksworld/ipc2023-learning");
    for i in 1..=5 {
        push(
            format!("bw ipc2023 medium p0{i}"),
            l23.join("domain.pddl"),
            l23.join(format!("testing/medium/p0{i}.pddl")),
            false,
            false,
            true,
        );
    }
    let cs = corpus.join("02-childsnack/ipc2014-optimal");
    for i in 1..=5 {
        push(
            format!("childsnack instance-{i}"),
            cs.join("domain.pddl"),
            cs.join(format!("instances/instance-{i}.pddl")),
            false,
            true,
            true,
        );
    }
    let icaps = corpus.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
    for d in ["openstacks", "rovers", "storage", "tpp", "trucks"] {
        let dir = icaps.join(d);
        for p in ["p01", "p02", "p03"] {
            let own = dir.join(format!("domain-{p}.pddl"));
            let dom = if own.is_file() {
                own
            } else {
                dir.join("domain.pddl")
            };
            push(
                format!("icaps2021 {d} {p}"),
                dom,
                dir.join(format!("{p}.pddl")),
                true,
                true,
                true,
            );
        }
    }
    let k = repo.join("domains/kitchen");
    // The spec and the scene name p01's objects, which p02 has too. p03 (three children,
    // two trays) has the objects the spec names but not all the scene's: it goes without the
    // scene, which the spec does not read.
    for p in ["p01", "p02", "p03"] {
        tasks.push(BenchTask {
            name: format!("kitchen {p} impl-glob"),
            domain: k.join("domain.pddl"),
            problem: k.join(format!("{p}.pddl")),
            scene: (p != "p03").then(|| k.join("scene-p01.json")),
            spec: Some(k.join("specs/p01-impl-glob.spec")),
            constrained: true,
            optimal: true,
            satisficing: true,
        });
    }
    // The paper's Impl Glob Attr kind, whose `within 40` counts steps: classical PDDL has no
    // counter for it (`--target pddl` refuses it), so the peers get no task and castl runs
    // alone, both its sides reading the deadline.
    tasks.push(BenchTask {
        name: "kitchen p01 impl-glob-attr".into(),
        domain: k.join("domain.pddl"),
        problem: k.join("p01.pddl"),
        scene: Some(k.join("scene-p01.json")),
        spec: Some(k.join("specs/p01-impl-glob-attr.spec")),
        constrained: true,
        optimal: true,
        satisficing: true,
    });
    tasks
}

pub fn run_solve(
    corpus: &Path,
    timeout: f64,
    python: Option<&str>,
    madagascar: Option<&Path>,
) -> u8 {
    use crate::ground::ground;
    use crate::solve::{Backend, Engine, Want};
    outln!(
        "castl bench solve: corpus {}, {timeout} s per task and solver",
        corpus.display()
    );
    // Fast Downward's translator takes minutes on the largest file: `bench ground` times it.
    ground_table(corpus, 1, None);
    outln!("(Fast Downward's translator on the same files: castl bench ground --python PY)");
    let fd = python.and_then(|py| crate::external::fd_script(py).map(|f| (py, f)));
    if python.is_some() && fd.is_none() {
        outln!("\n(the interpreter has no up_fast_downward: pip install up-fast-downward)");
    }
    let repo = std::env::current_dir().unwrap_or_default();
    let tasks = bench_tasks(corpus, &repo);
    let mut rows: Vec<(String, Vec<String>)> = Vec::new();
    let mut sat_rows: Vec<(String, Vec<String>)> = Vec::new();
    let mut anytime_rows: Vec<(String, Vec<String>)> = Vec::new();
    let (mut wins, mut losses) = ([0usize; 2], [0usize; 2]);
    // Rows where castl's plan at the peer's time was no longer than the peer's, of rows
    // where the peer had one: Madagascar, lama-first.
    let (mut no_longer, mut peer_rows) = ([0usize; 2], [0usize; 2]);
    for t in tasks {
        let mut s = Session::new();
        let checked = crate::pipeline::check(
            &mut s,
            &crate::pipeline::TaskInputs::files(
                &t.domain,
                Some(&t.problem),
                t.spec.as_deref(),
                t.scene.as_deref(),
            ),
        );
        let scene = checked.scene.clone();
        let (Some(task), Some(spec)) = (checked.parsed.into_task(), checked.spec) else {
            outln!(
                "{:<28} (not readable: {} errors)",
                t.name,
                s.diags.error_count()
            );
            continue;
        };
        let ground_now = |s: &mut Session| ground(&task, Some(&spec), &scene, &mut s.diags);
        let Some(g) = ground_now(&mut s) else {
            outln!("{:<28} (not groundable)", t.name);
            continue;
        };
        // FD reads no PDDL3 constraints or specs: constrained tasks go through castl's
        // compile-away (its time, about a millisecond, is not counted).
        let compiled = if t.constrained {
            compiled_files(&g, &task)
        } else {
            Some((t.domain.clone(), t.problem.clone()))
        };
        let fd_with = |alias: &str| match (&fd, &compiled) {
            (None, _) => Run::Failed("-".into()),
            (Some(_), None) => Run::Failed("no compile".into()),
            (Some((py, fd)), Some((cd, cp))) => fd_run(fd, py, alias, cd, cp, timeout),
        };
        let who =
            |side: Option<crate::solve::Side>| side.map_or("-", |s| s.name(Engine::Portfolio));
        if t.optimal {
            let mut cells = Vec::new();
            let t0 = Instant::now();
            let (port, by) = engine_run(&g, Engine::Portfolio, Want::Optimal, timeout, t0);
            let mut runs = Vec::new();
            for engine in [Engine::Bounded(Backend::Sat), Engine::Heuristic] {
                let Some(g1) = ground_now(&mut s) else {
                    continue;
                };
                let t1 = Instant::now();
                runs.push(engine_run(&g1, engine, Want::Optimal, timeout, t1).0);
            }
            let opt = fd_with("seq-opt-lmcut");
            cells.push(format!("{} {:<6}", port.cell(), who(by)));
            cells.extend(runs.iter().map(Run::cell));
            cells.push(opt.cell());
            cells.push(ratio(&opt, &port, &mut wins[0], &mut losses[0]));
            rows.push((t.name.clone(), cells));
        }
        if t.satisficing {
            let Some(g1) = ground_now(&mut s) else {
                continue;
            };
            let t1 = Instant::now();
            let (port, by) = engine_run(&g1, Engine::Portfolio, Want::AnyPlan, timeout, t1);
            let lama = fd_with("lama-first");
            sat_rows.push((
                t.name.clone(),
                vec![
                    format!("{} {:<6}", port.cell(), who(by)),
                    lama.cell(),
                    ratio(&lama, &port, &mut wins[1], &mut losses[1]),
                ],
            ));
            // Plans by time: castl's anytime run against each peer's first plan.
            let Some(g2) = ground_now(&mut s) else {
                continue;
            };
            let t2 = Instant::now();
            let (plans, proved) = anytime_run(&g2, timeout, t2);
            let mg = match (madagascar, &compiled) {
                (None, _) => Run::Failed("-".into()),
                (Some(_), None) => Run::Failed("no compile".into()),
                (Some(m), Some((cd, cp))) => madagascar_run(m, cd, cp, timeout),
            };
            let mut cells = vec![mg.cell()];
            for (k, peer) in [&mg, &lama].into_iter().enumerate() {
                let (cell, ok) = at_peer(&plans, peer);
                if let Some(ok) = ok {
                    peer_rows[k] += 1;
                    no_longer[k] += usize::from(ok);
                }
                if k == 1 {
                    cells.push(lama.cell());
                }
                cells.push(cell);
            }
            let last = plans
                .last()
                .map_or("-".to_string(), |&(t, l)| format!("{l:>4} at {t:.2} s"));
            cells.push(format!("{last:>16}"));
            cells.push(proved.map_or(format!("{:>8}", "-"), |t| format!("{t:>6.2} s")));
            anytime_rows.push((t.name.clone(), cells));
        }
    }
    outln!(
        "\noptimal plans (fewest actions): time (s) and plan length. castl portfolio: SAT and A* \
with LM-cut in two threads (who answered); castl sat, castl search: each side alone; FD opt: \
seq-opt-lmcut. castl's time includes grounding; FD's is the whole planner run (translate, \
preprocess, search, Python start, about 0.15 s)."
    );
    outln!(
        "{:<28} {:>21} {:>14} {:>14} {:>14} {:>9}",
        "task",
        "castl portfolio",
        "castl sat",
        "castl search",
        "FD opt",
        "FD/castl"
    );
    for (name, cells) in &rows {
        outln!("{name:<28} {}", cells.join(" "));
    }
    outln!(
        "\nany plan (the first one): castl portfolio --satisficing (greedy search with h_FF and \
parallel SAT), FD lama-first."
    );
    outln!(
        "{:<28} {:>21} {:>14} {:>9}",
        "task",
        "castl portfolio",
        "FD lama",
        "FD/castl"
    );
    for (name, cells) in &sat_rows {
        outln!("{name:<28} {}", cells.join(" "));
    }
    outln!(
        "\nplans by time: castl solve --satisficing --timeout {timeout} (every better plan as it \
comes) against Madagascar M's and lama-first's first plan; \"castl@\" is the length of castl's \
best plan by the peer's time (5 % allowance), \"castl best\" its last plan and when, \"proved\" when the run ended on a proof that this plan is shortest (-: at the time limit)."
    );
    outln!(
        "{:<28} {:>14} {:>8} {:>14} {:>8} {:>16} {:>8}",
        "task",
        "Madagascar M",
        "castl@M",
        "FD lama",
        "castl@",
        "castl best",
        "proved"
    );
    for (name, cells) in &anytime_rows {
        outln!("{name:<28} {}", cells.join(" "));
    }
    outln!(
        "\ncastl's plan no longer than the peer's at the peer's time: {} of {} rows against Madagascar, {} of {} against lama-first (rows where the peer had a plan)",
        no_longer[0],
        peer_rows[0],
        no_longer[1],
        peer_rows[1]
    );
    outln!(
        "\ncastl faster than the peer: {} of {} optimal rows, {} of {} satisficing rows (rows where either answered)",
        wins[0],
        wins[0] + losses[0],
        wins[1],
        wins[1] + losses[1]
    );
    if fd.is_none() {
        outln!(
            "\n(no Fast Downward: pass --python PY for an interpreter with `pip install up-fast-downward`)"
        );
    }
    EXIT_OK
}

/// The peer's time over castl's, counting who was faster.
fn ratio(peer: &Run, castl: &Run, wins: &mut usize, losses: &mut usize) -> String {
    match (peer.secs(), castl.secs()) {
        (Some(a), Some(b)) => {
            if b <= a {
                *wins += 1;
            } else {
                *losses += 1;
            }
            format!("{:>8.1}x", a / b.max(1e-3))
        }
        (None, Some(_)) => {
            *wins += 1;
            format!("{:>9}", "peer -")
        }
        (Some(_), None) => {
            *losses += 1;
            format!("{:>9}", "castl -")
        }
        (None, None) => format!("{:>9}", "-"),
    }
}

/// The task compiled to classical PDDL (lifted where the constraints allow, as `castl plan`
/// gives it to a planner), in a temporary directory.
pub(super) fn compiled_files(
    g: &crate::ground::Grounded,
    task: &Task,
) -> Option<(PathBuf, PathBuf)> {
    use crate::back::classical::{Options, compile_lifted};
    let c = compile_lifted(task, g, Options::default()).ok()?;
    let dir = std::env::temp_dir().join(format!("castl-bench-cl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    std::fs::write(dir.join("domain.pddl"), &c.domain).ok()?;
    std::fs::write(dir.join("problem.pddl"), &c.problem).ok()?;
    Some((dir.join("domain.pddl"), dir.join("problem.pddl")))
}
