//! `castl fmt`: print a PDDL file in canonical form.

use super::{EXIT_BAD_INPUT, Session, SpecForm, finish};
use crate::back::pddl::{print_domain, print_problem};
use crate::diag::{Diagnostic, codes};
use crate::front::pddl;
use crate::front::spec;
use crate::front::spec::print::{to_dsl, to_json};
use std::path::Path;

/// Whether a file is PDDL: its first character after white space and `;` comments is `(`.
fn looks_like_pddl(text: &str) -> bool {
    text.trim_start_matches('\u{feff}')
        .split(['\n', '\r'])
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with(';'))
        .is_some_and(|l| l.starts_with('('))
}

fn run_spec(
    mut s: Session,
    file: crate::diag::FileId,
    to: Option<SpecForm>,
    output: Option<&Path>,
) -> u8 {
    let Some(ast) = spec::parse(&s.src.map, file, &mut s.src.diags) else {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    };
    let own = match spec::form_of(s.map.text(file)) {
        spec::Form::Dsl => SpecForm::Dsl,
        spec::Form::Json => SpecForm::Json,
    };
    let text = match to.unwrap_or(own) {
        SpecForm::Dsl => to_dsl(&ast),
        SpecForm::Json => format!(
            "{}\n",
            serde_json::to_string_pretty(&to_json(&ast)).unwrap_or_default()
        ),
    };
    finish(s, output, &text)
}

pub fn run(file: &Path, to: Option<SpecForm>, domain: Option<&Path>, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    if domain.is_none() {
        let Some(f) = s.load(file) else {
            s.print_diagnostics();
            return EXIT_BAD_INPUT;
        };
        if to.is_some() || !looks_like_pddl(s.map.text(f)) {
            return run_spec(s, f, to, output);
        }
        s = Session::new();
    }
    let mut files = Vec::new();
    if let Some(d) = domain {
        files.extend(s.load(d));
    }
    let target = s.load(file);
    files.extend(target);
    if s.diags.has_errors() {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    }
    let parsed = pddl::parse(&s.src.map, &files, &mut s.src.diags);
    if s.diags.has_errors() {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    }
    let Some(d) = &parsed.domain else {
        s.diags.push(
            Diagnostic::error_nowhere(codes::NO_DEFINE, "no domain to print against")
                .with_help("pass --domain DOMAIN"),
        );
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    };
    let mut text = String::new();
    // Print what the target file holds: its domain (unless it came from --domain) and its problems.
    if domain.is_none() {
        text.push_str(&print_domain(d));
    }
    for p in &parsed.problems {
        if !text.is_empty() {
            text.push('\n');
        }
        text.push_str(&print_problem(d, p));
    }
    finish(s, output, &text)
}
