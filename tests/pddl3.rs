//! `castl compile --target pddl3`: the output parses back; castl's solver finds the same
//! optimal length on it as on the original task with its spec; and the validator gives every
//! plan the same verdict on both (the spec read by castl, the PDDL3 read back from the output).

mod common;
use castl::back::pddl::{print_domain, print_problem};
use castl::back::pddl3::lower;
use castl::validate::{Options, validate};
use common::*;

/// Lowers, writes, reads back; the two tasks agree on the optimum (when `max` is given) and
/// on every plan in `plans` (ground action indices of the original). Returns the text.
fn agrees(name: &str, c: &Case, max: Option<usize>, plans: &[Vec<usize>]) -> String {
    let g = grounded(c);
    let out = lower(&c.task, &c.spec, &c.scene, &g).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let (d, p) = (
        print_domain(&out.domain),
        print_problem(&out.domain, &out.problem),
    );
    let back = read_back(&format!("p3-{name}"), &d, &p);
    let gb = grounded(&back);
    if let Some(max) = max {
        assert_eq!(
            shortest(&gb, max).map(|p| p.len()),
            shortest(&g, max).map(|p| p.len()),
            "{name}: optimal length"
        );
    }
    assert!(plans.len() > 1, "{name}: plans to compare");
    let mut plans = plans.to_vec();
    plans.extend(shortest(&g, max.unwrap_or(0)));
    for pl in &plans {
        let plan = plan_of(c, &g, pl);
        let a = validate(&c.task, Some(&c.spec), &c.scene, &plan, Options::default());
        let b = validate(
            &back.task,
            Some(&back.spec),
            &back.scene,
            &plan,
            Options::default(),
        );
        assert_eq!(
            a.valid, b.valid,
            "{name}: verdicts differ on {:?}",
            plan.steps
        );
        if !a.valid {
            assert_eq!(
                a.failures.first().and_then(|f| f.step),
                b.failures.first().and_then(|f| f.step),
                "{name}: the same first failing step"
            );
        }
    }
    format!("{d}\n{p}")
}

/// Plans to compare verdicts on: the plain optimum, and its prefixes.
fn probes(c: &Case, max: usize) -> Vec<Vec<usize>> {
    let plain = Case {
        task: c.task.clone(),
        spec: castl::ir::spec::Spec {
            constraints: vec![],
        },
        scene: c.scene.clone(),
    };
    let g = grounded(&plain);
    let gc = grounded(c);
    let Some(p) = shortest(&g, max) else {
        return vec![];
    };
    // The same ground actions by name in the constrained grounding (which may prune some).
    let map: Option<Vec<usize>> = p
        .iter()
        .map(|&a| gc.actions.iter().position(|x| x.name == g.actions[a].name))
        .collect();
    let Some(p) = map else { return vec![] };
    (0..=p.len()).map(|k| p[..k].to_vec()).collect()
}

#[test]
fn pddl3_output_agrees_with_the_spec() {
    let bw = repo().join("domains/blocksworld");
    for f in BW_P04_SPECS {
        let c = bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json"));
        let pr = probes(&c, 14);
        let out = agrees(f, &c, Some(24), &pr);
        if f == "p04-impl-glob-attr" {
            insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
                insta::assert_snapshot!("pddl3@bw-p04-impl-glob-attr", out);
            });
        }
    }
    let p01 = |s: &str| case(&bw.join("domain.pddl"), &bw.join("p01.pddl"), Some(s), None);
    for (i, spec) in [
        "always not holding(a)",
        "never on(c, a)",
        "sometime on(d, a)",
        "at-most-once holding(b)",
        "sometime-before on(c, b), on(b, a)",
        "sometime-after holding(b), on(b, a)",
        "at-end clear(d)",
        "within 2 holding(d)",
        "always-within 1 holding(b), on(b, a)",
        "hold-during 0 3 ontable(d)",
        "hold-after 2 on(b, a)",
        "forall ?x: block . sometime holding(?x)",
        "forbid stack(?x, ?y) unless ontable(?y)",
        "forbid pick-up(c) until on(b, a)",
        "forbid pick-up(b) until holding(c)",
        "forbid pick-up(b)",
    ]
    .iter()
    .enumerate()
    {
        let c = p01(spec);
        let pr = probes(&c, 8);
        let out = agrees(&format!("p01-{i}"), &c, Some(10), &pr);
        if spec.starts_with("forall") {
            assert!(
                out.contains("(forall (?x - block) (sometime (holding ?x)))"),
                "kept lifted: {out}"
            );
        }
    }
    // Kitchen (too symmetric for step-optimal search): verdicts on the reference plan's
    // prefixes only.
    let k = repo().join("domains/kitchen");
    for f in [
        "p01-no",
        "p01-impl",
        "p01-glob",
        "p01-impl-glob",
        "p01-impl-glob-attr",
    ] {
        let c = bundled("kitchen", "p01.pddl", Some(f), Some("scene-p01.json"));
        let g = grounded(&c);
        let reference = std::fs::read_to_string(k.join("p01.plan")).expect("plan");
        let acts: Vec<usize> = reference
            .lines()
            .filter(|l| l.trim_start().starts_with('('))
            .filter_map(|l| g.actions.iter().position(|a| a.name == l.trim()))
            .collect();
        assert_eq!(
            acts.len(),
            21,
            "{f}: the reference plan's actions are ground actions"
        );
        let pr: Vec<Vec<usize>> = (0..=acts.len()).map(|n| acts[..n].to_vec()).collect();
        agrees(f, &c, None, &pr);
    }
}
