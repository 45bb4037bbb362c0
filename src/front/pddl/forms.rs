//! Shared readers for the small forms of PDDL: typed lists, type references, terms, formulas,
//! numeric expressions and PDDL3 constraints. They resolve names against a [`Names`] table,
//! check arity and types, and push every mistake into the sink without stopping.

use super::sexp_parts::*;
use crate::diag::{Diagnostic, Diagnostics, Span, codes, did_you_mean, list_names};
use crate::front::pddl::sexpr::{AtomKind, Sexp, SexpKind};
use crate::ir::*;

/// What names are in scope: the domain's tables and, in a problem, its objects.
#[derive(Debug, Clone)]
pub struct Names<'a> {
    pub domain: &'a Domain,
    /// The problem's own objects (empty while reading a domain).
    pub objects: &'a [Object],
    index: std::collections::HashMap<&'a str, ObjId>,
}

impl<'a> Names<'a> {
    pub fn new(domain: &'a Domain, objects: &'a [Object]) -> Self {
        let mut index = std::collections::HashMap::new();
        for (i, o) in domain.constants.iter().chain(objects).enumerate() {
            index.entry(o.name.as_str()).or_insert(ObjId(i as u32));
        }
        Names {
            domain,
            objects,
            index,
        }
    }
    pub fn domain_only(domain: &'a Domain) -> Self {
        Self::new(domain, &[])
    }
    pub fn object_count(&self) -> usize {
        self.domain.constants.len() + self.objects.len()
    }
    pub fn object(&self, o: ObjId) -> &'a Object {
        let i = o.0 as usize;
        let k = self.domain.constants.len();
        if i < k {
            &self.domain.constants[i]
        } else {
            &self.objects[i - k]
        }
    }
    pub fn find_object(&self, name: &str) -> Option<ObjId> {
        self.index.get(name).copied()
    }
    pub fn object_names(&self) -> impl Iterator<Item = &'a str> + '_ {
        (0..self.object_count() as u32).map(|o| self.object(ObjId(o)).name.as_str())
    }
}

/// First use of each feature that needs a requirement flag.
#[derive(Debug, Default)]
pub struct Features {
    pub used: Vec<(Requirement, Span)>,
}

impl Features {
    pub fn note(&mut self, r: Requirement, span: Span) {
        if !self.used.iter().any(|(u, _)| *u == r) {
            self.used.push((r, span));
        }
    }

    /// A warning for every feature used whose requirement `declared` does not imply.
    pub fn check(
        &self,
        declared: &[Requirement],
        where_declared: Option<Span>,
        diags: &mut Diagnostics,
    ) {
        for &(r, span) in &self.used {
            if declared.iter().any(|d| d.implied().contains(&r)) {
                continue;
            }
            let mut d = Diagnostic::warning(
                codes::MISSING_REQUIREMENT,
                span,
                format!(
                    "this uses `{}`, which the `:requirements` do not declare",
                    r.name()
                ),
            )
            .with_label(format!("needs `{}`", r.name()))
            .with_help(format!("add `{}` to `:requirements`", r.name()));
            if let Some(w) = where_declared {
                d = d.with_secondary(w, "requirements declared here");
            }
            diags.push(d);
        }
    }
}

/// Where a formula stands: it decides what is allowed in it and which requirements it uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    Precondition,
    Goal,
    /// The condition of `when`, a derived predicate's body, a constraint's formula.
    Condition,
}

/// Reads formulas, effects and constraints against the names in scope.
#[derive(Debug)]
pub struct FormReader<'a, 'd> {
    pub names: Names<'a>,
    pub diags: &'d mut Diagnostics,
    pub features: &'d mut Features,
    /// Variables in scope, innermost last.
    pub vars: Vec<Param>,
}

impl<'a, 'd> FormReader<'a, 'd> {
    pub fn new(names: Names<'a>, diags: &'d mut Diagnostics, features: &'d mut Features) -> Self {
        FormReader {
            names,
            diags,
            features,
            vars: Vec::new(),
        }
    }

    fn domain(&self) -> &'a Domain {
        self.names.domain
    }

    pub fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Resolves a type name (E0101 if it is not declared).
    pub fn type_named(&mut self, name: &str, span: Span) -> TypeId {
        if let Some(t) = self.domain().find_type(name) {
            return t;
        }
        let names: Vec<&str> = self
            .domain()
            .types
            .iter()
            .map(|t| t.name.as_str())
            .collect();
        let hint = did_you_mean(name, names.iter().copied()).unwrap_or_else(|| {
            format!(
                "the declared types are: {}",
                list_names(names.iter().copied(), 12)
            )
        });
        self.err(
            Diagnostic::error(
                codes::UNDEFINED_TYPE,
                span,
                format!("undefined type `{name}`"),
            )
            .with_label("not declared in `:types`")
            .with_help(hint),
        );
        TypeId::OBJECT
    }

    /// Resolves a type reference: `t` or `(either t1 t2)`.
    pub fn type_spec(&mut self, r: &TypeRef) -> TypeSpec {
        match r {
            TypeRef::Name(n, span) => TypeSpec(vec![self.type_named(n, *span)]),
            TypeRef::Either(ns, _) => {
                TypeSpec(ns.iter().map(|(n, s)| self.type_named(n, *s)).collect())
            }
        }
    }

    /// Reads a typed variable list into parameters, checking for repeated names.
    pub fn params(&mut self, items: &[Sexp]) -> Vec<Param> {
        let entries = typed_list(items, AtomKind::Variable, self.diags);
        let mut out: Vec<Param> = Vec::new();
        let mut spans: Vec<Span> = Vec::new();
        for e in entries {
            let ty = match &e.ty {
                Some(r) => {
                    self.features.note(Requirement::Typing, r.span());
                    self.type_spec(r)
                }
                None => TypeSpec::object(),
            };
            if let Some(i) = out.iter().position(|p| p.name == e.name) {
                self.err(
                    Diagnostic::error(
                        codes::DUPLICATE,
                        e.span,
                        format!("the variable `{}` is declared twice", e.name),
                    )
                    .with_label("declared again here")
                    .with_secondary(spans[i], "first declared here")
                    .with_help("give each parameter its own name"),
                );
                continue;
            }
            spans.push(e.span);
            out.push(Param { name: e.name, ty });
        }
        out
    }

    fn var_type(&self, name: &str) -> Option<TypeSpec> {
        self.vars
            .iter()
            .rev()
            .find(|p| p.name == name)
            .map(|p| p.ty.clone())
    }

    /// Reads a term: a variable in scope or a declared object or constant.
    pub fn term(&mut self, s: &Sexp) -> Option<(Term, TypeSpec)> {
        match &s.kind {
            SexpKind::Atom(AtomKind::Variable, v) => match self.var_type(v) {
                Some(ty) => Some((Term::Var(v.clone()), ty)),
                None => {
                    let in_scope: Vec<&str> = self.vars.iter().map(|p| p.name.as_str()).collect();
                    let help = did_you_mean(v, in_scope.iter().copied()).unwrap_or_else(|| {
                        if in_scope.is_empty() {
                            "no variable is in scope here; bind it with a parameter or `forall`/`exists`".to_string()
                        } else {
                            format!("the variables in scope are: {}", in_scope.join(" "))
                        }
                    });
                    self.err(
                        Diagnostic::error(
                            codes::UNDEFINED_VARIABLE,
                            s.span,
                            format!("undeclared variable `{v}`"),
                        )
                        .with_label("not bound here")
                        .with_help(help),
                    );
                    None
                }
            },
            SexpKind::Atom(AtomKind::Name, n) | SexpKind::Atom(AtomKind::Number, n) => {
                match self.names.find_object(n) {
                    Some(o) => Some((Term::Obj(o), self.names.object(o).ty.clone())),
                    None => {
                        let what = if self.names.objects.is_empty() {
                            "constant"
                        } else {
                            "object"
                        };
                        let all: Vec<&str> = self.names.object_names().collect();
                        let help = did_you_mean(n, all.iter().copied()).unwrap_or_else(|| {
                            if self.names.objects.is_empty() {
                                format!(
                                    "a domain may name only its `:constants` ({}); a variable needs a `?`",
                                    list_names(all.iter().copied(), 12)
                                )
                            } else {
                                format!("the objects are: {}", list_names(all.iter().copied(), 12))
                            }
                        });
                        self.err(
                            Diagnostic::error(
                                codes::UNDEFINED_OBJECT,
                                s.span,
                                format!("undefined {what} `{n}`"),
                            )
                            .with_label(format!("no {what} of this name"))
                            .with_help(help),
                        );
                        None
                    }
                }
            }
            SexpKind::List(_) => {
                self.features.note(Requirement::ObjectFluents, s.span);
                self.err(
                    Diagnostic::error(
                        codes::UNSUPPORTED,
                        s.span,
                        "unsupported: function terms (:object-fluents)",
                    )
                    .with_label("a function application where an object or variable is expected")
                    .with_help("castl supports objects and variables as arguments"),
                );
                None
            }
            SexpKind::Atom(AtomKind::Keyword, k) => {
                self.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        s.span,
                        format!("expected an object or a variable, found `{k}`"),
                    )
                    .with_label("a keyword cannot be an argument"),
                );
                None
            }
        }
    }

    /// Reads the arguments of a predicate (or function), checking arity and types.
    pub fn args(
        &mut self,
        what: &str,
        name: &str,
        params: &[Param],
        args: &[Sexp],
        whole: Span,
    ) -> Option<Vec<Term>> {
        let mut out = Vec::new();
        let mut ok = true;
        for a in args {
            match self.term(a) {
                Some(t) => out.push((t, a.span)),
                None => ok = false,
            }
        }
        if args.len() != params.len() {
            let sig = if params.is_empty() {
                "no arguments".to_string()
            } else {
                let fd = FormulaDisplay::new(self.domain(), None);
                fd.params(params)
            };
            self.err(
                Diagnostic::error(
                    codes::WRONG_ARITY,
                    whole,
                    format!(
                        "{what} `{name}` takes {} argument{}, but {} {} given",
                        params.len(),
                        if params.len() == 1 { "" } else { "s" },
                        args.len(),
                        if args.len() == 1 { "was" } else { "were" }
                    ),
                )
                .with_label(format!(
                    "{} argument{} here",
                    args.len(),
                    if args.len() == 1 { "" } else { "s" }
                ))
                .with_help(format!("`{name}` takes: {sig}")),
            );
            return None;
        }
        for ((t, span), p) in out.iter().zip(params) {
            let (Term::Obj(_) | Term::Var(_)) = &t.0;
            let fits = match &t.0 {
                Term::Obj(_) => self.domain().spec_within(&t.1, &p.ty),
                Term::Var(_) => self.domain().specs_overlap(&t.1, &p.ty),
            };
            if !fits {
                let d = self.domain();
                let shown = FormulaDisplay::new(d, None);
                let arg = match &t.0 {
                    Term::Var(v) => v.clone(),
                    Term::Obj(o) => self.names.object(*o).name.clone(),
                };
                let _ = shown;
                self.err(
                    Diagnostic::error(
                        codes::WRONG_TYPE,
                        *span,
                        format!(
                            "`{arg}` is of type `{}`, but `{}` of `{name}` must be `{}`",
                            d.spec_name(&t.1),
                            p.name,
                            d.spec_name(&p.ty)
                        ),
                    )
                    .with_label(format!("of type `{}`", d.spec_name(&t.1)))
                    .with_help(format!("pass an argument of type `{}`", d.spec_name(&p.ty))),
                );
                ok = false;
            }
        }
        if ok {
            Some(out.into_iter().map(|(t, _)| t.0).collect())
        } else {
            None
        }
    }

    /// Reads an atom `(p t1 ... tn)`.
    pub fn atom(&mut self, s: &Sexp) -> Option<Atom> {
        let xs = s.as_list()?;
        let head = xs.first()?;
        let name = match head.as_atom() {
            Some((AtomKind::Name, n)) => n.to_string(),
            _ => {
                self.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        head.span,
                        format!("expected a predicate name, found {}", head.describe()),
                    )
                    .with_label("a predicate name goes here"),
                );
                return None;
            }
        };
        let Some(pred) = self.domain().find_pred(&name) else {
            let names: Vec<&str> = self
                .domain()
                .predicates
                .iter()
                .map(|p| p.name.as_str())
                .collect();
            let help = did_you_mean(&name, names.iter().copied()).unwrap_or_else(|| {
                format!(
                    "the domain's predicates are: {}",
                    list_names(names.iter().copied(), 12)
                )
            });
            self.err(
                Diagnostic::error(
                    codes::UNDEFINED_PREDICATE,
                    head.span,
                    format!("undefined predicate `{name}`"),
                )
                .with_label("not declared in `:predicates`")
                .with_help(help),
            );
            // Still check the arguments, to report their mistakes in the same pass.
            for a in &xs[1..] {
                self.term(a);
            }
            return None;
        };
        let params = self.domain().pred(pred).params.clone();
        let args = self.args("predicate", &name, &params, &xs[1..], s.span)?;
        Some(Atom { pred, args })
    }

    /// Binds `params` while `f` runs.
    pub fn scoped<T>(&mut self, params: &[Param], f: impl FnOnce(&mut Self) -> T) -> T {
        let n = self.vars.len();
        self.vars.extend(params.iter().cloned());
        let r = f(self);
        self.vars.truncate(n);
        r
    }

    fn expect_args(&mut self, s: &Sexp, xs: &[Sexp], n: usize, shape: &str) -> bool {
        if xs.len() == n + 1 {
            return true;
        }
        self.err(
            Diagnostic::error(
                codes::MALFORMED,
                s.span,
                format!(
                    "`{}` takes {n} argument{}",
                    xs[0].describe().trim_matches('`'),
                    if n == 1 { "" } else { "s" }
                ),
            )
            .with_label(format!("{} given", xs.len() - 1))
            .with_help(format!("write it as `{shape}`")),
        );
        false
    }

    /// Reads a goal description.
    pub fn formula(&mut self, s: &Sexp, place: Place) -> Formula {
        self.formula_opt(s, place).unwrap_or(Formula::True)
    }

    fn formula_opt(&mut self, s: &Sexp, place: Place) -> Option<Formula> {
        let Some(xs) = s.as_list() else {
            self.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    s.span,
                    format!("expected a formula in parentheses, found {}", s.describe()),
                )
                .with_label("expected `(...)`")
                .with_help("an atom is written `(predicate arg ...)`"),
            );
            return None;
        };
        if xs.is_empty() {
            return Some(Formula::True);
        }
        let head = xs[0]
            .as_atom()
            .map(|(_, h)| h.to_string())
            .unwrap_or_default();
        let span = s.span;
        match head.as_str() {
            // `(and)` is the empty conjunction: true, the same as a missing precondition.
            "and" if xs.len() == 1 => Some(Formula::True),
            "and" => Some(Formula::And(
                xs[1..].iter().map(|x| self.formula(x, place)).collect(),
            )),
            "or" => {
                self.note_cond(Requirement::DisjunctivePreconditions, xs[0].span, place);
                Some(Formula::Or(
                    xs[1..].iter().map(|x| self.formula(x, place)).collect(),
                ))
            }
            "not" => {
                if !self.expect_args(s, xs, 1, "(not φ)") {
                    return None;
                }
                let inner = xs[1].head();
                if inner == Some("=") {
                    // `(not (= ?x ?y))` needs only `:equality`.
                } else if inner.is_some_and(|h| !is_connective(h)) {
                    self.note_cond(Requirement::NegativePreconditions, xs[0].span, place);
                } else {
                    self.note_cond(Requirement::DisjunctivePreconditions, xs[0].span, place);
                }
                Some(Formula::Not(Box::new(self.formula(&xs[1], place))))
            }
            "imply" => {
                if !self.expect_args(s, xs, 2, "(imply φ ψ)") {
                    return None;
                }
                self.note_cond(Requirement::DisjunctivePreconditions, xs[0].span, place);
                let a = self.formula(&xs[1], place);
                let b = self.formula(&xs[2], place);
                Some(Formula::Imply(Box::new(a), Box::new(b)))
            }
            "forall" | "exists" => {
                if !self.expect_args(s, xs, 2, &format!("({head} (?x - type) φ)")) {
                    return None;
                }
                let req = if head == "forall" {
                    Requirement::UniversalPreconditions
                } else {
                    Requirement::ExistentialPreconditions
                };
                self.note_cond(req, xs[0].span, place);
                let Some(vs) = xs[1].as_list() else {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            xs[1].span,
                            format!("`{head}` needs a list of variables"),
                        )
                        .with_label("expected `(?x - type ...)`"),
                    );
                    return None;
                };
                let params = self.params(vs);
                let body = self.scoped(&params, |r| r.formula(&xs[2], place));
                Some(if head == "forall" {
                    Formula::Forall(params, Box::new(body))
                } else {
                    Formula::Exists(params, Box::new(body))
                })
            }
            "=" => {
                if !self.expect_args(s, xs, 2, "(= t1 t2)") {
                    return None;
                }
                if xs[1].as_list().is_some()
                    || xs[2].as_list().is_some()
                    || matches!(xs[1].as_atom(), Some((AtomKind::Number, _)))
                        && matches!(xs[2].as_atom(), Some((AtomKind::Number, _)))
                {
                    return self.numeric_condition(s, &xs[0]);
                }
                self.features.note(Requirement::Equality, xs[0].span);
                let a = self.term(&xs[1]);
                let b = self.term(&xs[2]);
                Some(Formula::Eq(a?.0, b?.0))
            }
            "<" | ">" | "<=" | ">=" => self.numeric_condition(s, &xs[0]),
            "preference" => {
                if place == Place::Condition {
                    self.err(
                        Diagnostic::error(codes::MALFORMED, xs[0].span, "a preference is allowed only in a goal, a precondition or a constraint")
                            .with_label("not allowed here"),
                    );
                    return None;
                }
                self.features.note(Requirement::Preferences, xs[0].span);
                let (name, body) = match xs.len() {
                    2 => (None, &xs[1]),
                    3 => match xs[1].name() {
                        Some(n) => (Some(n.to_string()), &xs[2]),
                        None => {
                            self.err(
                                Diagnostic::error(
                                    codes::MALFORMED,
                                    xs[1].span,
                                    "expected a preference name",
                                )
                                .with_label("a name goes here"),
                            );
                            return None;
                        }
                    },
                    _ => {
                        self.err(
                            Diagnostic::error(
                                codes::MALFORMED,
                                span,
                                "a preference is written `(preference name φ)`",
                            )
                            .with_label("malformed preference"),
                        );
                        return None;
                    }
                };
                Some(Formula::Preference(
                    name,
                    Box::new(self.formula(body, Place::Condition)),
                ))
            }
            _ if is_time_specifier(xs, &self.names) => {
                self.features.note(Requirement::DurativeActions, xs[0].span);
                let spec = format!("{head} {}", xs[1].name().unwrap_or_default());
                self.err(
                    Diagnostic::error(
                        codes::UNSUPPORTED,
                        xs[0].span.to(xs[1].span),
                        format!("unsupported: `{spec}` time specifier (:durative-actions)"),
                    )
                    .with_label("temporal condition")
                    .with_help("castl plans with instantaneous actions only"),
                );
                None
            }
            _ => self.atom(s).map(Formula::Atom),
        }
    }

    fn numeric_condition(&mut self, s: &Sexp, head: &Sexp) -> Option<Formula> {
        self.features.note(Requirement::NumericFluents, head.span);
        self.err(
            Diagnostic::error(
                codes::UNSUPPORTED,
                s.span,
                "unsupported: numeric conditions (:numeric-fluents)",
            )
            .with_label("a comparison of numbers")
            .with_help(
                "castl supports numbers only as action costs: `(increase (total-cost) ...)`",
            ),
        );
        None
    }

    fn note_cond(&mut self, r: Requirement, span: Span, place: Place) {
        // In effects' conditions and constraints the same requirement flags apply as in preconditions.
        let _ = place;
        self.features.note(r, span);
    }

    /// Reads an effect.
    pub fn effect(&mut self, s: &Sexp) -> Effect {
        self.effect_opt(s).unwrap_or(Effect::And(Vec::new()))
    }

    fn effect_opt(&mut self, s: &Sexp) -> Option<Effect> {
        let Some(xs) = s.as_list() else {
            self.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    s.span,
                    format!("expected an effect in parentheses, found {}", s.describe()),
                )
                .with_label("expected `(...)`"),
            );
            return None;
        };
        if xs.is_empty() {
            return Some(Effect::And(Vec::new()));
        }
        let head = xs[0]
            .as_atom()
            .map(|(_, h)| h.to_string())
            .unwrap_or_default();
        match head.as_str() {
            "and" => Some(Effect::And(
                xs[1..].iter().map(|x| self.effect(x)).collect(),
            )),
            "not" => {
                if !self.expect_args(s, xs, 1, "(not (p ...))") {
                    return None;
                }
                if xs[1].head() == Some("=") {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            xs[1].span,
                            "an effect cannot change equality",
                        )
                        .with_label("`=` is not a fluent"),
                    );
                    return None;
                }
                self.atom_in_effect(&xs[1]).map(Effect::Del)
            }
            "forall" => {
                if !self.expect_args(s, xs, 2, "(forall (?x - type) effect)") {
                    return None;
                }
                self.features
                    .note(Requirement::ConditionalEffects, xs[0].span);
                let Some(vs) = xs[1].as_list() else {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            xs[1].span,
                            "`forall` needs a list of variables",
                        )
                        .with_label("expected `(?x - type ...)`"),
                    );
                    return None;
                };
                let params = self.params(vs);
                let body = self.scoped(&params, |r| r.effect(&xs[2]));
                Some(Effect::Forall(params, Box::new(body)))
            }
            "when" => {
                if !self.expect_args(s, xs, 2, "(when condition effect)") {
                    return None;
                }
                self.features
                    .note(Requirement::ConditionalEffects, xs[0].span);
                let c = self.formula(&xs[1], Place::Condition);
                let e = self.effect(&xs[2]);
                Some(Effect::When(c, Box::new(e)))
            }
            "increase" if xs.len() == 3 && xs[1].head() == Some("total-cost") => {
                self.features.note(Requirement::ActionCosts, xs[0].span);
                self.total_cost_ref(&xs[1]);
                let v = self.num_expr(&xs[2]);
                Some(Effect::IncreaseCost(v?))
            }
            "increase" | "decrease" | "assign" | "scale-up" | "scale-down" => {
                self.features.note(Requirement::NumericFluents, xs[0].span);
                self.err(
                    Diagnostic::error(codes::UNSUPPORTED, s.span, format!("unsupported: numeric effect `{head}` (:numeric-fluents)"))
                        .with_label("changes a numeric fluent")
                        .with_help("castl supports one numeric effect: `(increase (total-cost) ...)` for action costs"),
                );
                None
            }
            _ if is_time_specifier(xs, &self.names) => {
                self.features.note(Requirement::DurativeActions, xs[0].span);
                let spec = format!("{head} {}", xs[1].name().unwrap_or_default());
                self.err(
                    Diagnostic::error(
                        codes::UNSUPPORTED,
                        xs[0].span.to(xs[1].span),
                        format!("unsupported: `{spec}` time specifier (:durative-actions)"),
                    )
                    .with_label("temporal effect"),
                );
                None
            }
            _ => self.atom_in_effect(s).map(Effect::Add),
        }
    }

    fn atom_in_effect(&mut self, s: &Sexp) -> Option<Atom> {
        if s.as_list().is_none() {
            self.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    s.span,
                    format!("expected an atom `(p ...)`, found {}", s.describe()),
                )
                .with_label("expected an atom"),
            );
            return None;
        }
        self.atom(s)
    }

    /// Checks that `(total-cost)` refers to a declared function.
    fn total_cost_ref(&mut self, s: &Sexp) -> Option<FuncId> {
        match self.domain().find_func("total-cost") {
            Some(f) => Some(f),
            None => {
                self.err(
                    Diagnostic::error(
                        codes::UNDEFINED_FUNCTION,
                        s.span,
                        "undefined function `total-cost`",
                    )
                    .with_label("not declared in `:functions`")
                    .with_help("declare it: `(:functions (total-cost) - number)`"),
                );
                None
            }
        }
    }

    /// Reads a numeric expression: a number, a numeric fluent, or arithmetic over them.
    pub fn num_expr(&mut self, s: &Sexp) -> Option<NumExpr> {
        match &s.kind {
            SexpKind::Atom(AtomKind::Number, n) => match n.parse::<f64>() {
                Ok(x) => Some(NumExpr::Number(x)),
                Err(_) => {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            s.span,
                            format!("`{n}` is not a number"),
                        )
                        .with_label("not a number"),
                    );
                    None
                }
            },
            SexpKind::List(xs) if !xs.is_empty() => {
                let head = xs[0]
                    .as_atom()
                    .map(|(_, h)| h.to_string())
                    .unwrap_or_default();
                match head.as_str() {
                    "+" | "*" if xs.len() >= 2 => {
                        let parts: Option<Vec<NumExpr>> =
                            xs[1..].iter().map(|x| self.num_expr(x)).collect();
                        let parts = parts?;
                        Some(if head == "+" {
                            NumExpr::Add(parts)
                        } else {
                            NumExpr::Mul(parts)
                        })
                    }
                    "-" if xs.len() == 2 => Some(NumExpr::Neg(Box::new(self.num_expr(&xs[1])?))),
                    "-" | "/" if xs.len() == 3 => {
                        let a = self.num_expr(&xs[1]);
                        let b = self.num_expr(&xs[2]);
                        let (a, b) = (Box::new(a?), Box::new(b?));
                        Some(if head == "-" {
                            NumExpr::Sub(a, b)
                        } else {
                            NumExpr::Div(a, b)
                        })
                    }
                    "is-violated" if xs.len() == 2 && xs[1].name().is_some() => Some(
                        NumExpr::IsViolated(xs[1].name().unwrap_or_default().to_string()),
                    ),
                    "total-time" if xs.len() == 1 => Some(NumExpr::TotalTime),
                    _ => self.fluent(s, xs).map(|(f, a)| NumExpr::Fluent(f, a)),
                }
            }
            _ => {
                self.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        s.span,
                        format!(
                            "expected a number or a numeric fluent, found {}",
                            s.describe()
                        ),
                    )
                    .with_label("not a numeric expression"),
                );
                None
            }
        }
    }

    /// Reads a function application `(f t1 ... tn)`.
    pub fn fluent(&mut self, s: &Sexp, xs: &[Sexp]) -> Option<(FuncId, Vec<Term>)> {
        let Some(name) = xs[0].name() else {
            self.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    xs[0].span,
                    format!("expected a function name, found {}", xs[0].describe()),
                )
                .with_label("a function name goes here"),
            );
            return None;
        };
        let Some(f) = self.domain().find_func(name) else {
            let names: Vec<&str> = self
                .domain()
                .functions
                .iter()
                .map(|f| f.name.as_str())
                .collect();
            let help = did_you_mean(name, names.iter().copied()).unwrap_or_else(|| {
                format!(
                    "the domain's functions are: {}",
                    list_names(names.iter().copied(), 12)
                )
            });
            self.err(
                Diagnostic::error(
                    codes::UNDEFINED_FUNCTION,
                    xs[0].span,
                    format!("undefined function `{name}`"),
                )
                .with_label("not declared in `:functions`")
                .with_help(help),
            );
            return None;
        };
        let params = self.domain().func(f).params.clone();
        let name = name.to_string();
        let args = self.args("function", &name, &params, &xs[1..], s.span)?;
        Some((f, args))
    }

    /// Reads a PDDL3 constraint (`con-GD`).
    pub fn constraint(&mut self, s: &Sexp, in_preference: bool) -> Option<Constraint> {
        let Some(xs) = s.as_list() else {
            self.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    s.span,
                    format!(
                        "expected a constraint in parentheses, found {}",
                        s.describe()
                    ),
                )
                .with_label("expected `(always ...)`, `(sometime ...)`, ..."),
            );
            return None;
        };
        if xs.is_empty() {
            return Some(Constraint::And(Vec::new()));
        }
        self.features.note(Requirement::Constraints, s.span);
        let head = xs[0]
            .as_atom()
            .map(|(_, h)| h.to_string())
            .unwrap_or_default();
        let f = |r: &mut Self, i: usize| r.formula(&xs[i], Place::Condition);
        let num = |r: &mut Self, i: usize| -> Option<f64> {
            match xs[i].as_atom() {
                Some((AtomKind::Number, n)) => n.parse().ok(),
                _ => {
                    r.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            xs[i].span,
                            format!("expected a number, found {}", xs[i].describe()),
                        )
                        .with_label("a time bound goes here"),
                    );
                    None
                }
            }
        };
        let arity = |r: &mut Self, n: usize, shape: &str| r.expect_args(s, xs, n, shape);
        match head.as_str() {
            "and" => Some(Constraint::And(
                xs[1..]
                    .iter()
                    .filter_map(|x| self.constraint(x, in_preference))
                    .collect(),
            )),
            "forall" => {
                if !arity(self, 2, "(forall (?x - type) constraint)") {
                    return None;
                }
                let vs = xs[1].as_list().unwrap_or(&[]);
                let params = self.params(vs);
                let body = self.scoped(&params, |r| r.constraint(&xs[2], in_preference))?;
                Some(Constraint::Forall(params, Box::new(body)))
            }
            "preference" => {
                self.features.note(Requirement::Preferences, xs[0].span);
                if in_preference {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            xs[0].span,
                            "a preference cannot hold another preference",
                        )
                        .with_label("nested preference")
                        .with_help("write the inner constraint without `preference`"),
                    );
                    return None;
                }
                let (name, body) = match xs.len() {
                    2 => (None, &xs[1]),
                    3 if xs[1].name().is_some() => (xs[1].name().map(str::to_string), &xs[2]),
                    _ => {
                        self.err(
                            Diagnostic::error(
                                codes::MALFORMED,
                                s.span,
                                "a preference is written `(preference name constraint)`",
                            )
                            .with_label("malformed preference"),
                        );
                        return None;
                    }
                };
                let body = self.constraint(body, true)?;
                Some(Constraint::Preference(name, Box::new(body)))
            }
            "at" if xs.len() == 3 && xs[1].name() == Some("end") => {
                Some(Constraint::AtEnd(f(self, 2)))
            }
            "always" => arity(self, 1, "(always φ)").then(|| Constraint::Always(f(self, 1))),
            "sometime" => arity(self, 1, "(sometime φ)").then(|| Constraint::Sometime(f(self, 1))),
            "at-most-once" => {
                arity(self, 1, "(at-most-once φ)").then(|| Constraint::AtMostOnce(f(self, 1)))
            }
            "within" => {
                if !arity(self, 2, "(within n φ)") {
                    return None;
                }
                let t = num(self, 1);
                let a = f(self, 2);
                Some(Constraint::Within(t?, a))
            }
            "sometime-after" => arity(self, 2, "(sometime-after φ ψ)").then(|| {
                let a = f(self, 1);
                Constraint::SometimeAfter(a, f(self, 2))
            }),
            "sometime-before" => arity(self, 2, "(sometime-before φ ψ)").then(|| {
                let a = f(self, 1);
                Constraint::SometimeBefore(a, f(self, 2))
            }),
            "always-within" => {
                if !arity(self, 3, "(always-within n φ ψ)") {
                    return None;
                }
                let t = num(self, 1);
                let a = f(self, 2);
                let b = f(self, 3);
                Some(Constraint::AlwaysWithin(t?, a, b))
            }
            "hold-during" => {
                if !arity(self, 3, "(hold-during n1 n2 φ)") {
                    return None;
                }
                let a = num(self, 1);
                let b = num(self, 2);
                let c = f(self, 3);
                Some(Constraint::HoldDuring(a?, b?, c))
            }
            "hold-after" => {
                if !arity(self, 2, "(hold-after n φ)") {
                    return None;
                }
                let t = num(self, 1);
                let a = f(self, 2);
                Some(Constraint::HoldAfter(t?, a))
            }
            _ => {
                let ops = [
                    "always",
                    "sometime",
                    "within",
                    "at-most-once",
                    "sometime-after",
                    "sometime-before",
                    "always-within",
                    "hold-during",
                    "hold-after",
                    "at end",
                    "forall",
                    "preference",
                    "and",
                ];
                let help = did_you_mean(&head, ops.iter().copied())
                    .unwrap_or_else(|| format!("the constraint operators are: {}", ops.join(", ")));
                self.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        xs[0].span,
                        format!("`{head}` is not a PDDL3 constraint operator"),
                    )
                    .with_label("expected a trajectory operator")
                    .with_help(help),
                );
                None
            }
        }
    }
}

fn is_connective(h: &str) -> bool {
    matches!(h, "and" | "or" | "not" | "imply" | "forall" | "exists")
}

/// `(at start φ)`, `(at end φ)`, `(over all φ)`: a durative action's time specifier, unless the
/// domain has a predicate `at` of arity 2 and `start`/`end` names one of its objects.
fn is_time_specifier(xs: &[Sexp], names: &Names<'_>) -> bool {
    let (Some(h), Some(w)) = (
        xs.first().and_then(Sexp::name),
        xs.get(1).and_then(Sexp::name),
    ) else {
        return false;
    };
    if xs.len() != 3 {
        return false;
    }
    match (h, w) {
        ("over", "all") => true,
        ("at", "start" | "end") => {
            let at_pred = names
                .domain
                .find_pred("at")
                .is_some_and(|p| names.domain.pred(p).params.len() == 2);
            !(at_pred && names.find_object(w).is_some())
        }
        _ => false,
    }
}
