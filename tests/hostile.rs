//! Hostile input, one test per class of the reliability issue: what used to panic, abort,
//! answer wrongly or fail silently now gives a located error with exit 2, or the right
//! answer. Inputs are generated here or live in `tests/hostile/`.

mod common;
use castl::ir::plan::Plan;
use castl::pipeline::{Input, Sources, TaskInputs};
use castl::validate::{Options, validate};
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn castl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("run castl")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A scratch directory of this test process.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("castl-hostile-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("dir");
    d
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p.to_string_lossy().into_owned()
}

const BW: &str = "domains/blocksworld/domain.pddl";
const P01: &str = "domains/blocksworld/p01.pddl";
const P04: &str = "domains/blocksworld/p04.pddl";

// 1. A goal preference under `forall` (80 corpus problems) panicked in validate, solve, plan.

#[test]
fn goal_preferences_under_forall_count_one_violation_per_binding() {
    let hostile = repo().join("tests/hostile/pref-forall.pddl");
    let c = case(&repo().join(BW), &hostile, None, None);
    let empty = Plan::default();
    let v = validate(&c.task, Some(&c.spec), &c.scene, &empty, Options::default());
    assert!(v.valid);
    assert_eq!(v.preferences.len(), 1);
    assert_eq!(v.preferences[0].violations, 0);
    // Picking a up makes `clear a` false: one binding of the preference is violated.
    let g = grounded(&c);
    let ix = castl::ground::Index::new(&c.task, &g);
    let pick_a = ix.action_named("pick-up", &["a"]).expect("action");
    let v = validate(
        &c.task,
        Some(&c.spec),
        &c.scene,
        &g.plan(&c.task, &[pick_a]),
        Options::default(),
    );
    assert_eq!(v.preferences[0].violations, 1, "{:?}", v.preferences);
    for cmd in ["validate", "solve"] {
        let plan = write(&scratch("pref"), "empty.plan", "");
        let mut args = vec![cmd, BW, "tests/hostile/pref-forall.pddl"];
        if cmd == "validate" {
            args.push(&plan);
        }
        let o = castl(&args);
        assert_eq!(o.status.code(), Some(0), "{cmd}: {}", stderr(&o));
    }
}

#[test]
fn every_corpus_preference_problem_validates_an_empty_plan_without_panicking() {
    let Some(root) = corpus() else { return };
    let mut n = 0;
    for pair in pairs(&root.join("03-ipc2006-pddl3")) {
        let mut src = Sources::new();
        let inputs = TaskInputs::files(&pair.domain, Some(&pair.problem), None, None);
        let checked = castl::pipeline::check(&mut src, &inputs);
        if src.diags.has_errors() {
            continue;
        }
        let Some(task) = checked.task() else { continue };
        let spec = checked.spec.clone().expect("spec");
        let r = std::panic::catch_unwind(|| {
            validate(
                &task,
                Some(&spec),
                &checked.scene,
                &Plan::default(),
                Options::default(),
            )
        });
        assert!(r.is_ok(), "{} panics", pair.problem.display());
        n += 1;
    }
    assert!(n >= 80, "only {n} problems checked clean");
}

// 2. Deep nesting aborted every command with a stack overflow.

#[test]
fn deep_nesting_is_a_located_error_and_moderate_nesting_works() {
    let d = scratch("deep");
    for (depth, ok) in [(10_000, false), (100_000, false), (400, true)] {
        let goal = format!("{}(on a b){}", "(and ".repeat(depth), ")".repeat(depth));
        let p = write(
            &d,
            &format!("deep-{depth}.pddl"),
            &format!(
                "(define (problem p) (:domain blocks) (:objects a b - block)\n(:init (clear a) (clear b) (ontable a) (ontable b) (handempty))\n(:goal {goal}))\n"
            ),
        );
        for cmd in ["check", "solve"] {
            let o = castl(&[cmd, BW, &p]);
            let e = stderr(&o);
            if ok {
                assert_eq!(o.status.code(), Some(0), "{cmd} at {depth}: {e}");
            } else {
                assert_eq!(o.status.code(), Some(2), "{cmd} at {depth}: {e}");
                assert!(e.contains("E0003") && e.contains("deeper than 500"), "{e}");
                assert!(
                    e.contains(&format!("deep-{depth}.pddl:3:")),
                    "not located: {e}"
                );
            }
        }
    }
    // Specs: parentheses and `not` chains.
    for (name, text) in [
        (
            "parens",
            format!("never {}handempty{}\n", "(".repeat(1800), ")".repeat(1800)),
        ),
        (
            "nots",
            format!("never {}handempty\n", "not ".repeat(100_000)),
        ),
    ] {
        let s = write(&d, &format!("{name}.spec"), &text);
        let o = castl(&["check", BW, P04, "--spec", &s]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(
            e.contains("E0201") && e.contains("deeper than 100"),
            "{name}: {e}"
        );
    }
}

#[test]
fn every_spec_castl_accepts_round_trips_through_json() {
    let d = scratch("json");
    // The deepest `not` chain accepted, and one more.
    for (k, ok) in [(99usize, true), (100, false), (126, false)] {
        let s = write(
            &d,
            &format!("n{k}.spec"),
            &format!("never {}handempty\n", "not ".repeat(k)),
        );
        let o = castl(&["fmt", &s, "--to", "json"]);
        assert_eq!(o.status.success(), ok, "{k}: {}", stderr(&o));
        if !ok {
            continue;
        }
        let j = write(
            &d,
            &format!("n{k}.json"),
            &String::from_utf8_lossy(&o.stdout),
        );
        let back = castl(&["fmt", &j, "--to", "dsl"]);
        assert!(back.status.success(), "{k}: {}", stderr(&back));
        let again = castl(&["fmt", &s]);
        assert_eq!(
            back.stdout, again.stdout,
            "{k}: DSL -> JSON -> DSL changed the spec"
        );
    }
}

// 3. `--timeout inf`, `nan` or 2^64 panicked (and `plan` left its directory behind).

#[test]
fn unusable_timeouts_are_rejected_before_anything_runs() {
    let temp_dirs = || {
        std::fs::read_dir(std::env::temp_dir())
            .map(|rd| {
                rd.flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with("castl-plan-"))
                    .count()
            })
            .unwrap_or(0)
    };
    let before = temp_dirs();
    for t in ["inf", "nan", "18446744073709551616", "-1", "soon"] {
        let arg = format!("--timeout={t}");
        for cmd in [
            vec!["solve", BW, P04, arg.as_str()],
            vec!["plan", BW, P04, "--planner", "true", arg.as_str()],
        ] {
            let o = castl(&cmd);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{cmd:?}: {e}");
            assert!(e.contains("--timeout") && !e.contains("panicked"), "{e}");
        }
    }
    assert!(
        temp_dirs() <= before,
        "a temporary directory was left behind"
    );
}

// 4-6. Step counts: exact integers, no overflow, memory that follows the horizon, and the
// encoder and the validator reading states alike.

#[test]
fn step_counts_are_exact_integers_with_located_errors() {
    let d = scratch("steps");
    let s = write(&d, "big.spec", "within 9007199254740993 holding(a)\n");
    let o = castl(&["fmt", &s]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("within 9007199254740993 "),
        "{o:?}"
    );
    for (text, what) in [
        ("within 1.5 holding(a)\n", "whole number"),
        ("within -1 holding(a)\n", "negative"),
        ("within 18446744073709551616 holding(a)\n", "too large"),
        ("hold-during 5 2 holding(a)\n", "ends before it starts"),
    ] {
        let s = write(&d, "bad.spec", text);
        let o = castl(&["check", BW, P04, "--spec", &s]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{text}: {e}");
        assert!(e.contains(what) && e.contains("bad.spec:1:"), "{text}: {e}");
    }
    // The largest counts: p04's plan is valid, and solve finds a plan.
    for text in [
        "always-within 18446744073709551615 holding(a), handempty\n",
        "hold-after 18446744073709551615 on(a, e)\n",
        "hold-during 0 18446744073709551615 not on(b, c)\n",
        "hold-during 0 100000000 not on(b, c)\n",
    ] {
        let s = write(&d, "max.spec", text);
        let o = castl(&[
            "validate",
            BW,
            P04,
            "domains/blocksworld/p04.plan",
            "--spec",
            &s,
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{text}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        let o = castl(&["solve", BW, P04, "--spec", &s]);
        assert_eq!(o.status.code(), Some(0), "{text}: {}", stderr(&o));
        let o = castl(&[
            "compile",
            BW,
            P04,
            "--spec",
            &s,
            "--target",
            "smtlib",
            "--horizon",
            "12",
        ]);
        assert_eq!(o.status.code(), Some(0), "{text}: {}", stderr(&o));
        assert!(
            o.stdout.len() < 3_000_000,
            "{text}: {} bytes",
            o.stdout.len()
        );
    }
}

/// The states a plan passes through, from the initial one (the test's own simulation over
/// the ground task).
fn states(g: &castl::ground::Grounded, plan: &[usize]) -> Vec<Vec<bool>> {
    let mut s = g.init.clone();
    let mut out = vec![s.clone()];
    for &a in plan {
        let ga = &g.actions[a];
        let mut next = s.clone();
        for e in ga.effects.iter().filter(|e| !e.add) {
            next[e.fluent as usize] = false;
        }
        for e in ga.effects.iter().filter(|e| e.add) {
            next[e.fluent as usize] = true;
        }
        s = next;
        out.push(s.clone());
    }
    out
}

fn applicable(g: &castl::ground::Grounded, s: &[bool], a: usize) -> bool {
    fn holds(p: &castl::ground::Prop, s: &[bool]) -> bool {
        use castl::ground::Prop;
        match p {
            Prop::True => true,
            Prop::False => false,
            Prop::Lit(f, pos) => s[*f as usize] == *pos,
            Prop::And(xs) => xs.iter().all(|x| holds(x, s)),
            Prop::Or(xs) => xs.iter().any(|x| holds(x, s)),
        }
    }
    holds(&g.actions[a].pre, s)
}

/// Every applicable action sequence of up to `max` steps.
fn all_plans(g: &castl::ground::Grounded, max: usize) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new()];
    let mut frontier = vec![(Vec::new(), g.init.clone())];
    for _ in 0..max {
        let mut next = Vec::new();
        for (plan, s) in &frontier {
            for a in 0..g.actions.len() {
                if applicable(g, s, a) {
                    let mut p: Vec<usize> = plan.clone();
                    p.push(a);
                    let st = states(g, &p).pop().expect("state");
                    out.push(p.clone());
                    next.push((p, st));
                }
            }
        }
        frontier = next;
    }
    out
}

/// The step-counting operators by their definition (PDDL3, the final state persisting after
/// the plan's end), over the truth of one fluent in each state.
fn brute(op: &str, a: u64, b: u64, phi: &[bool], psi: &[bool]) -> bool {
    let n = phi.len() - 1;
    let at = |t: &[bool], i: u64| t[usize::try_from(i).unwrap_or(usize::MAX).min(n)];
    // Past state n every state is state n, so n + 2 consecutive states of any range show
    // everything it can show.
    let k = n + 2;
    match op {
        "within" => (0..=a).take(k).any(|i| at(phi, i)),
        "always-within" => (0..=n as u64)
            .filter(|&i| at(phi, i))
            .all(|i| (i..=i.saturating_add(a)).take(k).any(|j| at(psi, j))),
        "hold-during" => (a..b).take(k).all(|i| at(phi, i)),
        "hold-after" => (a.saturating_add(1)..=u64::MAX).take(k).all(|i| at(phi, i)),
        _ => unreachable!(),
    }
}

/// A goal as the fluents it needs: (predicate, arguments).
type Goal = &'static [(&'static str, &'static [&'static str])];

#[test]
fn step_counting_operators_agree_with_a_brute_force_reading() {
    // Small random 3-block tasks (seeded): every plan up to 5 steps is judged by the
    // validator and by the definition; solve's plan validates and is the shortest the
    // definition allows.
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut rand = move |n: u64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % n
    };
    let towers = [
        "(ontable a) (ontable b) (ontable c) (clear a) (clear b) (clear c)",
        "(ontable a) (on b a) (ontable c) (clear b) (clear c)",
        "(ontable c) (on a c) (on b a) (clear b)",
    ];
    let goals: [(&str, Goal); 4] = [
        ("(on a b)", &[("on", &["a", "b"])]),
        (
            "(and (on a b) (on b c))",
            &[("on", &["a", "b"]), ("on", &["b", "c"])],
        ),
        ("(ontable c)", &[("ontable", &["c"])]),
        ("(on c a)", &[("on", &["c", "a"])]),
    ];
    let d = scratch("diff");
    let mut checked = 0;
    for task in 0..4 {
        let init = towers[rand(towers.len() as u64) as usize];
        let (goal, goal_atoms) = goals[rand(goals.len() as u64) as usize];
        let p = write(
            &d,
            &format!("t{task}.pddl"),
            &format!(
                "(define (problem t{task}) (:domain blocks) (:objects a b c - block)\n(:init {init} (handempty))\n(:goal {goal}))\n"
            ),
        );
        for (op, args) in [
            ("within", vec![(0, 0), (1, 0), (3, 0), (99, 0)]),
            ("always-within", vec![(0, 0), (1, 0), (2, 0), (u64::MAX, 0)]),
            (
                "hold-during",
                vec![(0, 0), (0, 1), (0, 2), (1, 3), (2, 9), (0, u64::MAX)],
            ),
            ("hold-after", vec![(0, 0), (1, 0), (3, 0), (u64::MAX, 0)]),
        ] {
            for (a, b) in args {
                let (phi, psi) = ("clear(b)", "handempty");
                let text = match op {
                    "always-within" => format!("{op} {a} holding(a), {psi}\n"),
                    "hold-during" => format!("{op} {a} {b} {phi}\n"),
                    _ => format!("{op} {a} {phi}\n"),
                };
                let c = case(&repo().join(BW), Path::new(&p), Some(&text), None);
                let g = grounded(&c);
                let ix = castl::ground::Index::new(&c.task, &g);
                let fluent = |pred: &str, args: &[&str]| match ix.fact_named(pred, args) {
                    Some(castl::ground::Fact::Fluent(f)) => Some(f as usize),
                    _ => None,
                };
                let (f1, f2) = match op {
                    "always-within" => (fluent("holding", &["a"]), fluent("handempty", &[])),
                    _ => (fluent("clear", &["b"]), fluent("clear", &["b"])),
                };
                let goal_ok = |s: &[bool]| {
                    goal_atoms
                        .iter()
                        .all(|(pred, args)| match ix.fact_named(pred, args) {
                            Some(castl::ground::Fact::Fluent(f)) => s[f as usize],
                            Some(castl::ground::Fact::Fixed(v)) => v,
                            None => false,
                        })
                };
                let mut shortest: Option<usize> = None;
                for plan in all_plans(&g, 5) {
                    let st = states(&g, &plan);
                    let truth = |f: Option<usize>| -> Vec<bool> {
                        st.iter().map(|s| f.is_some_and(|f| s[f])).collect()
                    };
                    let want = brute(op, a, b, &truth(f1), &truth(f2));
                    let v = validate(
                        &c.task,
                        Some(&c.spec),
                        &c.scene,
                        &g.plan(&c.task, &plan),
                        Options { all: true },
                    );
                    let constraint_failed = v.failures.iter().any(|f| f.constraint.is_some());
                    assert_eq!(
                        !constraint_failed, want,
                        "{text} on t{task}, plan {plan:?}: {:?}",
                        v.failures
                    );
                    if want && goal_ok(st.last().expect("state")) {
                        shortest = Some(shortest.map_or(plan.len(), |s: usize| s.min(plan.len())));
                    }
                    checked += 1;
                }
                let out = castl::solve::solve(
                    &g,
                    castl::back::sat::SatOutlet::new(None),
                    &castl::solve::Options {
                        max_horizon: 5,
                        ..Default::default()
                    },
                    &mut |_| {},
                );
                match out {
                    castl::solve::Outcome::Plan { actions, .. } => {
                        let v = validate(
                            &c.task,
                            Some(&c.spec),
                            &c.scene,
                            &g.plan(&c.task, &actions),
                            Options::default(),
                        );
                        assert!(
                            v.valid,
                            "{text} on t{task}: solve's plan {actions:?} fails: {:?}",
                            v.failures
                        );
                        assert_eq!(Some(actions.len()), shortest, "{text} on t{task}");
                    }
                    other => assert_eq!(shortest, None, "{text} on t{task}: {other:?}"),
                }
            }
        }
    }
    assert!(checked > 5_000, "only {checked} plans enumerated");
}

// 7. Two problems, or a combined file with a PROBLEM argument: exit 2 with nothing said.

#[test]
fn more_than_one_problem_is_a_located_error_for_every_command() {
    for (d, p) in [
        (BW, "tests/hostile/two-problems.pddl"),
        ("tests/hostile/both.pddl", P04),
    ] {
        let plan = "domains/blocksworld/p04.plan";
        let dir = scratch("two");
        let out = dir.join("o").to_string_lossy().into_owned();
        for cmd in [
            vec!["solve", d, p],
            vec!["validate", d, p, plan],
            vec!["compile", d, p, "--target", "smtlib", "--horizon", "1"],
            vec!["compile", d, p, "--target", "pddl", "-o", &out],
            vec!["plan", d, p, "--planner", "true"],
        ] {
            let o = castl(&cmd);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{cmd:?}: {e}");
            assert!(
                e.contains("E0008") && e.contains("2 problems"),
                "{cmd:?}: {e}"
            );
            assert!(e.contains(".pddl:"), "not located: {e}");
        }
    }
    // The library says the same.
    let mut src = Sources::new();
    let inputs = TaskInputs {
        domain: Input::path(repo().join(BW)),
        problem: Some(Input::path(repo().join("tests/hostile/two-problems.pddl"))),
        spec: None,
        scene: None,
    };
    assert!(castl::pipeline::prepare(&mut src, &inputs).is_none());
    assert!(src.diags.has_errors());
    let _ = P01;
}
