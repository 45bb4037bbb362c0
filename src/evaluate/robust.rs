//! Robustness without an LLM: each ground-truth spec corrupted in the ways the CaStL paper saw
//! models fail (a missing or extra parameter, an object that does not exist, a flipped
//! negation, a many-to-one mapping half translated, a wrong action name), and where castl
//! stops each: rejected with a located diagnostic before any solver runs, flagged by a
//! warning, caught only when the plan is validated against the ground truth, or harmless for
//! this task (the corrupted spec still admits only plans the ground truth accepts).

use super::table::Case;
use super::{meets, solve_task};
use crate::ir::Task;
use crate::pipeline::{self, Input, Sources};

/// The corruptions, in report order.
pub const HOW: &[&str] = &[
    "missing parameter",
    "extra parameter",
    "non-existent object",
    "flipped negation",
    "half-translated",
    "wrong action name",
];

/// One corrupted spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Mutant {
    pub how: &'static str,
    pub spec: String,
}

/// Where castl stopped a mutant.
#[derive(Debug, Clone, PartialEq)]
pub enum Caught {
    /// An error with a place in the spec, before any solver ran.
    Rejected { code: String, at: String },
    /// A warning ("this does not say what you think").
    Warned { code: String },
    /// A plan was found for the corrupted spec, and the ground truth rejects it.
    Validation,
    /// No plan satisfies the corrupted spec (the solver's "no plan").
    NoPlan,
    /// The plan for the corrupted spec meets the ground truth too.
    Harmless,
}

impl Caught {
    pub fn column(&self) -> &'static str {
        match self {
            Caught::Rejected { .. } => "rejected",
            Caught::Warned { .. } => "warned",
            Caught::Validation => "validation",
            Caught::NoPlan => "no plan",
            Caught::Harmless => "harmless",
        }
    }
}

/// The identifier-like words of a text, with their byte ranges.
fn words(s: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c.is_ascii_alphabetic() || c == '?' {
            let st = i;
            i += 1;
            while i < b.len() && ((b[i] as char).is_ascii_alphanumeric() || b"-_".contains(&b[i])) {
                i += 1;
            }
            out.push((st, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The first application `name(args)` whose name is an action or a predicate: its name and
/// the byte range of its argument list (inside the parentheses).
fn application(spec: &str, task: &Task, actions: bool) -> Option<(String, usize, usize)> {
    for (a, z) in words(spec) {
        let name = &spec[a..z];
        let known = if actions {
            task.domain.actions.iter().any(|x| x.name == name)
        } else {
            task.domain.predicates.iter().any(|x| x.name == name)
        };
        if known && spec[z..].starts_with('(') {
            let close = spec[z..].find(')')? + z;
            return Some((name.to_string(), z + 1, close));
        }
    }
    None
}

/// The spec's statements: lines that do not start with a space (continuations do), comments
/// aside.
fn statements(spec: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for l in spec.lines() {
        if l.trim().is_empty() || l.trim_start().starts_with('#') {
            continue;
        }
        if (l.starts_with(' ') || l.starts_with('\t'))
            && let Some(last) = out.last_mut()
        {
            last.push('\n');
            last.push_str(l);
            continue;
        }
        out.push(l.to_string());
    }
    out
}

/// The mutants of a spec that each corruption applies to.
pub fn mutants(spec: &str, task: &Task) -> Vec<Mutant> {
    let mut out = Vec::new();
    let mut push = |how, s: String| {
        if s != spec {
            out.push(Mutant { how, spec: s });
        }
    };
    // Missing and extra parameters, on the first application of a predicate or action.
    let app = application(spec, task, true).or_else(|| application(spec, task, false));
    if let Some((_, a, z)) = &app {
        let args = &spec[*a..*z];
        if let Some(cut) = args.rfind(',') {
            push(
                "missing parameter",
                format!("{}{}{}", &spec[..*a], &args[..cut], &spec[*z..]),
            );
        }
        let extra = task
            .objects()
            .next()
            .map(|(_, o)| o.name.clone())
            .unwrap_or_else(|| "?extra".into());
        push(
            "extra parameter",
            format!("{}{args}, {extra}{}", &spec[..*a], &spec[*z..]),
        );
    }
    // An object that does not exist: the first object named, misspelt as models do.
    if let Some((a, z)) = words(spec)
        .into_iter()
        .find(|&(a, z)| task.find_object(&spec[a..z]).is_some())
    {
        let name = &spec[a..z];
        let mut wrong = format!("{name}s");
        while task.find_object(&wrong).is_some() {
            wrong.push('s');
        }
        push(
            "non-existent object",
            format!("{}{wrong}{}", &spec[..a], &spec[z..]),
        );
    }
    // A flipped negation: the first `not` dropped, or else `never` read as `always` (or a
    // condition negated).
    if let Some(i) = spec.find("not ") {
        push(
            "flipped negation",
            format!("{}{}", &spec[..i], &spec[i + 4..]),
        );
    } else if let Some(i) = spec.find("until ").or_else(|| spec.find("unless ")) {
        let k = if spec[i..].starts_with("until ") {
            6
        } else {
            7
        };
        push(
            "flipped negation",
            format!("{}not {}", &spec[..i + k], &spec[i + k..]),
        );
    } else if let Some(i) = spec.find("never ") {
        push(
            "flipped negation",
            format!("{}always {}", &spec[..i], &spec[i + 6..]),
        );
    }
    // A many-to-one mapping half translated: one statement of several left out.
    let st = statements(spec);
    if st.len() >= 2 {
        push("half-translated", st[..st.len() - 1].join("\n") + "\n");
    }
    // A wrong action name: the first action named, without its dash or underscore (or with
    // one), as models write `pickup` for `pick-up`.
    if let Some((name, a, _)) = application(spec, task, true) {
        let wrong = if name.contains(['-', '_']) {
            name.replace(['-', '_'], "")
        } else {
            format!("{name}_action")
        };
        let start = a - 1 - name.len();
        push(
            "wrong action name",
            format!("{}{wrong}{}", &spec[..start], &spec[a - 1..]),
        );
    }
    out
}

/// Where castl stops `m`, a corruption of `case`'s spec.
pub fn judge(case: &Case, m: &Mutant, timeout: f64) -> Caught {
    let mut inputs = case.inputs();
    inputs.spec = Some(Input::text("mutant.spec", m.spec.clone()));
    let mut src = Sources::new();
    let _ = pipeline::check(&mut src, &inputs);
    src.diags.coalesce();
    if let Some(d) = src.diags.iter().find(|d| d.is_error()) {
        let at = d.span.map(|s| src.map.locate(s)).unwrap_or_default();
        return Caught::Rejected {
            code: d.code.to_string(),
            at,
        };
    }
    if let Some(d) = src.diags.iter().next() {
        return Caught::Warned {
            code: d.code.to_string(),
        };
    }
    let mut src = Sources::new();
    let Some(p) = pipeline::prepare(&mut src, &inputs) else {
        return Caught::Rejected {
            code: "prepare".into(),
            at: String::new(),
        };
    };
    let mut tsrc = Sources::new();
    let Some(truth) = pipeline::prepare(&mut tsrc, &case.inputs()) else {
        return Caught::Harmless;
    };
    match solve_task(&p, &crate::stop::Stop::within(Some(timeout))) {
        Ok(r) if r.solved => {
            if meets(&truth, &r.plan) {
                Caught::Harmless
            } else {
                Caught::Validation
            }
        }
        _ => Caught::NoPlan,
    }
}
