//! Plan files as planners write them: one `(action arg ...)` per line, `;` comments (Fast
//! Downward's `; cost = 6 (unit cost)` trailer), blank lines, any case; also time-stamped
//! lines `0.000: (a b) [1.000]`, read as a sequence in order of their time stamps.

use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes, did_you_mean, list_names};
use crate::ir::plan::{Plan, Step};
use crate::ir::{FormulaDisplay, ObjId, Task};

/// Reads a plan; every bad line is a located error.
pub fn parse(file: FileId, text: &str, task: &Task, diags: &mut Diagnostics) -> Option<Plan> {
    let errors = diags.error_count();
    let mut plan = Plan::default();
    // Long plans name the same few hundred objects thousands of times.
    let objects: rustc_hash::FxHashMap<&str, ObjId> = task
        .objects()
        .map(|(id, o)| (o.name.as_str(), id))
        .collect();
    let mut timed: Vec<(f64, usize, Step)> = Vec::new();
    // A byte-order mark is not part of the first step; lines end at `\n`, `\r\n` or `\r`.
    let mut offset = if text.starts_with('\u{feff}') { 3 } else { 0 };
    let mut line_no = 0;
    let mut after_cr = false;
    for raw in text[offset..].split_inclusive(['\n', '\r']) {
        let line_start = offset;
        offset += raw.len();
        // The `\n` of a `\r\n` ends the line the `\r` ended.
        let crlf_tail = after_cr && raw == "\n";
        after_cr = raw.ends_with('\r');
        if crlf_tail {
            continue;
        }
        line_no += 1;
        let (code, comment) = match raw.find(';') {
            Some(k) => (&raw[..k], Some(&raw[k + 1..])),
            None => (raw, None),
        };
        if let Some(c) = comment {
            let c = c.trim().to_lowercase();
            if let Some(rest) = c.strip_prefix("cost =").or_else(|| c.strip_prefix("cost=")) {
                plan.claimed_cost = rest.split_whitespace().next().and_then(|x| x.parse().ok());
            }
        }
        let trimmed = code.trim();
        if trimmed.is_empty() {
            continue;
        }
        let lead = code.len() - code.trim_start().len();
        let span_of = |a: usize, b: usize| Span::new(file, line_start + a, line_start + b);
        // `0.000: (a b) [1.000]`
        let (time, body, body_at) = match trimmed.find(':') {
            Some(k)
                if trimmed[..k].trim().parse::<f64>().is_ok()
                    && trimmed[k + 1..].trim_start().starts_with('(') =>
            {
                let after = &trimmed[k + 1..];
                let at = lead + k + 1 + (after.len() - after.trim_start().len());
                (trimmed[..k].trim().parse::<f64>().ok(), after.trim(), at)
            }
            _ => (None, trimmed, lead),
        };
        let (Some(open), Some(close)) = (body.find('('), body.find(')')) else {
            diags.push(
                Diagnostic::error(
                    codes::PLAN_SYNTAX,
                    span_of(lead, lead + trimmed.len()),
                    "this plan line is not a step `(action arg ...)`",
                )
                .with_label("not a step")
                .with_help("write one step per line, like `(pick-up a)`; comments start with `;`"),
            );
            continue;
        };
        let tail = body[close + 1..].trim();
        if open != 0
            || close < open
            || !(tail.is_empty() || (tail.starts_with('[') && tail.ends_with(']')))
            || body[open + 1..close].contains('(')
        {
            diags.push(
                Diagnostic::error(
                    codes::PLAN_SYNTAX,
                    span_of(body_at, body_at + body.len()),
                    "this plan line is not a step `(action arg ...)`",
                )
                .with_label("malformed step")
                .with_help(
                    "a step is `(action arg ...)`, optionally `TIME: (action ...) [DURATION]`",
                ),
            );
            continue;
        }
        let inner = &body[open + 1..close];
        let words: Vec<(usize, &str)> = inner
            .split_whitespace()
            .map(|w| {
                (
                    body_at + open + 1 + (w.as_ptr() as usize - inner.as_ptr() as usize),
                    w,
                )
            })
            .collect();
        let whole = span_of(body_at, body_at + close + 1);
        let Some(&(name_at, name)) = words.first() else {
            diags.push(
                Diagnostic::error(codes::PLAN_SYNTAX, whole, "an empty step `()`")
                    .with_label("no action here"),
            );
            continue;
        };
        let name = name.to_lowercase();
        let Some(aid) = task.domain.find_action(&name) else {
            let names: Vec<&str> = task
                .domain
                .actions
                .iter()
                .map(|a| a.name.as_str())
                .collect();
            let help = did_you_mean(&name, names.iter().copied())
                .map(|d| {
                    format!(
                        "{d} (the domain's actions are: {})",
                        list_names(names.iter().copied(), 12)
                    )
                })
                .unwrap_or_else(|| {
                    format!(
                        "the domain's actions are: {}; is this plan for another domain?",
                        list_names(names.iter().copied(), 12)
                    )
                });
            diags.push(
                Diagnostic::error(
                    codes::PLAN_ACTION,
                    span_of(name_at, name_at + name.len()),
                    format!("the domain has no action `{name}`"),
                )
                .with_label("unknown action")
                .with_help(help),
            );
            continue;
        };
        let action = task.domain.action(aid);
        let given = words.len() - 1;
        if given != action.params.len() {
            let fd = FormulaDisplay::for_task(task);
            diags.push(
                Diagnostic::error(
                    codes::PLAN_ARITY,
                    whole,
                    format!(
                        "`{name}` takes {} argument{}, but this step gives {given}",
                        action.params.len(),
                        if action.params.len() == 1 { "" } else { "s" }
                    ),
                )
                .with_label("wrong number of arguments")
                .with_help(format!(
                    "`{name}` takes: {}",
                    if action.params.is_empty() {
                        "no arguments".to_string()
                    } else {
                        fd.params(&action.params)
                    }
                )),
            );
            continue;
        }
        let mut args = Vec::new();
        let mut ok = true;
        for &(at, w) in &words[1..] {
            let w = w.to_lowercase();
            match objects.get(w.as_str()) {
                Some(&o) => args.push(o),
                None => {
                    ok = false;
                    let names: Vec<&str> = task.objects().map(|(_, o)| o.name.as_str()).collect();
                    let help = did_you_mean(&w, names.iter().copied()).unwrap_or_else(|| {
                        format!(
                            "the problem's objects are: {}; is this plan for another problem?",
                            list_names(names.iter().copied(), 12)
                        )
                    });
                    diags.push(
                        Diagnostic::error(
                            codes::PLAN_OBJECT,
                            span_of(at, at + w.len()),
                            format!("the problem has no object `{w}`"),
                        )
                        .with_label("unknown object")
                        .with_help(help),
                    );
                }
            }
        }
        if !ok {
            continue;
        }
        let text = format!(
            "({})",
            words
                .iter()
                .map(|(_, w)| w.to_lowercase())
                .collect::<Vec<_>>()
                .join(" ")
        );
        let step = Step {
            action: aid,
            args,
            text,
            line: line_no,
            span: whole,
        };
        match time {
            Some(t) => timed.push((t, timed.len(), step)),
            None => plan.steps.push(step),
        }
    }
    if !timed.is_empty() {
        // Time-stamped steps, by time, file order among equal stamps (VAL reads them so).
        timed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut all: Vec<Step> = std::mem::take(&mut plan.steps);
        all.extend(timed.into_iter().map(|(_, _, s)| s));
        plan.steps = all;
    }
    (diags.error_count() == errors).then_some(plan)
}
