//! The constraint language: the bundled examples check clean (snapshots of what the compiler
//! understood), DSL and JSON give the same IR, printing round-trips, LLM-style mistakes give
//! located errors with codes, every PDDL3 `:constraints` of the corpus reads into the spec IR
//! and back, and mutated specs never panic.

mod common;
use castl::check;
use castl::diag::{Diagnostics, SourceMap};
use castl::front::spec as fspec;
use castl::front::spec::print::{to_dsl, to_json, unlower};
use castl::ir::scene::Scene;
use castl::ir::spec::Spec;
use castl::pipeline::summary::summary_text;
use castl::pipeline::{Checked, Sources, TaskInputs};
use common::*;
use std::path::{Path, PathBuf};

fn spec_files(dir: &Path) -> Vec<PathBuf> {
    let mut v = files_with_ext(dir, "spec");
    v.extend(
        files_with_ext(dir, "json")
            .into_iter()
            .filter(|p| !p.to_string_lossy().contains("scene")),
    );
    v.sort();
    v
}

fn relative(p: &Path) -> String {
    rel(&repo(), p)
}

/// Checks a spec file against its task with paths relative to the repository (stable output).
fn check_file(path: &Path) -> (Sources, Checked) {
    let (d, p, sc) = spec_task(path);
    let root = repo();
    let r = |x: &Path| PathBuf::from(relative(x));
    let _guard = CwdLock::enter(&root);
    let mut s = Sources::new();
    let c = castl::pipeline::check(
        &mut s,
        &TaskInputs::files(
            &r(&d),
            Some(&r(&p)),
            Some(&r(path)),
            sc.as_deref().map(r).as_deref(),
        ),
    );
    (s, c)
}

/// Tests in this file run in the repository's folder (file names in output stay relative).
struct CwdLock;
static CWD: std::sync::Mutex<()> = std::sync::Mutex::new(());
impl CwdLock {
    fn enter(dir: &Path) -> std::sync::MutexGuard<'static, ()> {
        let g = CWD.lock().unwrap_or_else(|e| e.into_inner());
        std::env::set_current_dir(dir).expect("cd");
        g
    }
}

fn snap(name: &str, text: &str) {
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!(name.to_string(), text);
    });
}

#[test]
fn bundled_specs_check_clean() {
    let mut n = 0;
    for dir in [
        "domains/blocksworld/specs",
        "domains/kitchen/specs",
        "domains/blocksworld-tables/specs",
        "domains/housechip/specs",
    ] {
        for f in spec_files(&repo().join(dir)) {
            let (mut s, c) = check_file(&f);
            s.diags.coalesce();
            assert!(
                !s.diags.has_errors(),
                "{}:\n{}",
                f.display(),
                render(&s.map, &s.diags)
            );
            assert_eq!(
                s.diags.warning_count(),
                0,
                "{}:\n{}",
                f.display(),
                render(&s.map, &s.diags)
            );
            let name = format!(
                "spec@{}-{}",
                dir.split('/').nth(1).unwrap_or(""),
                f.file_name().and_then(|x| x.to_str()).unwrap_or("")
            );
            snap(&name, &summary_text(&s, &c));
            n += 1;
        }
    }
    assert!(n >= 10, "{n} bundled specs");
}

fn parse_text(name: &str, text: &str) -> (SourceMap, Diagnostics, Option<fspec::SpecAst>) {
    let mut map = SourceMap::new();
    let f = map.add(name, text);
    let mut d = Diagnostics::new();
    let ast = fspec::parse(&map, f, &mut d);
    (map, d, ast)
}

fn checked_ir(path: &Path, text: &str) -> Spec {
    let (d, p, sc) = spec_task(path);
    let (_, _, parsed) = parse_files(&repo(), &[&d, &p]);
    let task = parsed.into_task().expect("task");
    let scene = match sc {
        Some(sc) => {
            let mut map = SourceMap::new();
            let t = std::fs::read_to_string(&sc).expect("scene");
            let f = map.add("scene.json", t.clone());
            let mut dg = Diagnostics::new();
            castl::front::scene::parse(f, &t, &task, &mut dg).expect("scene parses")
        }
        None => Scene::default(),
    };
    let (map, mut diags, ast) = parse_text("spec", text);
    let ast = ast.unwrap_or_else(|| panic!("{}: {}", path.display(), render(&map, &diags)));
    check::check_spec(&task, &scene, &ast, &mut diags)
        .unwrap_or_else(|| panic!("{}: {}", path.display(), render(&map, &diags)))
}

#[test]
fn dsl_json_round_trip_is_the_identity() {
    for dir in [
        "domains/blocksworld/specs",
        "domains/kitchen/specs",
        "domains/blocksworld-tables/specs",
        "domains/housechip/specs",
    ] {
        for f in spec_files(&repo().join(dir)) {
            let text = std::fs::read_to_string(&f).expect("spec");
            let (map, d, ast) = parse_text("a", &text);
            let ast = ast.unwrap_or_else(|| panic!("{}", render(&map, &d)));
            let dsl1 = to_dsl(&ast);
            let json1 = serde_json::to_string_pretty(&to_json(&ast)).expect("json");
            // DSL → AST → JSON → AST → DSL
            let (_, _, ast2) = parse_text("b.json", &json1);
            let ast2 = ast2.expect("printed JSON parses");
            assert_eq!(to_dsl(&ast2), dsl1, "{}", f.display());
            let (_, _, ast3) = parse_text("c", &dsl1);
            assert_eq!(
                serde_json::to_string_pretty(&to_json(&ast3.expect("printed DSL parses")))
                    .expect("json"),
                json1
            );
            // The same IR from the original, the printed DSL and the printed JSON.
            let ir0 = checked_ir(&f, &text);
            assert_eq!(checked_ir(&f, &dsl1), ir0, "{}", f.display());
            assert_eq!(checked_ir(&f, &json1), ir0, "{}", f.display());
        }
    }
}

#[test]
fn the_json_example_means_what_the_dsl_example_means() {
    let dsl = repo().join("domains/blocksworld/specs/p04-impl-glob-attr.spec");
    let json = dsl.with_extension("json");
    let a = checked_ir(&dsl, &std::fs::read_to_string(&dsl).expect("dsl"));
    let b = checked_ir(&json, &std::fs::read_to_string(&json).expect("json"));
    assert_eq!(a, b);
}

#[test]
fn fail_specs_give_their_codes_with_places_and_hints() {
    let files = spec_files(&repo().join("tests/spec/fail"));
    assert!(files.len() >= 14);
    for f in files {
        let want = expected_codes(&f);
        assert!(!want.is_empty(), "{}: no `# expect:`", f.display());
        let (mut s, _) = check_file(&f);
        s.diags.coalesce();
        let text = render(&s.map, &s.diags);
        for code in &want {
            assert!(
                s.diags.iter().any(|d| d.code.as_str() == code),
                "{}: no {code}:\n{text}",
                f.display()
            );
        }
        for d in s.diags.iter().filter(|d| d.is_error()) {
            assert!(d.span.is_some(), "{}: no place: {d:?}", f.display());
            assert!(
                d.help.is_some() || d.code.as_str() == "E0201",
                "{}: no hint: {}",
                f.display(),
                d.message
            );
        }
        if f.extension().is_some_and(|e| e == "json") {
            assert!(
                s.diags.iter().all(|d| d.pointer.is_some()),
                "{}: a JSON diagnostic without a pointer",
                f.display()
            );
        }
        snap(
            &format!(
                "diag@spec-{}",
                f.file_name().and_then(|x| x.to_str()).unwrap_or("")
            ),
            &text,
        );
    }
}

#[test]
fn check_json_lists_every_constraint_with_class_and_groundings() {
    let bin = env!("CARGO_BIN_EXE_castl");
    let out = std::process::Command::new(bin)
        .current_dir(repo())
        .args([
            "check",
            "domains/kitchen/domain.pddl",
            "domains/kitchen/p01.pddl",
            "--spec",
            "domains/kitchen/specs/p01-impl-glob-attr.spec",
            "--scene",
            "domains/kitchen/scene-p01.json",
            "--format",
            "json",
        ])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let cs = v["problem"]["constraints"].as_array().expect("constraints");
    let classes: Vec<&str> = cs
        .iter()
        .map(|c| c["class"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(classes, ["implication", "always", "always", "within"]);
    // 2 children older than 8 × 8 sandwiches × 2 trays × 4 places
    assert_eq!(cs[0]["groundings"], 128);
    assert_eq!(cs[0]["reading"], "latched");
    assert_eq!(cs[0]["label"], "young-first");
    assert_eq!(cs[1]["groundings"], 1, "one blue tray");
    snap(
        "check-json@kitchen-p01-spec",
        &String::from_utf8_lossy(&out.stdout),
    );
}

#[test]
fn corpus_pddl3_constraints_read_print_and_round_trip() {
    let Some(root) = corpus() else { return };
    let mut n = 0;
    let t_all = std::time::Instant::now();
    let all_pairs = pairs(&root);
    for pair in all_pairs {
        let (_, diags, parsed) = parse_files(&root, &[&pair.domain, &pair.problem]);
        if diags.has_errors() {
            continue;
        }
        let Some(task) = parsed.into_task() else {
            continue;
        };
        if task.problem.constraints.is_none() && task.domain.constraints.is_none() {
            continue;
        }
        let from = Spec {
            constraints: check::from_pddl3(&task),
        };
        let dsl = to_dsl(&unlower(&task, &from));
        let (map, mut d, ast) = parse_text("printed.spec", &dsl);
        let ast = ast.unwrap_or_else(|| {
            panic!(
                "{}: printed DSL does not parse:\n{}\n{dsl}",
                pair.problem.display(),
                render(&map, &d)
            )
        });
        let back = check::check_spec(&task, &Scene::default(), &ast, &mut d);
        let errors: Vec<_> = d
            .iter()
            .filter(|x| x.is_error())
            .map(|x| (x.code, x.message.clone()))
            .collect();
        let back = back.unwrap_or_else(|| {
            panic!(
                "{}: printed DSL does not check: {errors:?}",
                pair.problem.display()
            )
        });
        assert_eq!(back.constraints.len(), from.constraints.len());
        for (a, b) in back.constraints.iter().zip(&from.constraints) {
            assert_eq!(
                (&a.label, &a.prefix, &a.body),
                (&b.label, &b.prefix, &b.body),
                "{}",
                pair.problem.display()
            );
        }
        // And JSON.
        let json = serde_json::to_string(&to_json(&ast)).expect("json");
        let (_, mut d2, ast2) = parse_text("printed.json", &json);
        let back2 = check::check_spec(
            &task,
            &Scene::default(),
            &ast2.expect("json parses"),
            &mut d2,
        )
        .expect("json checks");
        assert_eq!(back2, back);
        n += 1;
    }
    eprintln!(
        "{n} problems' constraints round-tripped in {:.3}s",
        t_all.elapsed().as_secs_f64()
    );
    assert!(n >= 100, "only {n}");
}

#[test]
fn mutated_specs_never_panic() {
    let (d, p, sc) = spec_task(&repo().join("domains/kitchen/specs/p01-impl-glob-attr.spec"));
    let (_, _, parsed) = parse_files(&repo(), &[&d, &p]);
    let task = parsed.into_task().expect("task");
    let scene_text = std::fs::read_to_string(sc.expect("scene")).expect("scene");
    let mut map = SourceMap::new();
    let sf = map.add("scene.json", scene_text.clone());
    let scene =
        castl::front::scene::parse(sf, &scene_text, &task, &mut Diagnostics::new()).expect("scene");
    let mut sources: Vec<String> = Vec::new();
    for dir in [
        "domains/blocksworld/specs",
        "domains/kitchen/specs",
        "tests/spec/fail",
    ] {
        for f in spec_files(&repo().join(dir)) {
            sources.push(std::fs::read_to_string(f).expect("spec"));
        }
    }
    let mut n = 0;
    // Deterministic mutations: truncations, deleted and duplicated characters, swapped words.
    for src in &sources {
        let chars: Vec<char> = src.chars().collect();
        for k in (1..chars.len()).step_by((chars.len() / 23).max(1)) {
            let cut: String = chars[..k].iter().collect();
            let del: String = chars
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, c)| *c)
                .collect();
            let dup: String = chars[..k].iter().chain(chars[k - 1..].iter()).collect();
            for m in [cut, del, dup] {
                let (_, mut dg, ast) = parse_text(
                    if src.trim_start().starts_with('{') {
                        "m.json"
                    } else {
                        "m.spec"
                    },
                    &m,
                );
                if let Some(ast) = ast {
                    let _ = check::check_spec(&task, &scene, &ast, &mut dg);
                    let _ = to_dsl(&ast);
                }
                n += 1;
            }
        }
        let words: Vec<&str> = src.split(' ').collect();
        for i in 1..words.len() {
            let mut w = words.clone();
            w.swap(i - 1, i);
            let (_, mut dg, ast) = parse_text("s.spec", &w.join(" "));
            if let Some(ast) = ast {
                let _ = check::check_spec(&task, &scene, &ast, &mut dg);
            }
            n += 1;
        }
    }
    assert!(n > 500, "{n}");
}
