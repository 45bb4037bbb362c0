//! HouseChip end to end: every constraint class on the bundled map, the detour an obstacle
//! forces, generated maps, located map errors, and the independent path check catching
//! planted faults.

mod common;
use castl::ir::trajectory::Errand;
use castl::motion_check::route;
use castl::tamp::{self, Motions, Verdict};
use common::*;

const D: &str = "domains/housechip/domain.pddl";
const DIR: &str = "domains/housechip";

fn steps(out: &str) -> Vec<&str> {
    out.lines().filter(|l| l.starts_with('(')).collect()
}

fn tamp_run(
    problem: &str,
    scene: &str,
    spec: Option<&str>,
    extra: &[&str],
) -> std::process::Output {
    let p = format!("{DIR}/{problem}");
    let sc = format!("{DIR}/{scene}");
    let spec_path = spec.map(|s| format!("{DIR}/specs/{s}"));
    let mut args = vec!["tamp", D, &p, "--scene", &sc];
    if let Some(s) = &spec_path {
        args.extend(["--spec", s.as_str()]);
    }
    args.extend(extra);
    castl(&args)
}

/// The actions of a `--format json` account's plan.
fn json_plan(v: &serde_json::Value) -> Vec<&str> {
    v["plan"]
        .as_array()
        .expect("plan")
        .iter()
        .filter_map(|s| s["action"].as_str())
        .collect()
}

fn index(plan: &[&str], step: &str) -> usize {
    plan.iter()
        .position(|s| *s == step)
        .unwrap_or_else(|| panic!("{step} not in {plan:?}"))
}

#[test]
fn every_constraint_class_on_the_bundled_map() {
    for class in ["no", "impl", "glob", "impl-glob", "impl-glob-attr"] {
        let spec = format!("house1-{class}.spec");
        let o = tamp_run("house1.pddl", "house1.json", Some(&spec), &[]);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{class}: {out}{}", stderr(&o));
        assert!(out.contains("passed the independent motion check"), "{out}");
        let plan = steps(&out);
        match class {
            "no" => assert!(plan.contains(&"(visit room4)"), "{out}"),
            "impl" => assert!(
                index(&plan, "(visit room1)") < index(&plan, "(visit room3)"),
                "{out}"
            ),
            "glob" => assert!(!out.contains("room2 "), "entered the kitchen: {out}"),
            "impl-glob" => {
                assert!(
                    index(&plan, "(visit room3)") < index(&plan, "(visit room1)"),
                    "{out}"
                );
                assert!(!out.contains("k02"), "{out}");
            }
            _ => {
                // The largest bed (room3, size 3) first; no kitchen (room2).
                assert!(
                    index(&plan, "(visit room3)") < index(&plan, "(visit room1)"),
                    "{out}"
                );
                assert!(!out.contains("room2 "), "{out}");
            }
        }
        // The printed plan passes the validator with its spec.
        let d = tempdir(class);
        let f = d.0.join("plan");
        std::fs::write(&f, &out).expect("write");
        let v = castl(&[
            "validate",
            D,
            &format!("{DIR}/house1.pddl"),
            f.to_str().expect("path"),
            "--spec",
            &format!("{DIR}/specs/{spec}"),
            "--scene",
            &format!("{DIR}/house1.json"),
        ]);
        assert_eq!(v.status.code(), Some(0), "{class}: {}", stderr(&v));
    }
}

#[test]
fn an_obstacle_behind_the_short_way_forces_the_detour() {
    let o = tamp_run("detour.pddl", "detour.json", None, &["--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "solved");
    assert_eq!(v["counts"]["task_plans"], 2);
    let l = &v["lemmas"][0];
    assert_eq!(l["action"], "(move room0 room1 d01)");
    assert_eq!(l["kind"], "path-blocked");
    assert!(
        l["cause"]
            .as_str()
            .is_some_and(|c| c.contains("obstacle #1")),
        "{l}"
    );
    let plan = json_plan(&v);
    assert!(
        plan.contains(&"(move room0 room2 d02)") && plan.contains(&"(move room3 room1 d13)"),
        "{plan:?}"
    );
    assert!(!plan.contains(&"(move room0 room1 d01)"), "{plan:?}");
    // Without the wardrobe the short way works.
    let o = tamp_run("detour.pddl", "house1.json", None, &[]);
    let out = stdout(&o);
    // house1.json has k13 in room1, detour.pddl in room3: the scene disagrees with :init.
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        stderr(&o).contains("E0210") && stderr(&o).contains("key-at"),
        "{}",
        stderr(&o)
    );
    // --out: the route as JSON and the map per step, the blocking obstacle marked.
    let d = tempdir("out");
    let o = tamp_run(
        "detour.pddl",
        "detour.json",
        None,
        &["--out", d.0.to_str().expect("path")],
    );
    assert_eq!(o.status.code(), Some(0));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.0.join("route.json")).expect("route"))
            .expect("json");
    assert_eq!(r["steps"].as_array().map(Vec::len), Some(10));
    let lemma =
        std::fs::read_to_string(d.0.join("lemma-01-move-room0-room1-d01.svg")).expect("svg");
    assert!(
        lemma.contains("magenta: blocking") && lemma.contains("stroke=\"#c0c\""),
        "{lemma}"
    );
    let map = std::fs::read_to_string(d.0.join("map-10.svg")).expect("svg");
    assert!(
        map.contains("<polyline") && map.contains("stroke-dasharray=\"3,3\""),
        "the path and the visit circle"
    );
    // Keys picked up earlier are gone from the map; the first map has every key.
    let first = std::fs::read_to_string(d.0.join("map-01.svg")).expect("svg");
    let keys = |s: &str| s.matches("fill=\"gold\"").count();
    assert_eq!(keys(&first), 5, "every key at the start");
    assert!(
        keys(&map) < keys(&first),
        "keys picked up are not drawn again"
    );
}

#[test]
fn generated_maps_are_deterministic_and_solvable() {
    let mut lemmas = 0;
    for (class, seed) in [
        ("1", "1"),
        ("1", "2"),
        ("1", "3"),
        ("2", "1"),
        ("2", "5"),
        ("2", "6"),
    ] {
        let (a, b) = (
            tempdir(&format!("g{class}{seed}a")),
            tempdir(&format!("g{class}{seed}b")),
        );
        for d in [&a, &b] {
            let o = castl(&[
                "gen",
                "housechip",
                "--class",
                class,
                "--seed",
                seed,
                "-o",
                d.0.to_str().expect("path"),
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        }
        for f in ["domain.pddl", "problem.pddl", "scene.json"] {
            assert_eq!(
                std::fs::read(a.0.join(f)).ok(),
                std::fs::read(b.0.join(f)).ok(),
                "{f}"
            );
        }
        let p = |f: &str| a.0.join(f).to_string_lossy().into_owned();
        let scene: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(a.0.join("scene.json")).expect("scene"))
                .expect("json");
        let rooms = scene["objects"]
            .as_object()
            .expect("objects")
            .values()
            .filter(|o| o["geometry"]["kind"] == "room")
            .count();
        match class {
            "1" => assert!((4..=6).contains(&rooms), "{rooms} rooms"),
            _ => assert!((8..=12).contains(&rooms), "{rooms} rooms"),
        }
        let o = castl(&[
            "tamp",
            &p("domain.pddl"),
            &p("problem.pddl"),
            "--scene",
            &p("scene.json"),
            "--format",
            "json",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "class {class} seed {seed}: {}{}",
            stdout(&o),
            stderr(&o)
        );
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        lemmas += v["lemmas"].as_array().map_or(0, Vec::len);
        // An attribute constraint over room kinds reads on generated maps.
        let spec = a.0.join("spec.spec");
        std::fs::write(
            &spec,
            "no-storage: forall ?r: room where kind(?r) = storage . never visited(?r)\n",
        )
        .expect("spec");
        let o = castl(&[
            "check",
            &p("domain.pddl"),
            &p("problem.pddl"),
            "--scene",
            &p("scene.json"),
            "--spec",
            &p("spec.spec"),
        ]);
        let e = stderr(&o);
        // A map without a storage room gets a located "no object has" error, not a crash.
        assert!(o.status.code() == Some(0) || e.contains("E0204"), "{e}");
    }
    assert!(lemmas >= 1, "no generated case exercised the loop");
}

fn bad_map(tag: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(repo().join(format!("{DIR}/house1.json"))).expect("scene");
    assert!(text.contains(from), "{from}");
    let d = tempdir(tag);
    let f = d.0.join("scene.json");
    std::fs::write(&f, text.replacen(from, to, 1)).expect("write");
    let o = castl(&[
        "tamp",
        D,
        &format!("{DIR}/house1.pddl"),
        "--scene",
        f.to_str().expect("path"),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{tag}: {e}");
    assert!(e.contains("scene.json:"), "{tag}: not located: {e}");
    e
}

#[test]
fn bad_maps_are_located_errors() {
    let e = bad_map(
        "door",
        r#""gap": [20, 8, 20, 12]"#,
        r#""gap": [18, 8, 18, 12]"#,
    );
    assert!(
        e.contains("E0209") && e.contains("the door `d01` is not in a wall"),
        "{e}"
    );
    let e = bad_map("key", r#""at": [4, 14]"#, r#""at": [20, 14]"#);
    assert!(
        e.contains("E0209") && e.contains("the key `k01`") && e.contains("inside a wall"),
        "{e}"
    );
    let e = bad_map(
        "overlap",
        r#""rect": [20, 0, 40, 20]"#,
        r#""rect": [15, 0, 40, 20]"#,
    );
    assert!(e.contains("E0209") && e.contains("overlap"), "{e}");
    let e = bad_map("start", r#""start": [5, 5]"#, r#""start": [70, 5]"#);
    assert!(
        e.contains("E0209") && e.contains("the robot's start"),
        "{e}"
    );
    let e = bad_map(
        "outer",
        r#""gap": [40, 8, 40, 12]"#,
        r#""gap": [60, 8, 60, 12]"#,
    );
    assert!(e.contains("is in an outer wall"), "{e}");
    let e = bad_map(
        "diagonal",
        r#""gap": [20, 8, 20, 12]"#,
        r#""gap": [20, 8, 21, 12]"#,
    );
    assert!(e.contains("horizontal or vertical"), "{e}");
    let e = bad_map(
        "connects",
        r#""gap": [40, 8, 40, 12]"#,
        r#""gap": [20, 28, 20, 32.5]"#,
    );
    assert!(e.contains("E0210") || e.contains("E0209"), "{e}");
    let e = bad_map("kind", r#""kind": "door""#, r#""kind": "dor""#);
    assert!(e.contains("did you mean `door`"), "{e}");
}

/// The independent check rejects paths through walls, locked doors and obstacles, and
/// errands that end short.
#[test]
fn the_path_check_catches_planted_faults() {
    let p = castl::pipeline::prepare(
        &mut castl::pipeline::Sources::new(),
        &castl::pipeline::TaskInputs::files(
            &repo().join(D),
            Some(&repo().join(format!("{DIR}/detour.pddl"))),
            None,
            Some(&repo().join(format!("{DIR}/detour.json"))),
        ),
    )
    .expect("prepares");
    let r = tamp::tamp(&p, &tamp::Options::default()).expect("no bug");
    let Verdict::Solved {
        motions: Motions::Base { routes, .. },
        ..
    } = r.verdict
    else {
        panic!("{:?}", r.verdict)
    };
    let names: Vec<String> = p.task.objects().map(|(_, o)| o.name.clone()).collect();
    let scene = &p.scene;
    assert!(route::check(scene, &routes, &names).expect("real paths pass") > 20);
    let fails = |rs: &[castl::ir::trajectory::Route]| {
        route::check(scene, rs, &names).expect_err("a fault").why
    };
    // 1. Straight from the start through the wall into room1.
    let mut m = routes.clone();
    m[0].points = vec![[5.0, 5.0], [30.0, 5.0]];
    assert!(fails(&m).contains("crosses the wall"), "{}", fails(&m));
    // 2. Through d01, which is still locked at that point (the first errand).
    let mut m = routes.clone();
    m[0].points = vec![[5.0, 5.0], [5.0, 10.0], [25.0, 10.0]];
    assert!(fails(&m).contains("crosses the wall"));
    // 3. Into the wardrobe.
    let mut m = routes.clone();
    let last = routes.len() - 1;
    let end = *m[last].points.last().expect("point");
    m[last].points.push([22.0, 10.0]);
    m[last].points.push(end);
    let e = fails(&m);
    assert!(e.contains("obstacle #1") || e.contains("crosses"), "{e}");
    // 4. A visit that stops far from the centre.
    let mut m = routes.clone();
    let v = m
        .iter()
        .position(|r| matches!(r.errand, Errand::Visit { .. }))
        .expect("a visit");
    let from = m[v].points[0];
    m[v].points = vec![from];
    assert!(fails(&m).contains("not within 5"), "{}", fails(&m));
    // 5. A path that starts where the robot is not.
    let mut m = routes.clone();
    m[1].points[0][0] += 3.0;
    assert!(fails(&m).contains("the robot stands at"));
}

#[test]
fn a_split_room_is_entered_by_the_door_that_reaches_its_part() {
    // A wardrobe across room1: d01 opens onto its west part, its centre lies in the east
    // part. Visiting room1 after coming in through d01 fails; the lemma says "after coming in
    // through d01" (sound), and the loop goes round through d13.
    let o = tamp_run("split.pddl", "split.json", None, &["--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "solved");
    let plan = json_plan(&v);
    assert!(plan.contains(&"(move room3 room1 d13)"), "{plan:?}");
    assert_eq!(plan.last(), Some(&"(visit room1)"));
    let lemmas = v["lemmas"].as_array().expect("lemmas");
    assert!(!lemmas.is_empty());
    for l in lemmas {
        assert_eq!(l["sound"], true, "{l}");
        assert_eq!(
            l["history"][0], "the robot last came into `room1` through `d01`",
            "{l}"
        );
    }
    // The same map with its wardrobe across room0 instead: room2 lies beyond it, and no
    // other way leads there. A sound "infeasible", not a guess.
    let d = tempdir("north");
    let text = std::fs::read_to_string(repo().join(DIR).join("split.json")).expect("scene");
    let mut scene: serde_json::Value = serde_json::from_str(&text).expect("json");
    scene["map"]["obstacles"] = serde_json::json!([[0, 16, 20, 18]]);
    let sc = d.join("north.json");
    std::fs::write(&sc, scene.to_string()).expect("write");
    let problem = std::fs::read_to_string(repo().join(DIR).join("split.pddl"))
        .expect("problem")
        .replace("(visited room1)", "(visited room2)");
    let pp = d.join("north.pddl");
    std::fs::write(&pp, problem).expect("write");
    let o = castl(&[
        "tamp",
        D,
        pp.to_str().expect("path"),
        "--scene",
        sc.to_str().expect("path"),
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "infeasible", "{v}");
    let l = &v["lemmas"][0];
    assert_eq!(l["action"], "(unlock d02 k02 room0)");
    assert_eq!(l["sound"], true);
    assert!(
        l["history"][0]
            .as_str()
            .is_some_and(|h| h.contains("has not come into `room0` since the start")),
        "{l}"
    );
}

/// `castl gen housechip --class N` keeps its promise on 40 seeds per class: exactly the
/// class's obstacles, and the No task's first task plan runs into one (it fails in motion, so
/// Motion differs from Logic), after which the loop finds a motion-checked detour.
#[test]
fn generated_maps_keep_their_class_promises() {
    use castl::generate::{Class, HouseParams, housechip};
    use castl::pipeline::{Sources, prepare};
    for class in [1u8, 2] {
        for seed in 100..140 {
            let p = HouseParams::of_class(Class(class), seed);
            let g = housechip(&p).unwrap_or_else(|e| panic!("class {class} seed {seed}: {e}"));
            let scene: serde_json::Value = serde_json::from_str(&g.scene).expect("json");
            let obstacles = scene["map"]["obstacles"].as_array().map(Vec::len);
            assert_eq!(
                obstacles,
                Some(usize::from(class)),
                "class {class} seed {seed}"
            );
            let task = prepare(&mut Sources::new(), &g.inputs()).expect("reads back");
            let r = tamp::tamp(&task, &tamp::Options::default()).expect("no bug");
            assert!(
                matches!(r.verdict, Verdict::Solved { .. }),
                "class {class} seed {seed}: {:?}",
                r.verdict
            );
            let first = r.lemmas.iter().find(|l| l.attempt == 1);
            assert!(
                first.is_some_and(|l| l.cause.contains("obstacle")),
                "class {class} seed {seed}: the first plan did not meet an obstacle: {:?}",
                r.lemmas.iter().map(|l| &l.cause).collect::<Vec<_>>()
            );
        }
    }
}
