//! Parse → print → parse gives the same IR, for every pair in the corpus that castl accepts,
//! and printing is a fixed point (printing the reparsed IR gives the same bytes).

mod common;
use castl::back::pddl::{print_domain, print_problem};
use castl::diag::{Diagnostics, SourceMap};
use castl::front::pddl;
use common::*;

fn reparse(
    domain_text: &str,
    problem_text: Option<&str>,
) -> (SourceMap, Diagnostics, pddl::Parsed) {
    let mut map = SourceMap::new();
    let mut ids = vec![map.add("printed-domain.pddl", domain_text)];
    if let Some(p) = problem_text {
        ids.push(map.add("printed-problem.pddl", p));
    }
    let mut diags = Diagnostics::new();
    let parsed = pddl::parse(&map, &ids, &mut diags);
    (map, diags, parsed)
}

#[test]
fn corpus_round_trips() {
    let Some(root) = corpus() else { return };
    let mut checked = 0;
    let mut failures = Vec::new();
    let mut domains_done = std::collections::BTreeSet::new();
    for pair in pairs(&root) {
        let (_, diags, parsed) = parse_files(&root, &[&pair.domain, &pair.problem]);
        if diags.has_errors() {
            continue; // rejected input (temporal, numeric, broken): covered by corpus_check
        }
        let name = rel(&root, &pair.problem);
        let Some(task) = parsed.into_task() else {
            continue;
        };
        let d1 = print_domain(&task.domain);
        let p1 = print_problem(&task.domain, &task.problem);
        let (map, diags2, parsed2) = reparse(&d1, Some(&p1));
        if diags2.has_errors() {
            failures.push(format!(
                "{name}: printed text does not parse:\n{}",
                render(&map, &diags2)
            ));
            continue;
        }
        let Some(task2) = parsed2.into_task() else {
            failures.push(format!("{name}: printed text lost the task"));
            continue;
        };
        if task2 != task {
            let what = if task2.domain != task.domain {
                "domain"
            } else {
                "problem"
            };
            failures.push(format!("{name}: the {what} IR differs after a round trip"));
            continue;
        }
        let d2 = print_domain(&task2.domain);
        let p2 = print_problem(&task2.domain, &task2.problem);
        if d1 != d2 || p1 != p2 {
            failures.push(format!("{name}: printing is not a fixed point"));
        }
        if domains_done.insert(pair.domain.clone()) {
            // Warnings a reparse adds that the original did not have mean the printer invented something.
            let extra: Vec<String> = diags2
                .iter()
                .filter(|d| !diags.iter().any(|o| o.code == d.code))
                .map(|d| format!("{} {}", d.code, d.message))
                .collect();
            if !extra.is_empty() {
                failures.push(format!(
                    "{name}: the printed text has new warnings: {extra:?}"
                ));
            }
        }
        checked += 1;
    }
    eprintln!("{checked} pairs round-tripped");
    assert!(checked > 900, "only {checked} pairs round-tripped");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn bundled_domains_round_trip() {
    let root = repo();
    let pairs = pairs(&root.join("domains"));
    assert!(
        !pairs.is_empty(),
        "no bundled domain/problem pairs found under domains/"
    );
    for pair in pairs {
        let (map, diags, parsed) = parse_files(&root, &[&pair.domain, &pair.problem]);
        assert!(!diags.has_errors(), "{}", render(&map, &diags));
        let task = parsed.into_task().expect("one domain and one problem");
        let (map2, diags2, parsed2) = reparse(
            &print_domain(&task.domain),
            Some(&print_problem(&task.domain, &task.problem)),
        );
        assert!(!diags2.has_errors(), "{}", render(&map2, &diags2));
        assert_eq!(
            parsed2.into_task().as_ref(),
            Some(&task),
            "{}",
            pair.problem.display()
        );
    }
}
