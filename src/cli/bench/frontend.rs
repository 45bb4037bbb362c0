//! `castl bench frontend`: the front end on inputs that grow (actions, objects, JSON spec
//! constraints, scene values), castl's `check` in process, with the time per item and the
//! growth from one size to the next (4x the input should cost about 4x: linear), and, with
//! `--python`, Fast Downward's translator parsing the same PDDL in the same run.

use super::super::{EXIT_OK, Session};
use super::median;
use crate::pipeline::{Input, TaskInputs};
use std::fmt::Write;
use std::time::Instant;

/// The generated inputs of one family at size n: domain, problem, spec, scene.
fn inputs(family: &str, n: usize) -> (String, String, Option<String>, Option<String>) {
    let bw_domain = "(define (domain blocks) (:requirements :strips :typing) (:types block)\n (:predicates (on ?x ?y - block) (ontable ?x - block) (clear ?x - block) (handempty) (holding ?x - block))\n (:action pick-up :parameters (?x - block) :precondition (and (clear ?x) (ontable ?x) (handempty)) :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x))))\n";
    let bw_problem = "(define (problem p) (:domain blocks) (:objects a b - block) (:init (clear a) (clear b) (ontable a) (ontable b) (handempty)) (:goal (holding a)))\n";
    match family {
        "actions" => {
            let mut d = String::from("(define (domain d) (:predicates (p) (q))\n");
            for i in 0..n {
                let _ = writeln!(
                    d,
                    " (:action a{i} :parameters () :precondition (p) :effect (q))"
                );
            }
            d.push_str(")\n");
            let p = "(define (problem x) (:domain d) (:init (p)) (:goal (q)))\n".to_string();
            (d, p, None, None)
        }
        "objects" => {
            let d = "(define (domain d) (:predicates (p ?x) (q)) (:action a :parameters (?x) :precondition (p ?x) :effect (q)))\n".to_string();
            let objs: Vec<String> = (0..n).map(|i| format!("o{i}")).collect();
            let p = format!(
                "(define (problem x) (:domain d) (:objects {}) (:init (p o0)) (:goal (q)))\n",
                objs.join(" ")
            );
            (d, p, None, None)
        }
        "spec-json" => {
            let cs: Vec<String> = (0..n)
                .map(|i| {
                    format!(
                        "{{\"label\": \"c{i}\", \"never\": {{\"atom\": [\"on\", \"a\", \"b\"]}}}}"
                    )
                })
                .collect();
            let s = format!("{{\"constraints\": [{}]}}", cs.join(", "));
            (bw_domain.into(), bw_problem.into(), Some(s), None)
        }
        _ => {
            let tags: Vec<String> = (0..n).map(|i| format!("\"t{i}\"")).collect();
            let sc = format!(
                "{{\"objects\": {{\"a\": {{\"tags\": [{}]}}}}}}",
                tags.join(", ")
            );
            (bw_domain.into(), bw_problem.into(), None, Some(sc))
        }
    }
}

/// castl's `check` on generated text: median seconds over `runs`.
fn castl_check(family: &str, n: usize, runs: usize) -> Option<f64> {
    let (d, p, spec, scene) = inputs(family, n);
    let mut times = Vec::new();
    for _ in 0..runs {
        let mut s = Session::new();
        let t0 = Instant::now();
        let inputs = TaskInputs {
            domain: Input::text("domain.pddl", d.clone()),
            problem: Some(Input::text("problem.pddl", p.clone())),
            spec: spec.clone().map(|t| Input::text("spec.json", t)),
            scene: scene.clone().map(|t| Input::text("scene.json", t)),
        };
        let _ = crate::pipeline::check(&mut s, &inputs);
        if s.diags.has_errors() {
            return None;
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    Some(median(times))
}

/// FD's translator on the generated PDDL, as a whole process: median seconds.
fn fd_parse(
    python: &str,
    fd: &std::path::Path,
    family: &str,
    n: usize,
    runs: usize,
) -> Option<f64> {
    let (d, p, _, _) = inputs(family, n);
    let dir = std::env::temp_dir().join(format!("castl-bench-fe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).ok()?;
    let (dp, pp) = (dir.join("domain.pddl"), dir.join("problem.pddl"));
    std::fs::write(&dp, d).ok()?;
    std::fs::write(&pp, p).ok()?;
    let mut times = Vec::new();
    for _ in 0..runs {
        let (secs, status, _) =
            super::fd_process(python, fd, &["--translate"], &dp, &pp, 600.0, "fe", |_| ()).ok()?;
        status?;
        times.push(secs);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Some(median(times))
}

pub fn run_frontend(runs: usize, python: Option<&str>) -> u8 {
    let runs = runs.max(1);
    outln!("castl bench frontend: `check` on growing inputs, median of {runs} runs (in process)");
    let fd = python.and_then(|py| crate::external::fd_script(py).map(|f| (py, f)));
    outln!(
        "\n{:<10} {:>8} {:>10} {:>11} {:>8} {:>12} {:>9}",
        "input",
        "items",
        "castl s",
        "µs / item",
        "growth",
        "FD parse s",
        "FD/castl"
    );
    for family in ["actions", "objects", "spec-json", "scene"] {
        let sizes: &[usize] = match family {
            "actions" | "objects" => &[5_000, 20_000, 80_000],
            "spec-json" => &[1_250, 5_000, 20_000],
            _ => &[25_000, 100_000, 400_000],
        };
        let mut prev: Option<f64> = None;
        for &n in sizes {
            let Some(t) = castl_check(family, n, runs) else {
                outln!("{family:<10} {n:>8} (castl rejected the input)");
                continue;
            };
            let growth = prev.map_or("-".to_string(), |p| format!("{:.1}x", t / p.max(1e-9)));
            let peer = match (&fd, family) {
                (Some((py, f)), "actions" | "objects") => fd_parse(py, f, family, n, runs),
                _ => None,
            };
            outln!(
                "{family:<10} {n:>8} {t:>10.4} {:>11.3} {growth:>8} {:>12} {:>9}",
                t * 1e6 / n as f64,
                peer.map_or("-".to_string(), |x| format!("{x:.3}")),
                peer.map_or("-".to_string(), |x| format!("{:.0}x", x / t.max(1e-9)))
            );
            prev = Some(t);
        }
    }
    outln!("\n(growth: time at this size over the size before, 4x the items; linear is about 4x)");
    EXIT_OK
}
