//! The constraint DSL (`grammar/spec.pest`) to the spec AST.

use super::ast::*;
use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes};
use pest::Parser;
use pest::iterators::Pair;
use pest_derive::Parser;

#[derive(Parser)]
#[grammar = "../grammar/spec.pest"]
struct SpecParser;

type P<'i> = Pair<'i, Rule>;

/// Parses DSL text. A syntax error is one diagnostic (pest stops at the first), with what was
/// expected there.
pub fn parse(file: FileId, text: &str, diags: &mut Diagnostics) -> Option<SpecAst> {
    // The grammar recurses once per level: bound the nesting before it runs.
    if let Some(at) = too_deep(text, 2 * super::MAX_DEPTH) {
        let end = text[at..].chars().next().map_or(at, |c| at + c.len_utf8());
        diags.push(
            Diagnostic::error(
                codes::SPEC_SYNTAX,
                Span::new(file, at, end),
                format!(
                    "this formula nests deeper than {} levels",
                    super::MAX_DEPTH
                ),
            )
            .with_label("too deep")
            .with_help("write it flatter: `not not φ` is `φ`, and a long conjunction can be several constraints"),
        );
        return None;
    }
    match SpecParser::parse(Rule::spec, text) {
        Ok(mut pairs) => {
            let spec = pairs.next()?;
            let b = Builder { file, text };
            let statements = spec
                .into_inner()
                .filter(|p| p.as_rule() == Rule::statement)
                .map(|p| b.statement(p))
                .collect();
            Some(SpecAst { statements })
        }
        Err(e) => {
            diags.push(syntax_error(file, text, &e));
            None
        }
    }
}

fn rule_name(r: &Rule) -> Option<&'static str> {
    Some(match r {
        Rule::formula
        | Rule::disjunction
        | Rule::conjunction
        | Rule::negation
        | Rule::quantified => "a formula",
        Rule::statement | Rule::label => "a constraint",
        Rule::goal | Rule::k_goal => "`goal`",
        Rule::always | Rule::k_always => "`always`",
        Rule::never | Rule::k_never => "`never`",
        Rule::forbid | Rule::k_forbid => "`forbid`",
        Rule::sometime | Rule::k_sometime => "`sometime`",
        Rule::condition | Rule::k_unless | Rule::k_until => "`unless` or `until`",
        Rule::filter | Rule::k_where => "`where`",
        Rule::action_pattern => "an action `name(args)`",
        Rule::term | Rule::application => "a term",
        Rule::variable => "a variable `?x`",
        Rule::name => "a name",
        Rule::number => "a number",
        Rule::binders | Rule::binder => "variables `?x: type`",
        Rule::cmp => "a comparison (`=`, `!=`, `<`, ...)",
        Rule::atom => "an atom `pred(args)`",
        Rule::k_and => "`and`",
        Rule::k_or => "`or`",
        Rule::k_implies => "`implies`",
        Rule::EOI => "the end of the spec",
        _ => return None,
    })
}

fn syntax_error(file: FileId, text: &str, e: &pest::error::Error<Rule>) -> Diagnostic {
    let (start, end) = match e.location {
        pest::error::InputLocation::Pos(p) => (p, p),
        pest::error::InputLocation::Span((a, b)) => (a, b),
    };
    // Point at the token that was found, not at an empty spot.
    let tok_end = text[start..]
        .find(|c: char| c.is_whitespace() || "(),;.".contains(c))
        .map_or(text.len(), |i| start + i.max(1));
    let end = end.max(tok_end.min(text.len()));
    let found = text.get(start..end).unwrap_or("").trim();
    let mut expected: Vec<&str> = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            positives.iter().filter_map(rule_name).collect()
        }
        pest::error::ErrorVariant::CustomError { .. } => vec![],
    };
    expected.sort();
    expected.dedup();
    let found_desc = if found.is_empty() {
        "the end of the spec".to_string()
    } else {
        format!("`{found}`")
    };
    let message = if expected.is_empty() {
        format!("unexpected {found_desc}")
    } else {
        format!("expected {}, found {found_desc}", expected.join(" or "))
    };
    let mut d = Diagnostic::error(codes::SPEC_SYNTAX, Span::new(file, start, end), message)
        .with_label("here");
    let hint = if KEYWORDS.contains(&found) {
        Some(format!(
            "`{found}` is a keyword of the constraint language; it cannot be used as a name or label here"
        ))
    } else if found.starts_with('(') {
        Some("atoms are written `pred(a, b)`, not PDDL's `(pred a b)`".to_string())
    } else if let Some(k) = keyword_meant(found) {
        Some(format!(
            "did you mean `{k}`? (the constraint language's keywords are in docs/constraints.md)"
        ))
    } else if expected.contains(&"a constraint") {
        Some("each constraint starts with `goal`, `always`, `never`, `forbid`, `sometime`, ... (see docs/constraints.md)".to_string())
    } else {
        None
    };
    d = d.with_help_opt(hint);
    d
}

/// The keyword a misspelt or paraphrased word most likely means: `not-ever`, `at_most_once`,
/// `some`, `eventually`.
fn keyword_meant(found: &str) -> Option<&'static str> {
    const SAYS: &[(&str, &str)] = &[
        ("not-ever", "never"),
        ("never-ever", "never"),
        ("nowhere", "never"),
        ("globally", "always"),
        ("invariant", "always"),
        ("eventually", "sometime"),
        ("finally", "sometime"),
        ("some", "sometime"),
        ("once", "at-most-once"),
        ("before", "sometime-before"),
        ("after", "sometime-after"),
        ("forbidden", "forbid"),
        ("prohibit", "forbid"),
        ("disallow", "forbid"),
        ("except", "unless"),
        ("when", "where"),
        ("if", "where"),
        ("all", "forall"),
        ("every", "forall"),
        ("any", "exists"),
        ("exist", "exists"),
    ];
    let word = found
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'))
        .next()?;
    if word.is_empty() || KEYWORDS.contains(&word) {
        return None;
    }
    let w = word.to_ascii_lowercase();
    if let Some((_, k)) = SAYS.iter().find(|(s, _)| *s == w) {
        return Some(k);
    }
    crate::diag::closest(&w, KEYWORDS.iter().copied())
}

/// The keywords, for hints.
pub const KEYWORDS: &[&str] = &[
    "goal",
    "always-within",
    "always",
    "never",
    "forbid",
    "unless",
    "until",
    "where",
    "sometime-before",
    "sometime-after",
    "sometime",
    "at-most-once",
    "at-end",
    "within",
    "hold-during",
    "hold-after",
    "forall",
    "exists",
    "not",
    "and",
    "or",
    "implies",
    "true",
    "false",
];

struct Builder<'t> {
    file: FileId,
    text: &'t str,
}

impl Builder<'_> {
    fn span(&self, p: &P<'_>) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }

    fn ident(&self, p: &P<'_>) -> Ident {
        Ident {
            name: p.as_str().to_lowercase(),
            span: self.span(p),
        }
    }

    /// The children of a pair, keywords left out.
    fn kids<'i>(p: P<'i>) -> Vec<P<'i>> {
        p.into_inner()
            .filter(|c| !format!("{:?}", c.as_rule()).starts_with("k_"))
            .collect()
    }

    fn statement(&self, p: P<'_>) -> Statement {
        // A statement's span ends at its last character, not at the white space after it.
        let mut span = self.span(&p);
        let body = &self.text[span.start as usize..span.end as usize];
        span.end = span.start + body.trim_end().len() as u32;
        let mut label = None;
        let mut prefix = Vec::new();
        let mut body = None;
        for c in Self::kids(p) {
            match c.as_rule() {
                Rule::label => label = Some(self.ident(&c)),
                Rule::prefix => prefix.push(self.quant(c)),
                _ => body = Some(self.body(c)),
            }
        }
        let body = body.unwrap_or(Body::Goal(Formula {
            kind: FormulaKind::True,
            span,
        }));
        Statement {
            label,
            prefix,
            body,
            span,
            pointer: None,
        }
    }

    fn number(&self, p: &P<'_>) -> Number {
        let text = p.as_str();
        Number {
            value: text.parse().unwrap_or(0.0),
            int: text.parse::<u64>().ok(),
            span: self.span(p),
        }
    }

    fn body(&self, p: P<'_>) -> Body {
        let rule = p.as_rule();
        let k = Self::kids(p);
        let f = |i: usize| self.formula(k[i].clone());
        let n = |i: usize| self.number(&k[i]);
        match rule {
            Rule::goal => Body::Goal(f(0)),
            Rule::always => Body::Always(f(0)),
            Rule::never => Body::Never(f(0)),
            Rule::sometime => Body::Sometime(f(0)),
            Rule::at_most_once => Body::AtMostOnce(f(0)),
            Rule::at_end => Body::AtEnd(f(0)),
            Rule::sometime_before => Body::SometimeBefore(f(0), f(1)),
            Rule::sometime_after => Body::SometimeAfter(f(0), f(1)),
            Rule::within => Body::Within(n(0), f(1)),
            Rule::always_within => Body::AlwaysWithin(n(0), f(1), f(2)),
            Rule::hold_during => Body::HoldDuring(n(0), n(1), f(2)),
            Rule::hold_after => Body::HoldAfter(n(0), f(1)),
            _ => {
                // forbid
                let mut action = None;
                let mut filter = None;
                let mut condition = None;
                for c in k {
                    match c.as_rule() {
                        Rule::action_pattern => action = Some(self.app(c)),
                        Rule::filter => filter = Some(self.filter(c)),
                        Rule::condition => {
                            let reading = match c.clone().into_inner().next().map(|x| x.as_rule()) {
                                Some(Rule::k_until) => Reading::Latched,
                                _ => Reading::State,
                            };
                            let inner = Self::kids(c);
                            condition =
                                inner.into_iter().next().map(|x| (reading, self.formula(x)));
                        }
                        _ => {}
                    }
                }
                let action = action.unwrap_or_else(|| App {
                    name: Ident {
                        name: String::new(),
                        span: Span::new(self.file, 0, 0),
                    },
                    args: vec![],
                    span: Span::new(self.file, 0, 0),
                });
                Body::Forbid {
                    action,
                    filter,
                    condition,
                }
            }
        }
    }

    fn filter(&self, p: P<'_>) -> Formula {
        let span = self.span(&p);
        Self::kids(p).into_iter().next().map_or(
            Formula {
                kind: FormulaKind::True,
                span,
            },
            |x| self.formula(x),
        )
    }

    fn quant(&self, p: P<'_>) -> Quant {
        let span = self.span(&p);
        let mut binders = Vec::new();
        let mut filter = None;
        for c in Self::kids(p) {
            match c.as_rule() {
                Rule::binders => binders = self.binders(c),
                Rule::filter => filter = Some(Box::new(self.filter(c))),
                _ => {}
            }
        }
        Quant {
            binders,
            filter,
            span,
        }
    }

    /// `?x, ?y: block, ?r: room`: a type applies to the untyped variables before it.
    fn binders(&self, p: P<'_>) -> Vec<Binder> {
        let mut out: Vec<Binder> = Vec::new();
        let mut pending = 0;
        for b in p.into_inner() {
            for c in b.into_inner() {
                match c.as_rule() {
                    Rule::variable => {
                        out.push(Binder {
                            var: self.ident(&c),
                            ty: None,
                        });
                        pending += 1;
                    }
                    Rule::name => {
                        let ty = self.ident(&c);
                        let n = out.len();
                        for x in &mut out[n - pending..] {
                            x.ty = Some(ty.clone());
                        }
                        pending = 0;
                    }
                    _ => {}
                }
            }
        }
        out
    }

    fn app(&self, p: P<'_>) -> App {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let name = it.next().map(|n| self.ident(&n)).unwrap_or(Ident {
            name: String::new(),
            span,
        });
        let args = it
            .filter(|c| c.as_rule() == Rule::term)
            .map(|c| self.term(c))
            .collect();
        App { name, args, span }
    }

    fn term(&self, p: P<'_>) -> Term {
        let Some(c) = p.into_inner().next() else {
            unreachable!("a term has one child")
        };
        match c.as_rule() {
            Rule::variable => Term::Var(self.ident(&c)),
            Rule::number => Term::Number(self.number(&c)),
            Rule::string => {
                let s = c.as_str();
                Term::Str(s[1..s.len() - 1].to_string(), self.span(&c))
            }
            Rule::application => Term::App(self.app(c)),
            _ => Term::Name(self.ident(&c)),
        }
    }

    fn formula(&self, p: P<'_>) -> Formula {
        let span = self.span(&p);
        let rule = p.as_rule();
        if rule == Rule::atom {
            // `pred(args)` or a bare `pred`: the same shape as an application.
            return Formula {
                kind: FormulaKind::Atom(self.app(p)),
                span,
            };
        }
        let text = p.as_str().to_string();
        let mut k = Self::kids(p);
        let kind = match rule {
            Rule::formula => {
                if k.len() == 2 {
                    let b = self.formula(k.pop().unwrap_or_else(|| unreachable!()));
                    let a = self.formula(k.pop().unwrap_or_else(|| unreachable!()));
                    FormulaKind::Implies(Box::new(a), Box::new(b))
                } else {
                    return self.formula(k.remove(0));
                }
            }
            Rule::disjunction | Rule::conjunction => {
                if k.len() == 1 {
                    return self.formula(k.remove(0));
                }
                let parts: Vec<Formula> = k.into_iter().map(|x| self.formula(x)).collect();
                if rule == Rule::disjunction {
                    FormulaKind::Or(parts)
                } else {
                    FormulaKind::And(parts)
                }
            }
            Rule::negation => FormulaKind::Not(Box::new(self.formula(k.remove(0)))),
            Rule::quantified => {
                let is_forall =
                    k[0].clone().into_inner().next().map(|x| x.as_rule()) == Some(Rule::k_forall);
                let mut binders = Vec::new();
                let mut filter = None;
                let mut body = None;
                for c in k.into_iter().skip(1) {
                    match c.as_rule() {
                        Rule::binders => binders = self.binders(c),
                        Rule::filter => filter = Some(Box::new(self.filter(c))),
                        _ => body = Some(self.formula(c)),
                    }
                }
                let q = Quant {
                    binders,
                    filter,
                    span,
                };
                let body = Box::new(body.unwrap_or(Formula {
                    kind: FormulaKind::True,
                    span,
                }));
                if is_forall {
                    FormulaKind::Forall(q, body)
                } else {
                    FormulaKind::Exists(q, body)
                }
            }
            Rule::truth => {
                if text.trim() == "false" {
                    FormulaKind::False
                } else {
                    FormulaKind::True
                }
            }
            Rule::comparison => {
                let b = self.term(k.pop().unwrap_or_else(|| unreachable!()));
                let op = k.pop().map_or(CmpOp::Eq, |o| {
                    CmpOp::from_symbol(o.as_str()).unwrap_or(CmpOp::Eq)
                });
                let a = self.term(k.pop().unwrap_or_else(|| unreachable!()));
                FormulaKind::Cmp(a, op, b)
            }
            _ => FormulaKind::True,
        };
        Formula { kind, span }
    }
}

/// Where the text first nests deeper than `limit` (parentheses, `not`, quantifiers and
/// `implies` chains, read from the tokens alone), if it does. It over-estimates a little
/// (siblings joined by `and`/`or` reset the count of `not`s, quantifiers and `implies`
/// last to the closing parenthesis), so it is called with twice the real limit; the
/// parsed formula's depth is then checked exactly.
fn too_deep(text: &str, limit: usize) -> Option<usize> {
    const STARTS: &[&str] = &[
        "goal",
        "always",
        "never",
        "forbid",
        "sometime",
        "sometime-before",
        "sometime-after",
        "at-most-once",
        "at-end",
        "within",
        "always-within",
        "hold-during",
        "hold-after",
    ];
    // Per open parenthesis: the `not`s and the longer-lived nesting words since it.
    let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' && bytes[i] != b'\r' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' => stack.push((0, 0)),
            b')' if stack.len() > 1 => {
                stack.pop();
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    top.0 = 0;
                }
            }
            b';' if stack.len() == 1 => stack[0] = (0, 0),
            _ if c.is_ascii_alphabetic() || c == b'_' => {
                let start = i;
                while i < bytes.len()
                    && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'-' || bytes[i] == b'_')
                {
                    i += 1;
                }
                let word = &text[start..i];
                if let Some(top) = stack.last_mut() {
                    match word {
                        "not" => top.0 += 1,
                        "forall" | "exists" | "implies" => top.1 += 1,
                        "and" | "or" => top.0 = 0,
                        w if STARTS.contains(&w) && stack.len() == 1 => stack[0] = (0, 0),
                        _ => {}
                    }
                }
                let depth: usize = stack.len() + stack.iter().map(|(a, b)| a + b).sum::<usize>();
                if depth > limit {
                    return Some(start);
                }
                continue;
            }
            _ => {}
        }
        let depth: usize = stack.len() + stack.iter().map(|(a, b)| a + b).sum::<usize>();
        if depth > limit {
            return Some(i);
        }
        i += 1;
    }
    None
}
