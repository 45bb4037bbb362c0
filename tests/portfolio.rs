//! castl's heuristic search and the portfolio of `castl solve`: A* with LM-cut finds plans as
//! short as the step-optimal SAT search, greedy search finds valid plans, an exhausted search
//! proves that no plan exists, and the horizon bound is no trap when there is a time limit.
//! Every plan is judged by the independent validator against the original constraints.

mod common;
use castl::back::classical::lower;
use castl::search::{Control, Found, optimal, satisficing};
use castl::validate::{Options, validate};
use common::*;

/// The bundled tasks with specs (kitchen small-impl-glob-attr's `within` counts steps).
fn bundled_cases() -> Vec<(String, Case)> {
    let mut out = Vec::new();
    for spec in BW_P04_SPECS {
        out.push((
            format!("blocksworld {spec}"),
            bundled(
                "blocksworld",
                "p04.pddl",
                Some(spec),
                Some("scene-p04.json"),
            ),
        ));
    }
    for spec in ["no", "impl", "glob", "impl-glob", "impl-glob-attr"] {
        out.push((
            format!("kitchen small-{spec}"),
            bundled(
                "kitchen",
                "small.pddl",
                Some(&format!("small-{spec}")),
                Some("scene-small.json"),
            ),
        ));
    }
    out.push((
        "kitchen p03".into(),
        bundled("kitchen", "p03.pddl", None, None),
    ));
    out
}

fn check_plan(name: &str, c: &Case, g: &castl::ground::Grounded, actions: &[usize]) {
    let plan = plan_of(c, g, actions);
    let v = validate(&c.task, Some(&c.spec), &c.scene, &plan, Options::default());
    assert!(v.valid, "{name}: invalid plan: {:?}", v.failures);
}

#[test]
fn a_star_is_as_short_as_the_step_optimal_sat_search_and_greedy_plans_are_valid() {
    let mut compared = 0;
    for (name, c) in bundled_cases() {
        let g = grounded(&c);
        let compiled = lower(&g);
        let sat = shortest(&g, 30).unwrap_or_else(|| panic!("{name}: SAT finds a plan"));
        let (found, stats) = optimal(&compiled, &Control::default());
        let Found::Plan(a) = found else {
            panic!("{name}: A* found {found:?}")
        };
        assert_eq!(
            a.len(),
            sat.len(),
            "{name}: A* and SAT disagree on the optimum"
        );
        assert!(stats.expanded > 0 || a.is_empty(), "{name}");
        check_plan(&name, &c, &g, &a);
        let mut heard = Vec::new();
        let (found, st) = satisficing(&compiled, &Control::default(), &mut |p, _| {
            heard.push(p.len())
        });
        let Found::Plan(s) = found else {
            panic!("{name}: greedy search found {found:?}")
        };
        check_plan(&name, &c, &g, &s);
        // With no time limit it runs to its end: its last round (A* bounded by the best
        // plan), or a neighbourhood that closed, proves the plan shortest.
        assert_eq!(
            s.len(),
            a.len(),
            "{name}: satisficing search, run to its end"
        );
        assert_eq!(st.proved, s.len(), "{name}: the proof is not reported");
        // Each plan announced is shorter than the one before, the last is the answer.
        assert!(heard.windows(2).all(|w| w[1] < w[0]), "{name}: {heard:?}");
        assert_eq!(heard.last(), Some(&s.len()), "{name}");
        compared += 1;
    }
    assert!(compared >= 8, "only {compared} tasks compared");
}

#[test]
fn a_star_plans_satisfy_the_icaps_2021_hard_constraints() {
    let Some(root) = corpus() else { return };
    let dir = root.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
    for d in ["openstacks", "rovers", "storage", "tpp", "trucks"] {
        let own = dir.join(d).join("domain-p01.pddl");
        let domain = if own.exists() {
            own
        } else {
            dir.join(d).join("domain.pddl")
        };
        let c = case(&domain, &dir.join(d).join("p01.pddl"), None, None);
        let g = grounded(&c);
        let compiled = lower(&g);
        let (found, _) = optimal(&compiled, &Control::default());
        let Found::Plan(a) = found else {
            panic!("{d}: A* found {found:?}")
        };
        check_plan(d, &c, &g, &a);
    }
}

#[test]
fn a_star_with_operator_counting_reaches_the_kitchen_and_childsnack_optima() {
    // LM-cut says 11 or 12 here; operator counting (the state equation with LM-cut's
    // landmarks) says the optimum, and A* with it finds a plan that long, constraints and
    // all. Without it this search ran out of 60 s. States are estimated lazily, as they come
    // off the open list: a few of those generated (IPC-2014 satisficing childsnack
    // instance-2: 52 of 5,419; estimated as they were generated, 1.3 s instead of 0.1 s).
    let mut cases: Vec<(String, Case, usize)> = vec![(
        "kitchen p01".into(),
        bundled("kitchen", "p01.pddl", None, None),
        21,
    )];
    for spec in ["p01-impl", "p01-impl-glob"] {
        cases.push((
            format!("kitchen {spec}"),
            bundled("kitchen", "p01.pddl", Some(spec), Some("scene-p01.json")),
            21,
        ));
    }
    // No, where the trays go back to the kitchen: the state equation let a tray go from
    // table to table and back without ever leaving the kitchen, until a move out of the
    // kitchen counted as a landmark (first achievers). This search then took 53 s on medium
    // and ran out of 60 s on p01. The step-optimal SAT search proves medium's 16 in 37 s; on
    // p01 it refutes only up to 20 in 40 minutes, and Fast Downward's seq-opt-lmcut has
    // nothing in 300 s.
    cases.push((
        "kitchen medium small-no".into(),
        bundled(
            "kitchen",
            "medium.pddl",
            Some("small-no"),
            Some("scene-medium.json"),
        ),
        16,
    ));
    cases.push((
        "kitchen p01-no".into(),
        bundled(
            "kitchen",
            "p01.pddl",
            Some("p01-no"),
            Some("scene-p01.json"),
        ),
        22,
    ));
    if let Some(root) = corpus() {
        for (i, n) in [(2, 20), (4, 23)] {
            cases.push((format!("childsnack instance-{i}"), childsnack(&root, i), n));
        }
    }
    let ctl = Control {
        deadline: Some(std::time::Instant::now() + std::time::Duration::from_secs(120)),
        ..Control::default()
    };
    for (name, c, optimum) in &cases {
        let g = grounded(c);
        let compiled = lower(&g);
        let (found, stats) = optimal(&compiled, &ctl);
        let Found::Plan(a) = found else {
            panic!("{name}: A* found {found:?} ({stats:?})")
        };
        assert!(stats.counted, "{name}: no operator counting");
        assert!(stats.evaluated * 4 < stats.generated, "{name}: {stats:?}");
        assert_eq!(a.len(), *optimum, "{name}");
        check_plan(name, c, &g, &a);
    }
    // Where the LP says little more than LM-cut (blocksworld p10: 14 against 13), A* keeps
    // LM-cut alone.
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let (found, stats) = optimal(&lower(&grounded(&c)), &ctl);
    assert!(
        matches!(found, Found::Plan(ref a) if a.len() == 20),
        "{found:?}"
    );
    assert!(!stats.counted);
}

#[test]
fn an_exhausted_search_proves_there_is_no_plan() {
    let Some(root) = corpus() else { return };
    let mut seen = 0;
    for m in files_with_ext(&root, "unsolvable") {
        let dir = m.parent().expect("dir");
        let c = case(
            &dir.join("domain.pddl"),
            &m.with_extension("pddl"),
            None,
            None,
        );
        let g = grounded(&c);
        let compiled = lower(&g);
        let (a, _) = optimal(&compiled, &Control::default());
        assert_eq!(a, Found::Unsolvable, "{}", m.display());
        let (s, _) = satisficing(&compiled, &Control::default(), &mut |_, _| {});
        assert_eq!(s, Found::Unsolvable, "{}", m.display());
        // Bounded: no plan within the bound, not "none at all".
        let ctl = Control {
            max_len: Some(3),
            ..Control::default()
        };
        let (b, _) = optimal(&compiled, &ctl);
        assert!(
            matches!(b, Found::NoneWithin | Found::Unsolvable),
            "{}: {b:?}",
            m.display()
        );
        seen += 1;
        // The CLI says the same, with the time as the only bound.
        let o = castl(&[
            "solve",
            &dir.join("domain.pddl").to_string_lossy(),
            &m.with_extension("pddl").to_string_lossy(),
            "--backend",
            "search",
            "--timeout",
            "600",
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("no plan of any length"),
            "{}",
            stderr(&o)
        );
    }
    assert!(seen > 0, "no unsolvable case in the corpus");
}

/// A corridor of `n` cells: the only plan walks it, `n - 1` steps.
fn corridor(dir: &std::path::Path, n: usize) -> (String, String) {
    let cells: Vec<String> = (0..n).map(|i| format!("c{i}")).collect();
    let links: Vec<String> = (1..n).map(|i| format!("(next c{} c{i})", i - 1)).collect();
    let d = "(define (domain corridor) (:requirements :strips)
  (:predicates (at ?c) (next ?a ?b))
  (:action go :parameters (?a ?b) :precondition (and (at ?a) (next ?a ?b))
    :effect (and (at ?b) (not (at ?a)))))\n";
    let p = format!(
        "(define (problem walk) (:domain corridor) (:objects {})\n  (:init (at c0) {})\n  (:goal (at c{})))\n",
        cells.join(" "),
        links.join(" "),
        n - 1
    );
    std::fs::write(dir.join("domain.pddl"), d).expect("write");
    std::fs::write(dir.join("problem.pddl"), p).expect("write");
    (
        dir.join("domain.pddl").to_string_lossy().into_owned(),
        dir.join("problem.pddl").to_string_lossy().into_owned(),
    )
}

#[test]
fn with_a_time_limit_the_horizon_has_no_default_bound() {
    let dir = tempdir("corridor");
    let (d, p) = corridor(&dir, 51);
    // 50 steps: past the default bound of 40, which holds only without a time limit.
    let o = castl(&["solve", &d, &p, "--timeout", "600"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("; cost = 50 (unit cost)"),
        "{}",
        stdout(&o)
    );
    assert!(
        stdout(&o).contains("horizon 50 (step-optimal)"),
        "{}",
        stdout(&o)
    );
    let o = castl(&["solve", &d, &p]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("no plan of at most 40 steps"),
        "{}",
        stderr(&o)
    );
    // Any plan will do: no bound either.
    let o = castl(&["solve", &d, &p, "--satisficing"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("50 steps (satisficing)"),
        "{}",
        stdout(&o)
    );
    assert!(stderr(&o).contains("plan: 50 steps"), "{}", stderr(&o));
    // A bound the user gives holds for both sides.
    for backend in ["portfolio", "search", "sat"] {
        let o = castl(&["solve", &d, &p, "--max-horizon", "45", "--backend", backend]);
        assert_eq!(o.status.code(), Some(1), "{backend}: {}", stdout(&o));
        assert!(
            stderr(&o).contains("no plan of at most 45 steps"),
            "{backend}: {}",
            stderr(&o)
        );
    }
}

/// `castl solve` on the bundled blocksworld p04, with more arguments.
fn solve_p04(extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "solve",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
    ];
    args.extend_from_slice(extra);
    castl(&args)
}

#[test]
fn the_search_backend_reads_constraints_that_count_steps() {
    let dir = tempdir("search-within");
    let spec = dir.join("w.spec");
    std::fs::write(&spec, "within 8 holding(a)\n").expect("write");
    let spec = spec.to_string_lossy().into_owned();
    // The deadline is read from the clock the search's states carry: the plan is the
    // step-optimal SAT search's length, and valid.
    let search = solve_p04(&["--spec", &spec, "--backend", "search"]);
    let sat = solve_p04(&["--spec", &spec, "--backend", "sat"]);
    for o in [&search, &sat] {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
        assert!(stdout(o).contains("validated: Plan valid"), "{}", stdout(o));
    }
    assert!(
        stdout(&search).contains("; castl: search,"),
        "{}",
        stdout(&search)
    );
    let steps = |o: &std::process::Output| stdout(o).lines().filter(|l| l.starts_with('(')).count();
    assert_eq!(steps(&search), steps(&sat));
    // Any plan will do: the SAT side stays sequential (a parallel step would hold several
    // actions of the eight), beside the search.
    let o = solve_p04(&["--spec", &spec, "--satisficing"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("validated: Plan valid"),
        "{}",
        stdout(&o)
    );
    // A deadline no plan meets: the search sees every state (the step count is no part of
    // a state's identity, so there are finitely many) and proves that no plan exists.
    let tight = dir.join("t.spec");
    std::fs::write(&tight, "within 3 on(a, e)\n").expect("write");
    let o = solve_p04(&["--spec", &tight.to_string_lossy(), "--backend", "search"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no plan of any length"),
        "{}",
        stderr(&o)
    );
    let o = solve_p04(&["--backend", "search", "--parallel"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("sequential plans"), "{}", stderr(&o));
}

#[test]
fn the_portfolio_answers_where_the_sat_search_alone_runs_out_of_time() {
    // Openstacks p01 (30 steps): refuting horizons 18 to 29 takes SAT minutes, A* a second.
    let Some(root) = corpus() else { return };
    let dir = root.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical/openstacks");
    let o = castl(&[
        "solve",
        &dir.join("domain-p01.pddl").to_string_lossy(),
        &dir.join("p01.pddl").to_string_lossy(),
        "--timeout",
        "600",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("; castl: search, horizon 30 (step-optimal)"),
        "{out}"
    );
    // Childsnack's first IPC-2014 instance, any plan: found and validated.
    let cs = root.join("02-childsnack/ipc2014-optimal");
    let o = castl(&[
        "solve",
        &cs.join("domain.pddl").to_string_lossy(),
        &cs.join("instances/instance-1.pddl").to_string_lossy(),
        "--satisficing",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("(satisficing)") && stdout(&o).contains("validated: Plan valid"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn successors_are_exactly_the_applicable_actions_along_random_walks() {
    use castl::search::space::{Successors, holds, initial, step};
    for (name, c) in bundled_cases() {
        let g = grounded(&c);
        let compiled = lower(&g);
        let succ = Successors::new(&compiled);
        let words = compiled.names.len().div_ceil(64).max(1);
        let mut state = initial(&compiled, words);
        let mut next = Vec::new();
        let mut apps = Vec::new();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200 {
            succ.applicable(&compiled, &state, &mut apps);
            let brute: Vec<u32> = (0..compiled.actions.len() as u32)
                .filter(|&a| holds(&compiled.actions[a as usize].pre, &state))
                .collect();
            assert_eq!(apps, brute, "{name}");
            if apps.is_empty() {
                break;
            }
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let a = apps[(seed % apps.len() as u64) as usize];
            if !step(&compiled, &compiled.actions[a as usize], &state, &mut next) {
                break; // a deadline broken: no plan goes on from here
            }
            std::mem::swap(&mut state, &mut next);
        }
    }
}

/// A* holds every state it generates, each as large as the task's fluents, and one state
/// may have tens of thousands of children. Past `Control::max_bytes` (by default
/// `search::A_STAR_BYTES`) it stops as at a deadline, within an expansion too, and says so in
/// its counts: on 1.5 million fluents it had filled a 24 GB machine in a minute under
/// `--timeout 20`, and the kernel killed the whole portfolio. The greedy search stops as
/// promptly.
#[test]
fn the_searches_stop_at_their_limits_even_on_a_million_successors() {
    // Three parameters the precondition leaves free over 16 objects: 4,096 actions and as
    // many fluents (512 bytes a state), every one a child of the initial state (2.3 MB of
    // them with their nodes).
    let d = tempdir("a-star-cap");
    let dom = d.join("d.pddl");
    std::fs::write(
        &dom,
        "(define (domain w3) (:requirements :strips)\n (:predicates (p ?a ?b ?c) (q ?a) (done))\n (:action go :parameters (?a ?b ?c) :precondition (q ?a) :effect (p ?a ?b ?c))\n (:action fin :parameters (?x) :precondition (p ?x ?x ?x) :effect (done)))\n",
    )
    .expect("write");
    let objs: Vec<String> = (0..16).map(|i| format!("o{i}")).collect();
    let qs: Vec<String> = objs.iter().map(|o| format!("(q {o})")).collect();
    let prob = d.join("p.pddl");
    std::fs::write(
        &prob,
        format!(
            "(define (problem w) (:domain w3) (:objects {}) (:init {}) (:goal (done)))\n",
            objs.join(" "),
            qs.join(" ")
        ),
    )
    .expect("write");
    let c = case(&dom, &prob, None, None);
    let compiled = lower(&grounded(&c));
    let capped = Control {
        max_bytes: Some(256 << 10),
        ..Control::default()
    };
    let (found, stats) = optimal(&compiled, &capped);
    assert_eq!(found, Found::Stopped, "{stats:?}");
    assert!(stats.full, "{stats:?}");
    // Stopped within the first expansion, after its first 1,024 children.
    assert!(stats.bytes < 1 << 20, "{stats:?}");
    assert_eq!(stats.expanded, 1, "{stats:?}");
    // Within the default cap, the plan of two actions.
    let (found, stats) = optimal(&compiled, &Control::default());
    assert!(
        matches!(&found, Found::Plan(p) if p.len() == 2),
        "{found:?}"
    );
    assert!(!stats.full, "{stats:?}");
    // The greedy search reads the clock after every estimate, not every 64 entries: an
    // estimate took a tenth of a second on 1.5 million actions, and a five-second limit
    // waited minutes. Told to stop, it stops after the one estimate it is making.
    let stop = castl::stop::Stop::never();
    stop.cancel();
    let told = Control {
        stop: Some(stop),
        ..Control::default()
    };
    let (found, stats) = satisficing(&compiled, &told, &mut |_, _| {});
    assert_eq!(found, Found::Stopped, "{stats:?}");
    assert_eq!(stats.evaluated, 1, "{stats:?}");
}

/// A step-optimal portfolio gives A* a head start of a fixed number of evaluations: a small
/// task (the README's example) is answered by A* alone, before the SAT side starts, so the
/// plan is the same on every run however loaded the machine is, and it is A*'s own plan.
/// Past the head start the two sides race as before.
#[test]
fn a_small_step_optimal_task_gets_the_same_plan_on_every_run() {
    use castl::solve::{Engine, HEAD_START_EVALUATIONS, Request, Side, run};
    let c = bundled(
        "blocksworld",
        "p04.pddl",
        Some("p04-impl-glob"),
        Some("scene-p04.json"),
    );
    let g = grounded(&c);
    let stop = castl::stop::Stop::within(Some(120.0));
    let plan_of = |engine| {
        let req = Request {
            engine,
            ..Request::default()
        };
        let a = run(&g, &req, &stop).expect("runs");
        match a.outcome {
            castl::solve::Outcome::Plan { actions, .. } => (actions, a.by, a.search),
            o => panic!("{o:?}"),
        }
    };
    let (alone, _, stats) = plan_of(Engine::Heuristic);
    let stats = stats.expect("A* ran");
    assert!(stats.evaluated < HEAD_START_EVALUATIONS, "{stats:?}");
    check_plan("p04 impl-glob", &c, &g, &alone);
    for _ in 0..8 {
        let (plan, by, _) = plan_of(Engine::Portfolio);
        assert_eq!(by, Some(Side::Heuristic));
        assert_eq!(plan, alone);
    }
    // The cap itself: A* stops where it is told to, the same way on every machine.
    let compiled = lower(&g);
    let ctl = Control {
        max_evaluated: Some(2),
        ..Control::default()
    };
    let (found, stats) = optimal(&compiled, &ctl);
    // States are estimated as they come off the open list, one at a time, each before it
    // is expanded (the root's at the start): the third is never estimated.
    assert_eq!(found, Found::Stopped);
    assert!(stats.evaluated == 2 && stats.expanded <= 2, "{stats:?}");
}

#[test]
fn a_satisficing_run_proves_its_plan_shortest_on_the_core_the_sat_side_leaves() {
    // Kitchen p03 (11 actions). The SAT side has its fewest ∃-steps at once, and refuted
    // parallel horizons bound plans in steps, not in actions; A* bounded by the best plan
    // proves it shortest on the core the SAT side leaves free. Before, the run went on until
    // the time limit (600 s here) and never said the plan was shortest.
    let d = "domains/kitchen/domain.pddl";
    let p = "domains/kitchen/p03.pddl";
    let spec = "domains/kitchen/specs/p01-impl-glob.spec";
    for extra in [vec![], vec!["--spec", spec]] {
        let mut args = vec!["solve", d, p, "--satisficing", "--timeout", "600"];
        args.extend_from_slice(&extra);
        let o = castl(&args);
        assert_eq!(o.status.code(), Some(0), "{extra:?}: {}", stderr(&o));
        let out = stdout(&o);
        assert!(
            out.contains("11 steps (satisficing, proved shortest)")
                && out.contains("validated: Plan valid"),
            "{extra:?}: {out}"
        );
    }
    // The search alone: its A* bounded by its best plan (the probe of the first plan, or the
    // last round) proves it.
    let o = solve_p04(&["--satisficing", "--timeout", "600", "--backend", "search"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("; castl: search, 12 steps (satisficing, proved shortest)"),
        "{}",
        stdout(&o)
    );
    // The SAT side alone knows only that no plan has fewer parallel steps: it claims nothing.
    let sat_alone = |d: &str, p: &str| {
        castl(&[
            "solve",
            d,
            p,
            "--satisficing",
            "--timeout",
            "600",
            "--backend",
            "sat",
        ])
    };
    let o = sat_alone(d, p);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("11 steps (satisficing),"),
        "{}",
        stdout(&o)
    );
    // Unless its steps hold one action each, as on blocksworld (every action needs or gives
    // `handempty`): there a refuted horizon is a bound in actions, and once its schedule
    // ends on its own plan with every horizon below refuted, the plan is proved shortest.
    // Before, only a schedule cut short by the other side's plan could claim it.
    let o = sat_alone(
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p10.pddl",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("; castl: sat, 20 steps (satisficing, proved shortest)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn a_time_limited_satisficing_search_probes_its_first_plan_with_a_star() {
    // Openstacks p01: greedy search finds the optimum (30 actions) at once. The rounds after
    // it (plan neighbourhoods up to 64 MB, weighted A* pruned on g alone) reached the A* that
    // proves it only after 9 s; the probe (A* bounded by the first plan, for at least 0.1 s)
    // proves it in milliseconds, well inside this limit.
    let Some(root) = corpus() else { return };
    let dir = root.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical/openstacks");
    let c = case(
        &dir.join("domain-p01.pddl"),
        &dir.join("p01.pddl"),
        None,
        None,
    );
    let g = grounded(&c);
    let compiled = lower(&g);
    let ctl = Control {
        deadline: Some(std::time::Instant::now() + std::time::Duration::from_secs(5)),
        ..Control::default()
    };
    let (found, st) = satisficing(&compiled, &ctl, &mut |_, _| {});
    let Found::Plan(p) = found else {
        panic!("{found:?}")
    };
    check_plan("openstacks p01", &c, &g, &p);
    assert_eq!(
        (p.len(), st.proved),
        (30, 30),
        "proved shortest by the probe"
    );
}

#[test]
fn where_greedy_search_finds_nothing_a_star_takes_turns_before_a_first_plan() {
    // IPC-2014 satisficing childsnack instance-6: greedy search with h_FF took 58 s for its
    // first plan (67 actions), so the search alone (no SAT side to offer one) had nothing
    // by this limit.
    // Operator counting says 42 at the start, far above LM-cut, and 42 is the optimum: A*
    // takes turns beside the greedy round's slices and finds it, proved, long before the
    // limit (about 0.5 s).
    let Some(root) = corpus() else { return };
    let cs = root.join("02-childsnack/ipc2014-satisficing");
    let c = case(
        &cs.join("domain.pddl"),
        &cs.join("instances/instance-6.pddl"),
        None,
        None,
    );
    let g = grounded(&c);
    let compiled = lower(&g);
    let ctl = Control {
        deadline: Some(std::time::Instant::now() + std::time::Duration::from_secs(30)),
        ..Control::default()
    };
    let mut heard = Vec::new();
    let (found, st) = satisficing(&compiled, &ctl, &mut |p, _| heard.push(p.len()));
    let Found::Plan(p) = found else {
        panic!("{found:?} ({st:?})")
    };
    check_plan("childsnack instance-6", &c, &g, &p);
    assert_eq!((p.len(), st.proved), (42, 42), "{st:?}");
    // The shortest plan is the first one: A* found it, not the greedy round.
    assert_eq!(heard, [42]);
}

/// A plan another searcher offers (the SAT side, in the portfolio) is taken up in place of
/// a first plan of the search's own. Offered a shortest plan, the search hears no plan
/// (none is shorter) and ends on a shortest one, proved (the one offered, or another as
/// short that a closed neighbourhood gives); offered one with a detour, it hears only plans
/// shorter than it and ends on a shortest one. (Without the offer, its greedy search's first
/// plan would be heard: 22 and then 20 actions on p10.)
#[test]
fn the_satisficing_search_takes_up_a_plan_offered_in_place_of_its_own_first() {
    use castl::ground::Index;
    use castl::search::Offer;
    use std::sync::Arc;
    let cases = [
        (
            "blocksworld p10",
            bundled("blocksworld", "p10.pddl", None, None),
        ),
        (
            "blocksworld p04-impl-glob-attr",
            bundled(
                "blocksworld",
                "p04.pddl",
                Some("p04-impl-glob-attr"),
                Some("scene-p04.json"),
            ),
        ),
    ];
    for (name, c) in &cases {
        let g = grounded(c);
        let compiled = lower(&g);
        let Found::Plan(shortest) = optimal(&compiled, &Control::default()).0 else {
            panic!("{name}: no plan");
        };
        let offered = |plan: &[usize]| {
            let offer = Arc::new(Offer::default());
            offer.put(plan);
            Control {
                offer: Some(offer),
                ..Control::default()
            }
        };
        let mut heard = Vec::new();
        let (found, stats) = satisficing(&compiled, &offered(&shortest), &mut |p, _| {
            heard.push(p.len())
        });
        assert!(heard.is_empty(), "{name}: heard {heard:?}");
        let Found::Plan(end) = found else {
            panic!("{name}: {found:?}")
        };
        assert_eq!((end.len(), stats.proved), (shortest.len(), shortest.len()));
        check_plan(name, c, &g, &end);
        // The initial state again after two actions, then the shortest plan.
        let ix = Index::new(&c.task, &g);
        let detour: Vec<usize> = if *name == "blocksworld p10" {
            ["unstack", "stack"]
                .iter()
                .map(|n| ix.action_named(n, &["e", "g"]).expect("action"))
                .chain(shortest.iter().copied())
                .collect()
        } else {
            continue;
        };
        check_plan(name, c, &g, &detour);
        let mut heard = Vec::new();
        let (found, stats) = satisficing(&compiled, &offered(&detour), &mut |p, _| {
            heard.push(p.len())
        });
        assert!(
            !heard.is_empty() && heard.iter().all(|&n| n < detour.len()),
            "{name}: heard {heard:?}"
        );
        let Found::Plan(end) = found else {
            panic!("{name}: {found:?}")
        };
        assert_eq!((end.len(), stats.proved), (shortest.len(), shortest.len()));
        check_plan(name, c, &g, &end);
    }
}

/// While another searcher checks only the horizon just below the search's best plan
/// (`Offer::set_checking`), deciding whether a shorter plan exists, the satisficing search
/// looks for none by plan neighbourhoods or weighted rounds: A* bounded by the plan takes the
/// time. On blocksworld p10 the greedy search's first plan has 22 actions and the shortest
/// 20.
/// - Told that the other side checks 21 (and A* kept out by a memory cap of nothing), the
///   search keeps its 22 to the deadline; checking 20 and up, or once the other side says it
///   is done, it finds the 20.
/// - With A* let in, A* finds the 20 itself, proved shortest.
#[test]
fn the_satisficing_search_leaves_a_shorter_plan_to_a_side_deciding_it() {
    use castl::search::Offer;
    use std::sync::Arc;
    use std::time::{Duration, Instant};
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let g = grounded(&c);
    let compiled = lower(&g);
    let run = |checking: Option<usize>, max_bytes: Option<usize>, done_after: Option<Duration>| {
        let offer = Arc::new(Offer::default());
        offer.set_checking(checking);
        let started = Instant::now();
        let ctl = Control {
            deadline: Some(started + Duration::from_secs(1)),
            offer: Some(offer.clone()),
            max_bytes,
            ..Control::default()
        };
        let mut heard = Vec::new();
        let (found, stats) = std::thread::scope(|sc| {
            if let Some(d) = done_after {
                let o = offer.clone();
                sc.spawn(move || {
                    std::thread::sleep(d);
                    o.set_checking(None);
                });
            }
            satisficing(&compiled, &ctl, &mut |p, _| {
                heard.push((p.len(), started.elapsed()))
            })
        });
        let Found::Plan(p) = found else {
            panic!("{checking:?}: {found:?}")
        };
        check_plan("blocksworld p10", &c, &g, &p);
        (p.len(), stats.proved, heard)
    };
    let lens = |h: &[(usize, Duration)]| h.iter().map(|x| x.0).collect::<Vec<_>>();
    // Nobody deciding: 22, then 20 (the control: the search does improve it).
    let (len, _, heard) = run(None, Some(0), None);
    assert_eq!((len, lens(&heard)), (20, vec![22, 20]));
    // The other side decides whether a plan of fewer than 22 exists: the search waits.
    let (len, proved, heard) = run(Some(21), Some(0), None);
    assert_eq!((len, proved, lens(&heard)), (22, 0, vec![22]));
    // It checks horizons 20 and up: it does not decide that alone, the search improves.
    let (len, _, heard) = run(Some(20), Some(0), None);
    assert_eq!((len, lens(&heard)), (20, vec![22, 20]));
    // Done deciding (it found a plan of 21 steps with more actions, say): the search goes on.
    let wait = Duration::from_millis(300);
    let (len, _, heard) = run(Some(21), Some(0), Some(wait));
    assert_eq!((len, lens(&heard)), (20, vec![22, 20]));
    assert!(heard[1].1 >= wait, "improved while told to wait: {heard:?}");
    // A* takes the time: it finds the shortest plan, proved.
    let (len, proved, heard) = run(Some(21), None, None);
    assert_eq!((len, proved, lens(&heard)), (20, 20, vec![22, 20]));
}

/// The library frees what it allocates: many solves in one process (as `castl bench table`
/// runs its trials) hold no more memory after thirty than after five. Each run's SAT session
/// (CaDiCaL's clauses) used to be leaked on purpose, "freed at exit".
#[test]
fn many_solves_in_one_process_do_not_grow_its_memory() {
    use castl::solve::{Backend, Engine, Request, run};
    let rss = || -> u64 {
        let s = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
        s.split_whitespace()
            .nth(1)
            .and_then(|x| x.parse::<u64>().ok())
            .unwrap_or(0)
            * 4096
    };
    if rss() == 0 {
        eprintln!("skipped: no /proc/self/statm");
        return;
    }
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let g = grounded(&c);
    let req = Request {
        engine: Engine::Bounded(Backend::Sat),
        ..Request::default()
    };
    let solve = || {
        let a = run(&g, &req, &castl::stop::Stop::never()).expect("sat");
        assert!(matches!(a.outcome, castl::solve::Outcome::Plan { .. }));
    };
    for _ in 0..5 {
        solve();
    }
    let after5 = rss();
    for _ in 0..25 {
        solve();
    }
    let after30 = rss();
    assert!(
        after30 < after5 + (8 << 20),
        "{} MiB after 5 solves, {} MiB after 30",
        after5 >> 20,
        after30 >> 20
    );
}
