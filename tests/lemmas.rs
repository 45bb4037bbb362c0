//! The lemma API the TAMP loop uses: ground ids looked up by name, lemmas built from facts
//! (static ones decided when built), added behind activation literals, kept across
//! horizons, retracted, blamed apart from constraints in the "no plan" explanation, and
//! breaking symmetry only for the classes they name. Every test runs on every backend the
//! build has, and the backends agree.

mod common;
use castl::encode::{Answer, Encoder};
use castl::ground::{Fact, Index};
use castl::solve::{self, HorizonSearch as Search, Outcome};
use common::*;

/// Blocksworld p01 (goal: b on a, c on d... a 6-step plan) with "never pick up b while it is
/// on the table" as a lemma: b can then never leave the table.
#[test]
fn a_lemma_holds_across_horizons_and_its_retraction_brings_the_shorter_plan_back() {
    let c = bundled("blocksworld", "p01.pddl", None, None);
    let g = grounded(&c);
    let ix = Index::new(&c.task, &g);
    let pick_b = ix.action_named("pick-up", &["b"]).expect("action");
    assert_eq!(g.actions[pick_b].name, "(pick-up b)");
    let ontable_b = ix.fact_named("ontable", &["b"]).expect("fact");
    assert!(matches!(ontable_b, Fact::Fluent(_)));
    let lemma = ix.lemma(pick_b, &[(ontable_b, true)]).expect("applies");
    let mut firsts = Vec::new();
    for b in backends() {
        let mut e = Encoder::new(&g, outlet(b));
        let k = 3;
        for h in 0..=k {
            assert_eq!(e.check(h), Answer::Unsat, "{b}: horizon {h}");
        }
        let id = e.add_lemma(lemma.clone());
        assert_eq!(e.lemmas_in_force(), [id]);
        for h in k + 1..=k + 5 {
            assert_eq!(
                e.check(h),
                Answer::Unsat,
                "{b}: the lemma fails at horizon {h}"
            );
        }
        e.retract_lemma(id);
        assert!(e.lemmas_in_force().is_empty());
        let first = (0..=8).find(|&h| e.check(h) == Answer::Sat);
        assert_eq!(first, Some(6), "{b}: the shorter plan is back");
        // And the plan it finds is valid.
        let plan = plan_of(&c, &g, &e.plan(6));
        let v = castl::validate::validate(
            &c.task,
            Some(&c.spec),
            &c.scene,
            &plan,
            castl::validate::Options::default(),
        );
        assert!(v.valid, "{b}: {:?}", v.failures);
        firsts.push(first);
    }
    assert!(firsts.windows(2).all(|w| w[0] == w[1]), "backends disagree");
}

#[test]
fn no_plan_names_the_lemma_not_the_goal_nor_a_constraint() {
    let spec = "harmless: always ontable(a) or not ontable(a)\n";
    let c = case(
        &repo().join("domains/blocksworld/domain.pddl"),
        &repo().join("domains/blocksworld/p01.pddl"),
        Some(spec),
        None,
    );
    let g = grounded(&c);
    let ix = Index::new(&c.task, &g);
    let pick_b = ix.action_named("pick-up", &["b"]).expect("action");
    let ontable_b = ix.fact_named("ontable", &["b"]).expect("fact");
    let lemma = ix.lemma(pick_b, &[(ontable_b, true)]).expect("applies");
    let opts = solve::Options {
        max_horizon: 10,
        ..solve::Options::default()
    };
    let mut answers = Vec::new();
    for b in backends() {
        let mut s = Search::new(&g, outlet(b), &opts, &mut |_| {});
        let id = s.encoder.add_lemma(lemma.clone());
        let from = s.first_horizon();
        match s.run(from, &mut |_| {}) {
            Outcome::NoPlan {
                goal_reachable,
                core,
                ..
            } => {
                assert_eq!(
                    goal_reachable,
                    Some(true),
                    "{b}: the goal alone is reachable"
                );
                assert_eq!(core.lemmas, [id], "{b}");
                assert!(core.constraints.is_empty(), "{b}: {:?}", core.constraints);
            }
            other => panic!("{b}: {other:?}"),
        }
        // Retracted, the same search finds the 6-step plan from where it stopped.
        s.encoder.retract_lemma(id);
        let out = s.run(from, &mut |_| {});
        assert!(
            matches!(&out, Outcome::Plan { horizon: 6, .. }),
            "{b}: {out:?}"
        );
        answers.push(out);
    }
    assert!(
        answers.windows(2).all(|w| w[0] == w[1]),
        "backends disagree"
    );
}

#[test]
fn static_facts_are_decided_when_the_lemma_is_built() {
    let c = bundled("kitchen", "p03.pddl", None, None);
    let g = grounded(&c);
    let ix = Index::new(&c.task, &g);
    // `no_gluten_bread` is static: true of bread1, false of bread2.
    assert_eq!(
        ix.fact_named("no_gluten_bread", &["bread1"]),
        Some(Fact::Fixed(true))
    );
    assert_eq!(
        ix.fact_named("no_gluten_bread", &["bread2"]),
        Some(Fact::Fixed(false))
    );
    assert_eq!(ix.fact_named("no_gluten_bread", &["nobody"]), None);
    assert_eq!(
        ix.fact_named("no_gluten_bread", &["bread1", "bread2"]),
        None
    );
    assert_eq!(ix.action_named("fly", &["bread1"]), None);
    let a = ix
        .action_named("make_sandwich", &["sandw1", "bread2", "content2"])
        .expect("action");
    let at_kitchen = ix
        .fact_named("at_kitchen_bread", &["bread2"])
        .expect("fact");
    // A true static literal is dropped; a false one makes the lemma vacuous.
    let kept = ix
        .lemma(
            a,
            &[
                (at_kitchen, true),
                (
                    ix.fact_named("no_gluten_bread", &["bread1"]).expect("f"),
                    true,
                ),
            ],
        )
        .expect("applies");
    assert_eq!(kept.state.len(), 1);
    assert!(
        ix.lemma(
            a,
            &[(
                ix.fact_named("no_gluten_bread", &["bread2"]).expect("f"),
                true
            )]
        )
        .is_none()
    );
}

#[test]
fn a_lemma_turns_symmetry_breaking_off_only_for_the_classes_it_names() {
    let c = bundled("kitchen", "p03.pddl", None, None);
    let g = grounded(&c);
    let classes = castl::ground::symmetry::classes(&g);
    assert!(classes.len() >= 2, "{classes:?}");
    let ix = Index::new(&c.task, &g);
    let sandw1 = c.task.find_object("sandw1").expect("object");
    let hit = classes
        .iter()
        .position(|cl| cl.contains(&sandw1))
        .expect("the sandwiches are interchangeable");
    // Never make sandwich 1 from bread2 and content2 (names the sandwich, a bread and a
    // content portion, so their classes, and only theirs, lose symmetry breaking).
    let a = ix
        .action_named("make_sandwich", &["sandw1", "bread2", "content2"])
        .expect("action");
    let lemma = ix.lemma(a, &[]).expect("applies");
    let named: Vec<usize> = (0..classes.len())
        .filter(|&ci| g.actions[a].args.iter().any(|o| classes[ci].contains(o)))
        .collect();
    assert!(named.contains(&hit));
    let first = |symmetry: bool, b: &str| -> Option<usize> {
        let mut e = Encoder::new(&g, outlet(b));
        if symmetry {
            e.set_symmetry(&classes);
        }
        e.add_lemma(lemma.clone());
        if symmetry {
            let on = e.symmetry_in_force();
            let expect: Vec<usize> = (0..classes.len())
                .filter(|ci| !named.contains(ci))
                .collect();
            assert_eq!(on, expect, "only the named classes lose symmetry breaking");
            assert!(!on.is_empty());
        }
        (0..=14).find(|&h| e.check(h) == Answer::Sat)
    };
    for b in backends() {
        // The answer does not change with symmetry breaking kept for the other classes.
        assert_eq!(first(true, b), first(false, b), "{b}");
        assert!(first(true, b).is_some());
    }
}

/// History lemmas ("never a while the last of these actions was one of those", or "while
/// none of them has been taken yet") are encoded exactly: on random lemma sets over
/// blocksworld p01, the shortest plan the encoding finds has the length a breadth-first
/// search over (state, monitor values) finds, and it keeps every lemma step by step.
#[test]
fn history_lemmas_are_exact_against_a_breadth_first_search() {
    use castl::ground::{Lemma, Since};
    let c = bundled("blocksworld", "p01.pddl", None, None);
    let g = grounded(&c);
    let n = g.actions.len();
    let mut rng = castl::motion::rng::Rng::new(7);
    let mut pick = |k: usize| (rng.range(0.0, k as f64) as usize).min(k - 1);
    let applies = |l: &Lemma, s: &[bool], a: usize, prefix: &[usize]| {
        l.action == a
            && l.state.iter().all(|&(f, v)| s[f as usize] == v)
            && l.since.iter().all(|h| h.holds_after(prefix))
    };
    // Lemmas about the actions of a shortest plan, so that they bite.
    let plain = shortest(&g, 9).expect("p01 has a plan");
    let mut bit = 0;
    for round in 0..40 {
        let mut lemmas = Vec::new();
        for _ in 0..2 + pick(5) {
            let mut among: Vec<usize> = (0..2 + pick(5))
                .map(|k| {
                    if k % 2 == 0 {
                        plain[pick(plain.len())]
                    } else {
                        pick(n)
                    }
                })
                .collect();
            among.sort_unstable();
            among.dedup();
            let last: Vec<usize> = among.iter().copied().filter(|_| pick(2) == 0).collect();
            let since = Since {
                among,
                last,
                or_none: pick(2) == 0,
            };
            let state = if pick(4) == 0 {
                vec![(pick(g.fluents.len()) as u32, pick(2) == 0)]
            } else {
                Vec::new()
            };
            lemmas.push(Lemma {
                action: plain[pick(plain.len())],
                state,
                since: vec![since],
            });
        }
        // Breadth-first over plans, deduplicated by state and monitor values.
        let max = 9;
        let mut frontier: Vec<(Vec<bool>, Vec<usize>)> = vec![(g.init.clone(), Vec::new())];
        let mut seen = std::collections::HashSet::new();
        let mut bfs = None;
        'outer: for depth in 0..=max {
            let mut next = Vec::new();
            for (s, prefix) in &frontier {
                if g.goal.holds(s) {
                    bfs = Some(depth);
                    break 'outer;
                }
                for a in 0..n {
                    if !g.actions[a].pre.holds(s) || lemmas.iter().any(|l| applies(l, s, a, prefix))
                    {
                        continue;
                    }
                    let mut t = s.clone();
                    g.actions[a].apply(&mut t);
                    let mut p = prefix.clone();
                    p.push(a);
                    let monitors: Vec<bool> =
                        lemmas.iter().map(|l| l.since[0].holds_after(&p)).collect();
                    if seen.insert((t.clone(), monitors)) {
                        next.push((t, p));
                    }
                }
            }
            frontier = next;
        }
        bit += usize::from(bfs != Some(plain.len()));
        for b in backends() {
            let mut e = Encoder::new(&g, outlet(b));
            for l in &lemmas {
                e.add_lemma(l.clone());
            }
            let found = (0..=max).find(|&h| e.check(h) == Answer::Sat);
            assert_eq!(found, bfs, "{b}, round {round}: {lemmas:?}");
            if let Some(h) = found {
                let plan = e.plan(h);
                let mut s = g.init.clone();
                for (i, &a) in plan.iter().enumerate() {
                    assert!(
                        !lemmas.iter().any(|l| applies(l, &s, a, &plan[..i])),
                        "{b}, round {round}: step {i} breaks a lemma: {lemmas:?} {plan:?}"
                    );
                    g.actions[a].apply(&mut s);
                }
            }
        }
    }
    assert!(
        bit >= 3,
        "only {bit} of 12 lemma sets changed the shortest plan"
    );
}
