//! The `castl` binary: exit codes, output formats, help, determinism.

mod common;
use common::*;
use std::process::Command;

fn snap(name: &str, text: &str) {
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!(name.to_string(), text);
    });
}

#[test]
fn check_bundled_blocksworld_prints_a_summary() {
    let o = castl(&[
        "check",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p01.pddl",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    snap("check@blocksworld-p01", &stdout(&o));
}

#[test]
fn check_bundled_kitchen_prints_a_summary() {
    let o = castl(&[
        "check",
        "domains/kitchen/domain.pddl",
        "domains/kitchen/p01.pddl",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    snap("check@kitchen-p01", &stdout(&o));
}

#[test]
fn check_json_is_one_stable_object() {
    let args = [
        "check",
        "domains/kitchen/domain.pddl",
        "domains/kitchen/p01.pddl",
        "--format",
        "json",
    ];
    let a = castl(&args);
    let b = castl(&args);
    assert_eq!(a.status.code(), Some(0));
    assert_eq!(a.stdout, b.stdout, "same input, same bytes");
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).expect("JSON");
    assert_eq!(v["ok"], true);
    assert_eq!(v["domain"]["name"], "child-snack");
    assert_eq!(v["problem"]["name"], "prob-snack");
    assert_eq!(v["domain"]["actions"].as_array().map(Vec::len), Some(6));
    snap("check-json@kitchen-p01", &stdout(&a));
}

#[test]
fn check_json_with_errors_has_located_diagnostics_and_exit_2() {
    let o = castl(&[
        "check",
        "tests/pddl/fail/many-mistakes.pddl",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON even on errors");
    assert_eq!(v["ok"], false);
    let ds = v["diagnostics"].as_array().expect("array");
    assert!(ds.len() >= 4);
    for d in ds {
        for k in [
            "file",
            "line",
            "column",
            "end_line",
            "end_column",
            "code",
            "message",
            "severity",
        ] {
            assert!(!d[k].is_null(), "{k} missing in {d}");
        }
    }
    snap("check-json@many-mistakes", &stdout(&o));
}

#[test]
fn missing_file_is_bad_input() {
    let o = castl(&["check", "no/such/domain.pddl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("E0901") && stderr(&o).contains("no/such/domain.pddl"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn problem_without_domain_is_bad_input_with_a_hint() {
    let o = castl(&["check", "domains/blocksworld/p01.pddl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("without its domain"), "{}", stderr(&o));
}

#[test]
fn usage_errors_exit_2_and_help_has_examples() {
    assert_eq!(castl(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(castl(&["check"]).status.code(), Some(2));
    let h = castl(&["--help"]);
    assert_eq!(h.status.code(), Some(0));
    assert!(stdout(&h).contains("Examples:"));
    for sub in ["check", "fmt"] {
        let h = castl(&[sub, "--help"]);
        assert_eq!(h.status.code(), Some(0));
        assert!(
            stdout(&h).contains("Examples:"),
            "{sub} --help has no example"
        );
    }
}

#[test]
fn fmt_prints_canonical_pddl() {
    let o = castl(&["fmt", "domains/blocksworld/domain.pddl"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    snap("fmt@blocksworld-domain", &stdout(&o));
    let o = castl(&[
        "fmt",
        "domains/kitchen/p01.pddl",
        "--domain",
        "domains/kitchen/domain.pddl",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    snap("fmt@kitchen-p01", &stdout(&o));
    let o = castl(&["fmt", "tests/pddl/pass/adl-features.pddl"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    snap("fmt@adl-features", &stdout(&o));
}

#[test]
fn fmt_output_checks_and_formats_to_itself() {
    let dir = std::env::temp_dir().join(format!("castl-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let once = dir.join("once.pddl");
    let o = castl(&[
        "fmt",
        "tests/pddl/pass/adl-features.pddl",
        "-o",
        once.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let again = castl(&["fmt", once.to_str().expect("utf-8")]);
    assert_eq!(again.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(&once).expect("written"),
        stdout(&again)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmt_of_a_problem_alone_asks_for_the_domain() {
    let o = castl(&["fmt", "domains/blocksworld/p01.pddl"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("domain"), "{}", stderr(&o));
}

#[test]
fn binary_checks_one_pair_of_every_corpus_folder() {
    let Some(root) = corpus() else { return };
    let mut seen = std::collections::BTreeSet::new();
    let mut n = 0;
    for pair in pairs(&root) {
        let folder = pair.problem.parent().map(|p| p.to_path_buf());
        if !seen.insert(folder) || rel(&root, &pair.problem).contains("pddl4j-negative") {
            continue;
        }
        let mut args = vec![
            "check".to_string(),
            pair.domain.to_string_lossy().into_owned(),
        ];
        if pair.problem != pair.domain {
            args.push(pair.problem.to_string_lossy().into_owned());
        }
        let o = Command::new(env!("CARGO_BIN_EXE_castl"))
            .args(&args)
            .output()
            .expect("run castl");
        let code = o.status.code();
        let err = stderr(&o);
        // 0 for what castl supports, 2 with an `unsupported:` or located error otherwise; never a panic.
        assert!(
            code == Some(0) || code == Some(2),
            "{args:?}: {code:?}\n{err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        if code == Some(2) {
            assert!(
                err.contains("error["),
                "{args:?}: exit 2 without a diagnostic"
            );
        }
        n += 1;
    }
    assert!(n > 50, "only {n} folders");
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::io::Read;
    let Some(root) = corpus() else { return };
    let big = root.join("01-blocksworld/classical-domains-large-untyped");
    let mut child = Command::new(env!("CARGO_BIN_EXE_castl"))
        .args([
            "fmt",
            big.join("probblocks-500-0.pddl").to_str().expect("utf-8"),
            "--domain",
            big.join("domain.pddl").to_str().expect("utf-8"),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut first = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout")
        .read_exact(&mut first)
        .expect("some output");
    // stdout is now closed.
    let out = child.wait_with_output().expect("wait");
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("panicked"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        matches!(out.status.code(), Some(0) | Some(141)),
        "{:?}",
        out.status
    );
}

#[test]
fn spec_json_prints_step_counts_as_whole_numbers() {
    let o = castl(&[
        "fmt",
        "domains/kitchen/specs/p01-impl-glob-attr.spec",
        "--to",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let within = v["constraints"]
        .as_array()
        .and_then(|cs| cs.iter().find_map(|c| c.get("within")))
        .expect("a within constraint");
    assert_eq!(
        within[0].to_string(),
        "40",
        "a step count prints as 40, not 40.0"
    );
}

/// The README's solve example: a constrained task solved with the default backend, its plan
/// printed with the validator's verdict; and the same plan, written with `-o`, passes
/// `castl validate` against the spec.
#[test]
fn readme_first_command_solves_and_validates() {
    let args = [
        "solve",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "--spec",
        "domains/blocksworld/specs/p04-impl-glob.spec",
    ];
    let o = castl(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("; cost = 12 (unit cost)"), "{out}");
    assert!(out.contains("validated: Plan valid"), "{out}");
    assert_eq!(out, stdout(&castl(&args)), "same input, same plan");
    let dir = std::env::temp_dir().join(format!("castl-readme-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let plan = dir.join("p04.plan");
    let plan_s = plan.to_string_lossy().into_owned();
    let mut with_o = args.to_vec();
    with_o.extend(["-o", &plan_s]);
    assert_eq!(castl(&with_o).status.code(), Some(0));
    let v = castl(&[
        "validate",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        &plan_s,
        "--spec",
        "domains/blocksworld/specs/p04-impl-glob.spec",
    ]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
    assert!(stdout(&v).contains("Plan valid"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn parallel_solve_says_how_many_steps_and_rejects_step_counting_constraints() {
    let o = castl(&[
        "solve",
        "domains/kitchen/domain.pddl",
        "domains/kitchen/p01.pddl",
        "--parallel",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(" parallel steps (shortest in parallel steps"),
        "{}",
        stdout(&o)
    );
    let dir = std::env::temp_dir().join(format!("castl-par-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let spec = dir.join("w.spec");
    std::fs::write(&spec, "soon: within 3 holding(b)\n").expect("write");
    let o = castl(&[
        "solve",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "--spec",
        &spec.to_string_lossy(),
        "--parallel",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("error[E0010]: unsupported with --parallel") && err.contains("w.spec:1:1"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(not(feature = "z3"))]
#[test]
fn the_z3_backend_without_the_feature_is_a_clear_error() {
    let o = castl(&[
        "solve",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p01.pddl",
        "--backend",
        "z3",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("E0902"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--features z3"), "{}", stderr(&o));
}

/// With `--backend z3` the plan's trailer and progress lines name Z3, not the SAT solver.
#[cfg(feature = "z3")]
#[test]
fn the_z3_backend_is_named_as_the_one_that_found_the_plan() {
    let solve = |extra: &[&str]| {
        let mut args = vec![
            "solve",
            "domains/blocksworld/domain.pddl",
            "domains/blocksworld/p04.pddl",
            "--backend",
            "z3",
        ];
        args.extend_from_slice(extra);
        let o = castl(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        o
    };
    let o = solve(&[]);
    assert!(
        stdout(&o).contains("; castl: z3, horizon 12 (step-optimal)"),
        "{}",
        stdout(&o)
    );
    let o = solve(&["--satisficing", "--timeout", "20"]);
    assert!(stdout(&o).contains("; castl: z3, "), "{}", stdout(&o));
    assert!(
        stderr(&o)
            .lines()
            .any(|l| l.starts_with("plan: ") && l.contains("(z3, ")),
        "{}",
        stderr(&o)
    );
}

/// `castl plan` with a command template: castl itself as the external planner, and planners
/// that fail in each way castl tells apart (its own exit code for each).
#[test]
fn plan_with_a_command_template_maps_back_and_names_each_failure() {
    let bin = env!("CARGO_BIN_EXE_castl");
    let run = |planner: &str, extra: &[&str]| {
        let mut args = vec![
            "plan",
            "domains/blocksworld/domain.pddl",
            "domains/blocksworld/p04.pddl",
            "--spec",
            "domains/blocksworld/specs/p04-impl-glob.spec",
            "--planner",
            planner,
        ];
        args.extend(extra);
        castl(&args)
    };
    let ok = run(
        &format!("{bin} solve {{domain}} {{problem}} -o {{plan}}"),
        &[],
    );
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    let out = stdout(&ok);
    assert!(
        out.contains("(stack b d)") && out.contains("; cost = 12 (unit cost)"),
        "{out}"
    );
    assert!(out.contains("validated: Plan valid"), "{out}");
    // No plan written, exit 0: the planner found none.
    assert_eq!(run("true", &[]).status.code(), Some(1));
    // A crash: exit 4, with the planner's last words.
    let crash = run("echo planner exploded >&2; exit 7", &[]);
    assert_eq!(crash.status.code(), Some(4));
    assert!(
        stderr(&crash).contains("planner exploded"),
        "{}",
        stderr(&crash)
    );
    // A plan naming an action the compiled task does not have: exit 4.
    let bogus = run("echo '(fly-away)' > {plan}", &[]);
    assert_eq!(bogus.status.code(), Some(4));
    assert!(
        stderr(&bogus).contains("`(fly-away)`"),
        "{}",
        stderr(&bogus)
    );
    // A plan that fails validation against the original task: exit 3. Lifted (the default),
    // steps name the schema and its arguments; `--ground`, the 0-ary compiled action.
    for (step, form) in [
        ("(put-down a)", &[][..]),
        ("(put-down_a)", &["--ground"][..]),
    ] {
        let bad = run(&format!("echo '{step}' > {{plan}}"), form);
        assert_eq!(bad.status.code(), Some(3), "{step}: {}", stderr(&bad));
        assert!(
            stderr(&bad).contains("the planner's plan") && !stderr(&bad).contains("bug in castl"),
            "{}",
            stderr(&bad)
        );
    }
    // The ground name is no action of the lifted task, and the lifted one none of the ground.
    for (step, form) in [
        ("(put-down_a)", &[][..]),
        ("(put-down a)", &["--ground"][..]),
    ] {
        let other = run(&format!("echo '{step}' > {{plan}}"), form);
        assert_eq!(other.status.code(), Some(4), "{step}: {}", stderr(&other));
    }
    // Out of time: exit 5, and nothing the planner started is left running.
    let marker = format!("sleep 7.{}", std::process::id() % 1000);
    let slow = run(&format!("{marker} & {marker}; wait"), &["--timeout", "0.3"]);
    assert_eq!(slow.status.code(), Some(5));
    if let Ok(o) = std::process::Command::new("pgrep")
        .args(["-f", &marker])
        .output()
    {
        assert!(
            o.stdout.is_empty(),
            "left running: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    // --keep leaves the directory with the compiled task and the log.
    let kept = run("true", &["--keep"]);
    let err = stderr(&kept);
    let dir = err
        .lines()
        .find_map(|l| l.strip_prefix("kept "))
        .expect("kept dir");
    let dir = std::path::Path::new(dir);
    assert!(dir.join("domain.pddl").is_file() && dir.join("planner.log").is_file());
    let _ = std::fs::remove_dir_all(dir);
}
