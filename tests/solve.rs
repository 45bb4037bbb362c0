//! `castl solve` with every live backend (the embedded SAT solver always, Z3 with the cargo
//! feature `z3`): step-optimal plans, the same lengths from each, every constraint class,
//! unsat cores that name the constraints, lemmas kept across horizons, parallel plans, and the
//! SMT-LIB text agreeing with the z3 and cvc5 command-line solvers at every horizon.

mod common;
use castl::back::sat::SatOutlet;
use castl::back::smtlib::TextOutlet;
use castl::encode::{Answer, Encoder, Lemma, Semantics};
use castl::ir::plan::Plan;
use castl::validate::{Options, validate};
use common::*;
use std::path::Path;
use std::process::Command;

/// The live backends this build has, by name.
/// Solves with every backend; returns the plan (validated) or `None` when there is none up
/// to `max`, after checking that every backend gives the same length.
fn solve(c: &Case, max: usize) -> Option<Plan> {
    let mut out: Option<Option<Plan>> = None;
    for b in backends() {
        let p = solve_with(c, max, b, Semantics::Sequential).map(|(p, _)| p);
        if let Some(q) = &out {
            assert_eq!(
                q.as_ref().map(|p| p.steps.len()),
                p.as_ref().map(|p| p.steps.len()),
                "{b} disagrees with sat on the plan length"
            );
        }
        out.get_or_insert(p);
    }
    out.flatten()
}

/// Solves with one backend; the validated plan and the horizon it was found at.
fn solve_with(c: &Case, max: usize, backend: &str, sem: Semantics) -> Option<(Plan, usize)> {
    let g = grounded(c);
    let mut e = Encoder::new(&g, outlet(backend));
    e.set_semantics(sem);
    for h in 0..=max {
        if e.check(h) == Answer::Sat {
            let plan = plan_of(c, &g, &e.plan(h));
            let v = validate(&c.task, Some(&c.spec), &c.scene, &plan, Options::default());
            assert!(
                v.valid,
                "the plan at horizon {h} is invalid: {:?}",
                v.failures
            );
            if sem == Semantics::Sequential {
                assert_eq!(
                    plan.steps.len(),
                    h,
                    "a plan found at horizon {h} uses every step"
                );
            } else {
                assert!(plan.steps.len() >= h, "every parallel step holds an action");
            }
            return Some((plan, h));
        }
    }
    None
}

#[test]
fn plans_are_step_optimal() {
    let bw = repo().join("domains/blocksworld");
    for (p, len) in [("p01", 6), ("p04", 12), ("p10", 20)] {
        let c = case(
            &bw.join("domain.pddl"),
            &bw.join(format!("{p}.pddl")),
            None,
            None,
        );
        assert_eq!(solve(&c, 30).map(|p| p.steps.len()), Some(len), "{p}");
    }
    let Some(root) = corpus() else { return };
    for i in 1..=20 {
        let (c, optimal) = ipc_blocksworld(&root, i);
        let optimal = optimal.expect("plan");
        let got = solve(&c, 40);
        assert_eq!(got.map(|p| p.steps.len()), Some(optimal), "instance-{i}");
    }
}

#[test]
fn parallel_plans_are_valid_and_take_no_more_steps() {
    let bw = repo().join("domains/blocksworld");
    let mut cases = vec![(
        case(&bw.join("domain.pddl"), &bw.join("p10.pddl"), None, None),
        "p10".to_string(),
        20,
    )];
    for f in ["p04-no", "p04-impl", "p04-glob", "p04-impl-glob-attr"] {
        let c = bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json"));
        let len = solve_with(&c, 30, "sat", Semantics::Sequential)
            .expect("plan")
            .0
            .steps
            .len();
        cases.push((c, f.to_string(), len));
    }
    let kitchen = repo().join("domains/kitchen");
    let k = |p: &str| case(&kitchen.join("domain.pddl"), &kitchen.join(p), None, None);
    // Kitchen p01's optimum is 21 actions (the corpus's instance-1); p02 is a copy of
    // instance-2 (20). Sequential step-optimal search is hopeless on childsnack's symmetric
    // sandwiches, but parallel steps find plans fast.
    cases.push((k("p01.pddl"), "kitchen p01".into(), 21));
    cases.push((k("p02.pddl"), "kitchen p02".into(), 20));
    for (c, name, optimal) in &cases {
        for b in backends() {
            if b == "z3" && name.starts_with("kitchen") {
                continue;
            }
            let (plan, h) = solve_with(c, 40, b, Semantics::ForallStep)
                .unwrap_or_else(|| panic!("{name}: no plan"));
            assert!(
                plan.steps.len() >= *optimal,
                "{name} ({b}): {} actions beat the optimum {optimal}",
                plan.steps.len()
            );
            assert!(h <= *optimal, "{name} ({b}): {h} parallel steps");
        }
    }
    // With constraints, the one action of a step that touches what they read goes last, so
    // the linearised plan satisfies them (the validator in `solve_with` checks).
    // (Only the global spec: the implication specs read `ontray`, which most actions touch,
    // so steps hold one such action each and the search is as hard as the sequential one.)
    {
        let f = "p01-glob";
        let c = bundled("kitchen", "p01.pddl", Some(f), Some("scene-p01.json"));
        let (plan, h) = solve_with(&c, 40, "sat", Semantics::ForallStep)
            .unwrap_or_else(|| panic!("kitchen {f}: no plan"));
        assert!(
            h < plan.steps.len(),
            "kitchen {f}: {h} steps, {} actions",
            plan.steps.len()
        );
    }
    // Parallelism pays on childsnack: far fewer steps than actions.
    let (plan, h) = solve_with(&k("p01.pddl"), 40, "sat", Semantics::ForallStep).expect("plan");
    assert!(
        h * 2 < plan.steps.len(),
        "{h} steps for {} actions",
        plan.steps.len()
    );
    let Some(root) = corpus() else { return };
    for (i, optimal) in [(1, 21), (2, 20), (3, 24), (4, 23), (5, 27)] {
        let c = childsnack(&root, i);
        let (plan, _) = solve_with(&c, 40, "sat", Semantics::ForallStep).expect("plan");
        assert!(plan.steps.len() >= optimal, "instance-{i}");
    }
}

#[test]
fn every_constraint_class_is_satisfied_and_detours_are_taken() {
    let bw = repo().join("domains/blocksworld");
    let plain = case(&bw.join("domain.pddl"), &bw.join("p04.pddl"), None, None);
    let base = solve(&plain, 24).expect("plan").steps.len();
    for f in BW_P04_SPECS {
        let c = bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json"));
        let n = solve(&c, 24)
            .unwrap_or_else(|| panic!("{f}: no plan"))
            .steps
            .len();
        if f == "p04-impl-glob-attr" {
            assert!(
                n > base,
                "{f}: the attribute constraints force a detour ({n} vs {base})"
            );
        } else {
            assert!(n >= base);
        }
    }
    // Each PDDL3 operator, on p01 (plain optimum 6): the plan satisfies it (the validator says so in `solve`).
    let p01 = |s: &str| case(&bw.join("domain.pddl"), &bw.join("p01.pddl"), Some(s), None);
    for (spec, len) in [
        ("always not holding(a)", Some(6)),
        ("never on(c, a)", Some(6)),
        ("sometime on(d, a)", Some(10)),
        ("at-most-once handempty", None),
        ("at-most-once holding(b)", Some(6)),
        ("sometime-before on(c, b), on(b, a)", Some(6)),
        ("sometime-after holding(b), on(b, a)", Some(6)),
        ("sometime-after holding(d), ontable(d)", None),
        ("at-end clear(d)", Some(6)),
        ("within 2 holding(d)", Some(8)),
        ("always-within 1 holding(b), on(b, a)", Some(6)),
        ("hold-during 0 3 ontable(d)", Some(6)),
        ("hold-after 2 on(b, a)", Some(6)),
        ("goal ontable(a)", Some(6)),
        ("forbid stack(?x, ?y) unless ontable(?y)", None),
        ("forbid pick-up(c) until on(b, a)", Some(6)),
        ("forbid pick-up(b) until holding(c)", Some(8)),
        ("forbid pick-up(b)", None),
    ] {
        let got = solve(&p01(spec), 10).map(|p| p.steps.len());
        assert_eq!(got, len, "{spec}");
    }
}

#[test]
fn unsolvable_constraints_give_a_minimal_core_that_names_them() {
    let bw = repo().join("domains/blocksworld");
    let spec = "first-cd: sometime-before on(b, a), on(c, d)\nno-cd: never on(c, d)\nharmless: always ontable(a)\n";
    let c = case(
        &bw.join("domain.pddl"),
        &bw.join("p01.pddl"),
        Some(spec),
        None,
    );
    let g = grounded(&c);
    for b in backends() {
        let mut e = Encoder::new(&g, outlet(b));
        for h in 0..=10 {
            assert_eq!(e.check(h), Answer::Unsat, "{b}: horizon {h}");
        }
        let core = e.minimal_core(10).expect("unsat");
        let names: Vec<&str> = core
            .constraints
            .iter()
            .map(|&k| g.constraints[k].name.as_str())
            .collect();
        assert_eq!(names, ["first-cd", "no-cd"], "{b}");
        assert_eq!(
            e.check_goal_only(10),
            Answer::Sat,
            "{b}: the goal alone is reachable"
        );
    }
    // The CLI says the same.
    let dir = std::env::temp_dir().join(format!("castl-core-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("x.spec"), spec).expect("write");
    let o = Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args([
            "solve",
            "domains/blocksworld/domain.pddl",
            "domains/blocksworld/p01.pddl",
            "--spec",
        ])
        .arg(dir.join("x.spec"))
        .args(["--max-horizon", "10"])
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("goal alone is reachable")
            && err.contains("x.spec:1:1: first-cd:")
            && err.contains("x.spec:2:1: no-cd:")
            && !err.contains("harmless"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unsolvable_corpus_cases_exit_1() {
    let Some(root) = corpus() else { return };
    for m in files_with_ext(&root, "unsolvable") {
        let dir = m.parent().expect("dir");
        let o = Command::new(env!("CARGO_BIN_EXE_castl"))
            .arg("solve")
            .arg(dir.join("domain.pddl"))
            .arg(m.with_extension("pddl"))
            .args(["--max-horizon", "8"])
            .output()
            .expect("run");
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}: {}",
            m.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("not reachable"),
            "{}",
            m.display()
        );
    }
}

#[test]
fn a_lemma_added_at_horizon_k_holds_at_k_plus_5() {
    let bw = repo().join("domains/blocksworld");
    let c = case(&bw.join("domain.pddl"), &bw.join("p01.pddl"), None, None);
    let g = grounded(&c);
    let pick_b = g
        .actions
        .iter()
        .position(|a| a.name == "(pick-up b)")
        .expect("action");
    let ontable_b = g
        .fluent_names
        .iter()
        .position(|n| n == "ontable_b")
        .expect("fluent") as u32;
    for b in backends() {
        let mut e = Encoder::new(&g, outlet(b));
        let k = 3;
        for h in 0..=k {
            assert_eq!(e.check(h), Answer::Unsat);
        }
        // "Never pick up b while it is on the table": b can then never leave the table, and
        // the goal puts it on a.
        e.add_lemma(Lemma {
            action: pick_b,
            state: vec![(ontable_b, true)],
            since: Vec::new(),
        });
        for h in k + 1..=k + 5 {
            assert_eq!(
                e.check(h),
                Answer::Unsat,
                "{b}: the lemma no longer holds at horizon {h}"
            );
        }
        // Without it, horizon 6 is satisfiable.
        let mut free = Encoder::new(&g, outlet(b));
        assert_eq!(free.check(6), Answer::Sat, "{b}");
    }
}

/// The answers of a command-line solver to an incremental script, one per `check-sat-assuming`.
fn cli_answers(cmd: &str, args: &[&str], file: &Path) -> Option<Vec<String>> {
    let o = Command::new(cmd).args(args).arg(file).output().ok()?;
    Some(
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(str::trim)
            .filter(|l| *l == "sat" || *l == "unsat")
            .map(str::to_string)
            .collect(),
    )
}

#[test]
fn smt2_text_agrees_with_z3_and_cvc5_at_every_horizon() {
    let have = |c: &str| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !have("z3") || !have("cvc5") {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install the z3 and cvc5 command-line solvers"
        );
        eprintln!("note: z3 or cvc5 not installed; skipping");
        return;
    }
    let bw = repo().join("domains/blocksworld");
    let scene = bw.join("scene-p04.json");
    let cases = [
        ("p01", None, 7usize),
        (
            "p04",
            Some(std::fs::read_to_string(bw.join("specs/p04-impl.spec")).expect("spec")),
            12,
        ),
        (
            "p04",
            Some(std::fs::read_to_string(bw.join("specs/p04-impl-glob-attr.spec")).expect("spec")),
            8,
        ),
    ];
    let dir = std::env::temp_dir().join(format!("castl-smt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for (i, (p, spec, max)) in cases.iter().enumerate() {
        let sc = (*p == "p04").then_some(scene.as_path());
        let c = case(
            &bw.join("domain.pddl"),
            &bw.join(format!("{p}.pddl")),
            spec.as_deref(),
            sc,
        );
        let g = grounded(&c);
        let mut live = Encoder::new(&g, SatOutlet::new(None));
        let mut text = Encoder::new(&g, TextOutlet::new("test"));
        let mut want = Vec::new();
        for h in 0..=*max {
            want.push(
                if live.check(h) == Answer::Sat {
                    "sat"
                } else {
                    "unsat"
                }
                .to_string(),
            );
            text.check(h);
        }
        let file = dir.join(format!("case{i}.smt2"));
        std::fs::write(&file, &text.out.text).expect("write");
        assert_eq!(
            cli_answers("z3", &[], &file).as_deref(),
            Some(want.as_slice()),
            "z3 on case {i}"
        );
        assert_eq!(
            cli_answers("cvc5", &["--incremental"], &file).as_deref(),
            Some(want.as_slice()),
            "cvc5 on case {i}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
