//! The PDDL front end: text to [`Domain`] and [`Problem`] IR.
//!
//! [`parse`] is the one entry point: it reads the given files (a domain, a problem, or one file
//! holding both), checks them, and returns what it could build with every diagnostic pushed into
//! the sink. Inside: `sexpr` (pest, the tree) → `lower` (sections, declarations, bodies) with
//! `forms` (formulas, effects, constraints) resolving names as it goes.

mod forms;
mod lower;
mod sexp_parts;
pub mod sexpr;

pub use forms::{Features, FormReader, Names, Place};

use crate::diag::{Diagnostic, Diagnostics, FileId, SourceMap, codes};
use crate::ir::{Domain, Problem, Task};
use sexpr::Sexp;

/// What [`parse`] read: the domain, if one was found, and every problem.
#[derive(Debug, Default)]
pub struct Parsed {
    pub domain: Option<Domain>,
    pub problems: Vec<Problem>,
}

impl Parsed {
    /// The domain and its only problem, when there is exactly one of each.
    pub fn into_task(self) -> Option<Task> {
        let mut problems = self.problems;
        match (self.domain, problems.len()) {
            (Some(domain), 1) => problems.pop().map(|problem| Task { domain, problem }),
            _ => None,
        }
    }
}

/// The kind of a top-level `(define ...)` form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefineKind {
    Domain,
    Problem,
}

/// Reads PDDL files: exactly one domain among them, and any number of problems, which are
/// checked against it.
pub fn parse(map: &SourceMap, files: &[FileId], diags: &mut Diagnostics) -> Parsed {
    let mut trees = Vec::new();
    for &f in files {
        if let Some(items) = sexpr::parse(f, map.text(f), diags) {
            trees.push((f, items));
        }
    }
    let mut domains: Vec<&Sexp> = Vec::new();
    let mut problems: Vec<&Sexp> = Vec::new();
    for (f, items) in &trees {
        if items.is_empty() {
            let text = map.text(*f);
            diags.push(
                Diagnostic::error(
                    codes::NO_DEFINE,
                    crate::diag::Span::new(*f, text.len(), text.len()),
                    "this file holds no domain and no problem",
                )
                .with_label("end of the file")
                .with_help("a PDDL file holds `(define (domain NAME) ...)` or `(define (problem NAME) ...)`"),
            );
        }
        // One stray item is reported; a file of many (not PDDL at all) says so once.
        let mut stray = 0;
        for item in items {
            let mut local = Diagnostics::new();
            match define_kind(item, &mut local) {
                Some(DefineKind::Domain) => domains.push(item),
                Some(DefineKind::Problem) => problems.push(item),
                None => {
                    stray += 1;
                    if stray == 1 {
                        diags.extend(local);
                    }
                }
            }
        }
        if stray > 1
            && let Some(d) = diags.iter_mut().rev().find(|d| d.code == codes::NO_DEFINE)
        {
            d.notes.push(format!(
                "{} more items of this file are not definitions either; is it a PDDL file?",
                stray - 1
            ));
        }
    }
    let mut out = Parsed::default();
    if domains.len() > 1 {
        for d in &domains[1..] {
            diags.push(
                Diagnostic::error(codes::NO_DEFINE, d.span, "more than one domain given")
                    .with_label("a second domain")
                    .with_secondary(domains[0].span, "the first domain")
                    .with_help("give one domain and its problem"),
            );
        }
        return out;
    }
    let Some(d) = domains.first() else {
        if !trees.is_empty() && !diags.has_errors() {
            let span = problems.first().map(|p| p.span);
            let d = match span {
                Some(s) => Diagnostic::error(
                    codes::NO_DEFINE,
                    s,
                    "a problem was given without its domain",
                )
                .with_label("this problem needs a domain")
                .with_help("pass the domain file first: `castl check DOMAIN PROBLEM`"),
                None => Diagnostic::error_nowhere(
                    codes::NO_DEFINE,
                    "no `(define (domain ...))` found in the input",
                )
                .with_help("pass the domain file first: `castl check DOMAIN PROBLEM`"),
            };
            diags.push(d);
        }
        return out;
    };
    let Some(domain) = lower::lower_domain(d, diags) else {
        return out;
    };
    for p in problems {
        if let Some(problem) = lower::lower_problem(p, &domain, diags) {
            out.problems.push(problem);
        }
    }
    out.domain = Some(domain);
    out
}

/// Whether an item is `(define (domain ...) ...)` or `(define (problem ...) ...)`.
fn define_kind(item: &Sexp, diags: &mut Diagnostics) -> Option<DefineKind> {
    let bad = |diags: &mut Diagnostics, span, found: String| {
        diags.push(
            Diagnostic::error(codes::NO_DEFINE, span, format!("expected `(define (domain NAME) ...)` or `(define (problem NAME) ...)`, found {found}"))
                .with_label("not a PDDL definition"),
        );
        None
    };
    let Some(xs) = item.as_list() else {
        return bad(diags, item.span, item.describe());
    };
    if xs.first().and_then(Sexp::name) != Some("define") {
        return bad(diags, item.span, item.describe());
    }
    match xs.get(1).and_then(Sexp::head) {
        Some("domain") => Some(DefineKind::Domain),
        Some("problem") => Some(DefineKind::Problem),
        _ => {
            let at = xs.get(1).unwrap_or(&xs[0]);
            diags.push(
                Diagnostic::error(
                    codes::NO_DEFINE,
                    at.span,
                    "expected `(domain NAME)` or `(problem NAME)` after `define`",
                )
                .with_label("neither a domain nor a problem"),
            );
            None
        }
    }
}

/// Parses PDDL source text held in memory: a convenience for tests and tools.
///
/// ```
/// use castl::diag::{Diagnostics, SourceMap};
/// use castl::front::pddl::parse_str;
///
/// let text = "(define (domain d) (:predicates (p ?x)) (:action a :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))
///             (define (problem q) (:domain d) (:objects o) (:init (p o)) (:goal (not (p o))))";
/// let (mut map, mut diags) = (SourceMap::new(), Diagnostics::new());
/// let task = parse_str(&mut map, "both.pddl", text, &mut diags).into_task().unwrap();
/// assert_eq!(task.domain.actions[0].name, "a");
/// assert_eq!(task.problem.init.len(), 1);
/// assert!(!diags.has_errors());
///
/// // A mistake is a located diagnostic, not a panic.
/// let bad = "(define (domain d) (:predicates (p ?x)) (:action a :parameters (?x) :precondition (q ?x) :effect (p ?x)))";
/// let mut diags = Diagnostics::new();
/// parse_str(&mut map, "bad.pddl", bad, &mut diags);
/// let d = diags.iter().next().unwrap();
/// assert_eq!(d.code.as_str(), "E0102");
/// assert_eq!(map.locate(d.span.unwrap()), "bad.pddl:1:84");
/// ```
pub fn parse_str(map: &mut SourceMap, name: &str, text: &str, diags: &mut Diagnostics) -> Parsed {
    let f = map.add(name, text);
    parse(map, &[f], diags)
}
