//! No file in the corpus makes castl panic, whole or truncated: cut at several points, and cut
//! then re-balanced with `)`s so that the reader sees unfinished forms, not only a bracket error.

mod common;
use castl::diag::{Diagnostics, SourceMap};
use castl::front::pddl;
use common::*;

fn cut_points(text: &str) -> Vec<usize> {
    let n = text.len();
    let mut pts: Vec<usize> = vec![n / 5, n / 2, 4 * n / 5];
    for p in &mut pts {
        while *p > 0 && !text.is_char_boundary(*p) {
            *p -= 1;
        }
    }
    pts.dedup();
    pts
}

fn rebalance(text: &str) -> String {
    let mut depth: i64 = 0;
    let mut in_comment = false;
    for c in text.chars() {
        match c {
            '\n' => in_comment = false,
            ';' => in_comment = true,
            '(' if !in_comment => depth += 1,
            ')' if !in_comment => depth -= 1,
            _ => {}
        }
    }
    let mut out = text.to_string();
    out.push('\n');
    for _ in 0..depth.max(0) {
        out.push(')');
    }
    out
}

fn parse_with(domain: Option<&str>, text: &str) -> Diagnostics {
    let mut map = SourceMap::new();
    let mut ids = Vec::new();
    if let Some(d) = domain {
        ids.push(map.add("domain.pddl", d));
    }
    ids.push(map.add("cut.pddl", text));
    let mut diags = Diagnostics::new();
    let _ = pddl::parse(&map, &ids, &mut diags);
    // Rendering must not panic either.
    let _ = castl::diag::render_text(&map, &diags, false);
    let _ = castl::diag::render_json(&map, &diags);
    diags
}

#[test]
fn truncated_corpus_files_give_errors_not_panics() {
    let Some(root) = corpus() else { return };
    let mut n = 0;
    for pair in pairs(&root) {
        let dtext = std::fs::read_to_string(&pair.domain).unwrap_or_default();
        let ptext = std::fs::read_to_string(&pair.problem).unwrap_or_default();
        let same = pair.domain == pair.problem;
        for at in cut_points(&ptext) {
            let cut = &ptext[..at];
            let d = if same { None } else { Some(dtext.as_str()) };
            let diags = parse_with(d, cut);
            assert!(
                diags.has_errors(),
                "{} cut at {at} gave no error",
                pair.problem.display()
            );
            let _ = parse_with(d, &rebalance(cut));
            n += 2;
        }
    }
    // Every domain on its own, cut the same ways.
    let mut domains: Vec<_> = pairs(&root).into_iter().map(|p| p.domain).collect();
    domains.sort();
    domains.dedup();
    for d in domains {
        let text = std::fs::read_to_string(&d).unwrap_or_default();
        for at in cut_points(&text) {
            let diags = parse_with(None, &text[..at]);
            assert!(
                diags.has_errors(),
                "{} cut at {at} gave no error",
                d.display()
            );
            let _ = parse_with(None, &rebalance(&text[..at]));
            n += 2;
        }
    }
    eprintln!("{n} truncated inputs parsed without a panic");
}

#[test]
fn every_corpus_pddl_file_alone_is_handled() {
    let Some(root) = corpus() else { return };
    for f in files_with_ext(&root, "pddl") {
        let text = String::from_utf8_lossy(&std::fs::read(&f).unwrap_or_default()).into_owned();
        let _ = parse_with(None, &text);
    }
}
