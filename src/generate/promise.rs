//! The generators' promises, checked with castl's own TAMP loop on what they wrote.

use super::Generated;
use crate::pipeline::{self, Sources};
use crate::tamp::{self, Report, Verdict};

/// The loop's report on a generated environment's own goal (no constraints), within
/// `TIMEOUT` seconds; `None` when castl cannot read it back (a generator bug).
pub(super) fn run(g: &Generated) -> Option<Report> {
    let p = pipeline::prepare(&mut Sources::new(), &g.inputs())?;
    let opts = tamp::Options {
        timeout: Some(TIMEOUT),
        ..tamp::Options::default()
    };
    tamp::tamp(&p, &opts).ok()
}

/// How long the loop may take on a generated environment's goal.
pub(super) const TIMEOUT: f64 = 30.0;

/// Solved, and (when there are obstacles) only after the first task plan failed in motion.
pub(super) fn detours(r: &Report, obstacles: usize) -> bool {
    matches!(r.verdict, Verdict::Solved { .. })
        && (obstacles == 0 || r.lemmas.iter().any(|l| l.attempt == 1))
}

/// The doors of the moves of the solved plan (or the last plan tried), in order.
pub(super) fn moves(r: &Report) -> Vec<String> {
    let names: Vec<String> = match &r.verdict {
        Verdict::Solved { text, .. } => text
            .lines()
            .filter(|l| l.starts_with("(move "))
            .map(str::to_string)
            .collect(),
        _ => r.steps.iter().map(|s| s.action.clone()).collect(),
    };
    names
        .iter()
        .filter_map(|m| {
            m.trim_end_matches(')')
                .split_whitespace()
                .nth(3)
                .map(str::to_string)
        })
        .collect()
}
