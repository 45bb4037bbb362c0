//! Resolving a spec's AST against the task and the scene.

use super::eval::{StaticEval, Tri};
use crate::diag::{Diagnostic, Diagnostics, Span, codes, did_you_mean, list_names};
use crate::front::spec::ast::{self, FormulaKind};
use crate::ir::scene::{AttrValue, Scene};
use crate::ir::spec::{
    AttrTest, Body, CmpOp, Loc, Operand, Quant, Reading, SFormula, Source, Spec, SpecConstraint,
};
use crate::ir::{Atom, FormulaDisplay, Param, Task, Term, TypeId, TypeSpec};

/// Checks a spec against a task and a scene. Every mistake goes to `diags`; the spec comes
/// back when there is none.
pub fn check_spec(
    task: &Task,
    scene: &Scene,
    spec: &ast::SpecAst,
    diags: &mut Diagnostics,
) -> Option<Spec> {
    let errors_before = diags.error_count();
    let ctx = StaticEval::new(task, scene);
    let mut r = Resolver {
        task,
        scene,
        ctx: &ctx,
        diags,
        vars: Vec::new(),
    };
    let mut out = Vec::new();
    let mut labels: std::collections::HashMap<&str, Span> = Default::default();
    for st in &spec.statements {
        if let Some(l) = &st.label {
            if let Some(first) = labels.get(l.name.as_str()) {
                r.diags.push(
                    Diagnostic::error(
                        codes::DUPLICATE,
                        l.span,
                        format!("the label `{}` is used twice", l.name),
                    )
                    .with_label("used again here")
                    .with_secondary(*first, "first used here")
                    .with_help("give each constraint its own label"),
                );
            } else {
                labels.entry(&l.name).or_insert(l.span);
            }
        }
        let before = r.diags.error_count();
        let c = r.statement(st);
        if r.diags.error_count() == before {
            r.after_checks(st, &c);
            out.push(c);
        }
    }
    (diags.error_count() == errors_before).then_some(Spec { constraints: out })
}

struct Resolver<'a, 'c> {
    task: &'a Task,
    scene: &'a Scene,
    ctx: &'c StaticEval<'a>,
    diags: &'c mut Diagnostics,
    vars: Vec<Param>,
}

/// What an argument turned out to be.
enum Arg {
    Obj(Term, TypeSpec),
    Value(AttrValue),
    Attr(String, Term),
}

impl Resolver<'_, '_> {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn fd(&self) -> FormulaDisplay<'_> {
        FormulaDisplay::for_task(self.task)
    }

    fn statement(&mut self, st: &ast::Statement) -> SpecConstraint {
        self.vars.clear();
        let prefix: Vec<Quant> = st.prefix.iter().map(|q| self.quant(q)).collect();
        let body = self.body(&st.body);
        // A prefix variable the constraint never reads: the statement repeats without
        // depending on it, which is rarely what was meant (a misspelt use of it is).
        let mut used = std::collections::HashSet::new();
        let filters = st.prefix.iter().filter(|q| q.filter.is_some()).count();
        for f in st.body_formulas().skip(filters) {
            formula_vars(f, &mut used);
        }
        if let ast::Body::Forbid { action, .. } = &st.body {
            action.args.iter().for_each(|t| term_vars(t, &mut used));
        }
        for (i, q) in st.prefix.iter().enumerate() {
            // A later quantifier's filter may read it (its own filter does not count: the
            // constraint would still not depend on which one it is).
            let mut here = used.clone();
            for later in &st.prefix[i + 1..] {
                if let Some(f) = &later.filter {
                    formula_vars(f, &mut here);
                }
            }
            self.unread(&q.binders, &here, "not used in the constraint", |v| {
                format!("the constraint repeats for every `{v}` without depending on it: use `{v}` in it, or drop it")
            });
        }
        SpecConstraint {
            label: st.label.as_ref().map(|l| l.name.clone()),
            prefix,
            body,
            source: Source::Spec,
            soft: false,
            loc: Loc(Some(st.span)),
        }
    }

    fn body(&mut self, b: &ast::Body) -> Body {
        use ast::Body as B;
        match b {
            B::Goal(f) => Body::Goal(self.formula(f)),
            B::Always(f) => Body::Always(self.formula(f)),
            B::Never(f) => Body::Never(self.formula(f)),
            B::Sometime(f) => Body::Sometime(self.formula(f)),
            B::AtMostOnce(f) => Body::AtMostOnce(self.formula(f)),
            B::AtEnd(f) => Body::AtEnd(self.formula(f)),
            B::SometimeBefore(a, b) => Body::SometimeBefore(self.formula(a), self.formula(b)),
            B::SometimeAfter(a, b) => Body::SometimeAfter(self.formula(a), self.formula(b)),
            B::Within(n, f) => Body::Within(self.steps(n), self.formula(f)),
            B::AlwaysWithin(n, a, b) => {
                Body::AlwaysWithin(self.steps(n), self.formula(a), self.formula(b))
            }
            B::HoldDuring(a, b, f) => {
                let (x, y) = (self.steps(a), self.steps(b));
                if y < x {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            b.span,
                            "`hold-during` ends before it starts",
                        )
                        .with_label(format!("{y} is less than {x}"))
                        .with_help("write `hold-during FROM TO φ` with FROM <= TO"),
                    );
                }
                Body::HoldDuring(x, y, self.formula(f))
            }
            B::HoldAfter(n, f) => Body::HoldAfter(self.steps(n), self.formula(f)),
            B::Forbid {
                action,
                filter,
                condition,
            } => self.forbid(action, filter.as_ref(), condition.as_ref()),
        }
    }

    /// A step count: a whole number, not negative.
    fn steps(&mut self, n: &ast::Number) -> u64 {
        if let Some(i) = n.int {
            return i;
        }
        let (msg, label) = if n.value < 0.0 {
            ("a step count must not be negative", "negative")
        } else if n.value.fract() != 0.0 {
            ("a step count must be a whole number", "not an integer")
        } else {
            (
                "this step count is too large: at most 18446744073709551615",
                "too large",
            )
        };
        self.err(
            Diagnostic::error(codes::MALFORMED, n.span, msg)
                .with_label(label)
                .with_help("castl counts time in plan steps: 0, 1, 2, ..."),
        );
        0
    }

    fn forbid(
        &mut self,
        action: &ast::App,
        filter: Option<&ast::Formula>,
        condition: Option<&(Reading, ast::Formula)>,
    ) -> Body {
        let d = &self.task.domain;
        let names: Vec<&str> = d.actions.iter().map(|a| a.name.as_str()).collect();
        let Some(aid) = d.find_action(&action.name.name) else {
            let dym = did_you_mean(&action.name.name, names.iter().copied())
                .map(|s| format!("{s} "))
                .unwrap_or_default();
            self.err(
                Diagnostic::error(
                    codes::UNDEFINED_ACTION,
                    action.name.span,
                    format!("undefined action `{}`", action.name.name),
                )
                .with_label("no action of this name in the domain")
                .with_help(format!(
                    "{dym}The domain's actions are: {}",
                    list_names(names.iter().copied(), 20)
                )),
            );
            return Body::Implication {
                action: crate::ir::ActionId(0),
                args: vec![],
                params: vec![],
                filter: None,
                condition: None,
            };
        };
        let a = d.action(aid);
        let sig = |s: &Self| {
            format!(
                "`{}` takes {} argument{}: {}",
                a.name,
                a.params.len(),
                if a.params.len() == 1 { "" } else { "s" },
                s.fd().params(&a.params)
            )
        };
        if action.args.len() != a.params.len() {
            let msg = format!(
                "action `{}` takes {} argument{}, but {} {} given",
                a.name,
                a.params.len(),
                if a.params.len() == 1 { "" } else { "s" },
                action.args.len(),
                if action.args.len() == 1 {
                    "was"
                } else {
                    "were"
                }
            );
            let help = sig(self);
            self.err(
                Diagnostic::error(codes::WRONG_ARITY, action.span, msg)
                    .with_label("wrong number of arguments")
                    .with_help(format!(
                        "{help}; write a variable such as `?x` for any value"
                    )),
            );
            return Body::Implication {
                action: aid,
                args: vec![],
                params: vec![],
                filter: None,
                condition: None,
            };
        }
        let mut args = Vec::new();
        let mut params: Vec<Param> = Vec::new();
        for (t, p) in action.args.iter().zip(&a.params) {
            match t {
                ast::Term::Var(v) => {
                    if let Some(ty) = self.var_type(&v.name) {
                        if !d.specs_overlap(&ty, &p.ty) {
                            self.wrong_type(t.span(), &v.name, &ty, &p.name, &a.name, &p.ty);
                        }
                    } else if let Some(q) = params.iter().find(|q| q.name == v.name) {
                        if !d.specs_overlap(&q.ty, &p.ty) {
                            let qt = q.ty.clone();
                            self.wrong_type(t.span(), &v.name, &qt, &p.name, &a.name, &p.ty);
                        }
                    } else {
                        // A new variable that looks like a bound one is most likely a slip:
                        // it matches any object instead.
                        if let Some(b) = self.vars.iter().find(|b| lookalike(&b.name, &v.name)) {
                            let bound = b.name.clone();
                            self.diags.push(
                                Diagnostic::warning(
                                    codes::LOOKALIKE_VARIABLE,
                                    v.span,
                                    format!(
                                        "`{}` is a new variable: it matches any `{}`, not the bound `{bound}`",
                                        v.name,
                                        d.spec_name(&p.ty)
                                    ),
                                )
                                .with_label("any object here")
                                .with_help(format!(
                                    "write `{bound}` to mean the quantified one; if another variable is meant, give it a name unlike `{bound}`"
                                )),
                            );
                        }
                        params.push(Param {
                            name: v.name.clone(),
                            ty: p.ty.clone(),
                        });
                    }
                    args.push(Term::Var(v.name.clone()));
                }
                ast::Term::Name(n) => match self.task.find_object(&n.name) {
                    Some(o) => {
                        let ty = self.task.object(o).ty.clone();
                        if !d.spec_within(&ty, &p.ty) {
                            self.wrong_type(n.span, &n.name, &ty, &p.name, &a.name, &p.ty);
                        }
                        args.push(Term::Obj(o));
                    }
                    None => {
                        self.undefined_object(n);
                    }
                },
                other => {
                    self.err(
                        Diagnostic::error(
                            codes::MALFORMED,
                            other.span(),
                            "an action's argument is an object or a variable",
                        )
                        .with_label("not an object or a variable")
                        .with_help(sig(self)),
                    );
                }
            }
        }
        let n = self.vars.len();
        self.vars.extend(params.iter().cloned());
        let filter = filter.map(|f| self.static_formula(f));
        let condition = condition.map(|(r, f)| (*r, self.formula(f)));
        self.vars.truncate(n);
        Body::Implication {
            action: aid,
            args,
            params,
            filter,
            condition,
        }
    }

    fn wrong_type(
        &mut self,
        span: Span,
        what: &str,
        ty: &TypeSpec,
        param: &str,
        of: &str,
        want: &TypeSpec,
    ) {
        let d = &self.task.domain;
        let msg = format!(
            "`{what}` is of type `{}`, but `{param}` of `{of}` must be `{}`",
            d.spec_name(ty),
            d.spec_name(want)
        );
        let help = format!("pass an argument of type `{}`", d.spec_name(want));
        let label = format!("of type `{}`", d.spec_name(ty));
        self.err(
            Diagnostic::error(codes::WRONG_TYPE, span, msg)
                .with_label(label)
                .with_help(help),
        );
    }

    fn undefined_object(&mut self, n: &ast::Ident) {
        let names: Vec<&str> = self.task.objects().map(|(_, o)| o.name.as_str()).collect();
        let help = did_you_mean(&n.name, names.iter().copied()).unwrap_or_else(|| {
            format!(
                "the problem's objects are: {}",
                list_names(names.iter().copied(), 12)
            )
        });
        self.err(
            Diagnostic::error(
                codes::UNDEFINED_OBJECT,
                n.span,
                format!("undefined object `{}`", n.name),
            )
            .with_label("no object or constant of this name")
            .with_help(help),
        );
    }

    fn var_type(&self, v: &str) -> Option<TypeSpec> {
        self.vars
            .iter()
            .rev()
            .find(|p| p.name == v)
            .map(|p| p.ty.clone())
    }

    fn type_named(&mut self, t: &ast::Ident) -> TypeId {
        if let Some(id) = self.task.domain.find_type(&t.name) {
            return id;
        }
        let names: Vec<&str> = self
            .task
            .domain
            .types
            .iter()
            .map(|t| t.name.as_str())
            .collect();
        let help = did_you_mean(&t.name, names.iter().copied()).unwrap_or_else(|| {
            format!(
                "the domain's types are: {}",
                list_names(names.iter().copied(), 12)
            )
        });
        self.err(
            Diagnostic::error(
                codes::UNDEFINED_TYPE,
                t.span,
                format!("undefined type `{}`", t.name),
            )
            .with_label("not a type of the domain")
            .with_help(help),
        );
        TypeId::OBJECT
    }

    /// Binds a quantifier's variables (they stay bound; the caller truncates).
    fn quant(&mut self, q: &ast::Quant) -> Quant {
        let mut params = Vec::new();
        for b in &q.binders {
            let ty = match &b.ty {
                Some(t) => TypeSpec(vec![self.type_named(t)]),
                None => TypeSpec::object(),
            };
            if params.iter().any(|p: &Param| p.name == b.var.name) {
                self.err(
                    Diagnostic::error(
                        codes::DUPLICATE,
                        b.var.span,
                        format!("the variable `{}` is bound twice here", b.var.name),
                    )
                    .with_label("bound again")
                    .with_help("give each variable its own name"),
                );
                continue;
            }
            params.push(Param {
                name: b.var.name.clone(),
                ty,
            });
        }
        self.vars.extend(params.iter().cloned());
        let filter = q.filter.as_ref().map(|f| Box::new(self.static_formula(f)));
        let quant = Quant { params, filter };
        // A quantifier over nothing, when that does not depend on the variables around it.
        if !self.diags.has_errors() && !mentions_outer(&quant) {
            self.ctx.reset_budget();
            if self.ctx.count_capped(&quant, &Vec::new()) == Some(0) {
                let what = if quant.filter.is_some() {
                    "no object passes this filter"
                } else {
                    "the type has no objects"
                };
                self.diags.push(
                    Diagnostic::warning(
                        codes::EMPTY_QUANTIFIER,
                        q.span,
                        "this quantifier ranges over no object",
                    )
                    .with_label(what)
                    .with_help("check the filter's attribute values and the variables' types"),
                );
            }
        }
        quant
    }

    fn scoped_quant(&mut self, q: &ast::Quant, body: &ast::Formula) -> (Quant, SFormula) {
        let n = self.vars.len();
        let quant = self.quant(q);
        let b = self.formula(body);
        self.vars.truncate(n);
        (quant, b)
    }

    /// A filter: a formula that must be decidable at compile time.
    fn static_formula(&mut self, f: &ast::Formula) -> SFormula {
        let sf = self.formula(f);
        if let Some(p) = first_fluent(self.ctx, &sf) {
            let name = self.task.domain.pred(p).name.clone();
            self.err(
                Diagnostic::error(codes::NOT_STATIC, f.span, format!("this filter tests `{name}`, which the plan changes"))
                    .with_label("a `where` filter is evaluated at compile time")
                    .with_help(format!("test attributes, `=`, or predicates no action changes here; move `{name}` into the constraint's formula (e.g. after `unless`)")),
            );
        }
        sf
    }

    fn formula(&mut self, f: &ast::Formula) -> SFormula {
        match &f.kind {
            FormulaKind::True => SFormula::True,
            FormulaKind::False => SFormula::False,
            FormulaKind::Atom(app) => self.atom(app),
            FormulaKind::Cmp(a, op, b) => self.cmp(a, *op, b, f.span),
            FormulaKind::Not(x) => SFormula::Not(Box::new(self.formula(x))),
            FormulaKind::And(xs) => SFormula::And(xs.iter().map(|x| self.formula(x)).collect()),
            FormulaKind::Or(xs) => SFormula::Or(xs.iter().map(|x| self.formula(x)).collect()),
            FormulaKind::Implies(a, b) => {
                SFormula::Imply(Box::new(self.formula(a)), Box::new(self.formula(b)))
            }
            FormulaKind::Forall(q, b) => {
                self.unread_binders(q, b);
                let (q, b) = self.scoped_quant(q, b);
                SFormula::Forall(q, Box::new(b))
            }
            FormulaKind::Exists(q, b) => {
                self.unread_binders(q, b);
                let (q, b) = self.scoped_quant(q, b);
                SFormula::Exists(q, Box::new(b))
            }
        }
    }

    /// W0203 for a variable of a quantifier inside a formula that its body never reads (its
    /// own filter does not count, as for a statement's prefix): the formula does not depend on
    /// it, and castl grounds it once (a slip, such as a misspelt use, is the likely cause).
    fn unread_binders(&mut self, q: &ast::Quant, body: &ast::Formula) {
        let mut used = std::collections::HashSet::new();
        formula_vars(body, &mut used);
        self.unread(&q.binders, &used, "not used in the formula it binds", |v| {
            format!("the formula does not depend on `{v}`: use `{v}` in it, or drop it")
        });
    }

    /// W0203 at each of `binders` that `used` does not name, with `label` and the help
    /// `help(variable)`.
    fn unread(
        &mut self,
        binders: &[ast::Binder],
        used: &std::collections::HashSet<&str>,
        label: &str,
        help: impl Fn(&str) -> String,
    ) {
        for b in binders {
            if !used.contains(b.var.name.as_str()) {
                self.diags.push(
                    Diagnostic::warning(
                        codes::UNUSED_VARIABLE,
                        b.var.span,
                        format!("`{}` is bound but never used", b.var.name),
                    )
                    .with_label(label)
                    .with_help(help(&b.var.name)),
                );
            }
        }
    }

    fn is_attribute(&self, name: &str) -> bool {
        self.scene.attrs.values().any(|m| m.contains_key(name))
    }

    fn atom(&mut self, app: &ast::App) -> SFormula {
        let name = &app.name.name;
        let pred = self.task.domain.find_pred(name);
        let attr = self.is_attribute(name);
        match (pred, attr) {
            (Some(_), true) => {
                self.err(
                    Diagnostic::error(codes::AMBIGUOUS, app.name.span, format!("`{name}` is both a predicate of the domain and an attribute of the scene"))
                        .with_label("ambiguous")
                        .with_help("rename the attribute in the scene file"),
                );
                SFormula::True
            }
            (Some(p), false) => {
                let params = self.task.domain.pred(p).params.clone();
                if app.args.len() != params.len() {
                    let sig = if params.is_empty() {
                        "no arguments".to_string()
                    } else {
                        self.fd().params(&params)
                    };
                    self.err(
                        Diagnostic::error(
                            codes::WRONG_ARITY,
                            app.span,
                            format!(
                                "predicate `{name}` takes {} argument{}, but {} {} given",
                                params.len(),
                                if params.len() == 1 { "" } else { "s" },
                                app.args.len(),
                                if app.args.len() == 1 { "was" } else { "were" }
                            ),
                        )
                        .with_label("wrong number of arguments")
                        .with_help(format!("`{name}` takes: {sig}")),
                    );
                    return SFormula::True;
                }
                let mut args = Vec::new();
                for (t, p) in app.args.iter().zip(&params) {
                    match self.arg(t) {
                        Some(Arg::Obj(term, ty)) => {
                            let d = &self.task.domain;
                            let fits = match term {
                                Term::Obj(_) => d.spec_within(&ty, &p.ty),
                                Term::Var(_) => d.specs_overlap(&ty, &p.ty),
                            };
                            if !fits {
                                let shown = match &term {
                                    Term::Var(v) => v.clone(),
                                    Term::Obj(o) => self.task.object(*o).name.clone(),
                                };
                                self.wrong_type(t.span(), &shown, &ty, &p.name, name, &p.ty);
                            }
                            args.push(term);
                        }
                        Some(_) => match t {
                            ast::Term::Name(n) => self.undefined_object(n),
                            _ => self.err(
                                Diagnostic::error(
                                    codes::MALFORMED,
                                    t.span(),
                                    format!(
                                        "an argument of `{name}` must be an object or a variable"
                                    ),
                                )
                                .with_label("not an object or a variable")
                                .with_help(format!(
                                    "`{name}` takes: {}",
                                    self.fd().params(&params)
                                )),
                            ),
                        },
                        None => {}
                    }
                }
                if args.len() != params.len() {
                    return SFormula::True;
                }
                SFormula::Atom(Atom { pred: p, args })
            }
            (None, true) => self.attribute_test(app),
            (None, false) => {
                let mut names: Vec<&str> = self
                    .task
                    .domain
                    .predicates
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                let attrs = self.scene.attribute_names();
                names.extend(attrs.iter().copied());
                let dym = did_you_mean(name, names.iter().copied());
                let preds: Vec<&str> = self
                    .task
                    .domain
                    .predicates
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                let listing = format!(
                    "the domain's predicates are: {}",
                    list_names(preds.iter().copied(), 15)
                );
                let listing = if attrs.is_empty() {
                    listing
                } else {
                    format!(
                        "{listing}; the scene's attributes: {}",
                        list_names(attrs.iter().copied(), 10)
                    )
                };
                let help = match dym {
                    Some(d) => format!("{d} ({listing})"),
                    None => listing,
                };
                self.err(
                    Diagnostic::error(
                        codes::UNDEFINED_PREDICATE,
                        app.name.span,
                        format!("undefined predicate `{name}`"),
                    )
                    .with_label("neither a predicate of the domain nor an attribute of the scene")
                    .with_help(help),
                );
                for t in &app.args {
                    self.arg(t);
                }
                SFormula::True
            }
        }
    }

    /// `heavy(?b)` (a boolean attribute) or `has(?r, bed)` (a list attribute holds a value).
    fn attribute_test(&mut self, app: &ast::App) -> SFormula {
        let name = app.name.name.clone();
        let of = match app.args.first().map(|t| self.arg(t)) {
            Some(Some(Arg::Obj(t, _))) => t,
            Some(None) => return SFormula::True,
            _ => {
                self.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        app.span,
                        format!("the attribute `{name}` is tested on an object: `{name}(?x)`"),
                    )
                    .with_label("no object here"),
                );
                return SFormula::True;
            }
        };
        let values = self.scene.values_of(&name);
        let is_list = self
            .scene
            .attrs
            .values()
            .any(|m| matches!(m.get(&name), Some(AttrValue::List(_))));
        match app.args.len() {
            1 => {
                if !values.iter().all(|v| matches!(v, AttrValue::Bool(_))) {
                    let shown: Vec<String> = values.iter().map(|v| v.show()).collect();
                    self.err(
                        Diagnostic::error(
                            codes::ATTRIBUTE_VALUE,
                            app.span,
                            format!(
                                "`{name}` is not a boolean attribute, so it cannot stand alone"
                            ),
                        )
                        .with_label("test its value instead")
                        .with_help(format!(
                            "compare it: `{name}(?x) = v`; its values are: {}",
                            list_names(shown.iter().map(String::as_str), 10)
                        )),
                    );
                }
                SFormula::Attr(AttrTest::Flag { attr: name, of })
            }
            2 => {
                let value = match self.arg(&app.args[1]) {
                    Some(Arg::Value(v)) => v,
                    Some(Arg::Obj(Term::Obj(o), _)) => {
                        AttrValue::Str(self.task.object(o).name.clone())
                    }
                    _ => {
                        self.err(
                            Diagnostic::error(
                                codes::MALFORMED,
                                app.args[1].span(),
                                format!("the second argument of `{name}` is a value"),
                            )
                            .with_label("not a value"),
                        );
                        return SFormula::True;
                    }
                };
                if !is_list {
                    self.err(
                        Diagnostic::error(codes::ATTRIBUTE_VALUE, app.span, format!("`{name}` is not a list attribute, so `{name}(x, v)` cannot test membership"))
                            .with_label("not a list")
                            .with_help(format!("compare it: `{name}(x) = v`")),
                    );
                }
                self.check_value_occurs(&name, &value, app.args[1].span());
                SFormula::Attr(AttrTest::Has {
                    attr: name,
                    of,
                    value,
                })
            }
            n => {
                self.err(
                    Diagnostic::error(codes::WRONG_ARITY, app.span, format!("the attribute `{name}` takes 1 argument (or 2 to test a list), but {n} were given"))
                        .with_label("wrong number of arguments"),
                );
                SFormula::True
            }
        }
    }

    fn check_value_occurs(&mut self, attr: &str, value: &AttrValue, span: Span) {
        let values = self.scene.values_of(attr);
        if values.is_empty() || values.contains(&value) {
            return;
        }
        let kinds_match = values
            .iter()
            .any(|v| std::mem::discriminant(*v) == std::mem::discriminant(value));
        let shown: Vec<String> = values.iter().map(|v| v.show()).collect();
        let listing = list_names(shown.iter().map(String::as_str), 12);
        if !kinds_match {
            self.err(
                Diagnostic::error(
                    codes::ATTRIBUTE_VALUE,
                    span,
                    format!(
                        "`{attr}` is compared with {}, but its values are {}",
                        value.kind(),
                        values[0].kind()
                    ),
                )
                .with_label(format!("{} here", value.kind()))
                .with_help(format!("`{attr}` takes: {listing}")),
            );
        } else if matches!(value, AttrValue::Str(_)) {
            let dym = match value {
                AttrValue::Str(s) => did_you_mean(s, shown.iter().map(String::as_str))
                    .map(|d| format!("{d} "))
                    .unwrap_or_default(),
                _ => String::new(),
            };
            self.err(
                Diagnostic::error(
                    codes::ATTRIBUTE_VALUE,
                    span,
                    format!("no object has `{attr}` = {}", value.show()),
                )
                .with_label("a value the attribute never takes")
                .with_help(format!("{dym}`{attr}` takes: {listing}")),
            );
        }
    }

    /// Resolves a term: a bound variable, an object, an attribute application or a value.
    fn arg(&mut self, t: &ast::Term) -> Option<Arg> {
        match t {
            ast::Term::Var(v) => match self.var_type(&v.name) {
                Some(ty) => Some(Arg::Obj(Term::Var(v.name.clone()), ty)),
                None => {
                    let names: Vec<&str> = self.vars.iter().map(|p| p.name.as_str()).collect();
                    let help = did_you_mean(&v.name, names.iter().copied()).unwrap_or_else(|| {
                        if names.is_empty() {
                            "no variable is bound here: bind it with `forall ?x: type .`, `exists ?x: type .`, or in a `forbid` action pattern".to_string()
                        } else {
                            format!("the variables bound here are: {}", names.join(" "))
                        }
                    });
                    self.err(
                        Diagnostic::error(
                            codes::UNDEFINED_VARIABLE,
                            v.span,
                            format!("unbound variable `{}`", v.name),
                        )
                        .with_label("not bound by any quantifier or action pattern")
                        .with_help(help),
                    );
                    None
                }
            },
            ast::Term::Name(n) => match self.task.find_object(&n.name) {
                Some(o) => Some(Arg::Obj(Term::Obj(o), self.task.object(o).ty.clone())),
                None => Some(Arg::Value(AttrValue::Str(n.name.clone()))),
            },
            ast::Term::Number(n) => Some(Arg::Value(AttrValue::Num(n.value))),
            ast::Term::Str(s, _) => Some(Arg::Value(AttrValue::Str(s.to_lowercase()))),
            ast::Term::App(a) => {
                let name = a.name.name.clone();
                if !self.is_attribute(&name) {
                    let attrs = self.scene.attribute_names();
                    let help = if attrs.is_empty() {
                        "no scene was given, or it has no attributes: pass `--scene FILE`"
                            .to_string()
                    } else {
                        did_you_mean(&name, attrs.iter().copied()).unwrap_or_else(|| {
                            format!(
                                "the scene's attributes are: {}",
                                list_names(attrs.iter().copied(), 12)
                            )
                        })
                    };
                    let what = if self.task.domain.find_pred(&name).is_some() {
                        " (it is a predicate: write it as a formula, not compared)"
                    } else {
                        ""
                    };
                    self.err(
                        Diagnostic::error(
                            codes::UNKNOWN_ATTRIBUTE,
                            a.name.span,
                            format!("unknown attribute `{name}`{what}"),
                        )
                        .with_label("no object of the scene has this attribute")
                        .with_help(help),
                    );
                    return None;
                }
                if a.args.len() != 1 {
                    self.err(
                        Diagnostic::error(
                            codes::WRONG_ARITY,
                            a.span,
                            format!(
                                "the attribute `{name}` takes one object, but {} {} given",
                                a.args.len(),
                                if a.args.len() == 1 { "was" } else { "were" }
                            ),
                        )
                        .with_label("wrong number of arguments")
                        .with_help(format!("write `{name}(?x)`")),
                    );
                    return None;
                }
                match self.arg(&a.args[0])? {
                    Arg::Obj(term, _) => Some(Arg::Attr(name, term)),
                    _ => {
                        if let ast::Term::Name(n) = &a.args[0] {
                            self.undefined_object(n);
                        } else {
                            self.err(
                                Diagnostic::error(
                                    codes::MALFORMED,
                                    a.args[0].span(),
                                    format!("`{name}` is an attribute of an object"),
                                )
                                .with_label("not an object"),
                            );
                        }
                        None
                    }
                }
            }
        }
    }

    fn cmp(&mut self, a: &ast::Term, op: CmpOp, b: &ast::Term, span: Span) -> SFormula {
        let (x, y) = (self.arg(a), self.arg(b));
        let (Some(x), Some(y)) = (x, y) else {
            return SFormula::True;
        };
        match (x, y) {
            (Arg::Obj(s, _), Arg::Obj(t, _)) => {
                match op {
                    CmpOp::Eq => SFormula::Eq(s, t),
                    CmpOp::Ne => SFormula::Not(Box::new(SFormula::Eq(s, t))),
                    _ => {
                        self.err(
                        Diagnostic::error(codes::MALFORMED, span, format!("objects are compared with `=` or `!=`, not `{}`", op.symbol()))
                            .with_label("an ordering of objects")
                            .with_help("to order by an attribute, compare attributes: `size(?a) < size(?b)`"),
                    );
                        SFormula::True
                    }
                }
            }
            (Arg::Obj(..), Arg::Value(_)) | (Arg::Value(_), Arg::Obj(..)) => {
                let (value_term, obj_term) = if matches!(self.arg(a), Some(Arg::Value(_))) {
                    (a, b)
                } else {
                    (b, a)
                };
                let name = match value_term {
                    ast::Term::Name(n) => n.name.clone(),
                    other => format!("{other:?}"),
                };
                let _ = obj_term;
                self.err(
                    Diagnostic::error(
                        codes::UNDEFINED_OBJECT,
                        value_term.span(),
                        format!("`{name}` is not an object, so it cannot be compared with one"),
                    )
                    .with_label("not an object of the problem")
                    .with_help(format!(
                        "to test an attribute, compare it: `color(?x) = {name}`"
                    )),
                );
                SFormula::True
            }
            (Arg::Value(v), Arg::Value(w)) => {
                // Two constants: decided here; still a valid formula.
                if crate::ir::scene::compare(&v, op, &w) {
                    SFormula::True
                } else {
                    SFormula::False
                }
            }
            (l, r) => {
                let value_span =
                    |arg: &Arg, t: &ast::Term| matches!(arg, Arg::Value(_)).then(|| t.span());
                let attr_name = match (&l, &r) {
                    (Arg::Attr(n, _), _) | (_, Arg::Attr(n, _)) => n.clone(),
                    _ => String::new(),
                };
                for (arg, t) in [(&l, a), (&r, b)] {
                    if let (Arg::Value(v), Some(s)) = (arg, value_span(arg, t)) {
                        self.check_value_occurs(&attr_name, v, s);
                        if !matches!(op, CmpOp::Eq | CmpOp::Ne) && !matches!(v, AttrValue::Num(_)) {
                            self.err(
                                Diagnostic::error(
                                    codes::ATTRIBUTE_VALUE,
                                    s,
                                    format!(
                                        "`{}` orders numbers, but {} is {}",
                                        op.symbol(),
                                        v.show(),
                                        v.kind()
                                    ),
                                )
                                .with_label("not a number"),
                            );
                        }
                    }
                }
                let operand = |x: Arg| match x {
                    Arg::Attr(attr, of) => Operand::Attr { attr, of },
                    Arg::Value(v) => Operand::Value(v),
                    Arg::Obj(t, _) => Operand::Value(AttrValue::Str(match t {
                        Term::Var(v) => v,
                        Term::Obj(o) => self.task.object(o).name.clone(),
                    })),
                };
                let (left, right) = (operand(l), operand(r));
                SFormula::Attr(AttrTest::Compare { left, op, right })
            }
        }
    }

    /// Warnings and errors that need the resolved constraint: trivially true or false
    /// constraints, and `always φ` false in the initial state.
    /// Whether some match of an action pattern can be taken in some state, as far as the
    /// static facts tell.
    fn some_match_applies(
        &self,
        action: crate::ir::ActionId,
        args: &[crate::ir::Term],
        matches: &[super::eval::Binding],
    ) -> bool {
        let a = self.ctx.task.domain.action(action);
        matches.iter().any(|m| {
            let env: super::eval::Binding = a
                .params
                .iter()
                .zip(args)
                .filter_map(|(p, t)| {
                    let o = match t {
                        crate::ir::Term::Obj(o) => Some(*o),
                        crate::ir::Term::Var(v) => {
                            m.iter().rev().find(|(n, _)| n == v).map(|(_, o)| *o)
                        }
                    };
                    o.map(|o| (p.name.clone(), o))
                })
                .collect();
            self.ctx.precondition(&a.precondition, &env) != super::eval::Tri::False
        })
    }

    fn after_checks(&mut self, st: &ast::Statement, c: &SpecConstraint) {
        self.ctx.reset_budget();
        let Some(envs) = super::eval::prefix_bindings_capped(self.ctx, &c.prefix) else {
            return;
        };
        let label = c.label.as_ref().map_or_else(
            || format!("this `{}` constraint", st.body.keyword()),
            |l| format!("`{l}`"),
        );
        if envs.is_empty() {
            return; // the prefix already warned
        }
        let all = |r: &Self, f: &SFormula| -> Tri { agree(envs.iter().map(|e| r.ctx.eval(f, e))) };
        // The value of the first formula that satisfies the constraint outright, and the one
        // that violates it (for some classes no value of it alone does).
        let verdict: Option<(Tri, Option<Tri>)> = match &c.body {
            Body::Goal(_)
            | Body::Always(_)
            | Body::Sometime(_)
            | Body::AtEnd(_)
            | Body::Within(..)
            | Body::HoldDuring(..)
            | Body::HoldAfter(..) => Some((Tri::True, Some(Tri::False))),
            Body::Never(_) => Some((Tri::False, Some(Tri::True))),
            Body::AtMostOnce(_)
            | Body::SometimeBefore(..)
            | Body::SometimeAfter(..)
            | Body::AlwaysWithin(..) => Some((Tri::False, None)),
            Body::Implication { .. } => None,
        };
        if let Some((sat, viol)) = verdict {
            let f = c.body.formulas()[0];
            let mut v = all(self, f);
            // `always φ or not φ`: true (or false) in every state, whatever the plan.
            if v == Tri::Unknown && matches!(c.body, Body::Always(_) | Body::Never(_)) {
                let t: Vec<Tri> = envs
                    .iter()
                    .take(64)
                    .map(|e| self.ctx.truth_table(f, e))
                    .collect();
                if envs.len() <= 64 && t.iter().all(|x| *x == Tri::True) {
                    v = Tri::True;
                } else if envs.len() <= 64 && t.iter().all(|x| *x == Tri::False) {
                    v = Tri::False;
                }
            }
            if v == sat {
                self.diags.push(
                    Diagnostic::warning(
                        codes::TRIVIAL,
                        st.span,
                        format!("{label} is always satisfied once attributes are evaluated"),
                    )
                    .with_label("trivially true")
                    .with_help(
                        "check the attribute values and filters; as written it constrains nothing",
                    ),
                );
            } else if Some(v) == viol {
                self.diags.push(
                    Diagnostic::warning(
                        codes::TRIVIAL,
                        st.span,
                        format!("{label} can never be satisfied once attributes are evaluated"),
                    )
                    .with_label("trivially false")
                    .with_help("no plan satisfies it; check the attribute values and filters"),
                );
                return;
            }
        }
        if let Body::Implication {
            action,
            args,
            params,
            filter,
            condition,
        } = &c.body
        {
            // The matches, with the pattern's own variables bound: a condition may read them.
            let matches: Vec<super::eval::Binding> = envs
                .iter()
                .flat_map(|e| super::eval::ground_actions(self.ctx, params, filter.as_ref(), e))
                .collect();
            let n = matches.len();
            if n == 0 {
                self.diags.push(
                    Diagnostic::warning(
                        codes::EMPTY_QUANTIFIER,
                        st.span,
                        format!("{label} matches no ground action"),
                    )
                    .with_label("forbids nothing")
                    .with_help("check the pattern's objects and the filter"),
                );
            } else if n <= 10_000 && !self.some_match_applies(*action, args, &matches) {
                let schema = &self.ctx.task.domain.action(*action).name;
                self.diags.push(
                    Diagnostic::warning(
                        codes::NEVER_APPLICABLE,
                        st.span,
                        format!(
                            "{label} forbids only `{schema}` steps that no plan can take: the initial state's static facts rule out the precondition of all {n} of its matches"
                        ),
                    )
                    .with_label("forbids nothing")
                    .with_help(format!(
                        "check the pattern and its filter against `{schema}`'s precondition (a static fact it needs is false for every match); another action may be meant"
                    )),
                );
            } else if let Some((reading, cond)) = condition {
                let fold = |ctx: &StaticEval<'_>, f: &SFormula| -> Tri {
                    agree(matches.iter().map(|m| ctx.eval(f, m)))
                };
                let init = self.ctx.in_init();
                if *reading == Reading::Latched && fold(&init, cond) == Tri::True {
                    self.diags.push(
                        Diagnostic::warning(
                            codes::TRIVIAL,
                            st.span,
                            format!("the `until` condition of {label} already holds in the initial state"),
                        )
                        .with_label("forbids nothing")
                        .with_help("`until φ` releases the action once φ has held, and it holds from the start; if φ must hold when the action is taken, write `unless`"),
                    );
                    return;
                }
                match fold(self.ctx, cond) {
                    Tri::True => self.diags.push(
                        Diagnostic::warning(codes::TRIVIAL, st.span, format!("the condition of {label} always holds once attributes are evaluated"))
                            .with_label("forbids nothing"),
                    ),
                    Tri::False => self.diags.push(
                        Diagnostic::warning(codes::TRIVIAL, st.span, format!("the condition of {label} never holds once attributes are evaluated"))
                            .with_label("the action is simply forbidden")
                            .with_help("write `forbid ...` without a condition if that is what is meant"),
                    ),
                    Tri::Unknown => {}
                }
            }
        }
        // `always φ` (and `never φ`) must hold in the initial state; `sometime-before φ, ψ`
        // must not have φ there (nothing comes before the initial state).
        let (f, want) = match &c.body {
            Body::Always(f) => (f, Tri::True),
            Body::Never(f) => (f, Tri::False),
            Body::SometimeBefore(f, _) => (f, Tri::False),
            _ => return,
        };
        let init = self.ctx.in_init();
        for e in envs.iter().take(10_000) {
            let v = init.eval(f, e);
            if v != want && v != Tri::Unknown {
                let fd = self.fd();
                let binding = if e.is_empty() {
                    String::new()
                } else {
                    format!(
                        " for {}",
                        e.iter()
                            .map(|(n, o)| format!("{n} = {}", fd.object_name(*o)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                };
                let what = if want == Tri::True { "false" } else { "true" };
                let (message, caret) = if matches!(c.body, Body::SometimeBefore(..)) {
                    (
                        format!(
                            "the first formula of {label} holds in the initial state{binding}, so no plan can satisfy it"
                        ),
                        "true in the initial state, with nothing before it".to_string(),
                    )
                } else {
                    (
                        format!(
                            "{label} is {what} in the initial state{binding}, so no plan can satisfy it"
                        ),
                        format!("{what} in the initial state"),
                    )
                };
                self.diags.push(
                    Diagnostic::error(codes::UNSOLVABLE, st.span, message)
                        .with_label(caret)
                        .with_help(if matches!(c.body, Body::SometimeBefore(..)) {
                            "`sometime-before φ, ψ` needs ψ strictly before every state where φ holds, and no state comes before the initial one"
                        } else {
                            "a global constraint holds in every state, the initial one included; relax it or change the problem's `:init`"
                        }),
                );
                return;
            }
        }
    }
}

/// Whether a quantifier's filter mentions variables bound outside it.
fn mentions_outer(q: &Quant) -> bool {
    fn walk(f: &SFormula, bound: &mut Vec<String>) -> bool {
        let term = |t: &Term, bound: &Vec<String>| matches!(t, Term::Var(v) if !bound.contains(v));
        match f {
            SFormula::True | SFormula::False => false,
            SFormula::Atom(a) => a.args.iter().any(|t| term(t, bound)),
            SFormula::Eq(a, b) => term(a, bound) || term(b, bound),
            SFormula::Attr(t) => match t {
                AttrTest::Flag { of, .. } | AttrTest::Has { of, .. } => term(of, bound),
                AttrTest::Compare { left, right, .. } => [left, right]
                    .iter()
                    .any(|o| matches!(o, Operand::Attr { of, .. } if term(of, bound))),
            },
            SFormula::Not(x) => walk(x, bound),
            SFormula::And(xs) | SFormula::Or(xs) => xs.iter().any(|x| walk(x, bound)),
            SFormula::Imply(a, b) => walk(a, bound) || walk(b, bound),
            SFormula::Forall(q, x) | SFormula::Exists(q, x) => {
                let n = bound.len();
                bound.extend(q.params.iter().map(|p| p.name.clone()));
                let r = q.filter.as_ref().is_some_and(|f| walk(f, bound)) || walk(x, bound);
                bound.truncate(n);
                r
            }
        }
    }
    let mut bound: Vec<String> = q.params.iter().map(|p| p.name.clone()).collect();
    q.filter.as_ref().is_some_and(|f| walk(f, &mut bound))
}

/// The first fluent predicate a formula tests, if any.
fn first_fluent(ctx: &StaticEval<'_>, f: &SFormula) -> Option<crate::ir::PredId> {
    match f {
        SFormula::Atom(a) if ctx.is_fluent(a.pred) => Some(a.pred),
        SFormula::Not(x) => first_fluent(ctx, x),
        SFormula::And(xs) | SFormula::Or(xs) => xs.iter().find_map(|x| first_fluent(ctx, x)),
        SFormula::Imply(a, b) => first_fluent(ctx, a).or_else(|| first_fluent(ctx, b)),
        SFormula::Forall(q, x) | SFormula::Exists(q, x) => q
            .filter
            .as_ref()
            .and_then(|f| first_fluent(ctx, f))
            .or_else(|| first_fluent(ctx, x)),
        _ => None,
    }
}

/// The variables a formula mentions (bound or not), by name.
fn formula_vars<'f>(f: &'f ast::Formula, out: &mut std::collections::HashSet<&'f str>) {
    use ast::FormulaKind as K;
    match &f.kind {
        K::True | K::False => {}
        K::Atom(a) => a.args.iter().for_each(|t| term_vars(t, out)),
        K::Cmp(a, _, b) => {
            term_vars(a, out);
            term_vars(b, out);
        }
        K::Not(x) => formula_vars(x, out),
        K::And(xs) | K::Or(xs) => xs.iter().for_each(|x| formula_vars(x, out)),
        K::Implies(a, b) => {
            formula_vars(a, out);
            formula_vars(b, out);
        }
        K::Forall(q, x) | K::Exists(q, x) => {
            if let Some(g) = &q.filter {
                formula_vars(g, out);
            }
            formula_vars(x, out);
        }
    }
}

fn term_vars<'f>(t: &'f ast::Term, out: &mut std::collections::HashSet<&'f str>) {
    match t {
        ast::Term::Var(v) => {
            out.insert(v.name.as_str());
        }
        ast::Term::App(a) => a.args.iter().for_each(|x| term_vars(x, out)),
        ast::Term::Name(_) | ast::Term::Number(_) | ast::Term::Str(..) => {}
    }
}

/// Whether two different variable names look like one meant as the other: one is the other
/// with digits, `_` or `'` added (`?b`, `?b2`), or both are long and one letter apart
/// (`?block`, `?blok`). Short distinct names (`?x`, `?b`) are different variables.
fn lookalike(a: &str, b: &str) -> bool {
    if a == b {
        return false;
    }
    let (a, b) = (a.trim_start_matches('?'), b.trim_start_matches('?'));
    let suffix = |long: &str, short: &str| {
        !short.is_empty()
            && long.strip_prefix(short).is_some_and(|rest| {
                rest.chars()
                    .all(|c| c.is_ascii_digit() || c == '_' || c == '\'')
            })
    };
    suffix(a, b) || suffix(b, a) || (a.len() >= 4 && b.len() >= 4 && strsim::levenshtein(a, b) == 1)
}

/// `True` when every value is true, `False` when every one is false, else `Unknown`
/// (`True` for none at all, as before: callers skip empty sets).
fn agree(vals: impl Iterator<Item = Tri>) -> Tri {
    let (mut t, mut f, mut u) = (false, false, false);
    for v in vals {
        match v {
            Tri::True => t = true,
            Tri::False => f = true,
            Tri::Unknown => u = true,
        }
    }
    match (t, f, u) {
        (_, false, false) => Tri::True,
        (false, true, false) => Tri::False,
        _ => Tri::Unknown,
    }
}
