//! `castl bench recall`: the TAMP loop on BlocksWorld layouts feasible by construction.

use crate::evaluate::recall;

pub fn run(classes: &[u8], layouts: u64, timeout: f64) -> u8 {
    outln!(
        "castl bench recall: BlocksWorld layouts feasible by construction (a random walk of arm steps, each grounded and the whole passed by the independent motion check, sets the goal); the TAMP loop within {timeout} s per layout"
    );
    outln!(
        "{:<6} {:>8} {:>7} {:>7} {:>10} {:>8} {:>14} {:>11}",
        "class",
        "layouts",
        "solved",
        "recall",
        "median s",
        "max s",
        "median lemmas",
        "max lemmas"
    );
    let mut misses = Vec::new();
    let mut skipped = Vec::new();
    for &class in classes {
        let mut trials = Vec::new();
        for seed in 1..=layouts {
            match recall::trial(class, seed, timeout) {
                Ok(Some(t)) => {
                    if !recall::solved(&t) {
                        misses.push(t.clone());
                    }
                    trials.push(t);
                }
                Ok(None) => {
                    skipped.push(format!("class {class} seed {seed}: the walk moved nothing"))
                }
                Err(e) => skipped.push(format!("class {class} seed {seed}: {e}")),
            }
        }
        let solved = trials.iter().filter(|t| recall::solved(t)).count();
        let mut secs: Vec<f64> = trials.iter().map(|t| t.seconds).collect();
        secs.sort_by(f64::total_cmp);
        let mut lemmas: Vec<usize> = trials.iter().map(|t| t.lemmas).collect();
        lemmas.sort_unstable();
        let median = |v: &[f64]| v.get(v.len() / 2).copied().unwrap_or(0.0);
        outln!(
            "{:<6} {:>8} {:>7} {:>6.0}% {:>10.3} {:>8.3} {:>14} {:>11}",
            class,
            trials.len(),
            solved,
            100.0 * solved as f64 / trials.len().max(1) as f64,
            median(&secs),
            secs.last().copied().unwrap_or(0.0),
            lemmas.get(lemmas.len() / 2).copied().unwrap_or(0),
            lemmas.last().copied().unwrap_or(0)
        );
    }
    for t in &misses {
        outln!(
            "miss: class {} seed {}: {} after {:.1} s, {} task plans, {} lemmas (goal {})",
            t.class,
            t.seed,
            t.verdict,
            t.seconds,
            t.task_plans,
            t.lemmas,
            t.goal
        );
    }
    for s in &skipped {
        outln!("skipped: {s}");
    }
    super::super::EXIT_OK
}
