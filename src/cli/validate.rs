//! `castl validate`: check a plan against a task and its constraints.

use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Format, Session, TaskArgs};
use crate::front::plan;
use crate::front::spec::print::{statement_dsl, unlower_one};
use crate::ir::spec::Spec;
use crate::ir::{FormulaDisplay, Task, fmt_number};
use crate::validate::{Failure, Options, Verdict, validate};
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;

pub fn run(t: &TaskArgs, plan_path: &Path, format: Format, all: bool) -> u8 {
    let mut s = Session::new();
    let checked = crate::pipeline::check(&mut s, &t.inputs());
    let plan_file = s.load(plan_path);
    let task = if s.diags.has_errors() {
        None
    } else {
        crate::pipeline::one_task(&mut s, &checked)
    };
    let parsed_plan = match (&task, plan_file) {
        (Some(t), Some(f)) => plan::parse(f, s.src.map.text(f), t, &mut s.src.diags),
        _ => None,
    };
    let (Some(task), Some(p)) = (task, parsed_plan) else {
        match format {
            Format::Text => {
                s.print_diagnostics();
                errln!("bad input: the plan was not validated");
            }
            Format::Json => {
                let d = s.diagnostics_json();
                outln!(
                    "{}",
                    serde_json::to_string_pretty(&json!({"valid": null, "diagnostics": d}))
                        .unwrap_or_default()
                );
            }
        }
        return EXIT_BAD_INPUT;
    };
    let spec = checked.spec.unwrap_or(Spec {
        constraints: vec![],
    });
    let verdict = validate(&task, Some(&spec), &checked.scene, &p, Options { all });
    match format {
        Format::Text => {
            s.print_diagnostics();
            out!(
                "{}",
                verdict_text(&s, &task, &spec, &verdict, p.claimed_cost)
            );
        }
        Format::Json => {
            let mut v = verdict_json(&s, &task, &spec, &verdict);
            v["diagnostics"] = s.diagnostics_json();
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
    }
    if verdict.valid {
        EXIT_OK
    } else {
        EXIT_NEGATIVE
    }
}

fn binding_text(task: &Task, b: &[(String, crate::ir::ObjId)]) -> String {
    let fd = FormulaDisplay::for_task(task);
    b.iter()
        .map(|(v, o)| format!("{v} = {}", fd.object_name(*o)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The verdict as text: `Plan valid` or `Plan invalid` first, as VAL says it, then the details.
pub fn verdict_text(
    s: &Session,
    task: &Task,
    spec: &Spec,
    v: &Verdict,
    claimed: Option<f64>,
) -> String {
    let mut out = String::new();
    let cost = if v.unit_cost {
        format!("{} (unit cost)", fmt_number(v.cost))
    } else {
        fmt_number(v.cost)
    };
    if v.valid {
        let _ = writeln!(
            out,
            "Plan valid: {} step{}, cost {cost}",
            v.steps,
            if v.steps == 1 { "" } else { "s" }
        );
    } else {
        let n = v.failures.len();
        let _ = writeln!(
            out,
            "Plan invalid: {} step{}, {n} failure{}",
            v.steps,
            if v.steps == 1 { "" } else { "s" },
            if n == 1 { "" } else { "s" }
        );
    }
    for f in &v.failures {
        failure_text(&mut out, s, task, spec, f);
    }
    if let Some(c) = claimed
        && v.valid
        && (c - v.cost).abs() > 1e-9
    {
        let _ = writeln!(
            out,
            "note: the plan file claims cost {}, castl computes {}",
            fmt_number(c),
            fmt_number(v.cost)
        );
    }
    for p in &v.preferences {
        let verdict = if p.violations == 0 {
            "satisfied".to_string()
        } else if p.place == "precondition" {
            format!("violated {} times", p.violations)
        } else {
            "violated".to_string()
        };
        let _ = writeln!(out, "preference {} ({}): {verdict}", p.name, p.place);
    }
    out
}

fn failure_text(out: &mut String, s: &Session, task: &Task, spec: &Spec, f: &Failure) {
    let at = match (f.step, &f.action) {
        (Some(0), _) => "initial state".to_string(),
        (Some(n), Some(a)) => format!("step {n}, {a}"),
        (Some(n), None) => format!("state {n}"),
        (None, _) => "end of plan".to_string(),
    };
    let what = match f.kind {
        crate::validate::FailureKind::Goal => {
            format!("goal not satisfied: {}", f.literal.as_deref().unwrap_or(""))
        }
        crate::validate::FailureKind::Precondition => format!(
            "precondition {} is false",
            f.literal.as_deref().unwrap_or("")
        ),
        crate::validate::FailureKind::Constraint => {
            let (i, b) = f
                .constraint
                .as_ref()
                .map_or((0, vec![]), |(i, b)| (*i, b.clone()));
            let c = &spec.constraints[i];
            let name = c
                .label
                .as_ref()
                .map_or_else(|| format!("#{}", i + 1), |l| format!("`{l}`"));
            let bind = if b.is_empty() {
                String::new()
            } else {
                format!(" for {}", binding_text(task, &b))
            };
            format!(
                "constraint {name} ({}) violated{bind}: {}",
                c.body.class(),
                f.message
            )
        }
        _ => f.message.clone(),
    };
    let _ = writeln!(out, "{at}: {what}");
    if let Some((i, _)) = &f.constraint {
        let c = &spec.constraints[*i];
        if let Some(span) = c.loc.0 {
            let _ = writeln!(out, "  --> {}", s.map.locate(span));
        }
        let _ = writeln!(out, "  {}", statement_dsl(&unlower_one(task, c)));
    }
    if let Some(h) = &f.hint {
        let _ = writeln!(out, "  help: {h}");
    }
}

/// The verdict as data: `valid`, `steps`, `cost`, `failure` (the first), `failures`, `preferences`.
pub fn verdict_json(s: &Session, task: &Task, spec: &Spec, v: &Verdict) -> Value {
    let failures: Vec<Value> = v
        .failures
        .iter()
        .map(|f| failure_json(s, task, spec, f))
        .collect();
    json!({
        "valid": v.valid,
        "steps": v.steps,
        "cost": if v.cost.fract() == 0.0 && v.cost.abs() < 1e15 { json!(v.cost as i64) } else { json!(v.cost) },
        "unit_cost": v.unit_cost,
        "failure": failures.first().cloned(),
        "failures": failures,
        "preferences": v.preferences.iter().map(|p| json!({"name": p.name, "place": p.place, "satisfied": p.violations == 0, "violations": p.violations})).collect::<Vec<_>>(),
    })
}

fn failure_json(s: &Session, task: &Task, spec: &Spec, f: &Failure) -> Value {
    let constraint = f.constraint.as_ref().map(|(i, b)| {
        let c = &spec.constraints[*i];
        let place = c.loc.0.map(|sp| {
            let file = s.map.get(sp.file);
            let lc = file.line_col(sp.start as usize);
            json!({"file": file.name, "line": lc.line, "column": lc.column})
        });
        let fd = FormulaDisplay::for_task(task);
        let binding: serde_json::Map<String, Value> = b
            .iter()
            .map(|(v, o)| (v.clone(), json!(fd.object_name(*o))))
            .collect();
        json!({
            "index": i,
            "label": c.label,
            "class": c.body.class(),
            "source": c.source.name(),
            "text": statement_dsl(&unlower_one(task, c)),
            "place": place,
            "binding": binding,
        })
    });
    json!({
        "kind": f.kind.name(),
        "step": f.step,
        "action": f.action,
        "literal": f.literal,
        "constraint": constraint,
        "message": f.message,
        "hint": f.hint,
    })
}
