//! What `castl check` reports of a checked task: a one-screen text summary and the same as
//! one JSON object (with the diagnostics).

use super::{Checked, Sources};
use crate::check::ConstraintReport;
use crate::diag::list_names;
use crate::front::spec::print::{statement_dsl, unlower_one};
use crate::ir::{Domain, FormulaDisplay, Problem, Task};
use serde_json::{Value, json};
use std::fmt::Write;

/// `ok: no errors, 2 warnings` or `failed: 1 error, 0 warnings`.
pub fn verdict_line(s: &Sources) -> String {
    let (e, w) = (s.diags.error_count(), s.diags.warning_count());
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    if e == 0 {
        format!("ok: no errors, {}", plural(w, "warning"))
    } else {
        format!("failed: {}, {}", plural(e, "error"), plural(w, "warning"))
    }
}

/// The one-screen text summary of a checked domain and problem.
pub fn summary_text(s: &Sources, checked: &Checked) -> String {
    let mut out = String::new();
    let parsed = &checked.parsed;
    if let Some(d) = &parsed.domain {
        domain_text(&mut out, d);
        for p in &parsed.problems {
            problem_text(&mut out, d, p, checked);
        }
    }
    let _ = writeln!(out, "{}", verdict_line(s));
    out
}

fn row(out: &mut String, key: &str, value: impl std::fmt::Display) {
    let _ = writeln!(out, "  {key:<13} {value}");
}

fn domain_text(out: &mut String, d: &Domain) {
    let _ = writeln!(out, "domain {}", d.name);
    let reqs: Vec<&str> = d.requirements.iter().map(|r| r.name()).collect();
    row(
        out,
        "requirements",
        if reqs.is_empty() {
            "none declared".to_string()
        } else {
            reqs.join(" ")
        },
    );
    let types: Vec<String> = d.types[1..].iter().map(|t| t.name.clone()).collect();
    row(out, "types", counted(types.iter().map(String::as_str)));
    row(
        out,
        "constants",
        counted(d.constants.iter().map(|c| c.name.as_str())),
    );
    let preds: Vec<String> = d
        .predicates
        .iter()
        .map(|p| format!("{}/{}", p.name, p.params.len()))
        .collect();
    row(out, "predicates", counted(preds.iter().map(String::as_str)));
    if !d.functions.is_empty() {
        let fs: Vec<String> = d
            .functions
            .iter()
            .map(|f| format!("{}/{}", f.name, f.params.len()))
            .collect();
        row(out, "functions", counted(fs.iter().map(String::as_str)));
    }
    let acts: Vec<String> = d
        .actions
        .iter()
        .map(|a| format!("{}/{}", a.name, a.params.len()))
        .collect();
    row(out, "actions", counted(acts.iter().map(String::as_str)));
    if !d.derived.is_empty() {
        let ds: Vec<&str> = d
            .derived
            .iter()
            .map(|x| d.pred(x.pred).name.as_str())
            .collect();
        row(out, "derived", counted(ds.into_iter()));
    }
    if let Some(c) = &d.constraints {
        row(
            out,
            "constraints",
            format!("{} (domain-level)", c.conjuncts().len()),
        );
    }
}

fn counted<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<&str> = names.collect();
    if v.is_empty() {
        "0".to_string()
    } else {
        format!("{}: {}", v.len(), list_names(v, 10))
    }
}

fn shorten(s: String, max: usize) -> String {
    if s.chars().count() <= max {
        s
    } else {
        let cut: String = s.chars().take(max).collect();
        format!("{cut} …")
    }
}

fn problem_text(out: &mut String, d: &Domain, p: &Problem, checked: &Checked) {
    let fd = FormulaDisplay::new(d, Some(p));
    let _ = writeln!(out, "problem {} (domain {})", p.name, p.domain_name);
    row(
        out,
        "objects",
        counted(p.objects.iter().map(|o| o.name.as_str())),
    );
    let numeric = if p.numeric_init.is_empty() {
        String::new()
    } else {
        format!(", {} numeric values", p.numeric_init.len())
    };
    row(out, "init", format!("{} atoms{numeric}", p.init.len()));
    row(out, "goal", shorten(fd.formula(&p.goal), 90));
    constraints_text(out, d, p, checked);
    if let Some(m) = &p.metric {
        let o = match m.optimization {
            crate::ir::Optimization::Minimize => "minimize",
            crate::ir::Optimization::Maximize => "maximize",
        };
        row(
            out,
            "metric",
            shorten(format!("{o} {}", fd.num_expr(&m.expr)), 90),
        );
    }
}

fn constraints_text(out: &mut String, d: &Domain, p: &Problem, checked: &Checked) {
    let (Some(spec), true) = (&checked.spec, !checked.reports.is_empty()) else {
        row(out, "constraints", "none");
        return;
    };
    let task = Task {
        domain: d.clone(),
        problem: p.clone(),
    };
    let from_problem = spec
        .constraints
        .iter()
        .filter(|c| c.source != crate::ir::spec::Source::Spec)
        .count();
    row(
        out,
        "constraints",
        format!(
            "{} ({} from the PDDL, {} from the spec)",
            spec.constraints.len(),
            from_problem,
            spec.constraints.len() - from_problem
        ),
    );
    for (c, r) in spec.constraints.iter().zip(&checked.reports).take(40) {
        let mut head = r.class.to_string();
        if let Some(rd) = r.reading {
            head = format!("{head}, {rd}");
        }
        if r.soft {
            head = format!("{head}, soft");
        }
        let _ = writeln!(
            out,
            "    {:<34} {}{} grounding{}",
            format!("[{}]", head),
            if r.groundings_exact { "" } else { "at most " },
            r.groundings,
            if r.groundings == 1 { "" } else { "s" }
        );
        let _ = writeln!(
            out,
            "      {}",
            shorten(statement_dsl(&unlower_one(&task, c)), 110)
        );
        for q in &r.quantifiers {
            let _ = writeln!(
                out,
                "      quantifier {}: {}{} binding{}",
                q.vars,
                if q.exact { "" } else { "at most " },
                q.bindings,
                if q.bindings == 1 { "" } else { "s" }
            );
        }
    }
    if spec.constraints.len() > 40 {
        let _ = writeln!(out, "    … and {} more", spec.constraints.len() - 40);
    }
}

/// One constraint report as JSON.
pub fn report_json(
    task: &Task,
    c: &crate::ir::spec::SpecConstraint,
    r: &ConstraintReport,
) -> Value {
    let mut j = json!({
        "label": r.label,
        "class": r.class,
        "source": r.source.name(),
        "soft": r.soft,
        "reading": r.reading,
        "groundings": r.groundings,
        "quantifiers": r.quantifiers.iter().map(|q| {
            let mut j = json!({"vars": q.vars, "bindings": q.bindings});
            if !q.exact {
                j["at_most"] = json!(true);
            }
            j
        }).collect::<Vec<_>>(),
        "text": statement_dsl(&unlower_one(task, c)),
    });
    if !r.groundings_exact {
        j["groundings_at_most"] = json!(true);
    }
    j
}

/// The JSON summary: the domain, the problems and the diagnostics in one object.
pub fn summary_json(s: &mut Sources, checked: &Checked) -> Value {
    let parsed = &checked.parsed;
    let domain = parsed.domain.as_ref().map(|d| {
        json!({
            "name": d.name,
            "requirements": d.requirements.iter().map(|r| r.name()).collect::<Vec<_>>(),
            "types": d.types[1..].iter().map(|t| json!({
                "name": t.name,
                "parents": t.parents.iter().map(|&p| d.type_name(p)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "constants": d.constants.iter().map(|c| json!({"name": c.name, "type": d.spec_name(&c.ty)})).collect::<Vec<_>>(),
            "predicates": d.predicates.iter().map(|p| json!({"name": p.name, "arity": p.params.len()})).collect::<Vec<_>>(),
            "functions": d.functions.iter().map(|f| json!({"name": f.name, "arity": f.params.len()})).collect::<Vec<_>>(),
            "actions": d.actions.iter().map(|a| json!({"name": a.name, "arity": a.params.len()})).collect::<Vec<_>>(),
            "derived": d.derived.iter().map(|x| d.pred(x.pred).name.clone()).collect::<Vec<_>>(),
            "domain_constraints": d.constraints.as_ref().map_or(0, |c| c.conjuncts().len()),
        })
    });
    let problems: Vec<Value> = match &parsed.domain {
        Some(d) => parsed
            .problems
            .iter()
            .map(|p| problem_json(d, p, checked))
            .collect(),
        None => vec![],
    };
    s.diags.coalesce();
    let diagnostics = crate::diag::render_json(&s.map, &s.diags);
    json!({
        "ok": !s.diags.has_errors(),
        "errors": s.diags.error_count(),
        "warnings": s.diags.warning_count(),
        "domain": domain,
        "problem": problems.first().cloned(),
        "diagnostics": diagnostics,
    })
}

fn problem_json(d: &Domain, p: &Problem, checked: &Checked) -> Value {
    let fd = FormulaDisplay::new(d, Some(p));
    let task = Task {
        domain: d.clone(),
        problem: p.clone(),
    };
    let constraints: Vec<Value> = match &checked.spec {
        Some(spec) => spec
            .constraints
            .iter()
            .zip(&checked.reports)
            .map(|(c, r)| report_json(&task, c, r))
            .collect(),
        None => vec![],
    };
    json!({
        "name": p.name,
        "domain": p.domain_name,
        "objects": p.objects.iter().map(|o| json!({"name": o.name, "type": d.spec_name(&o.ty)})).collect::<Vec<_>>(),
        "init": p.init.len(),
        "numeric_init": p.numeric_init.len(),
        "goal": fd.formula(&p.goal),
        "constraints": constraints,
        "metric": p.metric.as_ref().map(|m| fd.num_expr(&m.expr)),
    })
}
