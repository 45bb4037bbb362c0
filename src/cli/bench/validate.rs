//! `castl bench validate`: times castl's validator on the longest plans of the corpus and, in
//! the same run, a peer's (unified-planning's sequential plan validator, when its Python
//! package is installed), so the two can be compared as a ratio on one machine.

use super::super::{EXIT_BAD_INPUT, EXIT_OK, Session};
use super::*;
use crate::front::plan;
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

/// Whole processes, castl's `validate` and VAL's `Validate` on the same files, alternating:
/// median wall times, and peak memory from `/usr/bin/time` when it is there.
fn processes(castl: &Path, val: &Path, files: [&Path; 3], runs: usize) -> String {
    let argv = |who: usize| -> Vec<std::ffi::OsString> {
        let mut v: Vec<std::ffi::OsString> = Vec::new();
        if who == 0 {
            v.push(castl.into());
            v.push("validate".into());
        } else {
            v.push(val.into());
        }
        v.extend(files.iter().map(|f| f.as_os_str().to_owned()));
        v
    };
    let quiet = |argv: &[std::ffi::OsString]| {
        let mut c = std::process::Command::new(&argv[0]);
        c.args(&argv[1..])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..runs.max(3) {
        for (who, t) in times.iter_mut().enumerate() {
            let t0 = Instant::now();
            if quiet(&argv(who)).status().is_err() {
                return format!("cannot run {}", argv(who)[0].to_string_lossy());
            }
            t.push(t0.elapsed().as_secs_f64());
        }
    }
    let time = Path::new("/usr/bin/time");
    let peak = |who: usize| -> Option<f64> {
        let out = std::process::Command::new(time)
            .arg("-f")
            .arg("castl-peak %M")
            .args(argv(who))
            .stdout(std::process::Stdio::null())
            .output()
            .ok()?;
        let text = String::from_utf8_lossy(&out.stderr).to_string();
        let kb: f64 = text
            .lines()
            .find_map(|l| l.strip_prefix("castl-peak "))?
            .trim()
            .parse()
            .ok()?;
        Some(kb / 1024.0)
    };
    let [c, v] = times.map(median);
    let mem = match time.is_file().then(|| (peak(0), peak(1))) {
        Some((Some(a), Some(b))) => {
            format!(", peak {a:.1} MiB against {b:.1} MiB ({:.2}x)", a / b)
        }
        _ => String::new(),
    };
    format!(
        "castl {:.1} ms, VAL {:.1} ms: VAL/castl {:.2}x{mem}",
        c * 1e3,
        v * 1e3,
        v / c
    )
}

/// Runs the benchmark; `python` is the interpreter with `unified-planning` (or none), `val`
/// VAL's `Validate` (or none).
pub fn run(corpus: &Path, runs: usize, python: Option<&str>, val: Option<&Path>) -> u8 {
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
        if let (Some(val), Ok(me)) = (val, std::env::current_exe()) {
            outln!(
                "  whole processes: {}",
                processes(&me, val, [&d, &p, &pl], runs)
            );
        }
    }
    if val.is_none() {
        outln!(
            "(no VAL: pass --val PATH to its Validate binary for whole-process times against it)"
        );
    }
    if python.is_none() {
        outln!(
            "(no peer: pass --python PY for an interpreter with `pip install unified-planning`)"
        );
    }
    EXIT_OK
}
