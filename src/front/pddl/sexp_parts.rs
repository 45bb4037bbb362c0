//! Typed lists (`a b - t c - (either u v) d`) and type references, read from s-expressions.

use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::front::pddl::sexpr::{AtomKind, Sexp, SexpKind};

/// A type as written: `t` or `(either t1 t2)`.
#[derive(Debug, Clone, PartialEq)]
pub enum TypeRef {
    Name(String, Span),
    Either(Vec<(String, Span)>, Span),
}

impl TypeRef {
    pub fn span(&self) -> Span {
        match self {
            TypeRef::Name(_, s) | TypeRef::Either(_, s) => *s,
        }
    }
}

/// One entry of a typed list.
#[derive(Debug, Clone)]
pub struct TypedEntry {
    pub name: String,
    pub span: Span,
    pub ty: Option<TypeRef>,
}

/// Reads `x1 x2 - t1 x3 - (either t2 t3) x4`; `kind` says whether entries are variables or
/// names. Entries after the last `- type` are untyped.
pub fn typed_list(items: &[Sexp], kind: AtomKind, diags: &mut Diagnostics) -> Vec<TypedEntry> {
    let mut out: Vec<TypedEntry> = Vec::new();
    let mut pending = 0usize; // entries at the end of `out` still waiting for a type
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        if it.name() == Some("-") {
            let Some(t) = items.get(i + 1) else {
                diags.push(
                    Diagnostic::error(
                        codes::MALFORMED,
                        it.span,
                        "a `-` must be followed by a type",
                    )
                    .with_label("no type after this `-`")
                    .with_help("write `name - type`"),
                );
                break;
            };
            if pending == 0 {
                diags.push(
                    Diagnostic::error(codes::MALFORMED, it.span, "a type with nothing to apply to")
                        .with_label("no names before this `- type`")
                        .with_help("write `name1 name2 - type`"),
                );
            }
            let r = type_ref(t, diags);
            let n = out.len();
            for e in &mut out[n - pending..] {
                e.ty = r.clone();
            }
            pending = 0;
            i += 2;
            continue;
        }
        match &it.kind {
            SexpKind::Atom(k, s)
                if *k == kind || (kind == AtomKind::Name && *k == AtomKind::Number) =>
            {
                out.push(TypedEntry {
                    name: s.clone(),
                    span: it.span,
                    ty: None,
                });
                pending += 1;
            }
            _ => {
                let want = if kind == AtomKind::Variable {
                    "a variable `?x`"
                } else {
                    "a name"
                };
                let mut d = Diagnostic::error(
                    codes::MALFORMED,
                    it.span,
                    format!("expected {want}, found {}", it.describe()),
                )
                .with_label(format!("expected {want}"));
                match it.name() {
                    // `?x -goods`: a type glued to its dash.
                    Some(n) if n.starts_with('-') && n.len() > 1 => {
                        d = d.with_help(format!("a type follows `-` and a space: `- {}`", &n[1..]));
                    }
                    Some(n) if kind == AtomKind::Variable => {
                        d = d.with_help(format!("variables start with `?`: `?{n}`"));
                    }
                    _ => {}
                }
                diags.push(d);
            }
        }
        i += 1;
    }
    out
}

/// Reads a type reference: a name or `(either ...)`.
pub fn type_ref(s: &Sexp, diags: &mut Diagnostics) -> Option<TypeRef> {
    if let Some(n) = s.name() {
        return Some(TypeRef::Name(n.to_string(), s.span));
    }
    if let Some(xs) = s.as_list()
        && xs.first().and_then(Sexp::name) == Some("either")
        && xs.len() >= 2
    {
        let mut names = Vec::new();
        for x in &xs[1..] {
            match x.name() {
                Some(n) => names.push((n.to_string(), x.span)),
                None => diags.push(
                    Diagnostic::error(
                        codes::MALFORMED,
                        x.span,
                        format!("expected a type name, found {}", x.describe()),
                    )
                    .with_label("expected a type name"),
                ),
            }
        }
        return Some(TypeRef::Either(names, s.span));
    }
    diags.push(
        Diagnostic::error(
            codes::MALFORMED,
            s.span,
            format!("expected a type, found {}", s.describe()),
        )
        .with_label("expected a type name or `(either t1 t2 ...)`"),
    );
    None
}
