//! `castl run`: a task in natural language, translated by the LLM stages, then solved (with
//! motion where the domain has it) and validated; the report says what each part took.

use super::translate::{TranslateArgs, semantic_json, semantic_line, translated};
use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Format, Session};
use crate::evaluate::{self, RunError};
use crate::pipeline::{Input, TaskInputs, display_path};
use serde_json::json;

pub fn run(a: &TranslateArgs, seed: u64, timeout: f64) -> u8 {
    let t = match translated(a) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let mut s = Session::new();
    if !super::translate::write_translation(a, &t, &mut s) {
        return EXIT_BAD_INPUT;
    }
    // The time limit bounds the solve from here on, grounding included.
    let stop = crate::stop::Stop::within(Some(timeout));
    let domain = Input::path(&a.domain);
    let scene = a.scene.as_ref().map(Input::path);
    let result = if t.subproblems.is_empty() {
        let inputs = TaskInputs {
            domain: domain.clone(),
            problem: Some(Input::text(
                format!("{} (translated goal)", display_path(&a.problem)),
                t.problem.clone(),
            )),
            spec: Some(Input::text("translated.spec", t.spec.clone())),
            scene: scene.clone(),
        };
        let Some(p) = crate::pipeline::prepare_within(&mut s, &inputs, &stop) else {
            return super::grounding_failed(&mut s);
        };
        evaluate::execute(&p, seed, &stop, &mut s.diags)
    } else {
        evaluate::execute_subtasks(
            &domain,
            scene.as_ref(),
            &t.subproblems,
            &t.problem,
            seed,
            &stop,
            &mut s.diags,
        )
    };
    let r = match result {
        Ok(r) => r,
        Err(RunError::World) => {
            s.print_diagnostics();
            return EXIT_BAD_INPUT;
        }
        Err(e @ RunError::Bug(_)) => {
            errln!("{e}");
            return super::solve::EXIT_INTERNAL;
        }
    };
    let code = if r.solved { EXIT_OK } else { EXIT_NEGATIVE };
    let calls: usize = t.stages.iter().map(|s| s.calls).sum();
    let ms = |x: f64| (x * 1000.0).round() / 1000.0;
    match a.format {
        Format::Json => {
            let v = json!({
                "verdict": if r.solved { "solved" } else { "no-plan" },
                "method": a.mode().method(),
                "resolved": t.resolved,
                "goal": t.goal,
                "spec": t.spec,
                "words": t.words,
                "semantic": semantic_json(&t),
                "plan": r.plan,
                "motion": r.motion,
                "logic": r.logic,
                "failure": r.failure,
                "stages": t.stages.iter().map(|s| json!({"stage": s.name, "calls": s.calls, "ok": s.ok})).collect::<Vec<_>>(),
                "llm": {
                    "calls": calls,
                    "prompt_tokens": t.usage.prompt_tokens,
                    "completion_tokens": t.usage.completion_tokens,
                    "seconds": ms(t.usage.latency.as_secs_f64()),
                },
                "solver_seconds": ms(r.task_seconds),
                "motion_seconds": ms(r.motion_seconds),
            });
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
        Format::Text => {
            outln!("; task: {}", a.task.replace('\n', " "));
            outln!("; resolved: {}", t.resolved.replace('\n', " "));
            if t.subproblems.is_empty() {
                outln!("; goal: {}", t.goal.replace('\n', " "));
            }
            for w in &t.words {
                outln!("; in words: {w}");
            }
            if let Some(sem) = &t.semantic {
                outln!("; semantic check: {}", semantic_line(sem));
            }
            for l in t.spec.lines() {
                outln!("; spec: {l}");
            }
            out!("{}", r.text);
            for l in r.summary.lines() {
                outln!("; {l}");
            }
            errln!(
                "LLM: {calls} calls, {} prompt + {} completion tokens, {:.2} s; solving{}: {:.3} s",
                t.usage.prompt_tokens,
                t.usage.completion_tokens,
                t.usage.latency.as_secs_f64(),
                if r.motion { " with motion" } else { "" },
                r.task_seconds + r.motion_seconds
            );
        }
    }
    code
}
