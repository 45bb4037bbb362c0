//! What the satisficing search adds: ∃-step parallel steps (one fixed order, valid plans,
//! never more steps than ∀-step), Rintanen's interleaved horizons (valid plans, the same
//! plan on every run, proofs of no plan), and plan improvement on the compiled task (action
//! elimination and plan neighbourhood graph search: never longer, still valid, constraints
//! kept).

mod common;
use castl::back::sat::{Profile, SatOutlet};
use castl::encode::{Answer, Encoder, Semantics};
use castl::ground::Index;
use castl::solve::{HorizonSearch as Search, Options, Outcome, Schedule};
use castl::validate::{Options as VOptions, validate};
use common::*;

/// The first horizon with a plan under `sem` (no symmetry breaking), with the plan, which
/// the validator accepts.
fn first(c: &Case, sem: Semantics, max: usize) -> Option<(usize, Vec<usize>)> {
    let g = grounded(c);
    let mut e = Encoder::new(&g, SatOutlet::new(None));
    e.set_semantics(sem);
    let h = (0..=max).find(|&h| e.check(h) == Answer::Sat)?;
    let actions = e.plan(h);
    let plan = plan_of(c, &g, &actions);
    let v = validate(&c.task, Some(&c.spec), &c.scene, &plan, VOptions::default());
    assert!(v.valid, "{sem:?}, horizon {h}: {:?}", v.failures);
    assert!(
        actions.len() >= h,
        "every step up to the last holds an action"
    );
    Some((h, actions))
}

fn valid(c: &Case, actions: &[usize]) -> bool {
    let g = grounded(c);
    let plan = plan_of(c, &g, actions);
    validate(&c.task, Some(&c.spec), &c.scene, &plan, VOptions::default()).valid
}

#[test]
fn exists_step_plans_are_valid_and_take_no_more_steps_than_forall_step() {
    let mut cases = vec![(
        "bw p10".to_string(),
        bundled("blocksworld", "p10.pddl", None, None),
    )];
    for f in ["p04-no", "p04-impl", "p04-glob", "p04-impl-glob-attr"] {
        cases.push((
            f.to_string(),
            bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json")),
        ));
    }
    cases.push((
        "kitchen p01".into(),
        bundled("kitchen", "p01.pddl", None, None),
    ));
    cases.push((
        "kitchen p01-glob".into(),
        bundled(
            "kitchen",
            "p01.pddl",
            Some("p01-glob"),
            Some("scene-p01.json"),
        ),
    ));
    if let Some(root) = corpus() {
        let icaps = root.join("03-ipc2006-pddl3/icaps2021-hard-constraints-classical");
        for d in ["rovers", "storage", "tpp", "trucks"] {
            let dir = icaps.join(d);
            let own = dir.join("domain-p01.pddl");
            let dom = if own.is_file() {
                own
            } else {
                dir.join("domain.pddl")
            };
            cases.push((
                format!("icaps {d} p01"),
                case(&dom, &dir.join("p01.pddl"), None, None),
            ));
        }
    }
    let mut fewer = 0;
    for (name, c) in &cases {
        let (hf, _) = first(c, Semantics::ForallStep, 40).unwrap_or_else(|| panic!("{name}"));
        let (he, _) = first(c, Semantics::ExistsStep, 40).unwrap_or_else(|| panic!("{name}"));
        assert!(he <= hf, "{name}: ∃-step {he} steps, ∀-step {hf}");
        fewer += usize::from(he < hf);
    }
    assert!(fewer > 0, "∃-step never took fewer steps than ∀-step");
}

/// Two actions where one disables the other: ∀-step needs two steps, ∃-step one, run in the
/// order that works (the disabled action first).
#[test]
fn an_exists_step_runs_its_actions_in_the_order_that_works() {
    let dir = tempdir("exists");
    let d = dir.0.join("d.pddl");
    let p = dir.0.join("p.pddl");
    std::fs::write(
        &d,
        "(define (domain order) (:requirements :strips :negative-preconditions)
  (:predicates (p) (q) (r) (s))
  (:action first-disables :parameters () :precondition (p) :effect (and (not (q)) (r)))
  (:action needs-q :parameters () :precondition (q) :effect (s)))",
    )
    .expect("write");
    std::fs::write(
        &p,
        "(define (problem o) (:domain order) (:init (p) (q)) (:goal (and (r) (s))))",
    )
    .expect("write");
    let c = case(&d, &p, None, None);
    let g = grounded(&c);
    let (hf, _) = first(&c, Semantics::ForallStep, 4).expect("plan");
    let (he, plan) = first(&c, Semantics::ExistsStep, 4).expect("plan");
    assert_eq!((hf, he), (2, 1));
    let names: Vec<&str> = plan.iter().map(|&a| g.action_names[a].as_str()).collect();
    assert_eq!(names, ["needs-q", "first-disables"]);
}

fn scheduled(c: &Case, sem: Semantics, max: usize, improving: bool) -> Outcome {
    let g = grounded(c);
    let opts = Options {
        semantics: sem,
        max_horizon: max,
        schedule: Some(Schedule::Interleaved),
        ..Options::default()
    };
    let mut s = Search::new(&g, SatOutlet::new(None), &opts, &mut |_| {});
    let from = s.first_horizon();
    let mut plans: Vec<usize> = Vec::new();
    let out = s.run_scheduled(from, improving, &|| usize::MAX, &mut |_| {}, &mut |p| {
        plans.push(p.len())
    });
    if let Outcome::Plan { actions, .. } = &out {
        assert!(valid(c, actions), "invalid interleaved plan");
        assert_eq!(
            plans.last(),
            Some(&actions.len()),
            "the last plan heard is the answer"
        );
        assert!(
            plans.windows(2).all(|w| w[1] < w[0]),
            "each plan shorter: {plans:?}"
        );
    }
    out
}

#[test]
fn interleaved_horizons_give_valid_plans_the_same_on_every_run() {
    let bw = bundled("blocksworld", "p10.pddl", None, None);
    let k = bundled(
        "kitchen",
        "p01.pddl",
        Some("p01-glob"),
        Some("scene-p01.json"),
    );
    for (name, c) in [("bw p10", &bw), ("kitchen p01-glob", &k)] {
        for sem in [Semantics::ExistsStep, Semantics::ForallStep] {
            let a = scheduled(c, sem, 200, false);
            let b = scheduled(c, sem, 200, false);
            assert!(matches!(a, Outcome::Plan { .. }), "{name} {sem:?}: {a:?}");
            assert_eq!(a, b, "{name} {sem:?}: two runs differ");
        }
        // Improving goes on below the first plan's horizon: never a longer plan.
        let Outcome::Plan { actions: first, .. } = scheduled(c, Semantics::ExistsStep, 200, false)
        else {
            unreachable!()
        };
        let Outcome::Plan { actions: best, .. } = scheduled(c, Semantics::ExistsStep, 200, true)
        else {
            panic!("{name}: improving lost the plan")
        };
        assert!(best.len() <= first.len(), "{name}");
    }
    // Sequential steps over interleaved horizons, improving to the end: the optimum (bw p10
    // has 20 steps), every horizon below it refuted.
    let Outcome::Plan { actions, .. } = scheduled(&bw, Semantics::Sequential, 200, true) else {
        panic!("no plan")
    };
    assert_eq!(actions.len(), 20);
}

#[test]
fn interleaved_horizons_prove_there_is_no_plan_and_say_why() {
    let bw = repo().join("domains/blocksworld");
    // p10 needs 20 steps: none up to 12.
    let c = case(&bw.join("domain.pddl"), &bw.join("p10.pddl"), None, None);
    match scheduled(&c, Semantics::ExistsStep, 12, false) {
        Outcome::NoPlan {
            bound,
            goal_reachable,
            ..
        } => assert_eq!((bound, goal_reachable), (12, Some(false))),
        o => panic!("{o:?}"),
    }
    let spec = "first-cd: sometime-before on(b, a), on(c, d)\nno-cd: never on(c, d)\n";
    let c = case(
        &bw.join("domain.pddl"),
        &bw.join("p01.pddl"),
        Some(spec),
        None,
    );
    let g = grounded(&c);
    match scheduled(&c, Semantics::ExistsStep, 10, true) {
        Outcome::NoPlan {
            goal_reachable,
            core,
            ..
        } => {
            assert_eq!(goal_reachable, Some(true));
            let names: Vec<&str> = core
                .constraints
                .iter()
                .map(|&k| g.constraints[k].name.as_str())
                .collect();
            assert_eq!(names, ["first-cd", "no-cd"]);
        }
        o => panic!("{o:?}"),
    }
}

/// Two blocks on the table, `a` to go on `b`; with `spec`, the compiled task's monitors.
fn two_blocks(spec: Option<&str>) -> Case {
    let dir = tempdir(&format!("two-{}", spec.is_some()));
    let p = dir.0.join("p.pddl");
    std::fs::write(
        &p,
        "(define (problem two) (:domain blocks) (:objects a b - block)
  (:init (clear a) (clear b) (ontable a) (ontable b) (handempty))
  (:goal (on a b)))",
    )
    .expect("write");
    case(
        &repo().join("domains/blocksworld/domain.pddl"),
        &p,
        spec,
        None,
    )
}

#[test]
fn action_elimination_drops_detours_but_not_what_a_constraint_needs() {
    use castl::search::{Control, neighbourhood, shorten};
    let quiet = Control::default();
    for spec in [None, Some("held: sometime holding(b)")] {
        let c = two_blocks(spec);
        let g = grounded(&c);
        let ix = Index::new(&c.task, &g);
        let act = |n: &str, args: &[&str]| ix.action_named(n, args).expect("action");
        // A detour through holding b, then the plan.
        let plan = vec![
            act("pick-up", &["b"]),
            act("put-down", &["b"]),
            act("pick-up", &["a"]),
            act("stack", &["a", "b"]),
        ];
        assert!(valid(&c, &plan));
        let compiled = castl::back::classical::lower(&g);
        let short = shorten(&compiled, &plan, &quiet).expect("runs");
        let near = neighbourhood(&compiled, &plan, 10_000, &quiet).expect("runs");
        // Two blocks: the neighbourhood closes (every reachable state), so it is shortest.
        assert!(near.whole, "{spec:?}");
        let near = near.plan;
        let want = if spec.is_some() { 4 } else { 2 };
        assert_eq!((short.len(), near.len()), (want, want), "{spec:?}");
        assert!(valid(&c, &short) && valid(&c, &near), "{spec:?}");
        // A plan that does not reach the goal is not castl's to shorten.
        assert_eq!(shorten(&compiled, &plan[..2], &quiet), None);
    }
}

#[test]
fn plan_improvement_never_lengthens_and_keeps_every_constraint() {
    use castl::search::{Control, neighbourhood, satisficing, shorten};
    let quiet = Control::default();
    let mut cases = vec![
        bundled("blocksworld", "p10.pddl", None, None),
        bundled(
            "kitchen",
            "p01.pddl",
            Some("p01-impl-glob"),
            Some("scene-p01.json"),
        ),
    ];
    for f in ["p04-impl", "p04-glob", "p04-impl-glob-attr"] {
        cases.push(bundled(
            "blocksworld",
            "p04.pddl",
            Some(f),
            Some("scene-p04.json"),
        ));
    }
    if let Some(root) = corpus() {
        for i in [20, 35] {
            cases.push(ipc_blocksworld(&root, i).0);
        }
    }
    for c in &cases {
        let g = grounded(c);
        let compiled = castl::back::classical::lower(&g);
        // Every plan the anytime search reports: each one valid and shorter than the last.
        let ctl = Control {
            deadline: Some(std::time::Instant::now() + std::time::Duration::from_secs(2)),
            ..Control::default()
        };
        let mut plans: Vec<Vec<usize>> = Vec::new();
        satisficing(&compiled, &ctl, &mut |p, _| plans.push(p.to_vec()));
        assert!(!plans.is_empty());
        for w in plans.windows(2) {
            assert!(w[1].len() < w[0].len());
        }
        for p in &plans {
            assert!(valid(c, p), "an improved plan is invalid");
            let s = shorten(&compiled, p, &quiet).expect("runs");
            let n = neighbourhood(&compiled, p, 4096, &quiet)
                .expect("runs")
                .plan;
            assert!(s.len() <= p.len() && n.len() <= p.len());
            assert!(valid(c, &s) && valid(c, &n));
        }
    }
}

/// Plan neighbourhoods hold their states as links (the state reached from, the action) and
/// make them again by replaying: a state held twice, or one made wrong, shows as a count
/// other than the reachable states' when the neighbourhood closes, or as a plan that is not
/// the shortest.
#[test]
fn a_plan_neighbourhood_holds_each_state_once_and_closes_on_the_reachable_ones() {
    use castl::search::space::{Successors, initial, step, steps_taken, words};
    use castl::search::{Control, Found, neighbourhood, optimal, satisficing};
    use std::collections::{HashSet, VecDeque};
    let quiet = Control::default();
    let mut cases = vec![
        (
            "bw p04".to_string(),
            bundled("blocksworld", "p04.pddl", None, None),
        ),
        (
            "bw p10".to_string(),
            bundled("blocksworld", "p10.pddl", None, None),
        ),
    ];
    for f in ["p04-impl", "p04-glob", "p04-impl-glob-attr"] {
        cases.push((
            f.to_string(),
            bundled("blocksworld", "p04.pddl", Some(f), Some("scene-p04.json")),
        ));
    }
    // Constraints that count steps: the states carry a step count and an age, and the
    // states that break a deadline are not reachable.
    let bw = repo().join("domains/blocksworld/domain.pddl");
    let p04 = repo().join("domains/blocksworld/p04.pddl");
    for (f, text) in [
        (
            "p04 within",
            "within 8 on(b, d)\nalways-within 1 holding(c), ontable(c)\n",
        ),
        (
            "p04 hold",
            "hold-during 2 6 not on(c, e)\nhold-after 11 handempty\n",
        ),
    ] {
        cases.push((f.to_string(), case(&bw, &p04, Some(text), None)));
    }
    for (name, c) in &cases {
        let g = grounded(c);
        let compiled = castl::back::classical::lower(&g);
        let Found::Plan(shortest) = optimal(&compiled, &quiet).0 else {
            panic!("{name}: no plan");
        };
        // The greedy search's first plan, longer than the shortest.
        let mut first: Option<Vec<usize>> = None;
        satisficing(&compiled, &quiet, &mut |p, _| {
            first.get_or_insert_with(|| p.to_vec());
        });
        let first = first.expect("a plan");
        // Every reachable state, breadth first, each held in full; with a clock, only those
        // fewer steps in than the plan is long (no others are on a shorter plan), and the
        // plan's own.
        let succ = Successors::new(&compiled);
        let w = words(compiled.names.len());
        let start = initial(&compiled, w);
        let mut seen: HashSet<Vec<u64>> = HashSet::from([start.clone()]);
        let (mut apps, mut next) = (Vec::new(), Vec::new());
        let mut queue = VecDeque::from([start.clone()]);
        while let Some(s) = queue.pop_front() {
            succ.applicable(&compiled, &s, &mut apps);
            for &a in &apps {
                if !step(&compiled, &compiled.actions[a as usize], &s, &mut next)
                    || steps_taken(&compiled, &next) >= first.len() as u64
                {
                    continue;
                }
                if seen.insert(next.clone()) {
                    queue.push_back(next.clone());
                }
            }
        }
        let mut s = start;
        for &a in &first {
            let i = compiled
                .actions
                .iter()
                .position(|x| x.ground == a)
                .expect("compiled");
            assert!(
                step(&compiled, &compiled.actions[i], &s, &mut next),
                "{name}"
            );
            s = next.clone();
            seen.insert(s.clone());
        }
        let reachable = seen.len();
        let near = neighbourhood(&compiled, &first, reachable + 1, &quiet).expect("runs");
        assert!(near.whole, "{name}: {} of {reachable}", near.states);
        assert_eq!(near.states, reachable, "{name}");
        assert_eq!(near.plan.len(), shortest.len(), "{name}");
        assert!(valid(c, &near.plan), "{name}");
        // Smaller budgets: exactly that many states, a valid plan, no longer as they grow.
        let mut last = first.len();
        for budget in [reachable / 16, reachable / 4, reachable / 2] {
            let budget = budget.max(first.len() + 2);
            let n = neighbourhood(&compiled, &first, budget, &quiet).expect("runs");
            assert!(!n.whole && n.states == budget, "{name}, budget {budget}");
            assert!(
                n.plan.len() <= last && valid(c, &n.plan),
                "{name}, budget {budget}"
            );
            last = n.plan.len();
        }
    }
}

#[test]
fn castl_solve_takes_the_parallel_kind_and_the_schedule() {
    let d = "domains/blocksworld/domain.pddl";
    let p = "domains/blocksworld/p10.pddl";
    for args in [
        vec!["--parallel=exists"],
        vec!["--parallel"],
        vec!["--satisficing", "--parallel=forall", "--horizons", "linear"],
        vec!["--satisficing", "--backend", "sat"],
        vec!["--satisficing", "--backend", "sat", "--timeout", "5"],
    ] {
        let mut a = vec!["solve", d, p];
        a.extend(&args);
        let o = castl(&a);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).contains("validated: Plan valid"), "{args:?}");
    }
    // The flag's value is optional, so it is given with `=` only: `--parallel` before the
    // domain, as a user types it, is the flag alone, not a value read from the domain.
    let o = castl(&["solve", "--parallel", d, p]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("parallel steps"), "{}", stdout(&o));
    // An interleaved schedule is for any plan, not the fewest steps.
    let o = castl(&["solve", d, p, "--horizons", "interleaved"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--satisficing"), "{}", stderr(&o));
}

/// With a long timeout, a satisficing run still ends as soon as the SAT side has refuted
/// every horizon below the best plan: that plan is then the shortest. (Were it to run on, the
/// test would wait out the ten minutes.)
#[test]
fn an_improving_run_ends_once_its_plan_is_proved_shortest() {
    use castl::solve::{Request, Want, run};
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let g = grounded(&c);
    let req = Request {
        want: Want::Improving,
        ..Request::default()
    };
    let a = run(&g, &req, &castl::stop::Stop::within(Some(600.0))).expect("sat");
    assert!(a.shortest, "the run ended on a proof, and says so");
    match a.outcome {
        Outcome::Plan { actions, .. } => {
            assert_eq!(actions.len(), 20, "p10's optimum");
            assert!(valid(&c, &actions));
        }
        o => panic!("{o:?}"),
    }
}

/// With constraints, the satisficing SAT side plans on the compiled task, where monitors are
/// fluents: actions that touch what a constraint reads (here every tray move, load and
/// serve) share ∃-step steps, where on the task itself they would go one per step.
#[test]
fn constrained_satisficing_steps_hold_several_constraint_touching_actions() {
    use castl::solve::{Backend, Engine, Request, Want, run};
    let c = bundled(
        "kitchen",
        "p01.pddl",
        Some("p01-impl-glob"),
        Some("scene-p01.json"),
    );
    let g = grounded(&c);
    assert!(!g.constraints.is_empty());
    // The horizon the SAT side found its plan at: its number of parallel steps.
    let steps = std::sync::Mutex::new(None);
    let on = |e: castl::solve::Event| {
        if let castl::solve::Event::Horizon {
            horizon,
            answer: Answer::Sat,
            ..
        } = e
        {
            steps.lock().expect("lock").get_or_insert(horizon);
        }
    };
    let req = Request {
        want: Want::AnyPlan,
        engine: Engine::Bounded(Backend::Sat),
        events: Some(&on),
        ..Request::default()
    };
    let a = run(&g, &req, &castl::stop::Stop::within(Some(120.0))).expect("sat");
    let steps = steps
        .into_inner()
        .expect("lock")
        .expect("a satisfiable horizon");
    match a.outcome {
        Outcome::Plan { actions, .. } => {
            assert!(valid(&c, &actions), "the plan breaks a constraint");
            // 21 or more actions, at least 14 of them touching a constraint's fluents.
            assert!(actions.len() >= 21, "{} actions", actions.len());
            assert!(steps * 2 < actions.len(), "{steps} steps");
        }
        o => panic!("{o:?}"),
    }
}

/// A satisficing run's SAT side breaks no symmetry (a model must then be the canonical one
/// of its class, which slows finding plans); a step-optimal run's does (it speeds the
/// refutations an optimum needs).
#[test]
fn satisficing_sat_side_goes_without_symmetry_breaking() {
    use castl::solve::{Backend, Engine, Request, Want, run};
    let c = bundled("kitchen", "p01.pddl", None, None);
    let g = grounded(&c);
    // How many objects the SAT side's symmetry classes hold, for one kind of run.
    let classes_of = |want: Want, seconds: f64| {
        let n = std::sync::Mutex::new(None);
        let on = |e: castl::solve::Event| {
            if let castl::solve::Event::Classes(cs) = e {
                *n.lock().expect("lock") = Some(cs.iter().map(Vec::len).sum::<usize>());
            }
        };
        let req = Request {
            want,
            engine: Engine::Bounded(Backend::Sat),
            max_horizon: Some(40),
            events: Some(&on),
            ..Request::default()
        };
        let a = run(&g, &req, &castl::stop::Stop::within(Some(seconds))).expect("sat");
        if want == Want::AnyPlan {
            assert!(matches!(a.outcome, Outcome::Plan { .. }), "{:?}", a.outcome);
        }
        n.into_inner().expect("lock").expect("a Classes event")
    };
    // (The step-optimal run's answer does not matter here: the classes come first.)
    assert!(
        classes_of(Want::Optimal, 0.5) > 0,
        "kitchen p01 has interchangeable objects"
    );
    assert_eq!(classes_of(Want::AnyPlan, 120.0), 0);
}

/// Why: symmetry breaking slows finding a plan at a satisfiable horizon. On childsnack 1 to
/// 5 at the ∃-step horizons 4 and 5 (the fewest parallel steps, both satisfiable), checked
/// as the interleaved schedule checks them (its CaDiCaL profile, turns of 250 conflicts
/// over one session, after horizon 0), the turns until a plan, up to 64 each, sum to 35
/// without lex-leader clauses and 289 with them (19 and 231 before 2026-12-24, when an
/// action's precondition became one clause per literal instead of a Tseitin variable; the
/// conflicts one task needs moved by up to four times with it, the sums far less).
#[test]
fn symmetry_breaking_slows_finding_a_plan_at_a_satisfiable_horizon() {
    let Some(root) = corpus() else { return };
    let mut turns = [0u32; 2];
    for instance in 1..=5 {
        let c = childsnack(&root, instance);
        let g = grounded(&c);
        let classes = castl::ground::symmetry::classes(&g);
        assert!(!classes.is_empty(), "childsnack {instance}");
        for h in [4, 5] {
            for symmetric in [false, true] {
                let out = SatOutlet::with_profile(None, None, Profile::Interleaved);
                let mut e = Encoder::new(&g, out);
                e.set_semantics(Semantics::ExistsStep);
                if symmetric {
                    e.set_symmetry(&classes);
                }
                assert_eq!(e.check(0), Answer::Unsat);
                let mut n = 1;
                while e.check_within(h, 250) == Answer::Unknown && n < 64 {
                    n += 1;
                }
                turns[usize::from(symmetric)] += n;
            }
        }
    }
    let [plain, symmetric] = turns;
    assert!(
        symmetric >= 4 * plain,
        "turns without symmetry breaking {plain}, with it {symmetric}"
    );
}

/// Pairs of actions that the mutex invariants keep out of one step need no interference
/// clause: on blocksworld (every pick-up and unstack needs `handempty` and adds a `holding`
/// the others' exclude) no chain is left, so a step adds one variable per action and per
/// fluent and no more, in both semantics, as in Madagascar (castl had 1,170 chain
/// variables per step on instance-35 before, and until 2026-12-24 a solver variable for
/// each action's precondition). Plans stay valid (the tests above).
#[test]
fn blocksworld_steps_need_no_interference_chain_where_mutexes_exclude_the_pair() {
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let g = grounded(&c);
    let per_step = g.actions.len() + g.fluents.len();
    for sem in [Semantics::ExistsStep, Semantics::ForallStep] {
        let mut e = Encoder::new(&g, SatOutlet::new(None));
        e.set_semantics(sem);
        e.add_step();
        let (before, solver_before) = (e.size.vars, e.out.stats.vars);
        e.add_step();
        assert_eq!(e.size.vars - before, per_step, "{sem:?}");
        // And the solver holds no more than these: no Tseitin variable for a precondition.
        assert_eq!(e.out.stats.vars - solver_before, per_step, "{sem:?}");
    }
}

/// A task with no mutex pair at all (two independent marks) has no exclusion to prune its
/// interference chains with: both parallel kinds leave the chains whole and plan (this
/// panicked once, when the empty exclusion was asked about a chain with one side empty).
#[test]
fn parallel_steps_plan_a_task_without_mutexes() {
    let dir = tempdir("no-mutex");
    let d = dir.0.join("d.pddl");
    let p = dir.0.join("p.pddl");
    std::fs::write(
        &d,
        "(define (domain free) (:requirements :strips) (:predicates (p ?x) (q ?x))
  (:action mark :parameters (?x) :precondition (p ?x) :effect (q ?x)))",
    )
    .expect("write");
    std::fs::write(
        &p,
        "(define (problem free1) (:domain free) (:objects a b)
  (:init (p a) (p b)) (:goal (and (q a) (q b))))",
    )
    .expect("write");
    let c = case(&d, &p, None, None);
    assert!(castl::ground::mutex::mutexes(&grounded(&c)).is_empty());
    for sem in [Semantics::ForallStep, Semantics::ExistsStep] {
        let (h, actions) = first(&c, sem, 3).expect("a plan");
        assert_eq!(
            (h, actions.len()),
            (1, 2),
            "{sem:?}: both marks in one step"
        );
    }
}

/// The interleaved schedule tells an offer the lowest horizon it checks, and nothing once it
/// returns: the heuristic side of the portfolio leaves a shorter plan to it while that is
/// just below the best plan (`Offer::set_checking`). Blocksworld p10, ∃-step, another side's
/// plan of 20 actions (the shortest) as the limit: the schedule checks from its lower bound
/// up (0, 5, 10, ...), ends checking 19 alone, and refutes it. (With one hand no two
/// blocksworld actions share a step, so no horizon below 20 has a plan.)
#[test]
fn the_interleaved_schedule_tells_the_offer_the_lowest_horizon_it_checks() {
    use castl::search::Offer;
    use std::sync::Arc;
    let c = bundled("blocksworld", "p10.pddl", None, None);
    let g = grounded(&c);
    let opts = Options {
        semantics: Semantics::ExistsStep,
        schedule: Some(Schedule::Interleaved),
        ..Options::default()
    };
    let offer = Arc::new(Offer::default());
    let mut s = Search::new(&g, SatOutlet::new(None), &opts, &mut |_| {});
    s.set_offer(offer.clone());
    let from = s.first_horizon();
    let seen = std::cell::RefCell::new(Vec::new());
    // `limit` is read at the top of every turn: what the offer was told by the turn before.
    let limit = || {
        let mut seen = seen.borrow_mut();
        let now = offer.checking();
        if seen.last() != Some(&now) {
            seen.push(now);
        }
        20
    };
    let out = s.run_scheduled(from, true, &limit, &mut |_| {}, &mut |p| {
        panic!("a plan of {} actions under a limit of 20", p.len())
    });
    assert!(matches!(out, Outcome::Timeout { reached: 19 }), "{out:?}");
    let seen = seen.into_inner();
    assert_eq!(seen.first(), Some(&None), "{seen:?}");
    assert_eq!(seen.last(), Some(&Some(19)), "{seen:?}");
    assert!(
        seen[1..].windows(2).all(|w| w[0] < w[1]),
        "lowest horizons rise as they are refuted: {seen:?}"
    );
    assert_eq!(offer.checking(), None, "told nothing once it returned");
}
