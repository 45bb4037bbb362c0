//! What `castl solve` adds to the bare encoding, and that it changes no answer: symmetry
//! breaking over interchangeable objects, and the LM-cut lower bound the sequential search
//! starts from.

mod common;
use castl::back::sat::SatOutlet;
use castl::encode::{Answer, Encoder, Semantics};
use castl::ground::{Grounded, bound::lower_bound, symmetry::classes};
use castl::ir::FormulaDisplay;
use castl::validate::{Options, validate};
use common::*;

/// The classes, by object name.
fn class_names(c: &Case, g: &Grounded) -> Vec<String> {
    let fd = FormulaDisplay::for_task(&c.task);
    classes(g)
        .iter()
        .map(|cl| {
            let v: Vec<&str> = cl.iter().map(|&o| fd.object_name(o)).collect();
            v.join(" ")
        })
        .collect()
}

/// The first horizon with a plan, with or without symmetry breaking; the plan is validated.
fn first_plan(c: &Case, g: &Grounded, sem: Semantics, symmetry: bool, max: usize) -> Option<usize> {
    let mut e = Encoder::new(g, SatOutlet::new(None));
    e.set_semantics(sem);
    if symmetry {
        e.set_symmetry(&classes(g));
    }
    let h = (0..=max).find(|&h| e.check(h) == Answer::Sat)?;
    let plan = plan_of(c, g, &e.plan(h));
    let v = validate(&c.task, Some(&c.spec), &c.scene, &plan, Options::default());
    assert!(v.valid, "invalid plan at horizon {h}: {:?}", v.failures);
    Some(h)
}

fn kitchen(p: &str, spec: Option<&str>) -> Case {
    // The scene names p01's objects.
    let scene = (spec.is_some() && p == "p01.pddl").then_some("scene-p01.json");
    bundled("kitchen", p, spec, scene)
}

#[test]
fn interchangeable_objects_are_found_and_attributes_tell_them_apart() {
    let c = kitchen("p01.pddl", None);
    assert_eq!(
        class_names(&c, &grounded(&c)),
        [
            "child2 child6",
            "bread1 bread3 bread4 bread6",
            "bread2 bread5",
            "content1 content2 content4 content5",
            "content3 content6",
            "tray1 tray2",
            "sandw1 sandw2 sandw3 sandw4 sandw5 sandw6 sandw7 sandw8",
        ]
    );
    // The spec reads the trays' colours and the children's ages: those objects are no longer
    // interchangeable, while breads, contents and sandwiches still are.
    let c = kitchen("p01.pddl", Some("p01-impl-glob-attr"));
    assert_eq!(
        class_names(&c, &grounded(&c)),
        [
            "bread1 bread3 bread4 bread6",
            "bread2 bread5",
            "content1 content2 content4 content5",
            "content3 content6",
            "sandw1 sandw2 sandw3 sandw4 sandw5 sandw6 sandw7 sandw8",
        ]
    );
    // Blocksworld blocks sit in different places: nothing is interchangeable.
    let bw = repo().join("domains/blocksworld");
    let c = case(&bw.join("domain.pddl"), &bw.join("p04.pddl"), None, None);
    assert!(class_names(&c, &grounded(&c)).is_empty());
}

#[test]
fn symmetry_breaking_keeps_every_shortest_horizon() {
    // Sequential and step-optimal on the small kitchen task, with and without a spec.
    for spec in [None, Some("p01-glob")] {
        let c = kitchen("p03.pddl", spec);
        let g = grounded(&c);
        assert!(!classes(&g).is_empty());
        let with = first_plan(&c, &g, Semantics::Sequential, true, 20);
        let without = first_plan(&c, &g, Semantics::Sequential, false, 20);
        assert_eq!(with, without, "kitchen p03 {spec:?}");
        assert_eq!(with, Some(11), "kitchen p03 {spec:?}");
    }
    // Parallel steps on the IPC childsnack tasks.
    let mut cases = vec![kitchen("p01.pddl", None), kitchen("p02.pddl", None)];
    if let Some(root) = corpus() {
        for i in 3..=5 {
            cases.push(childsnack(&root, i));
        }
    }
    for c in &cases {
        let g = grounded(c);
        let with = first_plan(c, &g, Semantics::ForallStep, true, 40);
        let without = first_plan(c, &g, Semantics::ForallStep, false, 40);
        assert!(with.is_some());
        assert_eq!(with, without);
    }
}

#[test]
fn the_lower_bound_never_exceeds_the_optimum() {
    let bw = repo().join("domains/blocksworld");
    let mut cases: Vec<(String, Case, usize)> = [("p01", 6), ("p04", 12), ("p10", 20)]
        .into_iter()
        .map(|(p, n)| {
            let c = case(
                &bw.join("domain.pddl"),
                &bw.join(format!("{p}.pddl")),
                None,
                None,
            );
            (p.to_string(), c, n)
        })
        .collect();
    cases.push(("kitchen p01".into(), kitchen("p01.pddl", None), 21));
    cases.push(("kitchen p03".into(), kitchen("p03.pddl", None), 11));
    if let Some(root) = corpus() {
        for i in 1..=35 {
            if let (c, Some(n)) = ipc_blocksworld(&root, i) {
                cases.push((format!("blocksworld instance-{i}"), c, n));
            }
        }
        for (i, n) in [(1, 21), (2, 20), (3, 24), (4, 23), (5, 27)] {
            cases.push((format!("childsnack instance-{i}"), childsnack(&root, i), n));
        }
    }
    let mut exact = 0;
    for (name, c, optimal) in &cases {
        let lb = lower_bound(&grounded(c)).expect("reachable");
        assert!(
            lb <= *optimal,
            "{name}: bound {lb} above the optimum {optimal}"
        );
        // Every task here needs some action, and LM-cut sees at least one landmark.
        assert!(lb > 0, "{name}: no bound");
        // Childsnack: the state equation counts three actions per child (make, put on a
        // tray, serve), where LM-cut alone saw 11 or 12 of 20 to 27, and LM-cut's landmarks
        // as constraints add the tray moves: operator counting is the optimum there.
        if name.starts_with("childsnack") || name == "kitchen p01" {
            assert_eq!(lb, *optimal, "{name}: bound {lb}, optimum {optimal}");
        }
        exact += usize::from(lb == *optimal);
    }
    // Not a formality: the bound is often the optimum itself (p01: 6 of 6).
    assert!(exact >= 1, "the bound met no optimum");
}

#[test]
fn an_unreachable_goal_has_no_bound_and_solve_explains() {
    // Kitchen p03 without bread: no sandwich can be made, the goal is out of reach.
    let k = repo().join("domains/kitchen");
    let text: String = std::fs::read_to_string(k.join("p03.pddl"))
        .expect("p03")
        .lines()
        .filter(|l| !l.contains("(at_kitchen_bread"))
        .map(|l| format!("{l}\n"))
        .collect();
    let dir = std::env::temp_dir().join(format!("castl-search-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join("p03-no-bread.pddl");
    std::fs::write(&p, text).expect("write");
    let c = case(&k.join("domain.pddl"), &p, None, None);
    assert_eq!(lower_bound(&grounded(&c)), None);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
        .arg("solve")
        .arg(k.join("domain.pddl"))
        .arg(&p)
        .args(["--max-horizon", "8"])
        .output()
        .expect("castl runs");
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the goal alone is not reachable within 8 steps"),
        "{err}"
    );
}

/// The truth of a ground formula in a state.
fn holds(g: &castl::ground::Prop, s: &[bool]) -> bool {
    use castl::ground::Prop;
    match g {
        Prop::True => true,
        Prop::False => false,
        Prop::Lit(f, pos) => s[*f as usize] == *pos,
        Prop::And(xs) => xs.iter().all(|x| holds(x, s)),
        Prop::Or(xs) => xs.iter().any(|x| holds(x, s)),
    }
}

#[test]
fn mutexes_are_the_classic_pairs_and_no_reached_state_breaks_one() {
    let bw = repo().join("domains/blocksworld");
    let kitchen_p03 = kitchen("p03.pddl", None);
    let cases = [
        case(&bw.join("domain.pddl"), &bw.join("p04.pddl"), None, None),
        kitchen_p03,
    ];
    for (i, c) in cases.iter().enumerate() {
        let g = grounded(c);
        let m = castl::ground::mutex::mutexes(&g);
        assert!(!m.is_empty());
        let name = |f: u32| g.fluent_names[f as usize].as_str();
        let has = |a: &str, b: &str| {
            m.iter()
                .any(|&(p, q)| (name(p), name(q)) == (a, b) || (name(p), name(q)) == (b, a))
        };
        if i == 0 {
            // Blocksworld's textbook invariants.
            assert!(has("holding_b", "handempty"));
            assert!(has("holding_b", "clear_b"));
            assert!(has("on_a_b", "clear_b"));
            assert!(has("on_a_b", "on_c_b"));
            assert!(has("on_a_b", "ontable_a"));
            // Two clear blocks are no mutex.
            assert!(!has("clear_a", "clear_b"));
        } else {
            // A sandwich is made once: it does not exist and sit in the kitchen at once.
            assert!(has("notexist_sandw1", "at_kitchen_sandwich_sandw1"));
        }
        // Sound: every state along the shortest plan holds no mutex pair.
        let plan = shortest(&g, 20).expect("plan");
        let mut s = g.init.clone();
        for a in std::iter::once(None).chain(plan.iter().map(Some)) {
            if let Some(&a) = a {
                let act = &g.actions[a];
                let before = s.clone();
                for e in act.effects.iter().filter(|e| !e.add) {
                    if holds(&e.cond, &before) {
                        s[e.fluent as usize] = false;
                    }
                }
                for e in act.effects.iter().filter(|e| e.add) {
                    if holds(&e.cond, &before) {
                        s[e.fluent as usize] = true;
                    }
                }
            }
            for &(p, q) in &m {
                assert!(
                    !(s[p as usize] && s[q as usize]),
                    "{} and {}",
                    name(p),
                    name(q)
                );
            }
        }
    }
}

#[test]
fn castl_solve_finds_the_same_optimum_with_and_without_symmetry_breaking() {
    let k = repo().join("domains/kitchen");
    for extra in [&[][..], &["--no-symmetry"][..]] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
            .arg("solve")
            .arg(k.join("domain.pddl"))
            .arg(k.join("p03.pddl"))
            .args(extra)
            .output()
            .expect("castl runs");
        let text = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{extra:?}: {text}");
        assert!(
            text.contains("; cost = 11 (unit cost)"),
            "{extra:?}: {text}"
        );
        assert!(
            text.contains("horizon 11 (step-optimal)"),
            "{extra:?}: {text}"
        );
    }
}

#[test]
fn castl_solve_matches_the_optimal_plans_of_other_domains() {
    // cpddl's optimal plans, unit-cost domains, the instances castl solves in about a second
    // (release): ADL (elevators), `:vars` and negative preconditions (mprime), no
    // requirements (movie), and the IPC-2006 propositional domains.
    let Some(root) = corpus() else { return };
    let dir = root.join("04-validator/cpddl-test-optimal-plans");
    let mut cases: Vec<(&str, String)> = Vec::new();
    for p in ["prob01", "prob02", "prob03"] {
        cases.push(("ipc1998-movie", p.into()));
    }
    for p in ["prob01", "prob02", "prob03", "prob04"] {
        cases.push(("ipc1998-mprime", p.into()));
    }
    for p in [
        "s1-0", "s1-1", "s1-2", "s1-3", "s1-4", "s2-0", "s2-1", "s2-2",
    ] {
        cases.push(("ipc2000-elevators-adl", p.into()));
    }
    for i in 1..=4 {
        cases.push(("ipc2006-rovers-propositional", format!("p0{i}")));
    }
    for i in 1..=5 {
        cases.push(("ipc2006-storage-propositional", format!("p0{i}")));
        cases.push(("ipc2006-tpp-propositional", format!("p0{i}")));
    }
    for i in 1..=2 {
        cases.push(("ipc2006-trucks-propositional", format!("p0{i}")));
    }
    // Each side of the portfolio on its own: the SAT horizon search and A* with LM-cut.
    for backend in ["sat", "search"] {
        for (d, p) in &cases {
            let optimal = plan_length(&dir.join(d).join(format!("{p}.plan"))).expect("plan");
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
                .arg("solve")
                .arg(dir.join(d).join("domain.pddl"))
                .arg(dir.join(d).join(format!("{p}.pddl")))
                .args(["--max-horizon", "40", "--backend", backend])
                .output()
                .expect("castl runs");
            let text = String::from_utf8_lossy(&out.stdout);
            assert_eq!(out.status.code(), Some(0), "{backend} {d} {p}: {text}");
            let want = format!("; castl: {backend}, horizon {optimal} (step-optimal)");
            assert!(
                text.contains(&want),
                "{backend} {d} {p}: want {optimal} steps, got {text}"
            );
        }
    }
}
