//! The independent validator: the corpus's reference plans are valid (at their known costs),
//! known-invalid plans are invalid, mutated plans fail where they must, every constraint
//! operator is satisfied and violated at a known step, and the CLI's verdicts and exit codes.

mod common;
use castl::diag::{Diagnostics, SourceMap};
use castl::front::plan;
use castl::ir::Task;
use castl::ir::plan::Plan;
use castl::ir::scene::Scene;
use castl::ir::spec::Spec;
use castl::validate::{FailureKind, Options, Verdict, validate};
use common::*;
use std::path::{Path, PathBuf};

/// The problem a plan file belongs to: `S.pddl` or `S` beside it, or the same path with the
/// `plans/` folder left out (`plans/instance-1.plan` → `instances/instance-1.pddl`).
fn problem_of(plan: &Path) -> Option<PathBuf> {
    let stem = plan.file_stem()?.to_str()?.trim_end_matches("_invalid");
    let dir = plan.parent()?;
    let s = plan.to_string_lossy().to_string();
    let cands = [
        dir.join(format!("{stem}.pddl")),
        dir.join(stem),
        dir.parent()?.join("instances").join(format!("{stem}.pddl")),
        PathBuf::from(s.replace("/plans/", "/").replace(".plan", ".pddl")),
        PathBuf::from(
            s.replace("/plans/", "/instances/")
                .replace(".plan", ".pddl"),
        ),
    ];
    cands.into_iter().find(|c| c.is_file() && c != plan)
}

fn load_task(root: &Path, domain: &Path, problem: &Path) -> Option<Task> {
    let (_, diags, parsed) = parse_files(root, &[domain, problem]);
    if diags.has_errors() {
        None
    } else {
        parsed.into_task()
    }
}

fn read_plan(task: &Task, text: &str) -> Result<Plan, String> {
    let mut map = SourceMap::new();
    let f = map.add("plan", text);
    let mut d = Diagnostics::new();
    plan::parse(f, text, task, &mut d).ok_or_else(|| render(&map, &d))
}

fn check(task: &Task, text: &str) -> Verdict {
    let p = read_plan(task, text).unwrap_or_else(|e| panic!("plan does not parse:\n{e}"));
    validate(task, None, &Scene::default(), &p, Options::default())
}

#[test]
fn corpus_reference_plans_are_valid_at_their_costs() {
    let Some(root) = corpus() else { return };
    let domain_of: std::collections::HashMap<PathBuf, PathBuf> = pairs(&root)
        .into_iter()
        .map(|p| (p.problem, p.domain))
        .collect();
    let (mut valid, mut skipped) = (0, 0);
    let mut failures = Vec::new();
    for plan_path in files_with_ext(&root, "plan") {
        if plan_path.to_string_lossy().ends_with("_invalid.plan") {
            continue;
        }
        let Some(problem) = problem_of(&plan_path) else {
            skipped += 1; // a plan without its instance (INDEX.md notes one)
            continue;
        };
        let domain = domain_of.get(&problem).cloned().or_else(|| {
            let d = problem.parent()?.join("Depots.pddl");
            d.is_file().then_some(d)
        });
        let Some(domain) = domain else {
            skipped += 1;
            continue;
        };
        let Some(task) = load_task(&root, &domain, &problem) else {
            skipped += 1; // a task castl rejects (numeric, temporal)
            continue;
        };
        let text = std::fs::read_to_string(&plan_path).expect("plan");
        let p = match read_plan(&task, &text) {
            Ok(p) => p,
            Err(e) => {
                failures.push(format!("{}: does not parse:\n{e}", rel(&root, &plan_path)));
                continue;
            }
        };
        let v = validate(&task, None, &Scene::default(), &p, Options { all: true });
        if !v.valid {
            failures.push(format!("{}: {:?}", rel(&root, &plan_path), v.failures));
            continue;
        }
        // `;; Optimal cost: N` (cpddl-test) must be the cost castl computes.
        if let Some(c) = text
            .lines()
            .find_map(|l| l.strip_prefix(";; Optimal cost:"))
            .and_then(|c| c.trim().parse::<f64>().ok())
            && (c - v.cost).abs() > 1e-9
        {
            failures.push(format!(
                "{}: cost {} but the file says {c}",
                rel(&root, &plan_path),
                v.cost
            ));
        }
        valid += 1;
    }
    eprintln!("{valid} reference plans valid, {skipped} skipped");
    assert!(valid >= 250, "only {valid} plans validated");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn known_invalid_plans_are_invalid_or_their_task_is_rejected_by_name() {
    let Some(root) = corpus() else { return };
    let domain_of: std::collections::HashMap<PathBuf, PathBuf> = pairs(&root)
        .into_iter()
        .map(|p| (p.problem, p.domain))
        .collect();
    let mut n_invalid = 0;
    for plan_path in files_with_ext(&root, "plan")
        .into_iter()
        .filter(|p| p.to_string_lossy().ends_with("_invalid.plan"))
    {
        let problem = problem_of(&plan_path)
            .unwrap_or_else(|| panic!("no problem for {}", plan_path.display()));
        let domain = &domain_of[&problem];
        let (map, diags, parsed) = parse_files(&root, &[domain, &problem]);
        if diags.has_errors() {
            assert!(
                diags.iter().any(|d| d.message.starts_with("unsupported:")),
                "{}: {}",
                plan_path.display(),
                render(&map, &diags)
            );
            continue;
        }
        let task = parsed.into_task().expect("task");
        let text = std::fs::read_to_string(&plan_path).expect("plan");
        // A plan that does not even parse is rejected with a located error: also a rejection.
        if let Ok(p) = read_plan(&task, &text) {
            let v = validate(&task, None, &Scene::default(), &p, Options::default());
            assert!(!v.valid, "{} is valid", plan_path.display());
        }
        n_invalid += 1;
    }
    assert!(n_invalid >= 5, "{n_invalid}");
}

#[test]
fn unsolvable_markers_have_no_empty_solution() {
    let Some(root) = corpus() else { return };
    for marker in files_with_ext(&root, "unsolvable") {
        let dir = marker.parent().expect("dir");
        let task = load_task(
            &root,
            &dir.join("domain.pddl"),
            &marker.with_extension("pddl"),
        )
        .expect("task");
        let v = check(&task, "");
        assert!(
            !v.valid && v.failures.iter().all(|f| f.kind == FailureKind::Goal),
            "{}",
            marker.display()
        );
    }
}

fn bundled(name: &str, problem: &str) -> (Task, String) {
    let d = repo().join("domains").join(name);
    let task = load_task(
        &repo(),
        &d.join("domain.pddl"),
        &d.join(format!("{problem}.pddl")),
    )
    .expect("task");
    let plan = std::fs::read_to_string(d.join(format!("{problem}.plan"))).expect("plan");
    (task, plan)
}

fn steps(plan: &str) -> Vec<String> {
    plan.lines()
        .map(str::trim)
        .filter(|l| l.starts_with('('))
        .map(str::to_string)
        .collect()
}

fn failing_step(v: &Verdict) -> Option<usize> {
    v.failures.first().and_then(|f| f.step)
}

#[test]
fn mutated_plans_fail_where_they_must() {
    let mut cases = vec![
        bundled("blocksworld", "p01"),
        bundled("blocksworld", "p04"),
        bundled("blocksworld", "p10"),
        bundled("kitchen", "p01"),
    ];
    if let Some(root) = corpus() {
        for i in [20, 30, 35] {
            let d = root.join("01-blocksworld/ipc2000-4ops-typed");
            let t = load_task(
                &root,
                &d.join("domain.pddl"),
                &d.join(format!("instances/instance-{i}.pddl")),
            )
            .expect("task");
            let p = std::fs::read_to_string(root.join(format!(
                "01-blocksworld/ipc2000-4ops-untyped/plans/instance-{i}.plan"
            )))
            .expect("plan");
            cases.push((t, p));
        }
    }
    for (task, plan) in &cases {
        let s = steps(plan);
        assert!(check(task, plan).valid);
        let bw = task.domain.name == "blocks";
        for k in 0..s.len() {
            // Drop step k+1: the plan is optimal, so it fails, and not before that step.
            let mut m = s.clone();
            m.remove(k);
            let v = check(task, &m.join("\n"));
            assert!(!v.valid, "dropping step {} keeps the plan valid", k + 1);
            if let Some(at) = failing_step(&v) {
                assert!(at > k, "dropping step {} fails earlier, at {at}", k + 1);
            }
            // Duplicate step k+1: in blocksworld every action deletes its own precondition.
            if bw {
                let mut m = s.clone();
                m.insert(k, s[k].clone());
                let v = check(task, &m.join("\n"));
                assert_eq!(failing_step(&v), Some(k + 2), "duplicating step {}", k + 1);
                assert_eq!(v.failures[0].kind, FailureKind::Precondition);
            }
            // Swap steps k+1 and k+2: consecutive blocksworld actions always depend on each other.
            if bw && k + 1 < s.len() {
                let mut m = s.clone();
                m.swap(k, k + 1);
                let v = check(task, &m.join("\n"));
                let at = failing_step(&v);
                assert!(
                    at == Some(k + 1) || at == Some(k + 2),
                    "swapping {} and {} fails at {at:?}",
                    k + 1,
                    k + 2
                );
            }
        }
        // Renaming an object to one the problem does not have is a located plan error.
        let renamed = plan.replacen(" a)", " zz)", 1).replacen(" a ", " zz ", 1);
        if renamed != *plan {
            let e = read_plan(task, &renamed).expect_err("an unknown object");
            assert!(e.contains("E0304") && e.contains("zz"), "{e}");
        }
    }
}

#[test]
fn plan_lines_in_every_format_read_the_same() {
    let (task, plan) = bundled("blocksworld", "p01");
    let plain = check(&task, &plan);
    let s = steps(&plan);
    let timed: String = s
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{}.000: {} [1.000]\n", i, l.to_uppercase()))
        .collect();
    let fd = format!("; a comment\n\n{}\n; cost = 6 (unit cost)\n", s.join("\n"));
    let shuffled: String = s
        .iter()
        .enumerate()
        .rev()
        .map(|(i, l)| format!("{i}.5: {l}\n"))
        .collect();
    for text in [timed, fd, shuffled] {
        let v = check(&task, &text);
        assert_eq!(v, plain, "{text}");
    }
}

#[test]
fn bad_plan_lines_are_located_errors() {
    let (task, _) = bundled("blocksworld", "p01");
    for (text, code, line) in [
        ("(pick-up b)\n(fly b a)\n", "E0302", 2),
        ("(pick-up b)\n(stack b)\n", "E0303", 2),
        ("(pick-up b)\n\n(stack b zz)\n", "E0304", 3),
        ("pick-up b\n", "E0301", 1),
        ("(pick-up b) (stack b a)\n", "E0301", 1),
    ] {
        let e = read_plan(&task, text).expect_err(text);
        assert!(
            e.contains(code) && e.contains(&format!("plan:{line}:")),
            "{text}: {e}"
        );
    }
}

/// `tests/validate/operators.txt`: `SPEC | valid` or `SPEC | invalid@STEP`, against the bundled
/// blocksworld p01 and its optimal plan:
/// (pick-up b) (stack b a) (pick-up c) (stack c b) (pick-up d) (stack d c).
#[test]
fn every_constraint_operator_is_satisfied_and_violated_at_a_known_step() {
    let (task, plan_text) = bundled("blocksworld", "p01");
    let plan = read_plan(&task, &plan_text).expect("plan");
    let table =
        std::fs::read_to_string(repo().join("tests/validate/operators.txt")).expect("table");
    let mut seen = std::collections::BTreeSet::new();
    for line in table
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
    {
        let (spec_text, want) = line.rsplit_once('|').expect("SPEC | VERDICT");
        let (spec_text, want) = (spec_text.trim(), want.trim());
        let mut map = SourceMap::new();
        let f = map.add("spec", spec_text);
        let mut d = Diagnostics::new();
        let ast = castl::front::spec::parse(&map, f, &mut d)
            .unwrap_or_else(|| panic!("{spec_text}: {}", render(&map, &d)));
        let spec: Spec = castl::check::check_spec(&task, &Scene::default(), &ast, &mut d)
            .unwrap_or_else(|| panic!("{spec_text}: {}", render(&map, &d)));
        seen.insert(
            spec.constraints[0].body.class().to_string()
                + spec.constraints[0]
                    .body
                    .formulas()
                    .len()
                    .to_string()
                    .as_str(),
        );
        let v = validate(
            &task,
            Some(&spec),
            &Scene::default(),
            &plan,
            Options::default(),
        );
        match want {
            "valid" => assert!(v.valid, "{spec_text}: {:?}", v.failures),
            w => {
                let step: usize = w
                    .strip_prefix("invalid@")
                    .and_then(|x| x.parse().ok())
                    .expect("invalid@N");
                assert!(!v.valid, "{spec_text} holds");
                assert_eq!(v.failures[0].kind, FailureKind::Constraint, "{spec_text}");
                assert_eq!(
                    v.failures[0].step,
                    Some(step),
                    "{spec_text}: {:?}",
                    v.failures[0]
                );
                assert_eq!(v.failures[0].constraint.as_ref().map(|c| c.0), Some(0));
            }
        }
    }
    for class in [
        "always",
        "sometime",
        "at-most-once",
        "sometime-before",
        "sometime-after",
        "at end",
        "within",
        "always-within",
        "hold-during",
        "hold-after",
        "goal",
        "implication",
    ] {
        assert!(
            seen.iter().any(|s| s.starts_with(class)),
            "no case for {class}"
        );
    }
}

#[test]
fn preferences_are_reported_not_enforced() {
    let (task, plan_text) = bundled("blocksworld", "p01");
    let plan = read_plan(&task, &plan_text).expect("plan");
    let mut spec = Spec {
        constraints: vec![],
    };
    let mut map = SourceMap::new();
    let f = map.add("s", "p1: sometime holding(a)\np2: sometime holding(b)");
    let mut d = Diagnostics::new();
    let ast = castl::front::spec::parse(&map, f, &mut d).expect("spec");
    spec.constraints = castl::check::check_spec(&task, &Scene::default(), &ast, &mut d)
        .expect("checks")
        .constraints;
    for c in &mut spec.constraints {
        c.soft = true;
    }
    let v = validate(
        &task,
        Some(&spec),
        &Scene::default(),
        &plan,
        Options::default(),
    );
    assert!(v.valid);
    let got: Vec<(&str, usize)> = v
        .preferences
        .iter()
        .map(|p| (p.name.as_str(), p.violations))
        .collect();
    assert_eq!(got, [("p1", 1), ("p2", 0)]);
}

fn castl(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("run")
}

fn snap(name: &str, text: &str) {
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!(name.to_string(), text);
    });
}

#[test]
fn cli_verdicts_exit_codes_and_json() {
    let bw = |p: &str| format!("domains/blocksworld/{p}");
    let ok = castl(&[
        "validate",
        &bw("domain.pddl"),
        &bw("p04.pddl"),
        &bw("p04.plan"),
    ]);
    assert_eq!(ok.status.code(), Some(0));
    assert_eq!(
        String::from_utf8_lossy(&ok.stdout),
        "Plan valid: 12 steps, cost 12 (unit cost)\n"
    );
    // Another problem's plan.
    let bad = castl(&[
        "validate",
        &bw("domain.pddl"),
        &bw("p04.pddl"),
        &bw("p01.plan"),
    ]);
    assert_eq!(bad.status.code(), Some(1));
    snap(
        "validate@bw-p04-with-p01-plan",
        &String::from_utf8_lossy(&bad.stdout),
    );
    // A spec the plan breaks, every failure, as text and JSON.
    let args = [
        "validate",
        &bw("domain.pddl"),
        &bw("p04.pddl"),
        &bw("p04.plan"),
        "--spec",
        "domains/blocksworld/specs/p04-impl-glob-attr.spec",
        "--scene",
        "domains/blocksworld/scene-p04.json",
        "--all",
    ];
    let t = castl(&args);
    assert_eq!(t.status.code(), Some(1));
    snap(
        "validate@bw-p04-attr-all",
        &String::from_utf8_lossy(&t.stdout),
    );
    let mut jargs = args.to_vec();
    jargs.extend(["--format", "json"]);
    let j = castl(&jargs);
    assert_eq!(j.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).expect("json");
    assert_eq!(v["valid"], false);
    assert_eq!(v["steps"], 12);
    let f = &v["failure"];
    assert_eq!(f["kind"], "constraint");
    assert!(f["step"].as_u64().is_some());
    assert!(f["constraint"]["label"].is_string() || f["constraint"]["label"].is_null());
    assert_eq!(
        f["constraint"]["place"]["file"],
        "domains/blocksworld/specs/p04-impl-glob-attr.spec"
    );
    snap(
        "validate-json@bw-p04-attr-all",
        &String::from_utf8_lossy(&j.stdout),
    );
    // Bad input: a plan naming an unknown action.
    let dir = std::env::temp_dir().join(format!("castl-val-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let p = dir.join("bad.plan");
    std::fs::write(&p, "(pick-up b)\n(teleport b a)\n").expect("write");
    let e = castl(&[
        "validate",
        &bw("domain.pddl"),
        &bw("p01.pddl"),
        p.to_str().expect("utf-8"),
    ]);
    assert_eq!(e.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&e.stderr).contains("bad.plan:2:2"),
        "{}",
        String::from_utf8_lossy(&e.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
