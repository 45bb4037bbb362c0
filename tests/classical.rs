//! `castl compile --target pddl` and `castl plan`: the constraints compiled away. The compiled
//! task parses back, has the same optimal plan length as the original with its constraints
//! (castl's own SAT solver on both), and its plans, mapped back, satisfy the original
//! constraints; a contradictory spec compiles to an unsolvable task. With Fast Downward
//! installed (CI installs it), the ICAPS-2021 problems and the bundled cases are solved by it.

mod common;
use castl::back::classical::{Classical, Options, compile, compile_lifted};
use castl::validate::{Options as VOptions, validate};
use common::*;
use std::process::Command;

/// Compiles, parses the output back, and compares optimal lengths; the compiled plan, mapped
/// back, must satisfy the original constraints. Both forms: ground, and lifted where the
/// constraints allow (`compile_lifted`). Returns the ground one.
fn compiles_faithfully(name: &str, c: &Case, max: usize, opts: Options) -> Classical {
    let g = grounded(c);
    let out = compile(&g, &c.task.domain.name, &c.task.problem.name, opts)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    keeps_meaning(&format!("{name}-ground"), c, &g, &out, max);
    let lifted = compile_lifted(&c.task, &g, opts).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    keeps_meaning(&format!("{name}-lifted"), c, &g, &lifted, max);
    if opts.no_conditional_effects {
        assert!(
            !lifted.domain.contains("(when "),
            "{name}: {}",
            lifted.domain
        );
    }
    out
}

fn keeps_meaning(name: &str, c: &Case, g: &castl::ground::Grounded, out: &Classical, max: usize) {
    let back = read_back(&format!("cl-{name}"), &out.domain, &out.problem);
    assert!(
        back.spec.constraints.is_empty(),
        "{name}: no constraints left"
    );
    let gb = grounded(&back);
    let want = shortest(g, max).map(|p| p.len());
    let got = shortest(&gb, max);
    assert_eq!(got.as_ref().map(Vec::len), want, "{name}: optimal length");
    if let Some(p) = got {
        // Compiled action names map back to the original ground actions.
        let actions: Vec<usize> = p
            .iter()
            .map(|&a| {
                let n = gb.actions[a].name.trim_matches(|ch| ch == '(' || ch == ')');
                out.actions
                    .iter()
                    .find(|(m, _)| m == n)
                    .unwrap_or_else(|| panic!("{name}: {n} maps back"))
                    .1
            })
            .collect();
        let v = validate(
            &c.task,
            Some(&c.spec),
            &c.scene,
            &plan_of(c, g, &actions),
            VOptions::default(),
        );
        assert!(v.valid, "{name}: {:?}", v.failures);
    }
}

#[test]
fn every_compilable_class_keeps_its_meaning() {
    let bw = repo().join("domains/blocksworld");
    for f in BW_P04_SPECS {
        let c = bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json"));
        compiles_faithfully(f, &c, 24, Options::default());
    }
    let p01 = |s: &str| case(&bw.join("domain.pddl"), &bw.join("p01.pddl"), Some(s), None);
    for (i, spec) in [
        "always not holding(a)",
        "never on(c, a)",
        "sometime on(d, a)",
        "at-most-once handempty",
        "at-most-once holding(b)",
        "sometime-before on(c, b), on(b, a)",
        "sometime-after holding(b), on(b, a)",
        "sometime-after holding(d), ontable(d)",
        "at-end clear(d)",
        "goal ontable(a)",
        "forbid stack(?x, ?y) unless ontable(?y)",
        "forbid pick-up(c) until on(b, a)",
        "forbid pick-up(b) until holding(c)",
        "forbid pick-up(b)",
    ]
    .iter()
    .enumerate()
    {
        compiles_faithfully(&format!("p01-{i}"), &p01(spec), 10, Options::default());
        let plain = compiles_faithfully(
            &format!("p01-{i}-nce"),
            &p01(spec),
            10,
            Options {
                no_conditional_effects: true,
                ..Options::default()
            },
        );
        assert!(!plain.domain.contains("(when "), "{spec}");
        assert!(!plain.domain.contains(":conditional-effects"), "{spec}");
    }
    for f in ["p01-no", "p01-impl", "p01-glob"] {
        let c = bundled("kitchen", "p01.pddl", Some(f), Some("scene-p01.json"));
        // Childsnack is too symmetric for step-optimal search: parse back and check size only.
        let g = grounded(&c);
        let out = compile(&g, "child-snack", "p01", Options::default()).expect(f);
        assert!(out.stats.actions <= g.actions.len(), "{f}");
    }
}

/// "φ has held" is φ where φ cannot be undone: no action deletes `served`, so the latch of a
/// `forbid ... until served(..)` is read as a precondition, with no monitor; on a fluent an
/// action deletes (`at`), the monitor stays. Both keep their meaning.
#[test]
fn a_latch_on_what_no_action_undoes_needs_no_monitor() {
    let k = repo().join("domains/kitchen");
    let p03 = |s: &str| case(&k.join("domain.pddl"), &k.join("p03.pddl"), Some(s), None);
    let forbid = "forbid serve_sandwich(?s, ?c, ?t, ?p) where ?c != child2 until";
    for (until, monitors) in [("served(child2)", 0), ("at(tray1, table2)", 1)] {
        let spec = format!("{forbid} {until}");
        let out = compiles_faithfully(&spec, &p03(&spec), 14, Options::default());
        assert_eq!(out.stats.monitors, monitors, "{spec}");
        assert_eq!(out.domain.contains("castl-held"), monitors > 0, "{spec}");
    }
}

#[test]
fn requirements_are_what_the_output_uses() {
    let bw = repo().join("domains/blocksworld");
    let plain = case(&bw.join("domain.pddl"), &bw.join("p01.pddl"), None, None);
    let out = compile(&grounded(&plain), "blocks", "p01", Options::default()).expect("compiles");
    assert!(
        out.domain.contains("(:requirements :strips)"),
        "{}",
        &out.domain[..300]
    );
    let c = case(
        &bw.join("domain.pddl"),
        &bw.join("p01.pddl"),
        Some("sometime on(d, a) and on(b, c)\nsometime-after holding(b), on(b, a)\n"),
        None,
    );
    let out = compile(&grounded(&c), "blocks", "p01", Options::default()).expect("compiles");
    assert!(out.domain.contains(":conditional-effects"));
    assert!(out.domain.contains(":negative-preconditions"));
}

#[test]
fn contradictory_constraints_compile_to_an_unsolvable_task() {
    let bw = repo().join("domains/blocksworld");
    let c = case(
        &bw.join("domain.pddl"),
        &bw.join("p01.pddl"),
        Some("sometime-before on(b, a), on(c, d)\nnever on(c, d)\n"),
        None,
    );
    let out = compiles_faithfully("contradiction", &c, 12, Options::default());
    assert!(out.stats.actions > 0);
}

#[test]
fn compiled_output_is_stable_and_snapshotted() {
    for f in ["p04-impl", "p04-impl-glob-attr"] {
        let c = bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json"));
        let a = compile(&grounded(&c), "blocks", "p04", Options::default()).expect("compiles");
        let b = compile(&grounded(&c), "blocks", "p04", Options::default()).expect("compiles");
        assert_eq!(a.domain, b.domain);
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("classical@bw-{f}"), format!("{}\n{}", a.domain, a.problem));
        });
        let a = compile_lifted(&c.task, &grounded(&c), Options::default()).expect("compiles");
        let b = compile_lifted(&c.task, &grounded(&c), Options::default()).expect("compiles");
        assert_eq!((&a.domain, &a.problem), (&b.domain, &b.problem));
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("classical-lifted@bw-{f}"), format!("{}\n{}", a.domain, a.problem));
        });
    }
}

#[test]
fn step_counting_constraints_are_named_unsupported() {
    let o = Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args([
            "compile",
            "domains/blocksworld/domain.pddl",
            "domains/blocksworld/p01.pddl",
            "--target",
            "pddl",
            "-o",
        ])
        .arg(std::env::temp_dir().join(format!("castl-cl-w-{}", std::process::id())))
        .args(["--spec", "tests/spec/within.spec"])
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("E0010") && err.contains("`within`") && err.contains("within.spec:1:1"),
        "{err}"
    );
}

/// The Python with up-fast-downward: `$CASTL_PYTHON`, or `python3`.
fn fd_python() -> Option<String> {
    let py = std::env::var("CASTL_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args([
            "-c",
            "import importlib.util, sys; sys.exit(importlib.util.find_spec('up_fast_downward') is None)",
        ])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(py);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI must install Fast Downward (pip install up-fast-downward)"
    );
    eprintln!("note: no Fast Downward (pip install up-fast-downward); skipping");
    None
}

fn castl_plan(py: &str, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .arg("plan")
        .args(args)
        .args(["--planner", "fd", "--python", py, "--timeout", "300"])
        .output()
        .expect("run")
}

#[test]
fn fast_downward_solves_the_compiled_tasks_and_plans_validate() {
    let Some(py) = fd_python() else { return };
    // The bundled cases, one per class.
    let bw = "domains/blocksworld";
    // Lifted (the default) and `--ground`.
    for (f, ground) in ["p04-impl", "p04-glob", "p04-impl-glob-attr"]
        .into_iter()
        .flat_map(|f| [(f, false), (f, true)])
    {
        let (domain, problem) = (format!("{bw}/domain.pddl"), format!("{bw}/p04.pddl"));
        let (spec, scene) = (
            format!("{bw}/specs/{f}.spec"),
            format!("{bw}/scene-p04.json"),
        );
        let mut args = vec![&*domain, &*problem, "--spec", &*spec, "--scene", &*scene];
        if ground {
            args.push("--ground");
        }
        let o = castl_plan(&py, &args);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            out.contains("validated: Plan valid"),
            "{f} (ground: {ground}): {out}"
        );
    }
    // Every compilable class on p01 (the operator table of tests/solve.rs), through FD.
    let dir = std::env::temp_dir().join(format!("castl-fd-ops-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for (i, (spec, solvable)) in [
        ("always not holding(a)", true),
        ("sometime on(d, a)", true),
        ("at-most-once handempty", false),
        ("at-most-once holding(b)", true),
        ("sometime-before on(c, b), on(b, a)", true),
        ("sometime-after holding(b), on(b, a)", true),
        ("sometime-after holding(d), ontable(d)", false),
        ("at-end clear(d)", true),
        ("forbid stack(?x, ?y) unless ontable(?y)", false),
        ("forbid pick-up(c) until on(b, a)", true),
        ("forbid pick-up(b) until holding(c)", true),
        ("forbid pick-up(b)", false),
    ]
    .iter()
    .enumerate()
    {
        let f = dir.join(format!("op{i}.spec"));
        std::fs::write(&f, format!("{spec}\n")).expect("write");
        let o = castl_plan(
            &py,
            &[
                &format!("{bw}/domain.pddl"),
                &format!("{bw}/p01.pddl"),
                "--spec",
                &f.to_string_lossy(),
            ],
        );
        let want = if *solvable { 0 } else { 1 };
        assert_eq!(
            o.status.code(),
            Some(want),
            "{spec}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        if *solvable {
            assert!(
                String::from_utf8_lossy(&o.stdout).contains("validated: Plan valid"),
                "{spec}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    // Unsolvable: Fast Downward proves it, castl says so with exit 1.
    let dir = std::env::temp_dir().join(format!("castl-fd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let spec = dir.join("x.spec");
    std::fs::write(
        &spec,
        "sometime-before on(b, a), on(c, d)\nnever on(c, d)\n",
    )
    .expect("write");
    let o = castl_plan(
        &py,
        &[
            &format!("{bw}/domain.pddl"),
            &format!("{bw}/p01.pddl"),
            "--spec",
            &spec.to_string_lossy(),
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Every ICAPS-2021 problem: PDDL3 constraints in the problem, compiled away.
    let Some(root) = corpus() else { return };
    let icaps = root.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
    for d in ["openstacks", "rovers", "storage", "tpp", "trucks"] {
        for p in ["p01", "p02", "p03"] {
            let dir = icaps.join(d);
            let dom = if dir.join(format!("domain-{p}.pddl")).is_file() {
                dir.join(format!("domain-{p}.pddl"))
            } else {
                dir.join("domain.pddl")
            };
            let o = castl_plan(
                &py,
                &[
                    &dom.to_string_lossy(),
                    &dir.join(format!("{p}.pddl")).to_string_lossy(),
                ],
            );
            let out = String::from_utf8_lossy(&o.stdout);
            assert_eq!(
                o.status.code(),
                Some(0),
                "{d} {p}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(out.contains("validated: Plan valid"), "{d} {p}: {out}");
        }
    }
}

/// The lifted form: schemas the constraints leave alone are the domain's own, the ones they
/// touch exclude exactly the specialised groundings (by one parameter when one tells them
/// apart, else by a static predicate of the touched argument tuples).
#[test]
fn lifted_output_keeps_untouched_schemas_as_written() {
    let bw = repo().join("domains/blocksworld");
    let plain = case(&bw.join("domain.pddl"), &bw.join("p04.pddl"), None, None);
    let out = compile_lifted(&plain.task, &grounded(&plain), Options::default()).expect("compiles");
    assert_eq!(out.stats.lifted, 4);
    assert!(!out.domain.contains(":constants"), "{}", out.domain);
    let original = castl::back::pddl::print_domain(&plain.task.domain);
    let actions = |d: &str| d[d.find("(:action").expect("actions")..].to_string();
    assert_eq!(actions(&out.domain), actions(&original));
    let lifted = |spec: &str| {
        let c = case(
            &bw.join("domain.pddl"),
            &bw.join("p04.pddl"),
            Some(spec),
            None,
        );
        compile_lifted(&c.task, &grounded(&c), Options::default()).expect("compiles")
    };
    // `never on(d, b)` touches only stack(d, b): neither parameter alone tells it apart.
    let out = lifted("never on(d, b)\n");
    assert_eq!(out.stats.lifted, 4);
    assert!(
        out.domain.contains("(not (castl-special-stack ?x ?y))"),
        "{}",
        out.domain
    );
    assert!(
        out.problem.contains("(castl-special-stack d b)"),
        "{}",
        out.problem
    );
    assert!(
        !out.domain.contains("(= ?"),
        "no equality needed: {}",
        out.domain
    );
    assert!(
        !out.domain.contains("(:action stack_d_b"),
        "forbidden, so not specialised"
    );
    // `sometime holding(c)` touches every grounding that picks c up: ?x tells them apart.
    let out = lifted("sometime holding(c)\n");
    assert!(out.domain.contains("(not (= ?x c))"), "{}", out.domain);
    assert!(out.domain.contains("(:action pick-up_c"), "{}", out.domain);
    assert!(
        !out.domain.contains("(:action stack_"),
        "stack never touches holding(c) being made true"
    );
    // Every ground action maps back by its name, once.
    let mut names: Vec<&str> = out.actions.iter().map(|(n, _)| n.as_str()).collect();
    let n = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), n, "names are unique");
}

/// `--no-conditional-effects` holds for the lifted form too: a schema with `when` is printed
/// ground and split, even when no constraint touches it.
#[test]
fn no_conditional_effects_reaches_untouched_schemas() {
    let dir = tempdir("lifted-nce");
    let domain = dir.0.join("domain.pddl");
    let problem = dir.0.join("problem.pddl");
    std::fs::write(
        &domain,
        "(define (domain lamps) (:requirements :strips :conditional-effects)
           (:predicates (on ?l) (wired ?l) (done))
           (:action flip :parameters (?l)
             :precondition (and)
             :effect (and (when (wired ?l) (on ?l)) (done))))",
    )
    .expect("write");
    std::fs::write(
        &problem,
        "(define (problem two) (:domain lamps) (:objects a b)
           (:init (wired a)) (:goal (and (on a) (done))))",
    )
    .expect("write");
    let c = case(&domain, &problem, None, None);
    let opts = Options {
        no_conditional_effects: true,
        ..Options::default()
    };
    compiles_faithfully("lamps-nce", &c, 4, opts);
    let out = compile_lifted(&c.task, &grounded(&c), opts).expect("compiles");
    assert_eq!(out.stats.lifted, 0, "{}", out.domain);
    assert!(
        !out.domain.contains(":conditional-effects"),
        "{}",
        out.domain
    );
    let lifted = compile_lifted(&c.task, &grounded(&c), Options::default()).expect("compiles");
    assert_eq!(lifted.stats.lifted, 1, "{}", lifted.domain);
    assert!(lifted.domain.contains("(when "), "{}", lifted.domain);
}
