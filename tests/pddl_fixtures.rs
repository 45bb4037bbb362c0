//! One test per file under `tests/pddl/{pass,fail}`. A `fail` file says the codes it must give
//! in its first line (`; expect: E0102 E0105`); its rendered diagnostics are snapshotted as
//! `diag@NAME`. A `pass` file must check with no errors; its `castl check` summary is
//! snapshotted as `check@NAME`.

mod common;
use common::*;

fn expected_codes(text: &str) -> Vec<String> {
    text.lines()
        .next()
        .and_then(|l| l.strip_prefix("; expect:"))
        .map(|s| s.split_whitespace().map(str::to_string).collect())
        .unwrap_or_default()
}

#[test]
fn fail_fixtures_give_their_codes() {
    let dir = repo().join("tests/pddl/fail");
    let files = files_with_ext(&dir, "pddl");
    assert!(files.len() >= 10);
    for f in files {
        let name = f
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let text = std::fs::read_to_string(&f).expect("fixture");
        let want = expected_codes(&text);
        assert!(!want.is_empty(), "{name}: no `; expect:` line");
        let (map, diags, _) = parse_files(&dir, &[&f]);
        assert!(diags.has_errors(), "{name}: no error");
        for code in &want {
            assert!(
                diags.iter().any(|d| d.code.as_str() == code),
                "{name}: no {code}:\n{}",
                render(&map, &diags)
            );
        }
        for d in diags.iter() {
            assert!(
                d.span.is_some(),
                "{name}: a diagnostic without a place: {d:?}"
            );
        }
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("diag@{name}"), render(&map, &diags));
        });
    }
}

#[test]
fn pass_fixtures_check_clean() {
    let dir = repo().join("tests/pddl/pass");
    for f in files_with_ext(&dir, "pddl") {
        let name = f
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
            .current_dir(&dir)
            .arg("check")
            .arg(f.file_name().expect("name"))
            .output()
            .expect("run castl");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
            insta::assert_snapshot!(format!("check@{name}"), stdout);
        });
    }
}
