//! The SMT-LIB text outlet and grounding, in any build: stable bytes, readable names,
//! snapshots of the bundled cases, and grounding that keeps repeated-object actions.

mod common;
use common::*;
use std::process::Command;

fn castl(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("run")
}

#[test]
fn smtlib_text_is_stable_and_readable() {
    let args = [
        "compile",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p01.pddl",
        "--target",
        "smtlib",
        "--horizon",
        "1",
    ];
    let a = castl(&args);
    assert_eq!(
        a.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&a.stderr)
    );
    assert_eq!(a.stdout, castl(&args).stdout, "same input, same bytes");
    let text = String::from_utf8_lossy(&a.stdout).into_owned();
    for want in [
        "(set-logic QF_UF)",
        "(declare-const on_b_a@1 Bool)",
        "(declare-const stack_b_a@0 Bool)",
        "(check-sat-assuming (horizon@1))",
    ] {
        assert!(text.contains(want), "missing {want}");
    }
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("smtlib@bw-p01-h1", text);
    });
    // With a spec: one activation literal per constraint, named after its label.
    let s = castl(&[
        "compile",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "--spec",
        "domains/blocksworld/specs/p04-impl.spec",
        "--target",
        "smtlib",
        "--horizon",
        "2",
        "--incremental",
    ]);
    let t = String::from_utf8_lossy(&s.stdout);
    assert!(
        t.contains("(declare-const constraint!b-first Bool)")
            && t.contains(
                "(check-sat-assuming (horizon@2 constraint!b-first constraint!c-grounded))"
            ),
        "{t}"
    );
    assert_eq!(t.matches("(check-sat-assuming").count(), 3);
}

/// The bundled cases with a spec: blocksworld in full at horizon 1; kitchen (400 kB at
/// horizon 1) as the lines that carry its constraints, which is what a spec changes.
#[test]
fn smtlib_snapshots_of_the_bundled_spec_cases() {
    let cases: &[(&str, &str, &str, &str, &str, bool)] = &[
        (
            "bw-p04-impl-glob-attr-h1",
            "blocksworld",
            "p04",
            "p04-impl-glob-attr",
            "scene-p04.json",
            true,
        ),
        (
            "kitchen-p01-impl-h1",
            "kitchen",
            "p01",
            "p01-impl",
            "scene-p01.json",
            false,
        ),
        (
            "kitchen-p01-glob-h1",
            "kitchen",
            "p01",
            "p01-glob",
            "scene-p01.json",
            false,
        ),
        (
            "kitchen-p01-impl-glob-attr-h1",
            "kitchen",
            "p01",
            "p01-impl-glob-attr",
            "scene-p01.json",
            false,
        ),
    ];
    for (name, dom, prob, spec, scene, full) in cases {
        let d = format!("domains/{dom}");
        let args = [
            "compile".to_string(),
            format!("{d}/domain.pddl"),
            format!("{d}/{prob}.pddl"),
            "--spec".into(),
            format!("{d}/specs/{spec}.spec"),
            "--scene".into(),
            format!("{d}/{scene}"),
            "--target".into(),
            "smtlib".into(),
            "--horizon".into(),
            "1".into(),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = castl(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            o.stdout,
            castl(&args).stdout,
            "{name}: same input, same bytes"
        );
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let text = if *full {
            text
        } else {
            text.lines()
                .filter(|l| l.contains("constraint!") || l.starts_with("(check-sat"))
                .map(|l| format!("{l}\n"))
                .collect()
        };
        assert!(text.contains("constraint!"), "{name}");
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("smtlib@{name}"), text);
        });
    }
}

#[test]
fn grounding_counts_follow_the_problem_size() {
    use castl::diag::Diagnostics;
    use castl::ground::ground;
    use castl::ir::scene::Scene;
    let Some(root) = corpus() else { return };
    let dir = root.join("01-blocksworld/classical-domains-large-untyped");
    for (file, n) in [
        ("probBLOCKS-60-0.pddl", 60usize),
        ("probblocks-100-0.pddl", 100),
    ] {
        let (_, d, parsed) = parse_files(&root, &[&dir.join("domain.pddl"), &dir.join(file)]);
        assert!(!d.has_errors());
        let task = parsed.into_task().expect("task");
        let g = ground(&task, None, &Scene::default(), &mut Diagnostics::new()).expect("grounds");
        // on(x, y) for every pair, repeats included (stack(x, x) is reachable in the relaxed
        // task: PDDL does not forbid it), plus ontable, clear, holding and handempty.
        assert_eq!(g.fluents.len(), n * n + 3 * n + 1, "{file}");
        assert_eq!(g.actions.len(), 2 * n * n + 2 * n, "{file}");
    }
}
