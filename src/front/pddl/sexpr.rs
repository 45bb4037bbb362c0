//! The tree layer: PDDL text to spanned s-expressions, with `grammar/pddl.pest`.
//!
//! When the brackets do not balance, pest's "expected `)`" at the end of the file helps no one,
//! so [`parse`] finds the `(` that is most likely missing its `)` itself (the innermost list
//! left open, or the one whose contents are indented less than it) and says so there.

use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes};
use pest::Parser;
use pest_derive::Parser;

#[derive(Parser)]
#[grammar = "../grammar/pddl.pest"]
struct PddlParser;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AtomKind {
    Variable,
    Keyword,
    Number,
    Name,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SexpKind {
    List(Vec<Sexp>),
    /// An atom, lower-cased (PDDL names are case-insensitive).
    Atom(AtomKind, String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Sexp {
    pub kind: SexpKind,
    pub span: Span,
}

impl Sexp {
    pub fn as_list(&self) -> Option<&[Sexp]> {
        match &self.kind {
            SexpKind::List(xs) => Some(xs),
            SexpKind::Atom(..) => None,
        }
    }
    pub fn as_atom(&self) -> Option<(AtomKind, &str)> {
        match &self.kind {
            SexpKind::Atom(k, s) => Some((*k, s)),
            SexpKind::List(_) => None,
        }
    }
    /// The atom's text if this is a name (`and`, `block`), else `None`.
    pub fn name(&self) -> Option<&str> {
        match self.as_atom() {
            Some((AtomKind::Name, s)) => Some(s),
            _ => None,
        }
    }
    pub fn keyword(&self) -> Option<&str> {
        match self.as_atom() {
            Some((AtomKind::Keyword, s)) => Some(s),
            _ => None,
        }
    }
    /// The head name of a list: `and` for `(and ...)`.
    pub fn head(&self) -> Option<&str> {
        self.as_list()
            .and_then(|xs| xs.first())
            .and_then(|h| h.as_atom())
            .map(|(_, s)| s)
    }
    /// A short description for "expected X, found Y" messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            SexpKind::List(xs) if xs.is_empty() => "`()`".to_string(),
            SexpKind::List(_) => match self.head() {
                Some(h) => format!("a list `({h} ...)`"),
                None => "a list".to_string(),
            },
            SexpKind::Atom(AtomKind::Variable, s) => format!("the variable `{s}`"),
            SexpKind::Atom(AtomKind::Keyword, s) => format!("the keyword `{s}`"),
            SexpKind::Atom(AtomKind::Number, s) => format!("the number `{s}`"),
            SexpKind::Atom(AtomKind::Name, s) => format!("`{s}`"),
        }
    }
}

/// How deep PDDL lists may nest. Real domains stay below 30; the bound keeps the parser and
/// every later phase (each recursing once per level) far from the end of the stack.
pub const MAX_DEPTH: usize = 500;

/// Parses one file into its top-level items. Bracket and token errors go to `diags`.
pub fn parse(file: FileId, text: &str, diags: &mut Diagnostics) -> Option<Vec<Sexp>> {
    if let Some(d) = check_brackets(file, text) {
        diags.push(d);
        return None;
    }
    match PddlParser::parse(Rule::file, text) {
        Ok(mut pairs) => {
            let file_pair = pairs.next()?;
            Some(
                file_pair
                    .into_inner()
                    .filter(|p| p.as_rule() != Rule::EOI)
                    .map(|p| build(file, p))
                    .collect(),
            )
        }
        Err(e) => {
            let (start, end) = match e.location {
                pest::error::InputLocation::Pos(p) => (p, (p + 1).min(text.len())),
                pest::error::InputLocation::Span((a, b)) => (a, b),
            };
            diags.push(
                Diagnostic::error(
                    codes::SYNTAX,
                    Span::new(file, start, end),
                    "this is not valid PDDL text",
                )
                .with_label("unexpected text here"),
            );
            None
        }
    }
}

fn build(file: FileId, pair: pest::iterators::Pair<'_, Rule>) -> Sexp {
    let sp = pair.as_span();
    let span = Span::new(file, sp.start(), sp.end());
    let kind = match pair.as_rule() {
        Rule::list => SexpKind::List(pair.into_inner().map(|p| build(file, p)).collect()),
        rule => {
            let kind = match rule {
                Rule::variable => AtomKind::Variable,
                Rule::keyword => AtomKind::Keyword,
                Rule::number => AtomKind::Number,
                _ => AtomKind::Name,
            };
            SexpKind::Atom(kind, pair.as_str().to_lowercase())
        }
    };
    Sexp { kind, span }
}

/// Finds unbalanced brackets before pest runs, to say where the mistake most likely is.
fn check_brackets(file: FileId, text: &str) -> Option<Diagnostic> {
    // Each open `(`: offset, line, column. A list whose child starts a later line at a column no
    // deeper than the list's own `(` is the likely culprit (the first such list in the file).
    struct Open {
        at: usize,
        line: usize,
        col: usize,
    }
    let mut stack: Vec<Open> = Vec::new();
    let mut suspicious: Option<(usize, usize)> = None; // (list's `(`, child's `(`)
    let (mut line, mut col, mut line_start_seen) = (1usize, 0usize, true);
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            ';' => {
                while let Some(&(_, c2)) = chars.peek() {
                    if c2 == '\n' || c2 == '\r' {
                        break;
                    }
                    chars.next();
                }
                continue;
            }
            '\r' if text.as_bytes().get(i + 1) == Some(&b'\n') => continue,
            '\n' | '\r' => {
                line += 1;
                col = 0;
                line_start_seen = true;
                continue;
            }
            '(' => {
                if line_start_seen {
                    if let Some(parent) = stack.last() {
                        if parent.line < line && col <= parent.col && suspicious.is_none() {
                            suspicious = Some((parent.at, i));
                        }
                    }
                }
                stack.push(Open { at: i, line, col });
                if stack.len() > MAX_DEPTH {
                    return Some(
                        Diagnostic::error(
                            codes::SYNTAX,
                            Span::new(file, i, i + 1),
                            format!("lists nest deeper than {MAX_DEPTH} levels here"),
                        )
                        .with_label("too deep")
                        .with_help(
                            "write the formula flatter: `(and (and a b) c)` is `(and a b c)`",
                        ),
                    );
                }
            }
            ')' if stack.pop().is_none() => {
                return Some(
                    Diagnostic::error(
                        codes::UNEXPECTED_CLOSE,
                        Span::new(file, i, i + 1),
                        "unexpected `)`",
                    )
                    .with_label("this closes nothing")
                    .with_help("remove it, or add the `(` it was meant to close"),
                );
            }
            _ => {}
        }
        if !c.is_whitespace() {
            line_start_seen = false;
        }
        col += 1;
    }
    let innermost = stack.last()?;
    let (at, child) = suspicious.map_or((innermost.at, None), |(a, c)| (a, Some(c)));
    let mut d = Diagnostic::error(
        codes::UNCLOSED,
        Span::new(file, at, at + 1),
        "unclosed `(`: a `)` is missing",
    )
    .with_label("this `(` is never closed");
    if let Some(c) = child {
        d = d.with_secondary(
            Span::new(file, c, c + 1),
            "this list is indented no deeper than the one above, which probably lacks its `)`",
        );
    }
    let open = stack.len();
    Some(d.with_help(format!(
        "{open} `(` {} still open at the end of the file; add the missing `)`",
        if open == 1 { "is" } else { "are" }
    )))
}
