//! `castl fmt`: print a PDDL file in canonical form.

use super::{EXIT_BAD_INPUT, EXIT_OK, Session, write_output};
use crate::back::pddl::{print_domain, print_problem};
use crate::diag::{Diagnostic, codes};
use crate::front::pddl;
use std::path::Path;

pub fn run(file: &Path, domain: Option<&Path>, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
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
    let parsed = pddl::parse(&s.map, &files, &mut s.diags);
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
    s.print_diagnostics();
    if write_output(output, &text, &mut s) {
        EXIT_OK
    } else {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    }
}
