//! Hostile input, one test per class of the reliability issue: what used to panic, abort,
//! answer wrongly or fail silently now gives a located error with exit 2, or the right
//! answer. Inputs are generated here or live in `tests/hostile/`.

mod common;
use castl::ir::plan::Plan;
use castl::pipeline::{Input, Sources, TaskInputs};
use castl::validate::{Options, validate};
use common::*;
use std::path::Path;
use std::process::Command;

/// A scratch directory of this test process, removed when the test ends.
fn scratch(tag: &str) -> TempDir {
    tempdir(&format!("hostile-{tag}"))
}

/// `body` inside `n` nested `exists`, over `?v0` (innermost) to `?v{n-1}` of type `ty`.
fn nested_exists(n: usize, ty: &str, body: String) -> String {
    (0..n).fold(body, |g, i| format!("(exists (?v{i} - {ty}) {g})"))
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p.to_string_lossy().into_owned()
}

/// How many `castl plan` temporary directories exist now.
fn plan_dirs() -> usize {
    std::fs::read_dir(std::env::temp_dir())
        .map(|rd| {
            rd.flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with("castl-plan-"))
                .count()
        })
        .unwrap_or(0)
}

/// Checks a spec text (in a file under `d`) against blocksworld p04: it must be rejected
/// (exit 2), and the stderr is returned.
fn rejected_spec(d: &Path, name: &str, text: &str) -> String {
    let s = write(d, name, text);
    let o = castl(&["check", BW, P04, "--spec", &s]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{text}: {e}");
    e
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
        let d = scratch("pref");
        let plan = write(&d, "empty.plan", "");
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
        let e = rejected_spec(&d, &format!("{name}.spec"), &text);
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
    let temp_dirs = plan_dirs;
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
        let e = rejected_spec(&d, "bad.spec", text);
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
                let out = castl::solve::shortest(
                    &g,
                    castl::back::sat::SatOutlet::new(None),
                    &castl::solve::Options {
                        max_horizon: 5,
                        ..Default::default()
                    },
                    &mut |_| {},
                );
                let sat = match out {
                    castl::solve::Outcome::Plan { actions, .. } => Ok(actions),
                    other => Err(format!("{other:?}")),
                };
                // castl's heuristic search reads the same operators from the compiled
                // task's clock: A* and the satisficing search, run to their end, agree.
                let compiled = castl::back::classical::lower(&g);
                let ctl = castl::search::Control {
                    max_len: Some(5),
                    ..Default::default()
                };
                let searched = |found: castl::search::Found| match found {
                    castl::search::Found::Plan(actions) => Ok(actions),
                    other => Err(format!("{other:?}")),
                };
                let a_star = searched(castl::search::optimal(&compiled, &ctl).0);
                let any = searched(castl::search::satisficing(&compiled, &ctl, &mut |_, _| {}).0);
                for (who, found) in [("solve", sat), ("A*", a_star), ("satisficing", any)] {
                    match found {
                        Ok(actions) => {
                            let v = validate(
                                &c.task,
                                Some(&c.spec),
                                &c.scene,
                                &g.plan(&c.task, &actions),
                                Options::default(),
                            );
                            assert!(
                                v.valid,
                                "{text} on t{task}: {who}'s plan {actions:?} fails: {:?}",
                                v.failures
                            );
                            assert_eq!(Some(actions.len()), shortest, "{who}: {text} on t{task}");
                        }
                        Err(other) => {
                            assert_eq!(shortest, None, "{who}: {text} on t{task}: {other}")
                        }
                    }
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

// 8. Duplicate JSON keys were last-wins without a word.

#[test]
fn a_json_key_given_twice_is_an_error_in_specs_and_scenes() {
    let d = scratch("dup");
    let s = write(
        &d,
        "dup.json",
        r#"{"constraints": [{"label": "keep-a-off-b", "never": {"atom": ["on","a","b"]}}], "constraints": []}"#,
    );
    let o = castl(&["check", BW, P04, "--spec", &s]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("E0202")
            && e.contains("`constraints` is given twice")
            && e.contains("dup.json:1:81"),
        "{e}"
    );
    let sc = write(
        &d,
        "scene.json",
        r#"{"objects": {"a": {"color": "red", "color": "blue"}}}"#,
    );
    let o = castl(&["check", BW, P04, "--scene", &sc]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("E0206") && e.contains("`color` is given twice"),
        "{e}"
    );
    // The same key in two objects is fine.
    let ok = write(
        &d,
        "ok.json",
        r#"{"objects": {"a": {"color": "red"}, "b": {"color": "blue"}}}"#,
    );
    let o = castl(&["check", BW, P04, "--scene", &ok]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

// 9. File kinds guessed from the text; BOMs and CR-only line endings.

#[test]
fn boms_and_cr_only_line_endings_read_as_editors_read_them() {
    let d = scratch("cr");
    let domain = std::fs::read_to_string(repo().join(BW)).expect("domain");
    let cr = write(&d, "cr.pddl", &domain.replace('\n', "\r"));
    let bom = write(&d, "bom.pddl", &format!("\u{feff}{domain}"));
    for f in [&cr, &bom] {
        let o = castl(&["fmt", f]);
        assert_eq!(o.status.code(), Some(0), "{f}: {}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).starts_with("(define (domain blocks)"));
    }
    // A mistake in a CR-only file is placed on its own line.
    let broken = write(
        &d,
        "broken.pddl",
        &domain
            .replace('\n', "\r")
            .replace("(holding ?x)\r", "(holdin ?x)\r"),
    );
    let o = castl(&["check", &broken]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("broken.pddl:1:"), "every error on line 1: {e}");
    // Plans with a BOM, CR-only or CRLF endings.
    for (name, text) in [
        ("bom.plan", "\u{feff}(pick-up b)\n(stack b a)\n"),
        ("cr.plan", "(pick-up b)\r(stack b a)\r"),
        ("crlf.plan", "(pick-up b)\r\n(stack b a)\r\n"),
    ] {
        let p = write(&d, name, text);
        let o = castl(&["validate", BW, P01, &p, "--format", "json"]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("\"steps\": 2"), "{name}: {out} {}", stderr(&o));
        let bad = write(&d, name, &text.replace("(stack b a)", "(fly b a)"));
        let o = castl(&["validate", BW, P01, &bad]);
        assert!(
            stderr(&o).contains(&format!("{name}:2:")),
            "{name}: {}",
            stderr(&o)
        );
    }
}

// 10. `-o` naming an input overwrote it; two outputs were not all-or-none.

#[test]
fn no_output_overwrites_an_input_and_outputs_are_all_or_none() {
    let d = scratch("lost");
    let dom = write(
        &d,
        "domain.pddl",
        &std::fs::read_to_string(repo().join(BW)).expect("d"),
    );
    let prob = write(
        &d,
        "problem.pddl",
        &std::fs::read_to_string(repo().join(P04)).expect("p"),
    );
    let spec = write(&d, "s.spec", "never on(a, b)\n");
    let alias = d.join("alias.pddl");
    let _ = std::fs::remove_file(&alias);
    std::os::unix::fs::symlink(&prob, &alias).expect("symlink");
    let before: Vec<String> = [&dom, &prob, &spec]
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("read"))
        .collect();
    let dir = d.to_string_lossy().into_owned();
    let alias = alias.to_string_lossy().into_owned();
    for cmd in [
        vec!["solve", &dom, &prob, "-o", &prob],
        vec!["solve", &dom, &prob, "--spec", &spec, "-o", &spec],
        vec![
            "compile",
            &dom,
            &prob,
            "--target",
            "smtlib",
            "--horizon",
            "2",
            "-o",
            &dom,
        ],
        vec!["compile", &dom, &prob, "--target", "pddl", "-o", &dir],
        vec!["compile", &dom, &prob, "--target", "pddl3", "-o", &dir],
        vec!["fmt", &alias, "--domain", &dom, "-o", &prob],
    ] {
        let o = castl(&cmd);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {e}");
        assert!(e.contains("refusing to write"), "{cmd:?}: {e}");
    }
    let after: Vec<String> = [&dom, &prob, &spec]
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("read"))
        .collect();
    assert_eq!(before, after, "an input changed");
    // problem.pddl unwritable (a directory there): domain.pddl is not replaced either.
    let out = scratch("pair");
    std::fs::write(out.join("domain.pddl"), "old").expect("w");
    std::fs::create_dir_all(out.join("problem.pddl")).expect("dir");
    let o = castl(&[
        "compile",
        BW,
        P04,
        "--target",
        "pddl",
        "-o",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("domain.pddl")).expect("r"),
        "old"
    );
    let leftovers = std::fs::read_dir(&*out).expect("ls").count();
    assert_eq!(leftovers, 2, "a temporary file was left behind");
}

// 11. SIGINT/SIGTERM to `castl plan` left the planner running and its directory behind.

#[test]
fn a_signal_stops_the_planner_and_removes_the_directory() {
    let marker = format!("sleep 30.{}", std::process::id());
    let dirs = plan_dirs;
    let before = dirs();
    let mut child = Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args(["plan", BW, P01, "--planner", &marker])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait until the planner runs.
    let running = || {
        Command::new("pgrep")
            .args(["-f", &marker])
            .output()
            .is_ok_and(|o| !o.stdout.is_empty())
    };
    let t0 = std::time::Instant::now();
    while !running() && t0.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert!(running(), "the planner never started");
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130));
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(!running(), "the planner outlived castl");
    assert!(dirs() <= before, "the temporary directory was left behind");
}

// 12. Work without bounds: the deadline holds while grounding, and too large is an error.

#[test]
fn grounding_keeps_the_deadline_and_a_budget() {
    let d = scratch("work");
    // Eleven nested `exists` over five blocks whose body reads every variable (a chain of
    // equalities): 48.8 million expansions, each decided without a fluent, so the time goes
    // and the memory stays small. (A body that reads none of them is ground once: below.)
    let chain: Vec<String> = (1..=10).map(|i| format!("(= ?v{} ?v{i})", i - 1)).collect();
    let goal = nested_exists(11, "block", format!("(and {} (on a e))", chain.join(" ")));
    let p = write(
        &d,
        "ex11.pddl",
        &format!(
            "(define (problem deep) (:domain blocks) (:objects b e a c d - block)\n(:init (clear d) (clear c) (ontable d) (ontable a) (on c e) (on e b) (on b a) (handempty))\n(:goal (and {goal} (on a e))))\n"
        ),
    );
    let t0 = std::time::Instant::now();
    let o = castl(&["solve", BW, &p, "--timeout", "2"]);
    let secs = t0.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("time limit"), "{}", stderr(&o));
    // Generous: the machine may be loaded; the point is that it stops, not how fast.
    assert!(secs < 20.0, "took {secs:.1} s under --timeout 2");
    // A 4-ary action over 40 objects: 2.5 million groundings of each schema.
    let objs: Vec<String> = (0..40).map(|i| format!("o{i}")).collect();
    let dom = write(
        &d,
        "d4.pddl",
        "(define (domain four) (:requirements :strips)\n (:predicates (r ?a ?b ?c ?d) (mark ?a) (done))\n (:action link :parameters (?a ?b ?c ?d) :precondition (and (mark ?a) (mark ?b) (mark ?c) (mark ?d)) :effect (r ?a ?b ?c ?d))\n (:action finish :parameters (?a ?b ?c ?d) :precondition (r ?a ?b ?c ?d) :effect (done)))\n",
    );
    let prob = write(
        &d,
        "p4.pddl",
        &format!(
            "(define (problem p) (:domain four) (:objects {}) (:init {}) (:goal (done)))\n",
            objs.join(" "),
            objs.iter()
                .map(|o| format!("(mark {o})"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
    );
    let o = castl(&[
        "compile",
        &dom,
        &prob,
        "--target",
        "smtlib",
        "--horizon",
        "1",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("E0011") && e.contains("too large") && e.contains("d4.pddl:"),
        "{e}"
    );
    // Six parameters the precondition leaves free over 30 objects: 729 million bindings,
    // each found before any becomes an action. Held, they filled 24 GB and the process was
    // killed; each now costs its bytes, so the budget stops it (at about 0.8 GB). Run under a
    // 4 GB address-space limit where the shell can set one, so that a regression fails here
    // instead of taking the machine.
    let dom = write(
        &d,
        "d6.pddl",
        "(define (domain six) (:requirements :strips)\n (:predicates (p ?a ?b ?c ?d ?e ?f) (q ?a))\n (:action go :parameters (?a ?b ?c ?d ?e ?f) :precondition (q ?a) :effect (p ?a ?b ?c ?d ?e ?f)))\n",
    );
    let objs: Vec<String> = (0..30).map(|i| format!("o{i}")).collect();
    let prob = write(
        &d,
        "p6.pddl",
        &format!(
            "(define (problem p) (:domain six) (:objects {}) (:init {}) (:goal (p o1 o2 o3 o4 o5 o6)))\n",
            objs.join(" "),
            objs.iter()
                .map(|o| format!("(q {o})"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
    );
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4000000 2>/dev/null; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_castl"))
        .args(["solve", &dom, &prob])
        .output()
        .expect("run castl under sh");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("E0011") && e.contains("grounding budget") && e.contains("d6.pddl:3:"),
        "{e}"
    );
}

#[test]
fn quantifiers_whose_body_reads_none_of_their_variables_are_ground_once() {
    let d = scratch("vacuous");
    // Twelve nested `exists` over five blocks around `(on a e)`: expanded, 244 million copies
    // of one atom (the process aborted at a 6 GB allocation limit, and ten levels took 950
    // MB); each one changes nothing, as the five blocks are there. Under a `forall` too, and
    // beside one that reads its variable.
    let mut goal = nested_exists(12, "block", "(on a e)".to_string());
    for i in 0..4 {
        goal = format!("(forall (?w{i} - block) {goal})");
    }
    goal = format!("(exists (?x - block) (and (on ?x e) {goal}))");
    let p = write(
        &d,
        "ex12.pddl",
        &format!(
            "(define (problem deep) (:domain blocks) (:objects b e a c d - block)\n(:init (clear d) (clear c) (ontable d) (ontable a) (on c e) (on e b) (on b a) (handempty))\n(:goal {goal}))\n"
        ),
    );
    let o = castl(&["solve", BW, &p, "--timeout", "20"]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.contains("Plan valid"), "{out}");
    // The validator binds what the body reads too: a plan that misses the goal is judged at
    // once (it took minutes on the last state).
    let bad = write(&d, "bad.plan", "(pick-up d)\n");
    let o = castl(&["validate", BW, &p, &bad]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stdout(&o).contains("goal not satisfied"), "{}", stdout(&o));
    // The same in a spec (an LLM may write it): `check` counts the bindings instead of
    // listing them (it held every byte of the machine), grounding and the validator bind
    // what the body reads.
    let mut f = "holding(a)".to_string();
    for i in 0..12 {
        f = format!("exists ?v{i}: block . {f}");
    }
    let spec = write(&d, "deep.spec", &format!("never ({f})\n"));
    let o = castl(&["check", BW, P04, "--spec", &spec]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("quantifier ?v0 - block: 244140625 bindings"),
        "{}",
        stdout(&o)
    );
    // Past the budget a filter is not read, so the count is an upper bound, and says so.
    let mut g = "exists ?v0: block where ?v0 != a . holding(?v0)".to_string();
    for i in 1..12 {
        g = format!("exists ?v{i}: block . {g}");
    }
    let filtered = write(&d, "filtered.spec", &format!("never ({g})\n"));
    let o = castl(&["check", BW, P04, "--spec", &filtered]);
    assert!(
        stdout(&o).contains("quantifier ?v0 - block: at most 244140625 bindings"),
        "{}",
        stdout(&o)
    );
    let o = castl(&["check", BW, P04, "--spec", &filtered, "--format", "json"]);
    assert!(stdout(&o).contains("\"at_most\": true"), "{}", stdout(&o));
    // p04 under a spec that forbids holding a: no plan (exit 1), its plan rejected (1).
    let judged = |spec: &str| {
        let solved = castl(&["solve", BW, P04, "--spec", spec, "--timeout", "20"]);
        assert_eq!(solved.status.code(), Some(1), "{}", stderr(&solved));
        assert!(stderr(&solved).contains("no plan"), "{}", stderr(&solved));
        let plan = "domains/blocksworld/p04.plan";
        let checked = castl(&["validate", BW, P04, plan, "--spec", spec]);
        assert_eq!(checked.status.code(), Some(1), "{}", stderr(&checked));
        assert!(
            stdout(&checked).contains("violated"),
            "{}",
            stdout(&checked)
        );
        solved
    };
    judged(&spec);
    // Twelve prefix variables the constraint never reads (W0203 says so): one instance, not
    // 244 million (solve and validate aborted at a 4 GB allocation limit).
    let vars: Vec<String> = (0..12).map(|i| format!("?p{i}")).collect();
    let spec = write(
        &d,
        "prefix.spec",
        &format!("forall {}: block . never holding(a)\n", vars.join(", ")),
    );
    let o = judged(&spec);
    assert!(stderr(&o).contains("W0203"), "{}", stderr(&o));
    // Ten prefix variables that the body reads: 9.8 million instances, more than any backend
    // takes (solve ran out of memory). Grounding stops at two million, at the constraint.
    let letters = ["?a", "?b", "?c", "?d", "?e", "?f", "?g", "?h", "?i", "?j"];
    let ons: Vec<String> = letters
        .chunks(2)
        .map(|p| format!("on({}, {})", p[0], p[1]))
        .collect();
    let spec = write(
        &d,
        "wide.spec",
        &format!(
            "forall {}: block . never ({})\n",
            letters.join(", "),
            ons.join(" and ")
        ),
    );
    // Exit 2, E0011 at the constraint.
    let too_many = |o: &std::process::Output, at: &str| {
        let e = stderr(o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("E0011") && e.contains("more than 2000000 instances") && e.contains(at),
            "{e}"
        );
    };
    too_many(
        &castl(&["solve", BW, P04, "--spec", &spec]),
        "wide.spec:1:1",
    );
    // The same where a filter leaves them: two variables over 1,500 objects, all but 1,500
    // pairs kept.
    let objs: Vec<String> = (0..1500).map(|i| format!("o{i}")).collect();
    let big_d = write(
        &d,
        "big-d.pddl",
        "(define (domain big) (:requirements :strips) (:predicates (p ?x) (done))\n (:action go :parameters (?x) :precondition (p ?x) :effect (done)))\n",
    );
    let big_p = write(
        &d,
        "big-p.pddl",
        &format!(
            "(define (problem q) (:domain big) (:objects {}) (:init (p o0)) (:goal (done)))\n",
            objs.join(" ")
        ),
    );
    let spec = write(
        &d,
        "pairs.spec",
        "forall ?x, ?y: object where ?x != ?y . never (p(?x) and p(?y))\n",
    );
    let o = castl(&["check", &big_d, &big_p, "--spec", &spec]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    too_many(
        &castl(&["solve", &big_d, &big_p, "--spec", &spec]),
        "pairs.spec:1:1",
    );
    // Over an empty type, a quantifier is vacuous whatever its body: `exists` is false (no
    // plan reaches the goal), `forall` true.
    let dom = write(
        &d,
        "typed.pddl",
        "(define (domain t) (:requirements :strips :typing) (:types thing gadget)\n (:predicates (p ?x - thing) (done))\n (:action go :parameters (?x - thing) :precondition (p ?x) :effect (done)))\n",
    );
    for (goal, code) in [
        ("(and (done) (exists (?g - gadget) (done)))", Some(1)),
        ("(and (done) (forall (?g - gadget) (not (done))))", Some(0)),
    ] {
        let prob = write(
            &d,
            "t.pddl",
            &format!(
                "(define (problem q) (:domain t) (:objects a - thing) (:init (p a)) (:goal {goal}))\n"
            ),
        );
        let o = castl(&["solve", &dom, &prob, "--timeout", "20"]);
        assert_eq!(o.status.code(), code, "{goal}: {}", stderr(&o));
    }
}

#[test]
fn forall_effects_bind_only_what_their_body_reads() {
    let d = scratch("forall-effects");
    // Nine nested `forall`s over ten objects around one add: bound, a billion copies of it
    // (grounding stopped at its budget with E0011, and the validator would have made every
    // binding). A cost under a variable its body does not read is paid once per object; a
    // `forall` over a type without objects has no effect.
    let mut done = "(done)".to_string();
    for i in 0..9 {
        done = format!("(forall (?v{i} - obj) {done})");
    }
    let dom = write(
        &d,
        "fx.pddl",
        &format!(
            "(define (domain fx) (:requirements :strips :typing :action-costs)\n (:types obj gadget)\n (:predicates (ready) (done) (flag) (mark ?x - obj))\n (:functions (total-cost) - number)\n (:action go :parameters () :precondition (ready)\n  :effect (and {done} (forall (?c - obj) (increase (total-cost) 2)) (forall (?g - gadget) (flag)) (forall (?x - obj) (mark ?x)))))\n"
        ),
    );
    let objs: Vec<String> = (0..10).map(|i| format!("o{i}")).collect();
    let problem = |name: &str, goal: &str| {
        write(
            &d,
            name,
            &format!(
                "(define (problem q) (:domain fx) (:objects {} - obj) (:init (ready) (= (total-cost) 0)) (:goal {goal}) (:metric minimize (total-cost)))\n",
                objs.join(" ")
            ),
        )
    };
    let p = problem("p.pddl", "(and (done) (mark o3))");
    let o = castl(&["solve", &dom, &p, "--timeout", "20"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("(go)") && out.contains("; cost = 20"), "{out}");
    // The ground action adds `done` once, marks every object, and costs 20.
    let out_dir = d.join("ground");
    let out_s = out_dir.to_string_lossy().to_string();
    let o = castl(&[
        "compile", "--target", "pddl", "--ground", &dom, &p, "-o", &out_s,
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = std::fs::read_to_string(out_dir.join("domain.pddl")).expect("domain.pddl");
    let go = &out[out.find("(:action go").expect("the ground action")..];
    assert_eq!(go.matches("(done)").count(), 1, "{go}");
    assert_eq!(go.matches("(mark_o").count(), 10, "{go}");
    assert!(go.contains("(increase (total-cost) 20)"), "{go}");
    assert!(!go.contains("(flag)"), "{go}");
    // Nothing adds `flag`: no plan, and the plan `(go)` misses it.
    let q = problem("q.pddl", "(flag)");
    let o = castl(&["solve", &dom, &q, "--timeout", "20"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let plan = write(&d, "go.plan", "(go)\n");
    let o = castl(&["validate", &dom, &q, &plan]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stdout(&o).contains("goal not satisfied"), "{}", stdout(&o));
    // The validator, on its own reading, pays the cost per object too.
    let o = castl(&["validate", &dom, &p, &plan]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("Plan valid: 1 step, cost 20\n"),
        "{}",
        stdout(&o)
    );
}

// 14-16. Diagnostics an LLM can act on.

#[test]
fn lookalike_and_unused_variables_are_warned() {
    let d = scratch("vars");
    for (text, code, what) in [
        (
            "forall ?b: block . forbid stack(?x, ?b2) until on(?b, d)\n",
            "W0204",
            "`?b2` is a new variable",
        ),
        (
            "forall ?b: block . never holding(a)\n",
            "W0203",
            "`?b` is bound but never used",
        ),
        // Inside a formula too (its own filter does not count).
        (
            "never (exists ?z: block where ?z != a . holding(a))\n",
            "W0203",
            "`?z` is bound but never used",
        ),
    ] {
        let s = write(&d, "v.spec", text);
        let o = castl(&["check", BW, P04, "--spec", &s]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{text}: {e}");
        assert!(e.contains(code) && e.contains(what), "{text}: {e}");
    }
    // Distinct short names are different variables, not slips.
    let s = write(
        &d,
        "ok.spec",
        "forall ?b: block . forbid stack(?x, ?b) until on(?b, d)\n",
    );
    let o = castl(&["check", BW, P04, "--spec", &s]);
    assert!(!stderr(&o).contains("W020"), "{}", stderr(&o));
}

/// A `forbid` pattern whose every match the static facts rule out (the gluten-free serve for
/// children who are not allergic) forbids nothing, and says so; one that can apply does not.
#[test]
fn a_pattern_the_static_facts_rule_out_is_warned() {
    let d = scratch("static-pattern");
    let kd = "domains/kitchen/domain.pddl";
    let kp = "domains/kitchen/p01.pddl";
    let scene = "domains/kitchen/scene-p01.json";
    let s = write(
        &d,
        "gf.spec",
        "young-first-gf: forbid serve_sandwich_no_gluten(?s, ?c, ?t, ?p) where age(?c) > 8\n    until forall ?y: child where age(?y) < 6 . served(?y)\n",
    );
    let o = castl(&["check", kd, kp, "--spec", &s, "--scene", scene]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("W0205") && e.contains("all 128 of its matches") && e.contains("gf.spec:1:1"),
        "{e}"
    );
    // Allergic children (ages 4 and 5) can be served gluten-free: no warning.
    let s = write(
        &d,
        "ok.spec",
        "forbid serve_sandwich_no_gluten(?s, ?c, ?t, ?p) where age(?c) < 6 until served(child2)\n",
    );
    let o = castl(&["check", kd, kp, "--spec", &s, "--scene", scene]);
    assert!(!stderr(&o).contains("W0205"), "{}", stderr(&o));
}

#[test]
fn names_and_keywords_as_llms_write_them_get_a_did_you_mean() {
    let d = scratch("dym");
    for (text, hint) in [
        ("not-ever on(a, b)\n", "did you mean `never`?"),
        ("at_most_once holding(a)\n", "did you mean `at-most-once`?"),
        ("some on(a, b)\n", "did you mean `sometime`?"),
        ("forbid put-on(a, b)\n", "did you mean `stack`?"),
        ("never on(block_a, b)\n", "did you mean `a`?"),
    ] {
        let e = rejected_spec(&d, "k.spec", text);
        assert!(e.contains(hint), "{text}: {e}");
    }
    // Every code explains itself.
    for (code, _) in castl::diag::codes::ALL {
        let o = castl(&["explain", code.as_str()]);
        assert_eq!(o.status.code(), Some(0), "{code}");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("What fixes it"),
            "{code} has no fix"
        );
    }
}

/// Every W0202 that says a constraint constrains nothing is checked against all plans of up
/// to four steps: with and without it, every plan gets the same verdict. And the condition
/// of a `forbid` may read the pattern's variables without a false "never holds".
#[test]
fn vacuity_warnings_are_true_of_every_short_plan() {
    for text in [
        "forbid pick-up(a) until ontable(a)\n",
        "forall ?b: block where ?b != ?b . never holding(?b)\n",
        "forall ?b: block where ?b = a and ?b = b . never holding(?b)\n",
        "always on(a, b) or not on(a, b)\n",
        "never holding(a) and not holding(a)\n",
        "forall ?x: block . always clear(?x) or not clear(?x)\n",
    ] {
        let with = case(&repo().join(BW), &repo().join(P01), Some(text), None);
        let without = case(&repo().join(BW), &repo().join(P01), None, None);
        // The checker warned (W0202 or W0201: it constrains nothing).
        let mut src = Sources::new();
        let inputs = TaskInputs {
            domain: Input::path(repo().join(BW)),
            problem: Some(Input::path(repo().join(P01))),
            spec: Some(Input::text("spec", text)),
            scene: None,
        };
        let _ = castl::pipeline::check(&mut src, &inputs);
        let warned = src
            .diags
            .iter()
            .any(|d| d.code.as_str() == "W0202" || d.code.as_str() == "W0201");
        assert!(warned, "{text}: no warning");
        let g = grounded(&without);
        for plan in all_plans(&g, 4) {
            let p = g.plan(&without.task, &plan);
            let a = validate(
                &with.task,
                Some(&with.spec),
                &with.scene,
                &p,
                Options { all: true },
            );
            let b = validate(
                &without.task,
                Some(&without.spec),
                &without.scene,
                &p,
                Options { all: true },
            );
            assert_eq!(a.valid, b.valid, "{text}: plan {plan:?} differs");
        }
    }
    let k = repo().join("domains/kitchen");
    let mut src = Sources::new();
    let inputs = TaskInputs {
        domain: Input::path(k.join("domain.pddl")),
        problem: Some(Input::path(k.join("p01.pddl"))),
        spec: Some(Input::text(
            "spec",
            "forbid move_tray(?t, kitchen, ?p) unless exists ?u: tray where ?u != ?t . at(?u, kitchen)\n",
        )),
        scene: None,
    };
    let _ = castl::pipeline::check(&mut src, &inputs);
    assert!(
        !src.diags.iter().any(|d| d.code.as_str() == "W0202"),
        "a false W0202 on a condition that reads the pattern's variable"
    );
}

// 17. The smaller ones.

#[test]
fn the_smaller_reliability_fixes_hold() {
    let d = scratch("small");
    // A planner that writes a binary plan failed, it did not plan wrongly: exit 4.
    let o = castl(&[
        "plan",
        BW,
        P01,
        "--planner",
        "printf '\\000\\001\\377' > {plan}",
    ]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("not text"), "{}", stderr(&o));
    // NUL bytes are not echoed raw.
    let nul = write(
        &d,
        "nul.pddl",
        "(define (domain x)\n (:predicates (p\0q)))\n",
    );
    let o = castl(&["check", &nul]);
    assert!(!o.stderr.contains(&0u8), "a NUL reached the terminal");
    // A type glued to its dash gets the right hint.
    let glued = write(
        &d,
        "glued.pddl",
        "(define (domain x) (:requirements :typing) (:types goods)\n (:predicates (p ?x -goods)))\n",
    );
    let o = castl(&["check", &glued]);
    let e = stderr(&o);
    assert!(e.contains("`- goods`") && !e.contains("?-goods"), "{e}");
    // Options that do nothing for the target are errors, not ignored.
    let out = d.join("o").to_string_lossy().into_owned();
    for args in [
        vec![
            "compile",
            BW,
            P01,
            "--target",
            "pddl",
            "-o",
            &out,
            "--horizon",
            "3",
        ],
        vec![
            "compile",
            BW,
            P01,
            "--target",
            "pddl3",
            "-o",
            &out,
            "--incremental",
        ],
        vec![
            "compile",
            BW,
            P01,
            "--target",
            "smtlib",
            "--horizon",
            "1",
            "--no-conditional-effects",
        ],
    ] {
        let o = castl(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    // --help names every exit code.
    let help = String::from_utf8_lossy(&castl(&["--help"]).stdout)
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    for code in [
        "0 success",
        "1 a negative",
        "2 bad input",
        "3 an internal",
        "4 the external",
        "5 the external",
    ] {
        assert!(help.contains(code), "--help lacks `{code}`");
    }
    assert!(!help.contains("later"));
    // castl's own PDDL3 output draws no requirement warning from castl.
    for (dir, problem, spec, scene) in [
        ("blocksworld", "p04", "p04-glob", None),
        (
            "blocksworld",
            "p04",
            "p04-impl-glob-attr",
            Some("scene-p04"),
        ),
        ("kitchen", "p01", "p01-glob", None),
        ("kitchen", "p01", "p01-impl-glob-attr", Some("scene-p01")),
    ] {
        let base = format!("domains/{dir}");
        let o3 = d.join(format!("p3-{spec}")).to_string_lossy().into_owned();
        let dom = format!("{base}/domain.pddl");
        let prob = format!("{base}/{problem}.pddl");
        let sp = format!("{base}/specs/{spec}.spec");
        let sc = scene.map(|s| format!("{base}/{s}.json"));
        let mut args = vec![
            "compile", &dom, &prob, "--spec", &sp, "--target", "pddl3", "-o", &o3,
        ];
        if let Some(s) = &sc {
            args.extend(["--scene", s]);
        }
        let o = castl(&args);
        assert_eq!(o.status.code(), Some(0), "{spec}: {}", stderr(&o));
        let o = castl(&[
            "check",
            &format!("{o3}/domain.pddl"),
            &format!("{o3}/problem.pddl"),
        ]);
        assert!(!stderr(&o).contains("W0102"), "{spec}: {}", stderr(&o));
    }
    // A warning about a 2,000-character line shows a window of it, not all of it.
    let objs: Vec<String> = (0..400).map(|i| format!("blk{i}")).collect();
    let long = write(
        &d,
        "long.pddl",
        &format!(
            "(define (problem p) (:domain blocks) (:objects {} - block) (:init (handempty) (nosuch blk399)) (:goal (handempty)))\n",
            objs.join(" ")
        ),
    );
    let o = castl(&["check", BW, &long]);
    let e = stderr(&o);
    assert!(
        e.lines().all(|l| l.chars().count() < 400),
        "a long line echoed whole: {} bytes",
        e.len()
    );
}

/// Ten nested `exists` whose body reads a fluent of every variable: expanded, 98 million
/// literals. Every command that grounds stops at the grounding budget with E0011 (or at its
/// `--timeout` with the time limit), never aborting on memory: `compile`, `plan` (before
/// any planner runs), `tamp`, and `solve`. Each runs under a 4 GB address-space limit where
/// the shell can set one, so a regression fails here instead of taking the machine (these
/// commands grew to 3.5–7.4 GB and aborted).
#[test]
fn every_command_that_grounds_keeps_the_budget_and_its_time_limit() {
    let d = scratch("budget-all");
    let goal = |ty: &str, pred: &str| {
        let body = (0..10)
            .map(|i| format!("({pred} ?v{i})"))
            .collect::<Vec<_>>();
        nested_exists(10, ty, format!("(and {})", body.join(" ")))
    };
    let bw = write(
        &d,
        "ex10.pddl",
        &format!(
            "(define (problem deep) (:domain blocks) (:objects b e a c d - block)\n(:init (clear d) (clear c) (ontable d) (ontable a) (on c e) (on e b) (on b a) (handempty))\n(:goal (and {} (on a e))))\n",
            goal("block", "clear")
        ),
    );
    let tables = "domains/blocksworld-tables";
    let fig = write(
        &d,
        "fig1-ex10.pddl",
        &format!(
            "(define (problem fig1) (:domain blocksworld-tables)\n (:objects red orange1 orange2 green blue - block table0 table1 - table)\n (:init (hand-empty) (on-table red table0) (on-table orange1 table0) (on-table orange2 table0) (on-table green table0) (on-table blue table1) (clear red) (clear orange1) (clear orange2) (clear green) (clear blue))\n (:goal (and {} (on-table red table1))))\n",
            goal("block", "clear")
        ),
    );
    let out = d.0.join("out");
    let out = out.to_string_lossy().into_owned();
    let capped = |args: &[&str]| {
        let t0 = std::time::Instant::now();
        let o = std::process::Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 4000000 2>/dev/null; exec \"$0\" \"$@\"")
            .arg(env!("CARGO_BIN_EXE_castl"))
            .args(args)
            .current_dir(repo())
            .output()
            .expect("run castl under sh");
        (o, t0.elapsed().as_secs_f64())
    };
    let budget = |o: &std::process::Output, what: &str| {
        let e = stderr(o);
        assert_eq!(o.status.code(), Some(2), "{what}: {e}");
        assert!(
            e.contains("E0011") && e.contains("grounding budget") && e.contains("ex10.pddl:3:"),
            "{what}: {e}"
        );
    };
    let (o, _) = capped(&["compile", BW, &bw, "--target", "smtlib", "--horizon", "2"]);
    budget(&o, "compile smtlib");
    let (o, _) = capped(&["compile", BW, &bw, "--target", "pddl", "-o", &out]);
    budget(&o, "compile pddl");
    assert!(!d.0.join("out").exists(), "nothing is written");
    let (o, _) = capped(&["plan", BW, &bw, "--planner", "true {domain}"]);
    budget(&o, "plan");
    let (o, _) = capped(&["solve", BW, &bw]);
    budget(&o, "solve");
    let scene = format!("{tables}/fig1.json");
    let dom = format!("{tables}/domain.pddl");
    let (o, _) = capped(&["tamp", &dom, &fig, "--scene", &scene]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "tamp: {e}");
    assert!(
        e.contains("E0011") && e.contains("fig1-ex10.pddl:4:"),
        "tamp: {e}"
    );
    // With a time limit shorter than the budget takes, the limit: exit 1, within 10 % of it
    // (and a second for the process, on a loaded machine).
    for args in [
        vec!["tamp", &dom, &fig, "--scene", &scene, "--timeout", "0.3"],
        vec!["solve", BW, &bw, "--timeout", "0.3"],
    ] {
        let (o, secs) = capped(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(e.contains("time limit"), "{args:?}: {e}");
        assert!(secs < 0.3 * 1.1 + 1.0, "{args:?} took {secs:.2} s");
    }
}

#[test]
fn gen_never_replaces_other_files_without_force() {
    let d = scratch("gen-into");
    let dir = d.to_str().expect("path");
    let mine = write(&d, "problem.pddl", "; my own problem, not castl's\n");
    for kind in ["blocksworld", "housechip"] {
        let o = castl(&["gen", kind, "--class", "1", "--seed", "4", "-o", dir]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{kind}: {e}");
        assert!(
            e.contains("refusing to replace") && e.contains("--force"),
            "{e}"
        );
        assert_eq!(
            std::fs::read_to_string(&mine).expect("read"),
            "; my own problem, not castl's\n",
            "{kind}: the file was replaced"
        );
        assert!(!d.join("scene.json").exists(), "{kind}: nothing is written");
    }
    // The same files again are no harm; --force replaces what differs.
    let o = castl(&[
        "gen",
        "housechip",
        "--class",
        "1",
        "--seed",
        "4",
        "-o",
        dir,
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let again = castl(&["gen", "housechip", "--class", "1", "--seed", "4", "-o", dir]);
    assert_eq!(again.status.code(), Some(0), "{}", stderr(&again));
    let other = castl(&["gen", "housechip", "--class", "1", "--seed", "5", "-o", dir]);
    assert_eq!(other.status.code(), Some(2), "{}", stderr(&other));
}
