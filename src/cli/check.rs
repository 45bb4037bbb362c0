//! `castl check`: parse and check, then print what castl understood.

use super::{EXIT_BAD_INPUT, EXIT_OK, Format, Session};
use crate::pipeline::summary::{summary_json, summary_text, verdict_line};
use crate::pipeline::{self, TaskInputs};
use serde_json::json;
use std::path::Path;

pub fn run(
    domain: &Path,
    problem: Option<&Path>,
    spec: Option<&Path>,
    scene: Option<&Path>,
    format: Format,
) -> u8 {
    let mut s = Session::new();
    let checked = pipeline::check(&mut s, &TaskInputs::files(domain, problem, spec, scene));
    let ok = !s.diags.has_errors();
    match format {
        Format::Text => {
            s.print_diagnostics();
            if ok {
                out!("{}", summary_text(&s, &checked));
            } else {
                errln!("{}", verdict_line(&s));
            }
        }
        Format::Json => {
            let mut v = summary_json(&mut s, &checked);
            v["ok"] = json!(ok);
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
    }
    if ok { EXIT_OK } else { EXIT_BAD_INPUT }
}
