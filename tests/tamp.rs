//! `castl tamp`, `castl gen blocksworld` and scene geometry, end to end through the binary.

mod common;
use common::*;
use std::path::Path;

const D: &str = "domains/blocksworld-tables/domain.pddl";
const DIR: &str = "domains/blocksworld-tables";

fn tamp(problem: &str, scene: &str, spec: Option<&str>, extra: &[&str]) -> std::process::Output {
    let p = format!("{DIR}/{problem}");
    let sc = format!("{DIR}/{scene}");
    let mut args = vec!["tamp", D, &p, "--scene", &sc];
    let spec_path;
    if let Some(s) = spec {
        spec_path = format!("{DIR}/specs/{s}");
        args.extend(["--spec", &spec_path]);
    }
    args.extend(extra);
    castl(&args)
}

fn steps(out: &str) -> Vec<&str> {
    out.lines().filter(|l| l.starts_with('(')).collect()
}

#[test]
fn fig1_moves_the_green_neighbour_first_and_never_an_orange_block() {
    let o = tamp("fig1.pddl", "fig1.json", Some("fig1.spec"), &[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    let plan = steps(&out);
    assert_eq!(plan.len(), 4, "{out}");
    assert_eq!(plan[0], "(pick-up green table0)");
    assert_eq!(plan[2], "(pick-up red table0)");
    assert_eq!(plan[3], "(put-down red table1)");
    assert!(!out.contains("(pick-up orange"), "{out}");
    // The direct plan failed in motion, and the lemma says why.
    assert!(
        out.contains("lemma 1 (sound): never (pick-up red table0) while `red`, `orange1`, `orange2`, `green` have not moved since the start")
            && out.contains("puts the fingers into `orange1`, `orange2`, `green`"),
        "{out}"
    );
    assert!(out.contains("passed the independent motion check"), "{out}");
    // The printed plan is a plan file the validator accepts, constraint and all.
    let d = tempdir("fig1");
    let plan_file = d.join("fig1.plan");
    std::fs::write(&plan_file, &out).expect("write");
    let v = castl(&[
        "validate",
        D,
        &format!("{DIR}/fig1.pddl"),
        plan_file.to_str().expect("path"),
        "--spec",
        &format!("{DIR}/specs/fig1.spec"),
        "--scene",
        &format!("{DIR}/fig1.json"),
    ]);
    assert_eq!(v.status.code(), Some(0), "{}", stderr(&v));
}

#[test]
fn walled_is_motion_infeasible_under_the_constraint_and_says_why() {
    let o = tamp("walled.pddl", "walled.json", Some("walled.spec"), &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(stdout(&o).is_empty());
    assert!(
        e.contains("infeasible: no motion-feasible plan of up to 60 steps (every lemma used is sound): lemma 1 and the constraint `keep-orange` rule out every plan"),
        "{e}"
    );
    assert!(
        e.contains("lemma 1 (sound): never (pick-up red table0) while `red`, `orange1`"),
        "{e}"
    );
    // Without the constraint an orange block may move, and the task is feasible.
    let o = tamp("walled.pddl", "walled.json", None, &[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert!(steps(&out)[0].starts_with("(pick-up orange"), "{out}");
}

#[test]
fn same_seed_same_bytes_and_out_writes_trajectories_and_pictures() {
    let (a, b) = (tempdir("a"), tempdir("b"));
    let run = |d: &Path| {
        tamp(
            "fig1.pddl",
            "fig1.json",
            Some("fig1.spec"),
            &["--seed", "5", "--out", d.to_str().expect("path")],
        )
    };
    let (x, y) = (run(&a), run(&b));
    assert_eq!(x.status.code(), Some(0), "{}", stderr(&x));
    assert_eq!(stdout(&x), stdout(&y), "stdout differs between two runs");
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .expect("dir")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let files = names(&a);
    assert_eq!(files, names(&b));
    for want in [
        "trajectory.json",
        "step-01.svg",
        "step-04.svg",
        "final.svg",
        "lemma-01-pick-up-red-table0.svg",
    ] {
        assert!(
            files.iter().any(|f| f == want),
            "{want} missing from {files:?}"
        );
    }
    for f in &files {
        assert_eq!(
            std::fs::read(a.join(f)).ok(),
            std::fs::read(b.join(f)).ok(),
            "{f} differs"
        );
    }
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("trajectory.json")).expect("read"))
            .expect("json");
    let steps = t["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), 4);
    assert_eq!(steps[0]["action"], "(pick-up green table0)");
    let segs = steps[0]["segments"].as_array().expect("segments");
    assert_eq!(
        segs.iter()
            .map(|s| s["phase"].as_str().unwrap_or(""))
            .collect::<Vec<_>>(),
        ["transit", "approach", "retreat"]
    );
    assert_eq!(segs[0]["waypoints"][0].as_array().map(Vec::len), Some(7));
    let lemma = std::fs::read_to_string(a.join("lemma-01-pick-up-red-table0.svg")).expect("svg");
    assert!(
        lemma.starts_with("<svg")
            && lemma.contains("blocked by (magenta): orange1, orange2, green"),
        "{lemma}"
    );
    let step = std::fs::read_to_string(a.join("step-03.svg")).expect("svg");
    assert!(step.contains("<polyline") && step.contains("step 3: (pick-up red table0)"));
    // One side view per table, and the arm drawn at the grasp.
    assert!(
        step.contains("side of table0") && step.contains("side of table1"),
        "{step}"
    );
    assert!(step.contains("the arm at the grasp"), "{step}");
    assert!(lemma.contains("the arm at the blocked grasp"), "{lemma}");
    // Another seed may sample other motions, but the plan and the lemmas are the same.
    let z = tamp(
        "fig1.pddl",
        "fig1.json",
        Some("fig1.spec"),
        &["--seed", "6"],
    );
    assert_eq!(steps_of(&stdout(&z)), steps_of(&stdout(&x)));
}

fn steps_of(s: &str) -> Vec<String> {
    s.lines()
        .filter(|l| l.starts_with('(') || l.starts_with("; lemma"))
        .map(String::from)
        .collect()
}

#[test]
fn json_has_the_plan_the_motions_the_lemmas_counts_and_times() {
    let o = tamp(
        "fig1.pddl",
        "fig1.json",
        Some("fig1.spec"),
        &["--format", "json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["verdict"], "solved");
    assert_eq!(v["plan"].as_array().map(Vec::len), Some(4));
    assert_eq!(v["steps"].as_array().map(Vec::len), Some(4));
    assert!(
        v["steps"]
            .as_array()
            .expect("steps")
            .iter()
            .all(|s| s["motion"] == "ok")
    );
    let l = &v["lemmas"][0];
    assert_eq!(l["kind"], "grasp-blocked");
    assert_eq!(l["action"], "(pick-up red table0)");
    assert_eq!(l["step"], 1);
    // Every blocker stands where it started: the lemma is sound, stated with the history.
    assert_eq!(l["sound"], true, "{l}");
    assert_eq!(l["while"].as_array().map(Vec::len), Some(0), "{l}");
    assert!(
        l["history"][0]
            .as_str()
            .is_some_and(|h| h.contains("`green`") && h.ends_with("have not moved since the start")),
        "{l}"
    );
    assert!(v["counts"]["task_plans"].as_u64() >= Some(2));
    assert!(v["counts"]["collision_checks"].as_u64() > Some(0));
    assert!(v["times"]["motion_s"].as_f64().is_some());
    // No motion-feasible plan: exit 1, and what ruled the rest out.
    let o = tamp(
        "walled.pddl",
        "walled.json",
        Some("walled.spec"),
        &["--format", "json"],
    );
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "infeasible");
    assert_eq!(v["lemmas"][0]["sound"], true);
    assert_eq!(v["ruled_out_by"]["constraints"][0], "keep-orange");
    assert_eq!(v["ruled_out_by"]["lemmas"][0], 1);
}

#[test]
fn generated_environments_are_deterministic_valid_and_solved() {
    for (class, seed) in [("1", "1"), ("1", "3"), ("2", "1"), ("2", "4")] {
        let (a, b) = (
            tempdir(&format!("g{class}{seed}a")),
            tempdir(&format!("g{class}{seed}b")),
        );
        for d in [&a, &b] {
            let o = castl(&[
                "gen",
                "blocksworld",
                "--class",
                class,
                "--seed",
                seed,
                "-o",
                d.to_str().expect("path"),
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        }
        for f in ["domain.pddl", "problem.pddl", "scene.json"] {
            assert_eq!(
                std::fs::read(a.join(f)).ok(),
                std::fs::read(b.join(f)).ok(),
                "{f}"
            );
        }
        let scene: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(a.join("scene.json")).expect("scene"))
                .expect("json");
        let objects = scene["objects"].as_object().expect("objects");
        let tables = objects.keys().filter(|k| k.starts_with("table")).count();
        let blocks = objects.keys().filter(|k| k.starts_with("block")).count();
        match class {
            "1" => assert!(
                tables == 2 && (4..=6).contains(&blocks),
                "{tables} {blocks}"
            ),
            _ => assert!(
                tables == 3 && (8..=12).contains(&blocks),
                "{tables} {blocks}"
            ),
        }
        // Attribute constraints work on generated scenes.
        let spec = a.join("spec.spec");
        let colour = objects["block0"]["color"].as_str().expect("a colour");
        std::fs::write(&spec, format!("keep: forall ?b: block where color(?b) = {colour} and ?b != block0 . never holding(?b)\n")).expect("spec");
        let p = |f: &str| a.join(f).to_string_lossy().into_owned();
        let o = castl(&[
            "check",
            &p("domain.pddl"),
            &p("problem.pddl"),
            "--spec",
            &p("spec.spec"),
            "--scene",
            &p("scene.json"),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let o = castl(&[
            "tamp",
            &p("domain.pddl"),
            &p("problem.pddl"),
            "--scene",
            &p("scene.json"),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "class {class} seed {seed}: {}{}",
            stdout(&o),
            stderr(&o)
        );
    }
    // The bundled generated environments are exactly what the generator writes.
    for (class, seed) in [("1", "1"), ("2", "1")] {
        let d = tempdir(&format!("bundled{class}"));
        let o = castl(&[
            "gen",
            "blocksworld",
            "--class",
            class,
            "--seed",
            seed,
            "-o",
            d.to_str().expect("path"),
        ]);
        assert_eq!(o.status.code(), Some(0));
        let bundled = repo().join(format!("{DIR}/gen/class{class}-seed{seed}"));
        for f in ["problem.pddl", "scene.json"] {
            assert_eq!(
                std::fs::read_to_string(d.join(f)).ok(),
                std::fs::read_to_string(bundled.join(f)).ok(),
                "{}/{f}: regenerate with `castl gen blocksworld --class {class} --seed {seed} -o {}`",
                bundled.display(),
                bundled.display()
            );
        }
    }
    let o = castl(&[
        "gen",
        "blocksworld",
        "--tables",
        "9",
        "-o",
        "/nonexistent/x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--tables must be 1 to 4"));
}

/// Writes a scene with one change to the Fig. 1 scene and runs `check` and `tamp` on it.
fn bad_scene(tag: &str, from: &str, to: &str) -> (String, String) {
    let text = std::fs::read_to_string(repo().join(format!("{DIR}/fig1.json"))).expect("scene");
    assert!(text.contains(from), "{from}");
    let d = tempdir(tag);
    let f = d.join("scene.json");
    std::fs::write(&f, text.replacen(from, to, 1)).expect("write");
    let fs = f.to_string_lossy().into_owned();
    let p = format!("{DIR}/fig1.pddl");
    let o = castl(&["tamp", D, &p, "--scene", &fs]);
    assert_eq!(o.status.code(), Some(2), "{tag}: {}", stderr(&o));
    (stderr(&o), fs)
}

#[test]
fn bad_geometry_is_a_located_error() {
    let cases = [
        (
            "negative",
            r#""size": [0.04, 0.04, 0.04]}}"#,
            r#""size": [0.04, -0.04, 0.04]}}"#,
            "E0209",
            "must be positive",
        ),
        (
            "overlap",
            r#""pose": [0.455, -0.25, 0.12]"#,
            r#""pose": [0.47, -0.25, 0.12]"#,
            "E0209",
            "overlap by",
        ),
        (
            "floating",
            r#""pose": [0.45, 0.3, 0.12]"#,
            r#""pose": [0.45, 0.3, 0.2]"#,
            "E0209",
            "rests on nothing",
        ),
        (
            "nan",
            r#""pose": [0.45, 0.3, 0.12]"#,
            r#""pose": [0.45, "NaN", 0.12]"#,
            "E0209",
            "finite numbers",
        ),
        (
            "kind",
            r#""kind": "table", "pose": [0.5, 0.3"#,
            r#""kind": "tabel", "pose": [0.5, 0.3"#,
            "E0209",
            "did you mean `table`",
        ),
        (
            "table-off-floor",
            r#""pose": [0.5, 0.3, 0.05]"#,
            r#""pose": [0.5, 0.3, 0.3]"#,
            "E0209",
            "does not stand on the floor",
        ),
        (
            "moved",
            r#""pose": [0.45, 0.3, 0.12]"#,
            r#""pose": [0.45, -0.35, 0.12]"#,
            "E0210",
            "but in the problem's :init it stands on `table1`",
        ),
    ];
    for (tag, from, to, code, msg) in cases {
        let (e, file) = bad_scene(tag, from, to);
        assert!(e.contains(code) && e.contains(msg), "{tag}: {e}");
        // Located: file:line:col.
        assert!(e.contains(&format!("{file}:")), "{tag}: {e}");
    }
    // The arm must start free: a base under a table.
    let (e, _) = bad_scene(
        "base",
        r#""base": [0, 0, 0, 0]"#,
        r#""base": [0.5, -0.25, 0, 0]"#,
    );
    assert!(
        e.contains("E0209") && e.contains("the robot's home configuration puts the arm into"),
        "{e}"
    );
    let (e, _) = bad_scene(
        "home",
        r#""base": [0, 0, 0, 0]"#,
        r#""base": [0, 0, 0, 0], "home": [0, 0, 0]"#,
    );
    assert!(e.contains("has 3 joint angles; the Panda has 7"), "{e}");
    // A block without geometry is pointed at where the problem declares it.
    let (e, _) = bad_scene(
        "missing",
        r#""blue": {"color": "blue", "geometry": {"kind": "block", "pose": [0.45, 0.3, 0.12], "size": [0.04, 0.04, 0.04]}}"#,
        r#""blue": {"color": "blue"}"#,
    );
    assert!(
        e.contains("E0209") && e.contains("`blue` has no geometry") && e.contains("fig1.pddl:"),
        "{e}"
    );
    // Every scene without geometry still reads; tamp says what it needs.
    let o = castl(&[
        "tamp",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "--scene",
        "domains/blocksworld/scene-p04.json",
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("has no motion") && e.contains("domain.pddl:"),
        "{e}"
    );
    let o = castl(&["tamp", D, &format!("{DIR}/fig1.pddl")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--scene"));
}

/// `castl bench motion` runs castl's planner on the TAMP runs' transits and, when
/// `$CASTL_MOTION_PYTHON` has OMPL and pybullet (CI installs them), the peer on the same
/// queries. Figures are not asserted (the machines are noisy), only that both ran and solved.
#[test]
fn bench_motion_runs_castl_and_the_peer_on_the_same_queries() {
    let python = std::env::var("CASTL_MOTION_PYTHON").ok();
    let mut args = vec!["bench", "motion", "--seeds", "1", "--runs", "1"];
    if let Some(p) = &python {
        args.extend(["--python", p.as_str()]);
    } else {
        eprintln!("note: CASTL_MOTION_PYTHON is not set; the peer is not run");
    }
    let o = castl(&args);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    for class in ["1", "2"] {
        let row = out
            .lines()
            .find(|l| l.starts_with(class) && l.contains(" ms "))
            .unwrap_or_else(|| panic!("no class-{class} row in\n{out}"));
        let cols: Vec<&str> = row.split_whitespace().collect();
        let queries: usize = cols[1].parse().expect("a query count");
        assert!(queries >= 1, "{row}");
        assert!(
            row.contains(&format!("{queries}/{queries}")),
            "castl solved every query: {row}"
        );
        if python.is_some() {
            assert!(
                row.matches(&format!("{queries}/{queries}")).count() == 2,
                "the peer solved them too: {row}"
            );
            assert!(row.contains('x'), "a ratio: {row}");
        }
    }
    assert!(out.contains("whole TAMP loop per case"), "{out}");
}

/// The README's first command, read from the README itself: the Fig. 1 `tamp` run.
#[test]
fn the_readme_first_command_is_the_fig1_tamp_run_and_works() {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README");
    let block = readme.split("```sh\n").nth(1).expect("a sh block");
    let first = block.lines().next().expect("a first command");
    let args: Vec<&str> = first
        .strip_prefix("cargo run -- ")
        .unwrap_or_else(|| panic!("the first command runs castl through cargo: {first}"))
        .split_whitespace()
        .collect();
    assert_eq!(args.first(), Some(&"tamp"), "{first}");
    assert!(first.contains("fig1"), "{first}");
    let o = castl(&args);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert_eq!(
        steps(&out).first(),
        Some(&"(pick-up green table0)"),
        "{out}"
    );
    assert_eq!(
        block.lines().nth(1),
        Some("cargo test"),
        "the second command runs the tests"
    );
}

/// A spec file in `dir`, for a task of the blocksworld-tables fixtures.
fn spec_file(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write spec");
    p.to_str().expect("path").to_string()
}

/// A copy of a bundled scene with some bodies' `x` changed.
fn moved_scene(dir: &Path, scene: &str, xs: &[(&str, f64)]) -> String {
    let text = std::fs::read_to_string(repo().join(DIR).join(scene)).expect("scene");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    for (name, x) in xs {
        v["objects"][*name]["geometry"]["pose"][0] = serde_json::json!(x);
    }
    let p = dir.join(scene);
    std::fs::write(&p, serde_json::to_string_pretty(&v).expect("json")).expect("write");
    p.to_str().expect("path").to_string()
}

/// The lemma lines of a run's account.
fn lemma_lines(s: &str) -> Vec<&str> {
    s.lines()
        .map(|l| l.trim_start_matches("; "))
        .filter(|l| l.starts_with("lemma "))
        .collect()
}

#[test]
fn blockers_that_must_stay_on_their_table_are_moved_along_it() {
    // The blocked grasp is blamed on blockers that have not moved since the start, not on
    // their table: a plan that sets them down elsewhere on the same table is not lost.
    let d = tempdir("stay");
    let cases = [
        (
            "fig1.pddl",
            "fig1.json",
            "keep-orange: forall ?b: block where color(?b) = orange . never holding(?b)\n\
             green-stays: never on-table(green, table1) or (exists ?x: block . on(green, ?x))\n",
            vec!["(put-down green table0)"],
        ),
        (
            "walled.pddl",
            "walled.json",
            "stay-home: forall ?b: block where color(?b) = orange . never on-table(?b, table1) or (exists ?x: block . on(?b, ?x))\n",
            vec![],
        ),
    ];
    for (k, (problem, scene, spec, must)) in cases.iter().enumerate() {
        let spec = spec_file(&d, &format!("stay{k}.spec"), spec);
        let (p, sc) = (format!("{DIR}/{problem}"), format!("{DIR}/{scene}"));
        let o = castl(&["tamp", D, &p, "--scene", &sc, "--spec", &spec]);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{problem}: {out}{}", stderr(&o));
        assert!(out.contains("passed the independent motion check"), "{out}");
        let plan = steps(&out);
        assert_eq!(plan.last(), Some(&"(put-down red table1)"), "{out}");
        for m in must {
            assert!(plan.contains(m), "{problem}: {m} not in {plan:?}");
        }
        // Some blocker was set down again on table0, and every lemma is sound.
        assert!(
            plan.iter()
                .any(|s| s.starts_with("(put-down") && s.ends_with("table0)")),
            "{plan:?}"
        );
        let lemmas = lemma_lines(&out);
        assert!(!lemmas.is_empty(), "{out}");
        assert!(lemmas.iter().all(|l| l.contains("(sound)")), "{out}");
        // The plan is valid, constraints and all.
        let f = d.join(format!("stay{k}.plan"));
        std::fs::write(&f, &out).expect("write");
        let v = castl(&[
            "validate",
            D,
            &p,
            f.to_str().expect("path"),
            "--spec",
            &spec,
            "--scene",
            &sc,
        ]);
        assert_eq!(v.status.code(), Some(0), "{}", stderr(&v));
    }
}

#[test]
fn bodies_beyond_the_arm_reach_are_named_before_any_plan() {
    let d = tempdir("reach");
    // Table1 (and blue on it) 1.4 m out: the goal puts red there.
    let scene = moved_scene(&d, "fig1.json", &[("table1", 1.7), ("blue", 1.65)]);
    let p = format!("{DIR}/fig1.pddl");
    let spec = format!("{DIR}/specs/fig1.spec");
    let args = ["tamp", D, &p, "--scene", &scene, "--spec", &spec];
    let o = castl(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.starts_with("infeasible: "), "{e}");
    assert!(
        e.contains("0 task plans"),
        "no task plan is grounded first: {e}"
    );
    let reason = lemma_lines(&e)
        .into_iter()
        .find(|l| l.contains("never (put-down red table1) (before planning"))
        .unwrap_or_else(|| panic!("{e}"));
    assert!(
        reason.contains("`table1` is out of the arm's reach") && reason.contains("(sound)"),
        "{reason}"
    );
    // The block on it is out of reach while it stands there; the JSON says so too.
    let mut json = args.to_vec();
    json.extend(["--format", "json"]);
    let o = castl(&json);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "infeasible");
    let lemmas = v["lemmas"].as_array().expect("lemmas");
    assert!(
        lemmas
            .iter()
            .all(|l| l["kind"] == "out-of-reach" && l["sound"] == true)
    );
    assert!(lemmas.iter().any(|l| l["action"] == "(pick-up blue table1)"
        && l["history"][0] == "`blue` has not moved since the start"));
    assert_eq!(v["counts"]["motion_queries"], 0);
    // Within reach again, the same task is solved.
    let near = moved_scene(&d, "fig1.json", &[]);
    let o = castl(&["tamp", D, &p, "--scene", &near, "--spec", &spec]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn heuristic_lemmas_give_not_found_never_infeasible() {
    // Table1 at the edge of the workspace: no proof that it is out of reach, but no grasp
    // there either. The answer is "not found" (exit 5) naming the heuristic lemmas.
    let d = tempdir("edge");
    let scene = moved_scene(&d, "fig1.json", &[("table1", 0.95), ("blue", 0.9)]);
    let p = format!("{DIR}/fig1.pddl");
    let spec = format!("{DIR}/specs/fig1.spec");
    let o = castl(&[
        "tamp",
        D,
        &p,
        "--scene",
        &scene,
        "--spec",
        &spec,
        "--timeout",
        "2",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "not-found");
    let heuristic = v["heuristic_in_force"].as_array().expect("list");
    assert!(!heuristic.is_empty(), "{v}");
    for id in heuristic {
        let l = &v["lemmas"][id.as_u64().expect("id") as usize - 1];
        assert_eq!(l["sound"], false, "{l}");
        assert_eq!(l["in_force"], true, "{l}");
    }
    // Over generated layouts, an "infeasible" verdict rests on sound lemmas only.
    for seed in 1..=6 {
        let g = d.join(format!("g{seed}"));
        let gs = g.to_str().expect("path");
        let seed = seed.to_string();
        let o = castl(&[
            "gen",
            "blocksworld",
            "--tables",
            "3",
            "--blocks",
            "10",
            "--seed",
            &seed,
            "-o",
            gs,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let (dp, pp, sp) = (
            g.join("domain.pddl"),
            g.join("problem.pddl"),
            g.join("scene.json"),
        );
        let o = castl(&[
            "tamp",
            dp.to_str().expect("path"),
            pp.to_str().expect("path"),
            "--scene",
            sp.to_str().expect("path"),
            "--timeout",
            "20",
            "--format",
            "json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        if v["verdict"] == "infeasible" {
            for id in v["ruled_out_by"]["lemmas"].as_array().expect("ids") {
                let l = &v["lemmas"][id.as_u64().expect("id") as usize - 1];
                assert_eq!(l["sound"], true, "seed {seed}: {l}");
            }
        }
    }
}

/// `castl gen blocksworld` keeps its promise: the layout's own goal has a motion-feasible plan
/// (the issue's 20 layouts of 3 tables and 10 blocks, three of which used to be infeasible).
#[test]
fn generated_layouts_are_feasible_for_their_own_goal() {
    use castl::generate::{Params, blocksworld};
    use castl::pipeline::{Sources, prepare};
    for seed in 1..=20 {
        let p = Params {
            tables: 3,
            blocks: 10,
            seed,
        };
        let g = blocksworld(&p).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let task = prepare(&mut Sources::new(), &g.inputs()).expect("reads back");
        let r = castl::tamp::tamp(&task, &castl::tamp::Options::default()).expect("no bug");
        assert!(
            matches!(r.verdict, castl::tamp::Verdict::Solved { .. }),
            "seed {seed}: {:?}",
            r.verdict
        );
    }
}

#[test]
fn bench_recall_solves_layouts_feasible_by_construction() {
    // Two layouts per class: each has a witness plan whose motions passed the independent
    // check, so the loop must solve every one.
    let o = castl(&["bench", "recall", "--layouts", "2", "--timeout", "30"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with('1') || l.starts_with('2'))
        .collect();
    assert_eq!(rows.len(), 2, "{out}");
    for r in rows {
        let cols: Vec<&str> = r.split_whitespace().collect();
        assert!(cols[1] != "0", "no layout built: {out}");
        assert_eq!(cols[1], cols[2], "a feasible layout not solved: {out}");
        assert_eq!(cols[3], "100%", "{out}");
    }
    assert!(!out.contains("miss:"), "{out}");
}
