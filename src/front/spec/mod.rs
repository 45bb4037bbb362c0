//! The constraint-spec front end: the DSL (`dsl`) and the JSON form (`json`) both give a
//! [`SpecAst`]; [`parse`] picks the form by the file's first character (`{` or `[` is JSON).

pub mod ast;
pub mod dsl;
pub mod json;
pub mod print;

pub use ast::SpecAst;

use crate::diag::{Diagnostics, FileId, SourceMap};

/// Which surface form a spec is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    Dsl,
    Json,
}

/// The form of a spec text: JSON when its first non-blank character is `{` or `[`.
pub fn form_of(text: &str) -> Form {
    match text
        .trim_start_matches('\u{feff}')
        .trim_start()
        .chars()
        .next()
    {
        Some('{') | Some('[') => Form::Json,
        _ => Form::Dsl,
    }
}

/// How deep a spec's formulas may nest (`not not ... φ`, parentheses, quantifiers). Far
/// beyond any real constraint; it keeps every later phase's recursion small and makes every
/// accepted spec printable as JSON that reads back (serde_json stops at 128 levels).
pub const MAX_DEPTH: usize = 100;

/// Parses a spec file in either form.
pub fn parse(map: &SourceMap, file: FileId, diags: &mut Diagnostics) -> Option<SpecAst> {
    let text = map.text(file);
    let form = form_of(text);
    let ast = match form {
        Form::Dsl => dsl::parse(file, text, diags),
        Form::Json => json::parse(file, text, diags),
    }?;
    let mut too_deep = None;
    for st in &ast.statements {
        if let Some(sp) = st.body_formulas().find_map(|f| deeper_than(f, MAX_DEPTH)) {
            too_deep = Some(sp);
            break;
        }
    }
    match too_deep {
        None => Some(ast),
        Some(sp) => {
            let code = match form {
                Form::Dsl => crate::diag::codes::SPEC_SYNTAX,
                Form::Json => crate::diag::codes::SPEC_JSON,
            };
            diags.push(
                crate::diag::Diagnostic::error(
                    code,
                    sp,
                    format!("this formula nests deeper than {MAX_DEPTH} levels"),
                )
                .with_label("too deep")
                .with_help("write it flatter: `not not φ` is `φ`, and a long conjunction can be several constraints"),
            );
            None
        }
    }
}

/// The span of a sub-formula below `limit` levels, if the formula nests that deep. Walks
/// at most `limit + 1` levels, so it is safe on any tree the parsers build.
pub fn deeper_than(f: &ast::Formula, limit: usize) -> Option<crate::diag::Span> {
    use ast::FormulaKind as K;
    if limit == 0 {
        // Its first character: the formula itself may run on for lines.
        let end = f
            .span
            .start
            .saturating_add(1)
            .min(f.span.end.max(f.span.start));
        return Some(crate::diag::Span { end, ..f.span });
    }
    let below = |g: &ast::Formula| deeper_than(g, limit - 1);
    let quant = |q: &ast::Quant| q.filter.as_deref().and_then(below);
    match &f.kind {
        K::True | K::False | K::Atom(_) | K::Cmp(..) => None,
        K::Not(x) => below(x),
        K::And(xs) | K::Or(xs) => xs.iter().find_map(below),
        K::Implies(a, b) => below(a).or_else(|| below(b)),
        K::Forall(q, x) | K::Exists(q, x) => quant(q).or_else(|| below(x)),
    }
}
