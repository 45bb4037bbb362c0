//! The evaluation: every task suite's ground truth checks, BlocksWorld trials move the blocks
//! and nothing else, and `castl bench table` in oracle mode writes resumable JSON Lines,
//! shards and merges, and prints Table I.

mod common;
use castl::evaluate::table::{self, KINDS};
use castl::pipeline::{self, Sources};
use common::*;

fn suites() -> Vec<table::Suite> {
    let mut out = Vec::new();
    for d in ["housechip", "kitchen", "blocksworld-tables"] {
        for f in files_with_ext(&repo().join("domains").join(d).join("tasks"), "json") {
            out.push(table::load_suite(&f).unwrap_or_else(|e| panic!("{e}")));
        }
    }
    out
}

#[test]
fn every_suite_has_every_kind_and_its_ground_truth_checks_clean_in_every_trial() {
    let suites = suites();
    let names: Vec<&str> = suites.iter().map(|s| s.suite.as_str()).collect();
    for want in ["HC 1", "HC 2", "KT 1", "KT 2", "BW 1", "BW 2", "BW 3"] {
        assert!(names.contains(&want), "no suite {want}: {names:?}");
    }
    for s in &suites {
        for (k, _) in KINDS {
            assert!(
                s.tasks.iter().any(|t| t.kind == *k),
                "{} has no {k} task",
                s.suite
            );
        }
        for c in table::cases(s, 3).expect("cases") {
            let mut src = Sources::new();
            let checked = pipeline::check(&mut src, &c.inputs());
            src.diags.coalesce();
            assert!(
                !src.diags.has_errors() && src.diags.warning_count() == 0,
                "{}:\n{}",
                c.id,
                render(&src.map, &src.diags)
            );
            let n = checked.spec.as_ref().map_or(0, |sp| sp.constraints.len());
            assert_eq!(n > 0, c.kind != "no", "{}: {n} constraints", c.id);
            assert!(!c.task.trim().is_empty());
        }
    }
}

#[test]
fn blocksworld_trials_place_the_blocks_anew_and_keep_the_problem() {
    use castl::generate::{Class, Params, blocksworld, blocksworld_trial};
    let p = Params::of_class(Class(2), 1);
    let base = blocksworld(&p).expect("base");
    assert_eq!(blocksworld_trial(&p, 0).expect("trial 0"), base);
    let mut scenes = std::collections::BTreeSet::new();
    for t in 1..=10 {
        let g = blocksworld_trial(&p, t).expect("trial");
        assert_eq!(g.problem, base.problem, "trial {t} keeps the problem");
        assert_ne!(g.scene, base.scene, "trial {t} moves the blocks");
        // The colours stay.
        let colours = |s: &str| -> Vec<String> {
            s.match_indices("\"color\": \"")
                .map(|(i, _)| s[i + 10..].split('"').next().unwrap_or("").to_string())
                .collect()
        };
        assert_eq!(colours(&g.scene), colours(&base.scene));
        scenes.insert(g.scene.clone());
        // And castl accepts the geometry (no overlaps, nothing floating, arm free).
        let mut src = Sources::new();
        let inputs = pipeline::TaskInputs {
            domain: pipeline::Input::text("domain.pddl", g.domain),
            problem: Some(pipeline::Input::text("p.pddl", g.problem.clone())),
            spec: None,
            scene: Some(pipeline::Input::text("scene.json", g.scene.clone())),
        };
        let prepared = pipeline::prepare(&mut src, &inputs).expect("prepares");
        let span = castl::diag::Span::new(castl::diag::FileId(0), 0, 0);
        assert!(
            castl::tamp::check_world(&prepared.task, &prepared.scene, span, &mut src.diags),
            "trial {t}:\n{}",
            render(&src.map, &src.diags)
        );
    }
    assert_eq!(scenes.len(), 10, "ten different layouts");
}

#[test]
fn bench_table_in_oracle_mode_resumes_shards_and_merges() {
    let dir = tempdir("bench-table");
    let out = dir.0.join("all");
    let o_ = out.to_string_lossy().into_owned();
    let args = |extra: &[&str]| {
        let mut a = vec![
            "bench",
            "table",
            "--domains",
            "kt,hc",
            "--classes",
            "1",
            "--trials",
            "2",
            "--jobs",
            "2",
            "--timeout",
            "60",
        ];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| {
        let r: Vec<&str> = a.iter().map(String::as_str).collect();
        castl(&r)
    };
    let o = run(args(&["--out", &o_]));
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("| KT 1 | 100% | – |"), "{text}");
    assert!(text.contains("| HC 1 | 100% | 100% |"), "{text}");
    let lines = std::fs::read_to_string(out.join("results.jsonl")).expect("results");
    let recs = table::read_records(&lines, "results.jsonl").expect("records");
    assert_eq!(recs.len(), 2 * 5 * 2);
    assert!(
        recs.iter()
            .all(|r| r.method == "oracle" && r.logic == Some(true))
    );
    assert!(
        recs.iter()
            .filter(|r| r.suite == "KT 1")
            .all(|r| r.motion.is_none())
    );
    assert!(
        recs.iter()
            .filter(|r| r.suite == "HC 1")
            .all(|r| r.motion == Some(true) && r.motion_seconds > 0.0)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("table.md")).expect("table.md"),
        text
    );
    let svg = std::fs::read_to_string(out.join("success.svg")).expect("success.svg");
    assert!(
        svg.starts_with("<svg") && svg.contains("Impl Glob Attr") && svg.contains("oracle"),
        "{svg}"
    );
    // Run again: every trial is already there, nothing runs, the same table.
    let o = run(args(&["--out", &o_]));
    assert!(
        stderr(&o).contains("20 trials already in"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("[1/"), "{}", stderr(&o));
    assert_eq!(stdout(&o), text);
    // Two shards, merged: the same records.
    let (s1, s2) = (dir.0.join("s1"), dir.0.join("s2"));
    for (i, s) in [("1/2", &s1), ("2/2", &s2)] {
        let o = run(args(&["--shard", i, "--out", &s.to_string_lossy()]));
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let n1 = std::fs::read_to_string(s1.join("results.jsonl"))
        .expect("s1")
        .lines()
        .count();
    assert_eq!(n1, 10);
    let merged = dir.0.join("merged");
    let o = castl(&[
        "bench",
        "table",
        "merge",
        &s1.to_string_lossy(),
        &s2.to_string_lossy(),
        "--out",
        &merged.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = table::read_records(
        &std::fs::read_to_string(merged.join("results.jsonl")).expect("merged"),
        "merged",
    )
    .expect("records");
    assert_eq!(m.len(), 20);
    let mut a: Vec<String> = recs.iter().map(|r| r.case.clone()).collect();
    let mut b: Vec<String> = m.iter().map(|r| r.case.clone()).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    // Bad arguments and a broken results file are clear errors.
    let o = run(args(&["--shard", "3/2"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not I/N"), "{}", stderr(&o));
    std::fs::write(out.join("results.jsonl"), "{\"case\": 1}\n").expect("write");
    let o = run(args(&["--out", &o_]));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("results.jsonl:1: not a result record"),
        "{}",
        stderr(&o)
    );
    let o = castl(&["bench", "table", "--domains", "xx"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Robustness without an LLM: the ground truth corrupted in the paper's failure ways. The
/// corruptions that break a name or an arity never reach a solver; a half translation is
/// well-formed, so only the solver or the ground truth can tell.
#[test]
fn corrupted_ground_truth_is_stopped_where_the_paper_says_llms_fail() {
    let dir = tempdir("robust");
    let o = castl(&[
        "bench",
        "table",
        "--mode",
        "robustness",
        "--domains",
        "kt,hc",
        "--classes",
        "1",
        "--timeout",
        "60",
        "--out",
        &dir.0.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("| corruption | rejected | warned |"),
        "{text}"
    );
    let lines = std::fs::read_to_string(dir.0.join("robustness.jsonl")).expect("jsonl");
    let recs: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).expect("json line"))
        .collect();
    let of = |how: &str| -> Vec<&serde_json::Value> {
        recs.iter().filter(|r| r["corruption"] == how).collect()
    };
    for how in [
        "missing parameter",
        "extra parameter",
        "non-existent object",
        "wrong action name",
    ] {
        let rs = of(how);
        assert!(!rs.is_empty(), "no {how} mutants");
        for r in rs {
            assert_eq!(r["caught"], "rejected", "{r}");
            // Located: a code and file:line:col in the corrupted spec.
            let d = r["detail"].as_str().unwrap_or_default();
            assert!(d.starts_with('E') && d.contains(" at mutant.spec:"), "{r}");
        }
    }
    assert!(
        of("non-existent object")
            .iter()
            .all(|r| r["detail"].as_str().unwrap_or("").starts_with("E0103")),
        "an unknown object is E0103"
    );
    let half = of("half-translated");
    assert!(!half.is_empty());
    assert!(
        half.iter()
            .all(|r| r["caught"] == "validation" || r["caught"] == "harmless"),
        "a half translation is well-formed: {half:?}"
    );
    assert!(
        of("flipped negation")
            .iter()
            .any(|r| r["caught"] == "warned"),
        "a flipped `until` forbids nothing and says so"
    );
    // The corrupted spec is kept, so each verdict can be read again.
    assert!(
        recs.iter()
            .all(|r| r["spec"].as_str().is_some_and(|s| !s.is_empty()))
    );
}

/// Live mode against a scripted loopback "model", recorded, then replayed: the request is
/// translated, solved, and judged against the ground truth. A model whose spec the reader
/// misses (it forbids the wrong thing) gets a plan that breaks the ground truth: a logic
/// failure at the judge, as the paper counts it.
/// `castl bench table` on one kitchen trial (KT 1, one kind) in a mode, with more arguments.
fn kt1(mode: &str, kind: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "bench",
        "table",
        "--mode",
        mode,
        "--domains",
        "kt",
        "--classes",
        "1",
        "--kinds",
        kind,
        "--trials",
        "1",
    ];
    a.extend_from_slice(extra);
    castl(&a)
}

#[test]
fn live_and_replay_modes_judge_the_models_plan_against_the_ground_truth() {
    use castl::llm::server::{Scripted, Server};
    let goal = "```pddl\n(:goal (and (served child1) (served child2) (served child3)))\n```";
    let answers = |spec: &str| {
        vec![
            Scripted::chat(
                "```text\nServe child1, child2 and child3. Trays leave the kitchen only with a sandwich.\n```",
            ),
            Scripted::chat("```json\n{\"implication\": true, \"global\": false}\n```"),
            Scripted::chat(goal),
            Scripted::chat(spec),
            Scripted::chat(
                "```json\n{\"match\": true, \"part\": \"constraints\", \"why\": \"\"}\n```",
            ),
        ]
    };
    let dir = tempdir("live");
    let run = |url: &str, extra: &[&str]| {
        let mut a = vec!["--jobs", "1", "--base-url", url];
        a.extend(extra);
        kt1("live", "impl", &a)
    };
    let good = Server::start(answers(
        "```castl\nloaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)\n```",
    ))
    .expect("server");
    let rec = dir.0.join("rec");
    let out = dir.0.join("out");
    let o = run(
        &good.url,
        &[
            "--record",
            &rec.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("method castl"), "{}", stdout(&o));
    let recs = castl::evaluate::table::read_records(
        &std::fs::read_to_string(out.join("results.jsonl")).expect("results"),
        "results",
    )
    .expect("records");
    assert_eq!(recs.len(), 1);
    assert_eq!(recs[0].method, "castl");
    assert_eq!(recs[0].logic, Some(true), "{:?}", recs[0]);
    assert_eq!(recs[0].attempts, 5);
    assert!(recs[0].prompt_tokens > 0);
    assert!(rec.join("KT-1-impl-0-castl/005-response.json").is_file());
    drop(good);
    // Replay the recording: no server of ours, the same verdict.
    let o = kt1("replay", "impl", &["--replay", &rec.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("| KT 1 | – | – | 100% | – |"),
        "{}",
        stdout(&o)
    );
    // Two methods in one run (Table II's comparison of the forms): each gets its Table I,
    // and the methods table puts them side by side.
    let both = dir.0.join("both");
    for m in ["castl", "json"] {
        let to = both.join(format!("KT-1-impl-0-{m}"));
        std::fs::create_dir_all(&to).expect("dir");
        for i in 1..=5 {
            let f = format!("{i:03}-response.json");
            std::fs::copy(rec.join("KT-1-impl-0-castl").join(&f), to.join(&f)).expect("copy");
        }
    }
    let json_spec = r#"{"constraints": [{"label": "loaded-trays", "forbid": {"action": ["move_tray", "?t", "kitchen", "?p"], "unless": {"exists": {"vars": [{"var": "?s", "type": "sandwich"}], "body": {"atom": ["ontray", "?s", "?t"]}}}}}]}"#;
    std::fs::write(
        both.join("KT-1-impl-0-json/004-response.json"),
        castl::llm::server::completion(&format!("```json\n{json_spec}\n```"), 100, 10).to_string(),
    )
    .expect("write");
    let o = kt1(
        "replay",
        "impl",
        &[
            "--replay",
            &both.to_string_lossy(),
            "--methods",
            "castl,json",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("method castl") && text.contains("method json"),
        "{text}"
    );
    assert!(text.contains("The methods side by side"), "{text}");
    assert!(
        text.contains("| KT 1 | 100% | – | 500 | 100% | – | 500 |"),
        "{text}"
    );
    // Another domain's examples are a method of their own (Table III).
    let o = kt1(
        "replay",
        "impl",
        &["--replay", "/nonexistent", "--examples-from", "bw"],
    );
    assert!(stdout(&o).contains("method castl@bw"), "{}", stdout(&o));
    // A goal that forgets half the request (the trays go back to the kitchen): it checks,
    // it solves, the reader misses it, and the plan breaks the ground truth.
    let bad = Server::start(vec![
        Scripted::chat("```text\nServe child1, child2 and child3.\n```"),
        Scripted::chat("```json\n{\"implication\": false, \"global\": false}\n```"),
        Scripted::chat(goal),
        Scripted::chat("```json\n{\"match\": true, \"part\": \"goal\", \"why\": \"\"}\n```"),
    ])
    .expect("server");
    let out2 = dir.0.join("out2");
    let o = kt1(
        "live",
        "no",
        &[
            "--jobs",
            "1",
            "--base-url",
            &bad.url,
            "--out",
            &out2.to_string_lossy(),
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let recs = castl::evaluate::table::read_records(
        &std::fs::read_to_string(out2.join("results.jsonl")).expect("results"),
        "results",
    )
    .expect("records");
    assert_eq!(recs[0].logic, Some(false), "{:?}", recs[0]);
    assert_eq!(recs[0].stage.as_deref(), Some("judge"), "{:?}", recs[0]);
    assert!(
        stdout(&o).contains("the plan breaks the ground truth"),
        "{}",
        stdout(&o)
    );
    // Replay without transcripts is a clear failure of the trial, not a crash.
    let o = kt1("replay", "impl", &["--replay", "/nonexistent"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("no transcript at"), "{}", stdout(&o));
}
