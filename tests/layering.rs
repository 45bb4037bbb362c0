//! The layering of `src/`, kept true (in the style of rust-analyzer's tidy tests): every
//! `crate::<module>` path in a module's code (imports and inline paths alike, comments
//! aside) must be an allowed edge of the table below, which ARCHITECTURE.md repeats; only
//! `cli` and `main.rs` print; and the checker itself fails on a planted forbidden import.

mod common;
use std::collections::BTreeSet;
use std::path::Path;

/// Which top-level modules each module may name. Anything not listed may name nothing but
/// itself. `main.rs` (the binary) may name `cli` only, through the crate's name.
const ALLOWED: &[(&str, &[&str])] = &[
    ("diag", &[]),
    ("names", &[]),
    ("stop", &[]),
    ("ir", &["diag"]),
    ("front", &["ir", "diag"]),
    ("check", &["front", "ir", "diag"]),
    ("validate", &["ir", "diag"]),
    ("ground", &["ir", "diag", "names"]),
    ("encode", &["ground", "ir", "diag"]),
    ("back", &["encode", "ground", "ir", "diag", "names", "stop"]),
    (
        "pipeline",
        &["front", "check", "ground", "validate", "ir", "diag", "stop"],
    ),
    ("search", &["back", "ground", "stop"]),
    (
        "solve",
        &[
            "pipeline", "validate", "encode", "ground", "back", "search", "ir", "diag", "stop",
        ],
    ),
    ("external", &["back", "ir", "diag"]),
    ("motion", &["ir"]),
    ("motion_check", &["ir"]),
    (
        "tamp",
        &[
            "pipeline",
            "solve",
            "encode",
            "ground",
            "motion",
            "motion_check",
            "ir",
            "diag",
            "stop",
        ],
    ),
    ("generate", &["motion", "pipeline", "tamp"]),
    ("llm", &["pipeline", "check", "ir", "diag"]),
    (
        "evaluate",
        &[
            "pipeline",
            "solve",
            "tamp",
            "back",
            "generate",
            "llm",
            "ir",
            "diag",
            "stop",
            "ground",
            "motion",
            "motion_check",
        ],
    ),
    (
        "cli",
        &[
            "pipeline", "solve", "external", "front", "check", "ground", "encode", "back",
            "validate", "ir", "diag", "names", "tamp", "motion", "generate", "llm", "evaluate",
            "search", "stop",
        ],
    ),
];

/// The modules that may print (to stdout or stderr).
const PRINTERS: &[&str] = &["cli"];

/// One violation: the file, the line, what it does.
type Violation = (String, usize, String);

/// The code of a line, without its `//` comment (string contents are kept: a path written
/// in a string is not an edge, but none of castl's strings spells `crate::`).
fn code(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The modules named by `crate::x` on a line.
fn edges(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code(line);
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        let tail = &rest[i + 7..];
        let name: String = tail
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        // `crate::` standing alone (not `castl_crate::`).
        if !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') && !name.is_empty() {
            out.push(name);
        }
        rest = tail;
    }
    out
}

/// Checks files given as (path relative to `src/`, text).
fn violations(files: &[(String, String)]) -> Vec<Violation> {
    let mut out = Vec::new();
    for (path, text) in files {
        let top = path
            .split('/')
            .next()
            .unwrap_or("")
            .trim_end_matches(".rs")
            .to_string();
        if top == "lib" {
            continue;
        }
        let allowed: BTreeSet<&str> = ALLOWED
            .iter()
            .find(|(m, _)| *m == top)
            .map(|(_, a)| a.iter().copied().collect())
            .unwrap_or_default();
        let mut in_tests = false;
        for (i, line) in text.lines().enumerate() {
            // Unit tests at the end of a file may use anything.
            if line.trim_start().starts_with("#[cfg(test)]") {
                in_tests = true;
            }
            if in_tests {
                continue;
            }
            if top == "main" {
                if code(line).contains("castl::") && !code(line).contains("castl::cli::") {
                    out.push((path.clone(), i + 1, "main.rs names more than cli".into()));
                }
                continue;
            }
            for m in edges(line) {
                if m != top && !allowed.contains(m.as_str()) {
                    out.push((path.clone(), i + 1, format!("{top} imports {m}")));
                }
            }
            let c = code(line);
            let prints = ["println!", "eprintln!", "print!(", "eprint!(", "dbg!("]
                .iter()
                .any(|p| c.contains(p));
            if prints && !PRINTERS.contains(&top.as_str()) {
                out.push((path.clone(), i + 1, format!("{top} prints")));
            }
        }
    }
    out
}

fn sources(dir: &Path) -> Vec<(String, String)> {
    common::files_with_ext(dir, "rs")
        .into_iter()
        .map(|p| {
            let rel = common::rel(dir, &p);
            (rel, std::fs::read_to_string(&p).expect("read"))
        })
        .collect()
}

#[test]
fn every_import_in_src_is_an_allowed_edge_and_only_cli_prints() {
    let files = sources(&common::repo().join("src"));
    assert!(files.len() > 40, "found only {} files", files.len());
    // Every top-level module has a row in the table.
    let tops: BTreeSet<String> = files
        .iter()
        .map(|(p, _)| {
            p.split('/')
                .next()
                .unwrap_or("")
                .trim_end_matches(".rs")
                .to_string()
        })
        .filter(|m| m != "lib" && m != "main")
        .collect();
    for m in &tops {
        assert!(
            ALLOWED.iter().any(|(a, _)| a == m),
            "src/{m} has no row in the layering table (tests/layering.rs and ARCHITECTURE.md)"
        );
    }
    let v = violations(&files);
    assert!(
        v.is_empty(),
        "forbidden edges:\n{}",
        v.iter()
            .map(|(f, l, w)| format!("  src/{f}:{l}: {w}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn the_checker_fails_on_planted_forbidden_imports() {
    let mut files = sources(&common::repo().join("src"));
    let planted = [
        (
            "validate/planted.rs",
            "use crate::ground::Grounded;\n",
            "validate imports ground",
        ),
        (
            "ir/planted.rs",
            "fn f() { crate::front::pddl::parse; }\n",
            "ir imports front",
        ),
        (
            "back/planted.rs",
            "use crate::front::spec::print;\n",
            "back imports front",
        ),
        (
            "ground/planted.rs",
            "use crate::cli::Session;\n",
            "ground imports cli",
        ),
        (
            "encode/planted.rs",
            "fn f() { eprintln!(\"x\"); }\n",
            "encode prints",
        ),
        (
            "main.rs",
            "fn g() { castl::pipeline::check; }\n",
            "main.rs names more than cli",
        ),
    ];
    for (path, text, what) in planted {
        files.push((path.to_string(), text.to_string()));
        let v = violations(&files);
        assert!(
            v.iter().any(|(f, _, w)| f == path && w == what),
            "the planted `{text}` in {path} was not caught: {v:?}"
        );
        files.pop();
    }
    // A comment naming a module is not an edge; a unit-test block may use anything.
    files.push((
        "validate/comment.rs".into(),
        "// see crate::ground\n#[cfg(test)]\nmod tests { use crate::ground::G; }\n".into(),
    ));
    assert!(violations(&files).is_empty());
}

/// ARCHITECTURE.md's code map has a paragraph for every module of `src/` (a folder or a
/// file), so that the map follows the tree.
#[test]
fn the_code_map_names_every_module() {
    let root = common::repo();
    let map = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let map = &map[map.find("## Code map").expect("a code map")..];
    let mut missing = Vec::new();
    for e in std::fs::read_dir(root.join("src")).expect("src").flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name == "lib.rs" || name == "main.rs" {
            continue;
        }
        let named = if e.path().is_dir() {
            format!("`src/{name}/`")
        } else {
            format!("`src/{name}`")
        };
        if !map.contains(&named) {
            missing.push(named);
        }
    }
    missing.sort();
    assert!(
        missing.is_empty(),
        "no paragraph in the code map for {missing:?}"
    );
}
