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

/// Parses a spec file in either form.
pub fn parse(map: &SourceMap, file: FileId, diags: &mut Diagnostics) -> Option<SpecAst> {
    let text = map.text(file);
    match form_of(text) {
        Form::Dsl => dsl::parse(file, text, diags),
        Form::Json => json::parse(file, text, diags),
    }
}
