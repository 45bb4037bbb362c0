//! `castl run`: a task in natural language, translated by the LLM stages, then solved (with
//! motion where the domain has it) and validated; the report says what each part took.

use super::translate::{TranslateArgs, translated};
use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Format, Session};
use crate::diag::Span;
use crate::pipeline::{Input, TaskInputs, display_path};
use crate::solve::{self, Outcome};
use crate::tamp::{self, Verdict};
use serde_json::json;
use std::time::Instant;

pub fn run(a: &TranslateArgs, seed: u64, timeout: f64) -> u8 {
    let t = match translated(a) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let mut s = Session::new();
    if !super::translate::write_translation(a, &t, &mut s) {
        return EXIT_BAD_INPUT;
    }
    let inputs = TaskInputs {
        domain: Input::path(&a.domain),
        problem: Some(Input::text(
            format!("{} (translated goal)", display_path(&a.problem)),
            t.problem.clone(),
        )),
        spec: Some(Input::text("translated.spec", t.spec.clone())),
        scene: a.scene.as_ref().map(Input::path),
    };
    let Some(p) = crate::pipeline::prepare(&mut s, &inputs) else {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    };
    let t0 = Instant::now();
    let motion =
        tamp::kind(&p.task).is_some() && (!p.scene.bodies.is_empty() || p.scene.map.is_some());
    let (code, plan, summary) = if motion {
        let span = Span::new(crate::diag::FileId(0), 0, 0);
        if !tamp::check_world(&p.task, &p.scene, span, &mut s.diags) {
            s.print_diagnostics();
            return EXIT_BAD_INPUT;
        }
        let opts = tamp::Options {
            seed,
            timeout: Some(timeout),
            ..tamp::Options::default()
        };
        match tamp::tamp(&p, &opts) {
            Ok(r) => {
                let sum = tamp::picture::summary(&r);
                match r.verdict {
                    Verdict::Solved { text, .. } => (EXIT_OK, text, sum),
                    _ => (EXIT_NEGATIVE, String::new(), sum),
                }
            }
            Err(bug) => {
                errln!("internal error: {bug}; this is a bug in castl, please report it");
                return super::solve::EXIT_INTERNAL;
            }
        }
    } else {
        let opts = solve::Options {
            deadline: solve::Options::deadline_in(Some(timeout)),
            ..solve::Options::default()
        };
        let Ok(outlet) = solve::outlet(solve::Backend::Sat, opts.deadline) else {
            return EXIT_BAD_INPUT;
        };
        match solve::solve(&p.grounded, outlet, &opts, &mut |_| {}) {
            Outcome::Plan { actions, .. } => match crate::pipeline::verify(&p, &actions) {
                Ok(v) => (EXIT_OK, v.text, "validated: Plan valid".to_string()),
                Err(_) => {
                    errln!(
                        "internal error: castl found a plan that its own validator rejects; this is a bug in castl, please report it"
                    );
                    return super::solve::EXIT_INTERNAL;
                }
            },
            Outcome::NoPlan { bound, .. } => (
                EXIT_NEGATIVE,
                String::new(),
                format!("no plan of up to {bound} steps satisfies the translated task"),
            ),
            Outcome::Timeout { .. } => (
                EXIT_NEGATIVE,
                String::new(),
                "no plan found: the time limit ran out".to_string(),
            ),
        }
    };
    let solve_s = t0.elapsed().as_secs_f64();
    let calls: usize = t.stages.iter().map(|s| s.calls).sum();
    match a.format {
        Format::Json => {
            let v = json!({
                "verdict": if code == EXIT_OK { "solved" } else { "no-plan" },
                "resolved": t.resolved,
                "goal": t.goal,
                "spec": t.spec,
                "plan": plan.lines().filter(|l| !l.starts_with(';')).collect::<Vec<_>>(),
                "motion": motion,
                "stages": t.stages.iter().map(|s| json!({"stage": s.name, "calls": s.calls, "ok": s.ok})).collect::<Vec<_>>(),
                "llm": {
                    "calls": calls,
                    "prompt_tokens": t.usage.prompt_tokens,
                    "completion_tokens": t.usage.completion_tokens,
                    "seconds": (t.usage.latency.as_secs_f64() * 1000.0).round() / 1000.0,
                },
                "solver_seconds": (solve_s * 1000.0).round() / 1000.0,
            });
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
        Format::Text => {
            outln!("; task: {}", a.task.replace('\n', " "));
            outln!("; resolved: {}", t.resolved.replace('\n', " "));
            outln!("; goal: {}", t.goal.replace('\n', " "));
            for l in t.spec.lines() {
                outln!("; spec: {l}");
            }
            out!("{plan}");
            for l in summary.lines() {
                outln!("; {l}");
            }
            errln!(
                "LLM: {calls} calls, {} prompt + {} completion tokens, {:.2} s; solving{}: {solve_s:.3} s",
                t.usage.prompt_tokens,
                t.usage.completion_tokens,
                t.usage.latency.as_secs_f64(),
                if motion { " with motion" } else { "" }
            );
        }
    }
    code
}
