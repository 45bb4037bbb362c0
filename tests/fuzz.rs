//! Mutation fuzzing of every front end (PDDL, the DSL, JSON specs, scenes, plans), seeded
//! and bounded so that it runs in CI in seconds: byte flips, deletions, duplications,
//! splices of grammar tokens, deep nesting, huge numbers and stray bytes, each fed through
//! the library's pipeline. No input may panic; every rejection must be a diagnostic with a
//! code. `CASTL_FUZZ_ROUNDS` raises the number of mutants per seed file.

mod common;
use castl::ir::plan::Plan;
use castl::pipeline::{Input, Sources, TaskInputs};
use common::*;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Pieces an adversary (or a confused LLM) splices in.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "((((",
    "))))",
    "and",
    "or",
    "not",
    "forall",
    "exists",
    "?x",
    "- block",
    ":",
    ",",
    ".",
    "\"",
    "{",
    "}",
    "[",
    "]",
    "null",
    "-1",
    "1.5",
    "18446744073709551616",
    "1e309",
    "NaN",
    "\u{feff}",
    "\r",
    "\0",
    "é",
    ";",
    "#",
    "until",
    "unless",
    "within",
    "hold-during",
    "(preference p (clear ?x))",
    "\"constraints\": []",
    "(:goal",
    "never not not",
    "?",
];

fn mutate(seed: &str, rng: &mut Rng) -> String {
    let mut b: Vec<u8> = seed.as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(6) {
            0 if !b.is_empty() => {
                let end = (at + 1 + rng.below(16)).min(b.len());
                b.drain(at.min(end)..end);
            }
            1 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                b.splice(at..at, t.iter().copied());
            }
            2 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = b[i].wrapping_add(1 + rng.below(200) as u8);
            }
            3 if !b.is_empty() => {
                let end = (at + rng.below(64)).min(b.len());
                let piece: Vec<u8> = b[at.min(end)..end].to_vec();
                b.splice(at..at, piece);
            }
            4 => {
                let deep = "(and ".repeat(1 + rng.below(700));
                b.splice(at..at, deep.bytes());
            }
            _ => b.truncate(at),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn rounds() -> usize {
    std::env::var("CASTL_FUZZ_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300)
}

/// Runs the pipeline on inputs, in a thread with a normal 8 MB stack (what `main` has),
/// and checks that it ends without a panic and that every error has a code.
fn run(inputs: TaskInputs, plan: Option<String>, what: &str) {
    let r = std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let mut src = Sources::new();
            let checked = castl::pipeline::check(&mut src, &inputs);
            if !src.diags.has_errors()
                && let Some(task) = checked.task()
            {
                let spec = checked.spec.clone().unwrap_or(castl::ir::spec::Spec {
                    constraints: vec![],
                });
                // The mutant plan when there is one, else the empty plan.
                let parsed = match plan {
                    Some(text) => {
                        let f = src.map.add("fuzz.plan", text);
                        let t = src.map.text(f).to_string();
                        castl::front::plan::parse(f, &t, &task, &mut src.diags)
                    }
                    None => Some(Plan::default()),
                };
                if let Some(p) = parsed {
                    let _ = castl::validate::validate(
                        &task,
                        Some(&spec),
                        &checked.scene,
                        &p,
                        castl::validate::Options { all: true },
                    );
                }
            }
            let _ = castl::diag::render_text(&src.map, &src.diags, false);
            let _ = castl::diag::render_json(&src.map, &src.diags);
            src.diags.coalesce();
            src.diags
                .sorted()
                .iter()
                .all(|d| !d.code.as_str().is_empty())
        })
        .expect("thread")
        .join();
    match r {
        Ok(coded) => assert!(coded, "{what}: a diagnostic without a code"),
        Err(_) => panic!("{what}: panicked"),
    }
}

fn read(p: &str) -> String {
    std::fs::read_to_string(repo().join(p)).expect("seed")
}

#[test]
fn mutated_pddl_never_panics() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let domain = read("domains/blocksworld/domain.pddl");
    for seed in ["domains/blocksworld/p04.pddl", "domains/kitchen/p01.pddl"] {
        let dom = if seed.contains("kitchen") {
            read("domains/kitchen/domain.pddl")
        } else {
            domain.clone()
        };
        let text = read(seed);
        for i in 0..rounds() {
            let (d, p) = if i % 2 == 0 {
                (mutate(&dom, &mut rng), text.clone())
            } else {
                (dom.clone(), mutate(&text, &mut rng))
            };
            run(
                TaskInputs {
                    domain: Input::text("domain.pddl", d),
                    problem: Some(Input::text("problem.pddl", p)),
                    spec: None,
                    scene: None,
                },
                None,
                &format!("{seed} mutant {i}"),
            );
        }
    }
}

fn with_spec(spec: Input, scene: Option<Input>) -> TaskInputs {
    TaskInputs {
        domain: Input::path(repo().join("domains/blocksworld/domain.pddl")),
        problem: Some(Input::path(repo().join("domains/blocksworld/p04.pddl"))),
        spec: Some(spec),
        scene,
    }
}

#[test]
fn mutated_specs_and_scenes_never_panic() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let scene = read("domains/blocksworld/scene-p04.json");
    for seed in [
        "domains/blocksworld/specs/p04-impl-glob-attr.spec",
        "domains/blocksworld/specs/p04-impl-glob-attr.json",
        "domains/blocksworld/specs/p04-glob.spec",
    ] {
        let text = read(seed);
        for i in 0..rounds() {
            run(
                with_spec(
                    Input::text("spec", mutate(&text, &mut rng)),
                    Some(Input::text("scene.json", scene.clone())),
                ),
                None,
                &format!("{seed} mutant {i}"),
            );
        }
    }
    let spec = read("domains/blocksworld/specs/p04-impl-glob-attr.spec");
    for i in 0..rounds() {
        run(
            with_spec(
                Input::text("spec", spec.clone()),
                Some(Input::text("scene.json", mutate(&scene, &mut rng))),
            ),
            None,
            &format!("scene mutant {i}"),
        );
    }
}

#[test]
fn mutated_plans_never_panic() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let plan = read("domains/blocksworld/p04.plan");
    let spec = read("domains/blocksworld/specs/p04-impl-glob.spec");
    for i in 0..rounds() * 2 {
        run(
            with_spec(Input::text("spec", spec.clone()), None),
            Some(mutate(&plan, &mut rng)),
            &format!("plan mutant {i}"),
        );
    }
}
