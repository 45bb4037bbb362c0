//! Motion: the planner's kinematics against the checker's, its collision model against the
//! checker's exact shapes, IK, RRT-Connect, the typed failures of step grounding, and the
//! independent motion check catching planted faults.

mod common;
use castl::ir::ObjId;
use castl::ir::scene::{Body, BodyKind, Pose, Scene};
use castl::motion::panda::{self, Config, DOF};
use castl::motion::rng::Rng;
use castl::motion::{Budget, Failure, Grounder, Primitive, World, ik, rrt};
use castl::motion_check;
use castl::tamp::{self, Verdict};
use common::*;
use nalgebra::Isometry3;

fn random_config(r: &mut Rng) -> Config {
    std::array::from_fn(|i| r.range(panda::LOWER[i], panda::UPPER[i]))
}

fn fig1() -> Case {
    bundled(
        "blocksworld-tables",
        "fig1.pddl",
        Some("fig1"),
        Some("fig1.json"),
    )
}

fn obj(c: &Case, name: &str) -> ObjId {
    c.task.find_object(name).expect("object")
}

fn grounder(scene: &Scene) -> Grounder {
    Grounder::new(
        World::new(tamp::base_of(scene), &scene.bodies),
        panda::READY,
        Budget::default(),
    )
}

#[test]
fn the_dh_table_and_the_urdf_chain_agree() {
    let mut r = Rng::new(1);
    let base = Isometry3::translation(0.1, -0.2, 0.05);
    for _ in 0..500 {
        let q = random_config(&mut r);
        let a = panda::fk(&base, &q).tcp;
        let b = motion_check::tool_pose(&base, &q);
        let dp = (a.translation.vector - b.translation.vector).norm();
        let dr = a.rotation.angle_to(&b.rotation);
        assert!(dp < 1e-9 && dr < 1e-9, "{q:?}: {dp} m, {dr} rad apart");
    }
    // And a figure from the published kinematics: at zero the flange stands 0.088 m ahead
    // of the axis and 0.333 + 0.316 + 0.384 - 0.107 m high (the wrist points down).
    let f = panda::fk(&Isometry3::identity(), &[0.0; DOF]);
    let p = f.flange.translation.vector;
    assert!((p.x - 0.088).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
    assert!(
        (p.z - (0.333 + 0.316 + 0.384 - 0.107)).abs() < 1e-12,
        "{p:?}"
    );
}

/// Random boxes around random configurations: whatever the checker's exact shapes hit, the
/// planner's cover hits too (the planner is conservative, never the other way round).
#[test]
fn the_planners_cover_holds_the_checkers_shapes() {
    let mut r = Rng::new(2);
    let (mut both, mut planner_only, mut selfs) = (0, 0, 0);
    for i in 0..3000 {
        let q = random_config(&mut r);
        let f = panda::fk(&Isometry3::identity(), &q);
        // A small box near some point of the arm.
        let at = [
            f.point(panda::At::Joint(1 + r.below(7))),
            f.tcp.translation.vector.into(),
        ][r.below(2)];
        let size = r.range(0.01, 0.05);
        let pose = Pose {
            x: at.x + r.range(-0.12, 0.12),
            y: at.y + r.range(-0.12, 0.12),
            z: at.z + r.range(-0.12, 0.12),
            yaw: r.range(-3.0, 3.0),
        };
        if pose.z - size / 2.0 < 0.0 {
            continue;
        }
        let mut scene = Scene::default();
        scene.bodies.insert(
            ObjId(0),
            Body {
                kind: BodyKind::Obstacle,
                pose,
                size: [size; 3],
                span: castl::diag::Span::new(castl::diag::FileId(0), 0, 0),
            },
        );
        let checker = motion_check::config_hits(&scene, &q);
        let mut g = grounder(&scene);
        let planner = g.hit(&q);
        // Self-collision and the floor count for both; only box hits are compared here.
        let checker_box = checker.as_deref().is_some_and(|m| m.contains(" hits "));
        if checker
            .as_deref()
            .is_some_and(|m| m.contains("hits itself"))
        {
            selfs += 1;
        }
        if checker_box {
            assert!(
                planner.is_some(),
                "case {i}: the checker sees `{checker:?}`, the planner nothing at {q:?}"
            );
            both += 1;
        } else if matches!(planner, Some(castl::motion::world::Hit::Body(_))) {
            planner_only += 1;
        }
    }
    assert!(
        selfs > 20,
        "too few self-collisions ({selfs}) to mean anything"
    );
    assert!(
        both > 100,
        "the test hit too few boxes ({both}) to mean anything"
    );
    // Conservative, not absurdly so.
    assert!(
        planner_only < 3 * both,
        "{planner_only} planner-only hits against {both}"
    );
}

#[test]
fn ik_reaches_what_fk_gives() {
    let mut r = Rng::new(3);
    let base = Isometry3::identity();
    let mut solved = 0;
    for _ in 0..60 {
        let q = random_config(&mut r);
        let target = panda::fk(&base, &q).tcp;
        if let Some(s) = ik::solve(&base, &panda::READY, &target, 10, &mut r, &mut |_| true) {
            let got = panda::fk(&base, &s).tcp;
            assert!((got.translation.vector - target.translation.vector).norm() < 2e-4);
            assert!(got.rotation.angle_to(&target.rotation) < 2e-3);
            assert!(panda::within_limits(&s));
            solved += 1;
        }
    }
    assert!(solved >= 50, "IK solved {solved} of 60 reachable poses");
}

#[test]
fn rrt_connect_is_deterministic_and_its_paths_pass_the_checker() {
    let c = fig1();
    let mut g = grounder(&c.scene);
    assert_eq!(g.hit(&panda::READY), None, "the ready pose is free");
    // A goal behind the tables: the arm must swing around.
    let goal: Config = [2.2, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8];
    assert_eq!(g.hit(&goal), None);
    let world = g.world.clone();
    let mut scratch = Vec::new();
    let mut plan = |seed: u64| {
        let mut rng = Rng::new(seed);
        let mut free = |q: &Config| world.collides(q, &[], &mut scratch).is_none();
        let mut p = rrt::connect(&panda::READY, &goal, 5000, &mut rng, &mut free).expect("a path");
        rrt::shortcut(&mut p, 50, &mut rng, &mut free);
        p
    };
    let a = plan(7);
    let b = plan(7);
    assert_eq!(a, b, "same seed, same path");
    assert_eq!(a.first(), Some(&panda::READY));
    assert_eq!(a.last(), Some(&goal));
    for w in a.windows(2) {
        let n = 400;
        for k in 0..=n {
            let q = rrt::lerp(&w[0], &w[1], k as f64 / n as f64);
            assert_eq!(motion_check::config_hits(&c.scene, &q), None, "{q:?}");
        }
    }
}

#[test]
fn grounding_fails_with_its_cause() {
    let c = fig1();
    let mut g = grounder(&c.scene);
    let mut rng = Rng::new(0);
    // Fig. 1: every grasp of the red block is blocked, and by whom.
    let red = obj(&c, "red");
    match g.step(0, Primitive::Pick { block: red }, &mut rng) {
        Err(Failure::GraspBlocked { block, by }) => {
            assert_eq!(block, red);
            let mut want = vec![obj(&c, "orange1"), obj(&c, "orange2"), obj(&c, "green")];
            want.sort();
            assert_eq!(by, want);
        }
        other => panic!("{other:?}"),
    }
    // Green can be picked, and set on the other table; then red can.
    let green = obj(&c, "green");
    let m = g
        .step(0, Primitive::Pick { block: green }, &mut rng)
        .expect("green");
    assert_eq!(m.segments.len(), 3);
    let t1 = obj(&c, "table1");
    g.step(
        1,
        Primitive::Place {
            block: green,
            onto: t1,
        },
        &mut rng,
    )
    .expect("put down");
    assert_eq!(g.support_of(green), Some(t1));
    g.step(2, Primitive::Pick { block: red }, &mut rng)
        .expect("red, once green is gone");
    // Holding red, another pick is inconsistent.
    assert!(matches!(
        g.step(3, Primitive::Pick { block: green }, &mut rng),
        Err(Failure::Inconsistent(_))
    ));
}

fn block(x: f64, y: f64, z: f64, s: [f64; 3]) -> Body {
    Body {
        kind: BodyKind::Block,
        pose: Pose { x, y, z, yaw: 0.0 },
        size: s,
        span: castl::diag::Span::new(castl::diag::FileId(0), 0, 0),
    }
}

#[test]
fn too_wide_and_no_placement_are_told_apart() {
    let mut scene = fig1().scene;
    let table = |x: f64, y: f64, s: f64| Body {
        kind: BodyKind::Table,
        pose: Pose {
            x,
            y,
            z: 0.05,
            yaw: 0.0,
        },
        size: [s, s, 0.1],
        span: castl::diag::Span::new(castl::diag::FileId(0), 0, 0),
    };
    scene.bodies.clear();
    scene.bodies.insert(ObjId(0), table(0.5, -0.25, 0.3));
    // A small table, just wide enough for the one block already on it.
    scene.bodies.insert(ObjId(1), table(0.5, 0.3, 0.09));
    scene
        .bodies
        .insert(ObjId(2), block(0.57, -0.17, 0.15, [0.1, 0.1, 0.1]));
    scene
        .bodies
        .insert(ObjId(3), block(0.43, -0.33, 0.12, [0.04, 0.04, 0.04]));
    scene
        .bodies
        .insert(ObjId(4), block(0.5, 0.3, 0.12, [0.04, 0.04, 0.04]));
    let mut g = grounder(&scene);
    let mut rng = Rng::new(0);
    assert_eq!(
        g.step(0, Primitive::Pick { block: ObjId(2) }, &mut rng),
        Err(Failure::TooWide { block: ObjId(2) })
    );
    g.step(0, Primitive::Pick { block: ObjId(3) }, &mut rng)
        .expect("a free block");
    match g.step(
        1,
        Primitive::Place {
            block: ObjId(3),
            onto: ObjId(1),
        },
        &mut rng,
    ) {
        Err(Failure::NoPlacement { onto, by }) => {
            assert_eq!(onto, ObjId(1));
            assert_eq!(by, [ObjId(4)]);
        }
        other => panic!("{other:?}"),
    }
}

/// The Fig. 1 run's motions pass the check; each planted fault fails it.
#[test]
fn the_motion_check_catches_planted_faults() {
    let c = fig1();
    let p = castl::pipeline::prepare(
        &mut castl::pipeline::Sources::new(),
        &castl::pipeline::TaskInputs::files(
            &repo().join("domains/blocksworld-tables/domain.pddl"),
            Some(&repo().join("domains/blocksworld-tables/fig1.pddl")),
            Some(&repo().join("domains/blocksworld-tables/specs/fig1.spec")),
            Some(&repo().join("domains/blocksworld-tables/fig1.json")),
        ),
    )
    .expect("prepares");
    let r = tamp::tamp(&p, &tamp::Options::default()).expect("no bug");
    let Verdict::Solved {
        motions: tamp::Motions::Arm { motions, .. },
        text,
        ..
    } = r.verdict
    else {
        panic!("{:?}", r.verdict)
    };
    let names: Vec<String> = c.task.objects().map(|(_, o)| o.name.clone()).collect();
    let (red, green) = (obj(&c, "red"), obj(&c, "green"));
    let (t0, t1, blue) = (obj(&c, "table0"), obj(&c, "table1"), obj(&c, "blue"));
    let o1 = obj(&c, "orange1");
    let o2 = obj(&c, "orange2");
    // Green is moved out of the way: to the other table or elsewhere on its own.
    assert!(text.contains("(pick-up green table0)"), "{text}");
    let green_on = if text.contains("(put-down green table1)") {
        t1
    } else {
        assert!(text.contains("(put-down green table0)"), "{text}");
        t0
    };
    let mut finals = vec![
        (red, Some(t1)),
        (green, Some(green_on)),
        (blue, Some(t1)),
        (o1, Some(t0)),
        (o2, Some(t0)),
    ];
    finals.sort();
    let tested =
        motion_check::check(&c.scene, &motions, &finals, &names).expect("the real motions pass");
    assert!(tested > 1000, "{tested} configurations tested");
    let fails =
        |m: &[castl::ir::trajectory::StepMotion], f: &[(ObjId, Option<ObjId>)], what: &str| {
            let e = motion_check::check(&c.scene, m, f, &names).expect_err(what);
            e.why
        };
    // 1. A joint beyond its limit.
    let mut m = motions.clone();
    m[0].segments[0].waypoints[1][3] = 0.5;
    assert!(fails(&m, &finals, "limits").contains("limits"));
    // 2. A waypoint that drives the hand into the table.
    let mut m = motions.clone();
    let seg = &mut m[0].segments[0];
    let last = *seg.waypoints.last().expect("waypoint");
    let base = tamp::base_of(&c.scene);
    let low = panda::fk(&base, &last).tcp;
    let into = Isometry3::translation(0.0, 0.0, -0.13) * low;
    let deep = ik::descend(&base, &last, &into, 500).expect("IK into the table");
    seg.waypoints.insert(seg.waypoints.len() - 1, deep);
    assert!(fails(&m, &finals, "collision").contains("hits"));
    // 3. A grasp that stops short of the block.
    let mut m = motions.clone();
    let approach = &mut m[0].segments[1];
    approach.waypoints.pop();
    approach.waypoints.pop();
    approach.waypoints.pop();
    approach.waypoints.pop();
    approach.waypoints.pop();
    approach.waypoints.pop();
    let e = fails(&m, &finals, "short grasp");
    assert!(e.contains("misses") || e.contains("starts"), "{e}");
    // 4. The final state the plan claims is not the one the motions leave.
    let mut wrong = finals.clone();
    for f in &mut wrong {
        if f.0 == red {
            f.1 = Some(t0);
        }
    }
    assert!(fails(&motions, &wrong, "final").contains("at the end"));
    // 5. Segments that do not join.
    let mut m = motions.clone();
    m[1].segments[0].waypoints[0][0] += 0.1;
    assert!(fails(&m, &finals, "gap").contains("starts"));
}

#[test]
fn the_reach_bound_holds_for_every_configuration_and_is_not_loose() {
    let bound = panda::reach_bound();
    let mut r = Rng::new(11);
    let base = Isometry3::translation(0.3, -0.2, 0.05);
    let shoulder = panda::shoulder(&base);
    let mut far: f64 = 0.0;
    for _ in 0..200_000 {
        // Any joint values, inside the limits or not: the bound is geometric.
        let q: Config =
            std::array::from_fn(|_| r.range(-std::f64::consts::PI, std::f64::consts::PI));
        let d = (panda::fk(&base, &q).tcp.translation.vector - shoulder.coords).norm();
        assert!(d <= bound + 1e-12, "{d} > {bound} at {q:?}");
        far = far.max(d);
    }
    assert!(
        bound - far < 0.03,
        "the bound {bound} is {} m above the farthest sample",
        bound - far
    );
}
