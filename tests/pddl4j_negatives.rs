//! PDDL4J's parser tests that must fail or warn (corpus `05-parser-edge-cases/pddl4j-negative-
//! parser-tests`): each gives the error INDEX.md expects, at the line where the fault is, through
//! `castl check --format json`; the rendered text is snapshotted.

mod common;
use common::*;
use std::process::Command;

/// (file, expected code, severity, the text of the fault: its first occurrence gives the line).
const CASES: &[(&str, &str, &str, &str)] = &[
    (
        "domain_lexical_error_0.pddl",
        "E0001",
        "error",
        "(domain blocks",
    ),
    ("domain_lexical_error_1.pddl", "E0005", "error", ":typs"),
    ("domain_parser_error_0.pddl", "E0101", "error", "?x - table"),
    ("domain_parser_error_1.pddl", "E0102", "error", "(available"),
    (
        "problem_lexical_error_0.pddl",
        "E0001",
        "error",
        "(problem blocks_0",
    ),
    ("problem_lexical_error_1.pddl", "E0005", "error", ":ini"),
    ("problem_parser_error_0.pddl", "E0103", "error", "(clear C)"),
    (
        "problem_parser_error_1.pddl",
        "E0102",
        "error",
        "(available",
    ),
    (
        "problem_parser_warning.pddl",
        "W0101",
        "warning",
        "(:domain domblock)",
    ),
];

fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the file"));
    text[..at].matches('\n').count() + 1
}

#[test]
fn pddl4j_negatives_give_the_expected_diagnostic_at_the_expected_line() {
    let Some(root) = corpus() else { return };
    let dir = root.join("05-parser-edge-cases/pddl4j-negative-parser-tests");
    for &(file, code, severity, fault) in CASES {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path).expect("corpus file");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_castl"));
        cmd.arg("check");
        if file.starts_with("problem") {
            cmd.arg(dir.join("domain.pddl"));
        }
        let out = cmd
            .arg(&path)
            .args(["--format", "json"])
            .output()
            .expect("run castl");
        let v: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");
        let diags = v["diagnostics"].as_array().expect("diagnostics");
        let first = diags
            .iter()
            .find(|d| d["code"] == code)
            .unwrap_or_else(|| panic!("{file}: no {code} in {diags:#?}"));
        assert_eq!(first["severity"], severity, "{file}");
        assert_eq!(first["line"], line_of(&text, fault), "{file}: {first:#}");
        assert!(
            first["file"].as_str().is_some_and(|f| f.ends_with(file)),
            "{file}: {first:#}"
        );
        let errors = diags.iter().filter(|d| d["severity"] == "error").count();
        if severity == "warning" {
            assert_eq!(
                out.status.code(),
                Some(0),
                "{file}: a warning alone must not fail"
            );
            assert_eq!(errors, 0, "{file}");
        } else {
            assert_eq!(out.status.code(), Some(2), "{file}");
            assert_eq!(v["ok"], false);
        }
        // The rendered text, snapshotted (paths relative to the corpus, no colour).
        let (map, d, _) = if file.starts_with("problem") {
            parse_files(&dir, &[&dir.join("domain.pddl"), &path])
        } else {
            parse_files(&dir, &[&path])
        };
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("diag@pddl4j-{}", file.trim_end_matches(".pddl")), render(&map, &d));
        });
    }
}

#[test]
fn pddl4j_single_file_with_domain_and_problem_checks() {
    let Some(root) = corpus() else { return };
    let path = root.join(
        "05-parser-edge-cases/pddl4j-negative-parser-tests/domainAndProblem-single-file.pddl",
    );
    let out = Command::new(env!("CARGO_BIN_EXE_castl"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("run castl");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("domain blocks") && stdout.contains("problem blocks-4-0"),
        "{stdout}"
    );
}
