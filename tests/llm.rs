//! The LLM front end over real HTTP on loopback: a scripted server answers the stages, with
//! chosen mistakes (an unknown object, prose, truncated JSON) and faults (429 with
//! Retry-After, 500, a dropped connection); the correction loop, record and replay, and the
//! key never leaving the Authorization header.

mod common;
use castl::llm::client::{ApiKey, Client, Config, LlmError, Message};
use castl::llm::server::{Scripted, Server, completion};
use castl::llm::translate::{self, Form, Mode, Request, TranslateError};
use castl::pipeline::Input;
use common::*;
use std::time::Duration;

const D: &str = "domains/housechip/domain.pddl";
const P: &str = "domains/housechip/house1.pddl";
const S: &str = "domains/housechip/house1.json";
const KEY: &str = "sk-test-NEVER-SHOWN-0123456789";

fn config(url: &str) -> Config {
    Config {
        base_url: url.to_string(),
        model: "scripted-model".into(),
        key: Some(ApiKey::new(KEY)),
        timeout: Duration::from_secs(10),
        retries: 3,
        backoff: Duration::from_millis(10),
        temperature: Some(0.0),
        seed: Some(7),
    }
}

const RESOLVED: &str = "```text\nThe robot must visit room1 and room3. The robot should visit room1 first. The robot must never be in room2.\n```";
const CLASSES: &str = "Here you are:\n```json\n{\"implication\": true, \"global\": true}\n```";
const GOAL: &str = "```pddl\n(:goal (and (visited room1) (visited room3)))\n```";
const SPEC: &str = "```castl\nroom1-first: forbid visit(room3) until visited(room1)\nno-kitchen: never at(room2)\n```";
const MATCH: &str = "```json\n{\"match\": true, \"part\": \"constraints\", \"why\": \"\"}\n```";

fn request<'a>(d: &'a Input, p: &'a Input, s: &'a Input) -> Request<'a> {
    Request {
        domain: d,
        problem: p,
        scene: Some(s),
        task: "Visit the bedrooms, room1 first, and keep out of the kitchen.",
        examples: "EXAMPLE-MARKER",
        attempts: 2,
        mode: Mode {
            semantic: false,
            ..Mode::default()
        },
    }
}

fn inputs() -> (Input, Input, Input) {
    (
        Input::path(repo().join(D)),
        Input::path(repo().join(P)),
        Input::path(repo().join(S)),
    )
}

#[test]
fn the_stages_produce_a_checked_goal_and_spec() {
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(SPEC),
    ])
    .expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let t = translate::translate(&client, &request(&d, &p, &s), None).expect("translates");
    assert!(t.implication && t.global);
    assert_eq!(t.goal, "(:goal (and (visited room1) (visited room3)))");
    assert!(t.spec.contains("room1-first") && t.spec.contains("never at(room2)"));
    assert!(
        t.problem
            .contains("(:goal (and (visited room1) (visited room3)))")
    );
    assert_eq!(
        t.stages.iter().map(|s| s.name).collect::<Vec<_>>(),
        ["resolve", "classify", "goal", "translate"]
    );
    assert_eq!(t.usage.prompt_tokens, 400);
    let reqs = server.requests();
    assert_eq!(reqs.len(), 4);
    assert!(reqs.iter().all(|r| r.path == "/v1/chat/completions"));
    let first: serde_json::Value = serde_json::from_str(&reqs[0].body).expect("json body");
    assert_eq!(first["model"], "scripted-model");
    assert_eq!(first["seed"], 7);
    let prompt = first["messages"][1]["content"].as_str().expect("prompt");
    assert!(
        prompt.contains("keep out of the kitchen")
            && prompt.contains("EXAMPLE-MARKER")
            && prompt.contains("room: room0"),
        "{prompt}"
    );
    // The key travels in the header, and only there.
    let auth = reqs[0]
        .headers
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("authorization"))
        .map(|(_, v)| v.clone());
    assert_eq!(auth.as_deref(), Some(format!("Bearer {KEY}").as_str()));
    assert!(reqs.iter().all(|r| !r.body.contains(KEY)));
    assert!(!format!("{client:?}").contains(KEY));
}

#[test]
fn castl_diagnostics_correct_the_model() {
    let wrong = "```castl\nroom1-first: forbid visit(room3) until visited(room9)\nno-kitchen: never at(room2, room1)\n```";
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(wrong),
        Scripted::chat(SPEC),
    ])
    .expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let t = translate::translate(&client, &request(&d, &p, &s), None)
        .expect("translates after one correction");
    assert_eq!(t.stages[3].calls, 2);
    let reqs = server.requests();
    let fix: serde_json::Value = serde_json::from_str(&reqs[4].body).expect("json");
    let msgs = fix["messages"].as_array().expect("messages");
    let last = msgs
        .last()
        .and_then(|m| m["content"].as_str())
        .expect("corrective prompt");
    // The corrective prompt carries castl's own codes, places and hints.
    assert!(
        last.contains("E0103") && last.contains("room9") && last.contains("spec.castl:1:"),
        "{last}"
    );
    assert!(last.contains("E0105"), "the arity error too: {last}");
    assert!(
        last.contains("did you mean") || last.contains("help:"),
        "{last}"
    );
    // The model's wrong answer is in the conversation it is asked to fix.
    assert!(
        msgs.iter().any(|m| m["role"] == "assistant"
            && m["content"].as_str().is_some_and(|c| c.contains("room9")))
    );
}

#[test]
fn a_flipped_negation_that_forbids_nothing_is_sent_back_with_castls_warning() {
    let flipped = "```castl\nroom1-first: forbid visit(room3) until not visited(room1)\nno-kitchen: never at(room2)\n```";
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(flipped),
        Scripted::chat(SPEC),
    ])
    .expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let t = translate::translate(&client, &request(&d, &p, &s), None).expect("corrected");
    assert_eq!(t.stages[3].calls, 2);
    assert!(t.spec.contains("until visited(room1)"));
    let fix: serde_json::Value = serde_json::from_str(&server.requests()[4].body).expect("json");
    let last = fix["messages"]
        .as_array()
        .and_then(|m| m.last())
        .and_then(|m| m["content"].as_str())
        .unwrap_or_default()
        .to_string();
    assert!(
        last.contains("W0202") && last.contains("already holds in the initial state"),
        "{last}"
    );
}

#[test]
fn prose_and_exhausted_attempts_are_a_stage_failure_with_the_raw_text() {
    let prose =
        "Sure! The robot should go to the bedrooms, but I'd avoid the kitchen, ```maybe``` ok?";
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(prose),
        Scripted::chat("```castl\nnever at(room99)\n```"),
    ])
    .expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let mut req = request(&d, &p, &s);
    req.attempts = 1;
    match translate::translate(&client, &req, None) {
        Err(TranslateError::Stage {
            stage,
            calls,
            why,
            raw,
        }) => {
            assert_eq!((stage, calls), ("translate", 2));
            assert!(why.contains("room99"), "{why}");
            assert!(raw.contains("room99"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn faults_are_retried_within_bounds() {
    let ok = || Scripted::chat("```text\nfine\n```");
    // 429 with Retry-After, 500, a dropped connection, a truncated body: each retried.
    let server = Server::start(vec![
        Scripted::status(429, Some("0")),
        Scripted::status(500, None),
        Scripted::Drop,
        Scripted::Truncated(completion("x", 1, 1).to_string()),
        ok(),
    ])
    .expect("server");
    let mut c = config(&server.url);
    c.retries = 4;
    let client = Client::new(c).expect("client");
    let r = client
        .chat(&[Message::user("hi")], None, None)
        .expect("after four faults");
    assert_eq!(r.usage.attempts, 5);
    assert_eq!(r.content, "```text\nfine\n```");
    // Out of retries: a clear error naming the status.
    let server = Server::start(vec![
        Scripted::status(503, None),
        Scripted::status(503, None),
        Scripted::status(503, None),
    ])
    .expect("server");
    let mut c = config(&server.url);
    c.retries = 2;
    let client = Client::new(c).expect("client");
    match client.chat(&[Message::user("hi")], None, None) {
        Err(LlmError::Status {
            status: 503,
            attempts: 3,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // A server slower than the client's timeout: the request times out and is retried.
    let server =
        Server::start(vec![Scripted::Stall(Duration::from_millis(1200)), ok()]).expect("server");
    let mut c = config(&server.url);
    // The retry is answered once the stall ends, well within its own second.
    c.timeout = Duration::from_millis(1000);
    c.retries = 1;
    let client = Client::new(c).expect("client");
    let r = client
        .chat(&[Message::user("hi")], None, None)
        .expect("after a timeout");
    assert_eq!(r.usage.attempts, 2);
    // Only stalls: a clear error, after the bounded retries.
    let server = Server::start(vec![
        Scripted::Stall(Duration::from_millis(600)),
        Scripted::Stall(Duration::from_millis(600)),
    ])
    .expect("server");
    let mut c = config(&server.url);
    c.timeout = Duration::from_millis(200);
    c.retries = 1;
    let client = Client::new(c).expect("client");
    match client.chat(&[Message::user("hi")], None, None) {
        Err(LlmError::Unreachable { why, .. }) => {
            assert!(
                why.contains("timed out") || why.contains("timeout"),
                "{why}"
            )
        }
        other => panic!("{other:?}"),
    }
    // A 401 is not retried.
    let server = Server::start(vec![Scripted::status(401, None), ok()]).expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    assert!(matches!(
        client.chat(&[Message::user("hi")], None, None),
        Err(LlmError::Status {
            status: 401,
            attempts: 1,
            ..
        })
    ));
    // Nobody listening.
    let mut c = config("http://127.0.0.1:9/v1");
    c.retries = 1;
    let client = Client::new(c).expect("client");
    assert!(matches!(
        client.chat(&[Message::user("hi")], None, None),
        Err(LlmError::Unreachable { .. })
    ));
}

#[test]
fn record_then_replay_through_the_command_and_the_key_is_never_written() {
    let dir = std::env::temp_dir().join(format!("castl-llm-rec-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(SPEC),
        Scripted::chat(MATCH),
    ])
    .expect("server");
    let task = "Visit the bedrooms, room1 first, and keep out of the kitchen.";
    let run = |extra: &[&str]| {
        let mut args = vec!["translate", D, P, "--scene", S, "--task", task];
        args.extend(extra);
        std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
            .current_dir(repo())
            .args(&args)
            .env("OPENAI_API_KEY", KEY)
            .env_remove("CASTL_LLM_BASE_URL")
            .output()
            .expect("run")
    };
    let d = dir.to_string_lossy().into_owned();
    let a = run(&["--base-url", &server.url, "--record", &d]);
    assert_eq!(a.status.code(), Some(0), "{}", stderr(&a));
    let out = stdout(&a);
    assert!(
        out.contains("(:goal (and (visited room1) (visited room3)))")
            && out.contains("no-kitchen: never at(room2)"),
        "{out}"
    );
    for i in 1..=5 {
        for kind in ["request", "response"] {
            let f = dir.join(format!("{i:03}-{kind}.json"));
            let t = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            assert!(!t.contains(KEY), "{} holds the key", f.display());
        }
    }
    assert!(!out.contains(KEY) && !stderr(&a).contains(KEY));
    drop(server);
    // Replay: no server of ours, the same answer.
    let b = run(&["--replay", &d]);
    assert_eq!(b.status.code(), Some(0), "{}", stderr(&b));
    assert_eq!(stdout(&b), out);
    // The JSON report.
    let c = run(&["--replay", &d, "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&c)).expect("json");
    assert_eq!(v["classes"]["global"], true);
    assert_eq!(v["stages"].as_array().map(Vec::len), Some(5));
    assert_eq!(v["stages"][4]["stage"], "semantic-check");
    assert_eq!(v["semantic"]["matched"], true);
    assert_eq!(v["usage"]["prompt_tokens"], 500);
    // An unreachable server: exit 4, a clear message, nothing written.
    let out_spec = dir.join("never.spec");
    let e = run(&[
        "--base-url",
        "http://127.0.0.1:9/v1",
        "-o",
        out_spec.to_str().expect("path"),
    ]);
    assert_eq!(e.status.code(), Some(4), "{}", stderr(&e));
    assert!(
        stderr(&e).contains("cannot reach the LLM server"),
        "{}",
        stderr(&e)
    );
    assert!(!out_spec.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fences_and_goals_are_parsed_strictly() {
    assert_eq!(
        translate::fenced("x\n```castl\nnever a\n```\ny", "castl").as_deref(),
        Some("never a")
    );
    assert_eq!(
        translate::fenced("never a", "castl").as_deref(),
        Some("never a")
    );
    assert_eq!(
        translate::fenced("```json\n{}\n``` and ```pddl\n(x)\n```", "castl"),
        None,
        "two blocks, none asked for"
    );
    assert_eq!(
        translate::fenced(&"x".repeat(translate::MAX_ANSWER + 1), "castl"),
        None,
        "size-limited"
    );
    // The goal outside the comment is the one replaced.
    let p = "(define (problem p) (:domain d) ; (:goal (fake))\n (:goal (and (a) (b))) )";
    assert_eq!(
        translate::replace_goal(p, "(:goal (c))").as_deref(),
        Some("(define (problem p) (:domain d) ; (:goal (fake))\n (:goal (c)) )")
    );
    assert_eq!(
        translate::replace_goal("(define (problem p))", "(:goal (c))"),
        None
    );
}

/// The paper's Fig. 1 from natural language to checked motions: the recorded transcript in
/// `tests/llm/fig1` replayed through `castl run`.
#[test]
fn castl_run_replays_fig1_from_words_to_motions() {
    let task = "Move the red block to another table. Do not move the orange blocks.";
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "domains/blocksworld-tables/domain.pddl",
            "domains/blocksworld-tables/fig1.pddl",
            "--scene",
            "domains/blocksworld-tables/fig1.json",
            "--task",
            task,
            "--replay",
            "tests/llm/fig1",
        ];
        args.extend(extra);
        castl(&args)
    };
    let o = run(&[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert!(
        out.contains("; goal: (:goal (and (on-table red table1)))"),
        "{out}"
    );
    assert!(out.contains("; spec: keep-orange:"), "{out}");
    let plan: Vec<&str> = out.lines().filter(|l| l.starts_with('(')).collect();
    assert_eq!(plan.first(), Some(&"(pick-up green table0)"), "{out}");
    assert_eq!(plan.last(), Some(&"(put-down red table1)"), "{out}");
    assert!(!out.contains("(pick-up orange"), "{out}");
    assert!(out.contains("passed the independent motion check"), "{out}");
    assert!(
        stderr(&o).contains("LLM: 5 calls, 2667 prompt + 98 completion tokens"),
        "{}",
        stderr(&o)
    );
    let o = run(&["--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "solved");
    assert_eq!(v["motion"], true);
    assert_eq!(v["llm"]["calls"], 5);
    assert_eq!(v["plan"].as_array().map(Vec::len), Some(4));
}

#[test]
fn every_in_context_example_checks_against_its_task() {
    let mut n = 0;
    for (dir, problem, scene) in [
        ("domains/housechip", "house1.pddl", "house1.json"),
        ("domains/blocksworld-tables", "fig1.pddl", "fig1.json"),
        ("domains/blocksworld", "p04.pddl", "scene-p04.json"),
        ("domains/kitchen", "small.pddl", "scene-small.json"),
    ] {
        for f in files_with_ext(&repo().join(dir).join("examples"), "md")
            .iter()
            .filter(|f| !f.ends_with("README.md"))
        {
            let text = std::fs::read_to_string(f).expect("example");
            for section in ["## Task", "## Resolved", "## Classes", "## Spec"] {
                assert!(text.contains(section), "{}: no {section}", f.display());
            }
            let spec = text.split("## Spec").nth(1).expect("spec").trim();
            let d = repo().join(dir);
            let c = case(
                &d.join("domain.pddl"),
                &d.join(problem),
                Some(spec),
                Some(&d.join(scene)),
            );
            assert!(!c.spec.constraints.is_empty(), "{}", f.display());
            n += 1;
        }
    }
    assert!(n >= 13, "{n} examples");
}

#[test]
fn the_semantic_check_reads_castls_words_back_and_a_mismatch_sends_the_translation_round_once() {
    // The model swaps the order (room3 before room1): castl cannot know, the reader can.
    let swapped = "```castl\nroom1-first: forbid visit(room1) until visited(room3)\nno-kitchen: never at(room2)\n```";
    let differs = "```json\n{\"match\": false, \"part\": \"constraints\", \"why\": \"room1 must come first, but the constraint makes room3 come first\"}\n```";
    let server = Server::start(vec![
        Scripted::chat(RESOLVED),
        Scripted::chat(CLASSES),
        Scripted::chat(GOAL),
        Scripted::chat(swapped),
        Scripted::chat(differs),
        Scripted::chat(SPEC),
        Scripted::chat(MATCH),
    ])
    .expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let mut req = request(&d, &p, &s);
    req.mode = Mode::default();
    let t = translate::translate(&client, &req, None).expect("translates");
    assert_eq!(
        t.stages.iter().map(|s| s.name).collect::<Vec<_>>(),
        [
            "resolve",
            "classify",
            "goal",
            "translate",
            "semantic-check",
            "translate",
            "semantic-check"
        ]
    );
    let sem = t.semantic.as_ref().expect("checked");
    assert!(sem.matched && sem.retried, "{sem:?}");
    assert!(sem.why.contains("room1 must come first"), "{sem:?}");
    assert!(t.spec.contains("forbid visit(room3) until visited(room1)"));
    let reqs = server.requests();
    let body = |i: usize| -> String {
        let v: serde_json::Value = serde_json::from_str(&reqs[i].body).expect("json");
        v["messages"]
            .as_array()
            .and_then(|m| m.last())
            .and_then(|m| m["content"].as_str())
            .unwrap_or_default()
            .to_string()
    };
    // The reader gets the request and castl's words for the compiled spec, not the DSL.
    let check = body(4);
    assert!(check.contains(req.task), "{check}");
    assert!(
        check.contains(
            "[room1-first] The robot may not visit room1 until room3 is visited (once that has held, the action is allowed from then on)."
        ),
        "{check}"
    );
    assert!(check.contains("[no-kitchen] In no state of the plan, the robot is at room2."));
    assert!(!check.contains("forbid visit"), "words, not DSL: {check}");
    // The second translation is told what differs and how castl read the first.
    let again = body(5);
    assert!(
        again.contains("room1 must come first") && again.contains("may not visit room1"),
        "{again}"
    );
    assert_eq!(t.words.len(), 3, "{:?}", t.words);
    assert!(t.words[0].starts_with("At the end, room1 is visited and room3 is visited"));
}

#[test]
fn one_step_writes_the_goal_and_the_constraints_in_one_query() {
    let answer = "Here is the task:\n```pddl\n(:goal (and (visited room1) (visited room3)))\n```\nand its constraints:\n```castl\nroom1-first: forbid visit(room3) until visited(room1)\n```";
    let server = Server::start(vec![Scripted::chat(answer)]).expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let (d, p, s) = inputs();
    let mut req = request(&d, &p, &s);
    req.mode.one_step = true;
    let t = translate::translate(&client, &req, None).expect("translates");
    assert_eq!(t.stages.len(), 1);
    assert_eq!(t.stages[0].name, "one-step");
    assert_eq!(t.goal, "(:goal (and (visited room1) (visited room3)))");
    assert_eq!(
        t.spec,
        "room1-first: forbid visit(room3) until visited(room1)\n"
    );
    assert!(t.implication && !t.global);
    assert_eq!(server.requests().len(), 1);
    let prompt: serde_json::Value = serde_json::from_str(&server.requests()[0].body).expect("json");
    let text = prompt["messages"][1]["content"].as_str().expect("prompt");
    assert!(
        text.contains(req.task) && text.contains("```castl"),
        "{text}"
    );
    // An unknown object in the one answer is corrected like any stage's.
    let wrong = answer.replace("visited(room1)", "visited(room7)");
    let server =
        Server::start(vec![Scripted::chat(&wrong), Scripted::chat(answer)]).expect("server");
    let client = Client::new(config(&server.url)).expect("client");
    let t = translate::translate(&client, &req, None).expect("corrected");
    assert_eq!(t.stages[0].calls, 2);
    let fix: serde_json::Value = serde_json::from_str(&server.requests()[1].body).expect("json");
    let last = fix["messages"]
        .as_array()
        .and_then(|m| m.last())
        .and_then(|m| m["content"].as_str())
        .unwrap_or_default()
        .to_string();
    assert!(last.contains("E0103") && last.contains("room7"), "{last}");
}

#[test]
fn the_json_form_asks_for_structured_output_with_the_task_schema_and_falls_back_when_refused() {
    let json_spec = r#"{"constraints": [{"label": "room1-first", "forbid": {"action": ["visit", "room3"], "until": {"atom": ["visited", "room1"]}}}, {"never": {"atom": ["at", "room2"]}}]}"#;
    let run = |refuse: bool| {
        let mut script = vec![
            Scripted::chat(RESOLVED),
            Scripted::chat(CLASSES),
            Scripted::chat(GOAL),
        ];
        if refuse {
            script.push(Scripted::status(400, None));
        }
        // Structured output comes without a fence.
        script.push(Scripted::chat(json_spec));
        let server = Server::start(script).expect("server");
        let client = Client::new(config(&server.url)).expect("client");
        let (d, p, s) = inputs();
        let mut req = request(&d, &p, &s);
        req.mode.form = Form::Json;
        req.mode.structured = true;
        let t = translate::translate(&client, &req, None).expect("translates");
        (t, server.requests())
    };
    let (t, reqs) = run(false);
    assert!(t.structured);
    assert_eq!(t.form, Form::Json);
    assert!(t.spec.starts_with("{\"constraints\""), "{}", t.spec);
    assert_eq!(t.words.len(), 3, "{:?}", t.words);
    let body: serde_json::Value = serde_json::from_str(&reqs[3].body).expect("json");
    let rf = &body["response_format"];
    assert_eq!(rf["type"], "json_schema");
    let schema = &rf["json_schema"]["schema"];
    assert!(schema["$defs"]["formula"].is_object(), "{rf}");
    // The schema knows the task: its rooms are the only objects of type room.
    let rooms = schema["$defs"]["arg-room"]["anyOf"][1]["enum"].clone();
    assert_eq!(
        rooms,
        serde_json::json!(["room0", "room1", "room2", "room3", "room4"])
    );
    // The earlier stages are free text.
    let first: serde_json::Value = serde_json::from_str(&reqs[0].body).expect("json");
    assert!(first.get("response_format").is_none());
    // A server without structured output answers 400: castl asks again without it.
    let (t, reqs) = run(true);
    assert!(!t.structured);
    assert_eq!(reqs.len(), 5);
    let again: serde_json::Value = serde_json::from_str(&reqs[4].body).expect("json");
    assert!(again.get("response_format").is_none());
    assert!(t.spec.contains("room1-first"));
}

/// A replay folder in a temporary directory, with these answers in order.
fn transcript(tag: &str, answers: &[&str]) -> TempDir {
    let dir = tempdir(tag);
    for (i, a) in answers.iter().enumerate() {
        let body = completion(a, 100, 10);
        std::fs::write(
            dir.0.join(format!("{:03}-response.json", i + 1)),
            serde_json::to_string_pretty(&body).expect("json"),
        )
        .expect("write");
    }
    dir
}

#[test]
fn the_subtask_baseline_solves_its_sub_goals_in_turn_and_grounds_the_joined_plan() {
    let dir = transcript(
        "subtask",
        &["```json\n[\"(:goal (and (visited room3)))\", \"(:goal (and (visited room1)))\"]\n```"],
    );
    let d = dir.0.to_string_lossy().into_owned();
    let o = castl(&[
        "run",
        D,
        P,
        "--scene",
        S,
        "--task",
        "Visit room3, then room1.",
        "--subtask",
        "--replay",
        &d,
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["method"], "subtask");
    assert_eq!(v["verdict"], "solved");
    assert_eq!(v["motion"], true, "HouseChip is grounded in base motion");
    assert!(
        v["semantic"].is_null(),
        "the baseline has no semantic check"
    );
    let plan: Vec<String> = v["plan"]
        .as_array()
        .expect("plan")
        .iter()
        .filter_map(|s| s.as_str().map(str::to_string))
        .collect();
    let at = |x: &str| plan.iter().position(|s| s == x);
    let (r3, r1) = (at("(visit room3)"), at("(visit room1)"));
    assert!(
        r3.is_some() && r1.is_some() && r3 < r1,
        "room3's sub-goal is reached first: {plan:?}"
    );
    // Without constraints, a sub-goal already met costs nothing; an unreachable one is a
    // clear failure naming which sub-goal.
    let dir = transcript(
        "subtask-bad",
        &[
            "```json\n[\"(:goal (and (visited room3)))\", \"(:goal (and (visited room3) (not (visited room3))))\"]\n```",
        ],
    );
    let d = dir.0.to_string_lossy().into_owned();
    let o = castl(&[
        "run",
        D,
        P,
        "--scene",
        S,
        "--task",
        "t",
        "--subtask",
        "--replay",
        &d,
        "--timeout",
        "20",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("sub-goal 2 of 2"), "{}", stdout(&o));
}

#[test]
fn examples_from_another_domain_reach_the_prompt_and_a_missing_folder_is_an_error() {
    let dir = tempdir("examples-from");
    let rec = dir.0.join("rec");
    let answers = transcript("examples-from-ans", &[RESOLVED, CLASSES, GOAL, SPEC, MATCH]);
    let (a, r) = (
        answers.0.to_string_lossy().into_owned(),
        rec.to_string_lossy().into_owned(),
    );
    let task = "Visit the bedrooms, room1 first, and keep out of the kitchen.";
    let o = castl(&[
        "translate",
        D,
        P,
        "--scene",
        S,
        "--task",
        task,
        "--replay",
        &a,
        "--record",
        &r,
        "--examples-from",
        "domains/blocksworld-tables/domain.pddl",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let first = std::fs::read_to_string(rec.join("001-request.json")).expect("recorded");
    assert!(
        first.contains("green-first: forbid pick-up(red, ?t)"),
        "BlocksWorld's examples in a HouseChip prompt"
    );
    assert!(!first.contains("room1-first: forbid visit(room3)"));
    let o = castl(&[
        "translate",
        D,
        P,
        "--task",
        task,
        "--replay",
        &a,
        "--examples-from",
        "domains/nowhere/domain.pddl",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no examples folder at domains/nowhere/examples"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn without_correction_the_first_mistake_is_final() {
    let (d, p, s) = (
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "domains/blocksworld/scene-p04.json",
    );
    let task = "Build the tower a-e-b-d-c. The red block must never be put on b, and whenever you hold e, b has to be clear.";
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            d,
            p,
            "--scene",
            s,
            "--task",
            task,
            "--replay",
            "tests/llm/bw-glob",
        ];
        args.extend(extra);
        castl(&args)
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&["--no-correction"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("no checkable translate after 1 call(s)") && err.contains("E0105"),
        "{err}"
    );
    assert!(err.contains("on(a, b, c)"), "the raw answer is kept: {err}");
}

/// One authored transcript per bundled domain and constraint class, replayed through
/// `castl run`, and the plan judged against the ground truth (the bundled spec), not against
/// the spec the model wrote.
#[test]
fn every_domain_and_class_replays_end_to_end_and_meets_its_ground_truth() {
    let root = repo().join("tests/llm");
    let mut seen = std::collections::BTreeSet::new();
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .expect("tests/llm")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("case.json").is_file())
        .collect();
    dirs.sort();
    let out = tempdir("llm-cases");
    for dir in &dirs {
        let name = dir
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        let c: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("case.json")).expect("case"))
                .expect("case json");
        let f = |k: &str| c[k].as_str().expect(k).to_string();
        let replay = dir.to_string_lossy().into_owned();
        let o = castl(&[
            "run",
            &f("domain"),
            &f("problem"),
            "--scene",
            &f("scene"),
            "--task",
            &f("task"),
            "--replay",
            &replay,
            "--format",
            "json",
        ]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        assert_eq!(v["verdict"], "solved", "{name}");
        assert_eq!(v["llm"]["calls"], c["calls"], "{name}: every answer used");
        assert_eq!(v["semantic"]["matched"], true, "{name}");
        let motion = !name.starts_with("bw-") && !name.starts_with("kt-");
        assert_eq!(v["motion"], motion, "{name}");
        // The judge: the plan against the original problem and the ground-truth spec.
        let steps: Vec<&str> = v["plan"]
            .as_array()
            .expect("plan")
            .iter()
            .filter_map(|s| s.as_str())
            .collect();
        let plan = out.0.join(format!("{name}.plan"));
        std::fs::write(&plan, steps.join("\n") + "\n").expect("plan");
        let j = castl(&[
            "validate",
            &f("domain"),
            &f("problem"),
            plan.to_str().expect("path"),
            "--spec",
            &f("truth"),
            "--scene",
            &f("scene"),
        ]);
        assert_eq!(
            j.status.code(),
            Some(0),
            "{name}: the plan breaks the ground truth\n{}{}",
            stdout(&j),
            stderr(&j)
        );
        let (dom, kind) = name.split_once('-').expect("domain-kind");
        seen.insert((dom.to_string(), kind.to_string()));
    }
    for dom in ["bt", "bw", "hc", "kt"] {
        for kind in ["no", "impl", "glob", "impl-glob", "impl-glob-attr"] {
            assert!(
                seen.contains(&(dom.to_string(), kind.to_string())),
                "no transcript for {dom}-{kind}"
            );
        }
    }
}

/// The paper judges success against the ground truth: a plan that satisfies the model's own
/// (wrong) spec but breaks the request is a logic failure, which `validate` with the
/// ground-truth spec reports.
#[test]
fn a_plan_for_a_wrong_spec_the_reader_missed_fails_the_ground_truth() {
    let swapped = "```castl\nroom1-first: forbid visit(room1) until visited(room3)\n```";
    let dir = transcript(
        "wrong-spec",
        &[
            "```text\nThe robot must visit room1 and room3, room1 first.\n```",
            "```json\n{\"implication\": true, \"global\": false}\n```",
            GOAL,
            swapped,
            MATCH,
        ],
    );
    let d = dir.0.to_string_lossy().into_owned();
    let o = castl(&[
        "run",
        D,
        P,
        "--scene",
        S,
        "--task",
        "Go to both bedrooms, room1 first.",
        "--replay",
        &d,
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let steps: Vec<&str> = v["plan"]
        .as_array()
        .expect("plan")
        .iter()
        .filter_map(|s| s.as_str())
        .collect();
    let plan = dir.0.join("plan");
    std::fs::write(&plan, steps.join("\n") + "\n").expect("plan");
    let j = castl(&[
        "validate",
        D,
        P,
        plan.to_str().expect("path"),
        "--spec",
        "domains/housechip/specs/house1-impl.spec",
        "--scene",
        S,
    ]);
    assert_eq!(j.status.code(), Some(1), "{}", stdout(&j));
    assert!(stdout(&j).contains("room1-first"), "{}", stdout(&j));
}

/// The semantic check's reading: `castl check --words`, one deterministic sentence per
/// constraint, each operator in its fixed phrase.
#[test]
fn castls_words_give_one_plain_sentence_per_constraint() {
    let o = castl(&[
        "check",
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
        "--spec",
        "domains/blocksworld/specs/p04-impl-glob-attr.spec",
        "--scene",
        "domains/blocksworld/scene-p04.json",
        "--words",
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(
        v["words"]["goal"],
        "At the end, block a is on block e and block e is on block b and block b is on block d and block d is on block c."
    );
    let cs: Vec<&str> = v["words"]["constraints"]
        .as_array()
        .expect("constraints")
        .iter()
        .filter_map(|c| c.as_str())
        .collect();
    assert_eq!(
        cs,
        [
            "[small-on-big] In no state of the plan, for some block ?x and some block ?y such that the size of ?x is greater than the size of ?y and ?x is not block c, ?x is on ?y.",
            "For every block ?f such that ?f is fragile: in no state of the plan, ?f is ontable.",
            "[blue-after-red] For every block ?b such that the color of ?b is blue, the robot may not pick up ?b until for some block ?r such that the color of ?r is red, the robot is holding ?r (once that has held, the action is allowed from then on).",
            "\"the robot is holding block c\" becomes true at most once (once it stops holding, it never holds again).",
        ]
    );
    // The other operators, from the kitchen and HouseChip specs.
    let words = |d: &str, p: &str, spec: &str, s: &str| {
        let o = castl(&["check", d, p, "--spec", spec, "--scene", s, "--words"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        stdout(&o)
    };
    let k = words(
        "domains/kitchen/domain.pddl",
        "domains/kitchen/p01.pddl",
        "domains/kitchen/specs/p01-impl-glob.spec",
        "domains/kitchen/scene-p01.json",
    );
    assert!(
        k.contains("the robot may not move tray ?t place kitchen ?p unless, in that state, for some sandwich ?s, ?s is ontray ?t."),
        "{k}"
    );
    assert!(
        k.contains("Whenever child2 is served, it must be that earlier (in a strictly earlier state) child1 is served."),
        "{k}"
    );
    let h = words(
        "domains/housechip/domain.pddl",
        "domains/housechip/house1.pddl",
        "domains/housechip/specs/house1-impl-glob.spec",
        "domains/housechip/house1.json",
    );
    assert!(
        h.contains("[keep-k02] In no state of the plan, the robot is holding key k02."),
        "{h}"
    );
    // Deterministic: the same bytes twice.
    assert_eq!(
        h,
        words(
            "domains/housechip/domain.pddl",
            "domains/housechip/house1.pddl",
            "domains/housechip/specs/house1-impl-glob.spec",
            "domains/housechip/house1.json",
        )
    );
}

#[test]
fn a_task_without_a_scene_translates_and_structured_output_needs_the_json_form() {
    let task = "Build the tower a on e on b on d on c, and make sure nothing ends up on a.";
    let (d, p) = (
        "domains/blocksworld/domain.pddl",
        "domains/blocksworld/p04.pddl",
    );
    let o = castl(&[
        "translate",
        d,
        p,
        "--task",
        task,
        "--replay",
        "tests/llm/bw-no",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("(clear a)"), "{}", stdout(&o));
    let o = castl(&[
        "translate",
        d,
        p,
        "--task",
        task,
        "--replay",
        "tests/llm/bw-no",
        "--structured",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("add --form json"), "{}", stderr(&o));
}

/// `castl run` gives the same bytes on every replay, however loaded the machine: the
/// bundled Kitchen transcript (whose plan once came as 11 or 14 steps, whichever side of the
/// portfolio answered first) replayed five times, each beside a process that keeps a core
/// busy. The report's times are left out: they are the only part that may differ.
#[test]
fn run_gives_the_same_plan_on_every_replay_beside_a_cpu_hog() {
    let case: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("tests/llm/kt-impl/case.json")).expect("case"),
    )
    .expect("case json");
    let field = |k: &str| case[k].as_str().expect("a string").to_string();
    let (domain, problem, scene, task) = (
        field("domain"),
        field("problem"),
        field("scene"),
        field("task"),
    );
    let mut hog = std::process::Command::new("sh")
        .args(["-c", "while :; do :; done"])
        .spawn()
        .expect("a busy loop");
    let mut outs = Vec::new();
    for _ in 0..5 {
        let o = castl(&[
            "run",
            &domain,
            &problem,
            "--scene",
            &scene,
            "--task",
            &task,
            "--replay",
            "tests/llm/kt-impl",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let plan: Vec<String> = stdout(&o)
            .lines()
            .filter(|l| l.starts_with('('))
            .map(str::to_string)
            .collect();
        assert!(!plan.is_empty(), "{}", stdout(&o));
        outs.push(plan);
    }
    let _ = hog.kill();
    let _ = hog.wait();
    assert!(outs.windows(2).all(|w| w[0] == w[1]), "{outs:#?}");
}
