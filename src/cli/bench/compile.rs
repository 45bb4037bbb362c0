//! `castl bench compile`: castl's compile-away against unified-planning's.

use super::super::{EXIT_OK, Session};
use super::*;
use crate::ir::scene::Scene;
use std::path::Path;
use std::time::Instant;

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
