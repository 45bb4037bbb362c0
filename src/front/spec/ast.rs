//! The syntax of a constraint spec, shared by the DSL and the JSON form: names as written
//! (lower-cased), spans kept. The checker (`crate::check`) resolves it against a task and a
//! scene; the printers (`crate::front::spec::print`) write it as DSL or JSON.

use crate::diag::Span;
pub use crate::ir::spec::{CmpOp, Reading};

#[derive(Debug, Clone, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A whole spec: its constraints in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpecAst {
    pub statements: Vec<Statement>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Statement {
    pub label: Option<Ident>,
    /// `forall ?b: block where φ .` quantifiers over the whole statement.
    pub prefix: Vec<Quant>,
    pub body: Body,
    pub span: Span,
    /// The JSON pointer of the statement, when it came from JSON.
    pub pointer: Option<String>,
}

/// Variables with their types, and an optional filter over them.
#[derive(Debug, Clone, PartialEq)]
pub struct Quant {
    pub binders: Vec<Binder>,
    pub filter: Option<Box<Formula>>,
    pub span: Span,
}

/// One variable and its type (`object` when none is written).
#[derive(Debug, Clone, PartialEq)]
pub struct Binder {
    pub var: Ident,
    pub ty: Option<Ident>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Number {
    pub value: f64,
    /// The exact value when the literal is a whole number that fits in a `u64` (step
    /// counts are read from it, never from `value`, which rounds above 2^53).
    pub int: Option<u64>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    Goal(Formula),
    Always(Formula),
    Never(Formula),
    Forbid {
        action: App,
        filter: Option<Formula>,
        condition: Option<(Reading, Formula)>,
    },
    Sometime(Formula),
    AtMostOnce(Formula),
    SometimeBefore(Formula, Formula),
    SometimeAfter(Formula, Formula),
    AtEnd(Formula),
    Within(Number, Formula),
    AlwaysWithin(Number, Formula, Formula),
    HoldDuring(Number, Number, Formula),
    HoldAfter(Number, Formula),
}

impl Statement {
    /// Every formula of the statement: its prefix filters, then its body's.
    pub fn body_formulas(&self) -> impl Iterator<Item = &Formula> {
        let prefix = self.prefix.iter().filter_map(|q| q.filter.as_deref());
        let body: Vec<&Formula> = match &self.body {
            Body::Goal(f)
            | Body::Always(f)
            | Body::Never(f)
            | Body::Sometime(f)
            | Body::AtMostOnce(f)
            | Body::AtEnd(f)
            | Body::Within(_, f)
            | Body::HoldDuring(_, _, f)
            | Body::HoldAfter(_, f) => vec![f],
            Body::SometimeBefore(a, b)
            | Body::SometimeAfter(a, b)
            | Body::AlwaysWithin(_, a, b) => vec![a, b],
            Body::Forbid {
                filter, condition, ..
            } => filter
                .iter()
                .chain(condition.iter().map(|(_, f)| f))
                .collect(),
        };
        prefix.chain(body)
    }
}

impl Body {
    /// The statement keyword, as the DSL writes it.
    pub fn keyword(&self) -> &'static str {
        match self {
            Body::Goal(_) => "goal",
            Body::Always(_) => "always",
            Body::Never(_) => "never",
            Body::Forbid { .. } => "forbid",
            Body::Sometime(_) => "sometime",
            Body::AtMostOnce(_) => "at-most-once",
            Body::SometimeBefore(..) => "sometime-before",
            Body::SometimeAfter(..) => "sometime-after",
            Body::AtEnd(_) => "at-end",
            Body::Within(..) => "within",
            Body::AlwaysWithin(..) => "always-within",
            Body::HoldDuring(..) => "hold-during",
            Body::HoldAfter(..) => "hold-after",
        }
    }
}

/// `name(args)`: an atom, an action pattern or an attribute application.
#[derive(Debug, Clone, PartialEq)]
pub struct App {
    pub name: Ident,
    pub args: Vec<Term>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    Var(Ident),
    /// An object, or an attribute value written as a name (`blue`).
    Name(Ident),
    Number(Number),
    /// A quoted attribute value (`"light blue"`).
    Str(String, Span),
    /// An attribute application (`color(?b)`).
    App(App),
}

impl Term {
    pub fn span(&self) -> Span {
        match self {
            Term::Var(i) | Term::Name(i) => i.span,
            Term::Number(n) => n.span,
            Term::Str(_, s) => *s,
            Term::App(a) => a.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Formula {
    pub kind: FormulaKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum FormulaKind {
    True,
    False,
    /// `on(a, b)`, `handempty`: a predicate atom or an attribute test, decided by the checker.
    Atom(App),
    Cmp(Term, CmpOp, Term),
    Not(Box<Formula>),
    And(Vec<Formula>),
    Or(Vec<Formula>),
    Implies(Box<Formula>, Box<Formula>),
    Forall(Quant, Box<Formula>),
    Exists(Quant, Box<Formula>),
}
