//! `castl check`: parse and check, then print what castl understood.

use super::{EXIT_BAD_INPUT, EXIT_OK, Format, Session};
use crate::ir::words::{goal_sentence, spec_sentences};
use crate::pipeline::summary::{summary_json, summary_text, verdict_line};
use crate::pipeline::{self, TaskInputs};
use serde_json::json;
use std::path::Path;

pub fn run(
    domain: &Path,
    problem: Option<&Path>,
    spec: Option<&Path>,
    scene: Option<&Path>,
    words: bool,
    format: Format,
) -> u8 {
    let mut s = Session::new();
    let checked = pipeline::check(&mut s, &TaskInputs::files(domain, problem, spec, scene));
    let ok = !s.diags.has_errors();
    // The goal and the constraints in words, when the task is whole.
    let sentences: Option<(String, Vec<String>)> = match (words && ok, checked.task()) {
        (true, Some(task)) => Some((
            goal_sentence(&task),
            checked
                .spec
                .as_ref()
                .map(|sp| spec_sentences(&task, sp))
                .unwrap_or_default(),
        )),
        _ => None,
    };
    match format {
        Format::Text => {
            s.print_diagnostics();
            if ok {
                out!("{}", summary_text(&s, &checked));
                if let Some((goal, cs)) = &sentences {
                    outln!("; in words:");
                    outln!(";   {goal}");
                    for c in cs {
                        outln!(";   {c}");
                    }
                }
            } else {
                errln!("{}", verdict_line(&s));
            }
        }
        Format::Json => {
            let mut v = summary_json(&mut s, &checked);
            v["ok"] = json!(ok);
            if let Some((goal, cs)) = &sentences {
                v["words"] = json!({"goal": goal, "constraints": cs});
            }
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
    }
    if ok { EXIT_OK } else { EXIT_BAD_INPUT }
}

/// `castl schema`: the JSON Schema of a spec for one task.
pub fn schema(domain: &Path, problem: &Path, scene: Option<&Path>, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let checked = pipeline::check(
        &mut s,
        &TaskInputs::files(domain, Some(problem), None, scene),
    );
    let task = match checked.task() {
        Some(t) if !s.diags.has_errors() => t,
        _ => {
            s.print_diagnostics();
            errln!("{}", verdict_line(&s));
            return EXIT_BAD_INPUT;
        }
    };
    let v = crate::check::schema::spec_schema(&task, &checked.scene);
    let text = format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default());
    match output {
        Some(o) => {
            if !super::write_files(&[(o.to_path_buf(), text.as_str())], &mut s) {
                s.print_diagnostics();
                return EXIT_BAD_INPUT;
            }
        }
        None => out!("{text}"),
    }
    EXIT_OK
}
