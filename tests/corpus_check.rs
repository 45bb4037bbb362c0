//! Every domain/problem pair in the corpus: classical ones check clean, temporal and numeric
//! ones are rejected with an "unsupported" diagnostic naming the feature. Which is which is
//! read from the files' declared requirements and, for files that use features they do not
//! declare, from the features column of the corpus's INDEX.md (written by its authors).
//! The assembly `*-bug.pddl` instances are the IPC's known-broken ones: they must fail with
//! located errors.

mod common;
use common::*;

/// Requirement flags castl rejects (or whose features it rejects where they are used).
const UNSUPPORTED_FLAGS: &[&str] = &[
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":timed-initial-literals",
    ":numeric-fluents",
    ":fluents",
    ":object-fluents",
    ":time",
];

#[test]
fn every_corpus_pair_checks_or_is_rejected_by_name() {
    let Some(root) = corpus() else { return };
    let pairs = pairs(&root);
    let index = index_features(&root);
    assert!(pairs.len() > 1000, "found only {} pairs", pairs.len());
    let mut failures = Vec::new();
    let (mut classical, mut rejected) = (0, 0);
    // The PDDL4J folder holds files that must fail; `pddl4j_negatives.rs` checks them.
    let pairs: Vec<Pair> = pairs
        .into_iter()
        .filter(|p| !rel(&root, &p.problem).contains("pddl4j-negative"))
        .collect();
    for pair in &pairs {
        let mut reqs = declared_requirements(&pair.domain);
        reqs.extend(declared_requirements(&pair.problem));
        let feats = [&pair.domain, &pair.problem]
            .map(|p| index.get(&rel(&root, p)).cloned().unwrap_or_default())
            .join(" ");
        let numeric =
            feats.contains("numeric-effects") && !reqs.iter().any(|r| r == ":action-costs");
        let expect_unsupported = reqs.iter().any(|r| UNSUPPORTED_FLAGS.contains(&r.as_str()))
            || feats.contains("durative-actions")
            || feats.contains("timed-initial-literals")
            || numeric;
        let known_broken = pair.problem.to_string_lossy().ends_with("-bug.pddl");
        let (map, diags, parsed) = parse_files(&root, &[&pair.domain, &pair.problem]);
        let name = format!(
            "{} + {}",
            rel(&root, &pair.domain),
            rel(&root, &pair.problem)
        );
        if known_broken {
            if !diags.has_errors() {
                failures.push(format!("{name}: a known-broken instance checked clean"));
            }
        } else if expect_unsupported {
            rejected += 1;
            let named = diags.iter().any(|d| {
                d.code == castl::diag::codes::UNSUPPORTED && d.message.starts_with("unsupported: ")
            });
            if !named {
                failures.push(format!(
                    "{name}: expected an `unsupported` diagnostic, got:\n{}",
                    render(&map, &diags)
                ));
            }
        } else {
            classical += 1;
            if diags.has_errors() || parsed.into_task().is_none() {
                failures.push(format!(
                    "{name}: expected to check clean, got:\n{}",
                    render(&map, &diags)
                ));
            }
        }
    }
    eprintln!("{classical} classical pairs checked, {rejected} temporal/numeric pairs rejected");
    assert!(
        failures.is_empty(),
        "{} of {} pairs failed:\n{}",
        failures.len(),
        pairs.len(),
        failures.join("\n")
    );
}
