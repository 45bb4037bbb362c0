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
