//! The LLM front end over real HTTP on loopback: a scripted server answers the stages, with
//! chosen mistakes (an unknown object, prose, truncated JSON) and faults (429 with
//! Retry-After, 500, a dropped connection); the correction loop, record and replay, and the
//! key never leaving the Authorization header.

mod common;
use castl::llm::client::{ApiKey, Client, Config, LlmError, Message};
use castl::llm::server::{Scripted, Server, completion};
use castl::llm::translate::{self, Request, TranslateError};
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

fn request<'a>(d: &'a Input, p: &'a Input, s: &'a Input) -> Request<'a> {
    Request {
        domain: d,
        problem: p,
        scene: Some(s),
        task: "Visit the bedrooms, room1 first, and keep out of the kitchen.",
        examples: "EXAMPLE-MARKER",
        attempts: 2,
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
    for i in 1..=4 {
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
    assert_eq!(v["stages"].as_array().map(Vec::len), Some(4));
    assert_eq!(v["usage"]["prompt_tokens"], 400);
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
        stderr(&o).contains("LLM: 4 calls, 2453 prompt + 80 completion tokens"),
        "{}",
        stderr(&o)
    );
    let o = run(&["--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["verdict"], "solved");
    assert_eq!(v["motion"], true);
    assert_eq!(v["llm"]["calls"], 4);
    assert_eq!(v["plan"].as_array().map(Vec::len), Some(4));
}

#[test]
fn every_in_context_example_checks_against_its_task() {
    let mut n = 0;
    for (dir, problem, scene) in [
        ("domains/housechip", "house1.pddl", "house1.json"),
        ("domains/blocksworld-tables", "fig1.pddl", "fig1.json"),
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
    assert!(n >= 7, "{n} examples");
}
