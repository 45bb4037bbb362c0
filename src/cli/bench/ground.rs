//! `castl bench ground`: castl's grounder against Fast Downward's translator.

use super::super::{EXIT_OK, Session};
use super::*;
use crate::ir::scene::Scene;
use std::path::Path;
use std::time::Instant;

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
pub(super) fn ground_table(corpus: &Path, runs: usize, fd: Option<(&str, &Path)>) {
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
