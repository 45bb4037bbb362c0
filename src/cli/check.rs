//! `castl check`: parse and check, then print what castl understood.

use super::{EXIT_BAD_INPUT, EXIT_OK, Format, Session};
use crate::diag::list_names;
use crate::front::pddl;
use crate::ir::{Domain, FormulaDisplay, Problem};
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;

pub fn run(domain: &Path, problem: Option<&Path>, format: Format) -> u8 {
    let mut s = Session::new();
    let mut files = Vec::new();
    files.extend(s.load(domain));
    if let Some(p) = problem {
        files.extend(s.load(p));
    }
    let parsed = if s.diags.has_errors() {
        pddl::Parsed::default()
    } else {
        pddl::parse(&s.map, &files, &mut s.diags)
    };
    let ok = !s.diags.has_errors();
    match format {
        Format::Text => {
            s.print_diagnostics();
            if ok {
                print!("{}", summary_text(&s, &parsed));
            } else {
                eprintln!("{}", verdict_line(&s));
            }
        }
        Format::Json => {
            let mut v = summary_json(&mut s, &parsed);
            v["ok"] = json!(ok);
            println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
    }
    if ok { EXIT_OK } else { EXIT_BAD_INPUT }
}

fn verdict_line(s: &Session) -> String {
    let (e, w) = (s.diags.error_count(), s.diags.warning_count());
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    if e == 0 {
        format!("ok: no errors, {}", plural(w, "warning"))
    } else {
        format!("failed: {}, {}", plural(e, "error"), plural(w, "warning"))
    }
}

/// The one-screen text summary of a checked domain and problem.
pub fn summary_text(s: &Session, parsed: &pddl::Parsed) -> String {
    let mut out = String::new();
    if let Some(d) = &parsed.domain {
        domain_text(&mut out, d);
        for p in &parsed.problems {
            problem_text(&mut out, d, p);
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

fn problem_text(out: &mut String, d: &Domain, p: &Problem) {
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
    match &p.constraints {
        None => row(out, "constraints", "none"),
        Some(c) => {
            let cs = c.conjuncts();
            row(out, "constraints", cs.len());
            for c in cs.iter().take(8) {
                let _ = writeln!(out, "    {}", shorten(fd.constraint(c), 96));
            }
            if cs.len() > 8 {
                let _ = writeln!(out, "    … and {} more", cs.len() - 8);
            }
        }
    }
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

/// The JSON summary: the domain, the problems and the diagnostics in one object.
pub fn summary_json(s: &mut Session, parsed: &pddl::Parsed) -> Value {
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
        Some(d) => parsed.problems.iter().map(|p| problem_json(d, p)).collect(),
        None => vec![],
    };
    let diagnostics = s.diagnostics_json();
    json!({
        "ok": !s.diags.has_errors(),
        "errors": s.diags.error_count(),
        "warnings": s.diags.warning_count(),
        "domain": domain,
        "problem": problems.first().cloned(),
        "diagnostics": diagnostics,
    })
}

fn problem_json(d: &Domain, p: &Problem) -> Value {
    let fd = FormulaDisplay::new(d, Some(p));
    let constraints: Vec<Value> = p.constraints.as_ref().map_or(vec![], |c| {
        c.conjuncts()
            .iter()
            .map(|c| {
                let (pref, inner) = match c {
                    crate::ir::Constraint::Preference(n, x) => (n.clone(), x.as_ref()),
                    other => (None, *other),
                };
                let class = strip_forall(inner).keyword();
                json!({"label": pref, "class": class, "soft": matches!(c, crate::ir::Constraint::Preference(..)), "text": fd.constraint(c)})
            })
            .collect()
    });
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

fn strip_forall(c: &crate::ir::Constraint) -> &crate::ir::Constraint {
    match c {
        crate::ir::Constraint::Forall(_, x) | crate::ir::Constraint::Preference(_, x) => {
            strip_forall(x)
        }
        other => other,
    }
}
