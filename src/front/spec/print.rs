//! Printing constraint specs: the AST as DSL text ([`to_dsl`]) or JSON ([`to_json`]), and the
//! checked IR back to an AST ([`unlower`]) so that a problem's PDDL3 constraints print as DSL.
//! The DSL output is canonical: one statement per line, `?x, ?y: t` binders, the fewest
//! parentheses that keep the meaning.

use super::ast::*;
use crate::diag::{FileId, Span};
use crate::ir::scene::AttrValue;
use crate::ir::spec::{self as ir, AttrTest, Operand, SFormula};
use crate::ir::{FormulaDisplay, Param, Task, Term as IrTerm, fmt_number};
use serde_json::{Map, Value, json};

/// A spec as DSL text.
pub fn to_dsl(spec: &SpecAst) -> String {
    let mut out = String::new();
    for st in &spec.statements {
        out.push_str(&statement_dsl(st));
        out.push('\n');
    }
    out
}

/// One statement as a DSL line.
pub fn statement_dsl(st: &Statement) -> String {
    let mut s = String::new();
    if let Some(l) = &st.label {
        s.push_str(&l.name);
        s.push_str(": ");
    }
    for q in &st.prefix {
        s.push_str("forall ");
        s.push_str(&quant_dsl(q));
        s.push_str(" . ");
    }
    let f = |x: &Formula| formula_dsl(x, 0);
    let n = |x: &Number| x.int.map_or_else(|| fmt_number(x.value), |i| i.to_string());
    let body = match &st.body {
        Body::Goal(x)
        | Body::Always(x)
        | Body::Never(x)
        | Body::Sometime(x)
        | Body::AtMostOnce(x)
        | Body::AtEnd(x) => {
            format!("{} {}", st.body.keyword(), f(x))
        }
        Body::SometimeBefore(a, b) | Body::SometimeAfter(a, b) => {
            format!("{} {}, {}", st.body.keyword(), f(a), f(b))
        }
        Body::Within(t, x) | Body::HoldAfter(t, x) => {
            format!("{} {} {}", st.body.keyword(), n(t), f(x))
        }
        Body::AlwaysWithin(t, a, b) => format!("always-within {} {}, {}", n(t), f(a), f(b)),
        Body::HoldDuring(a, b, x) => format!("hold-during {} {} {}", n(a), n(b), f(x)),
        Body::Forbid {
            action,
            filter,
            condition,
        } => {
            let mut s = format!("forbid {}", app_dsl(action, true));
            if let Some(w) = filter {
                s.push_str(&format!(" where {}", f(w)));
            }
            if let Some((r, c)) = condition {
                s.push_str(&format!(" {} {}", r.keyword(), f(c)));
            }
            s
        }
    };
    s.push_str(&body);
    s
}

fn quant_dsl(q: &Quant) -> String {
    let mut s = String::new();
    let mut i = 0;
    let bs = &q.binders;
    while i < bs.len() {
        let mut j = i;
        while j < bs.len()
            && bs[j].ty.as_ref().map(|t| &t.name) == bs[i].ty.as_ref().map(|t| &t.name)
        {
            j += 1;
        }
        if !s.is_empty() {
            s.push_str(", ");
        }
        let vars: Vec<&str> = bs[i..j].iter().map(|b| b.var.name.as_str()).collect();
        s.push_str(&vars.join(", "));
        if let Some(t) = &bs[i].ty {
            s.push_str(": ");
            s.push_str(&t.name);
        }
        i = j;
    }
    if let Some(w) = &q.filter {
        s.push_str(" where ");
        s.push_str(&formula_dsl(w, 0));
    }
    s
}

fn app_dsl(a: &App, parens_always: bool) -> String {
    if a.args.is_empty() && !parens_always {
        return a.name.name.clone();
    }
    let args: Vec<String> = a.args.iter().map(term_dsl).collect();
    format!("{}({})", a.name.name, args.join(", "))
}

fn term_dsl(t: &Term) -> String {
    match t {
        Term::Var(i) | Term::Name(i) => i.name.clone(),
        Term::Number(n) => fmt_number(n.value),
        Term::Str(s, _) => format!("{s:?}"),
        Term::App(a) => app_dsl(a, true),
    }
}

/// Precedence: 0 a whole formula, 1 inside `implies`'s left side, 2 inside `or`, 3 inside `and`,
/// 4 under `not`.
fn formula_dsl(f: &Formula, ctx: u8) -> String {
    let (prec, s) = match &f.kind {
        FormulaKind::True => (9, "true".to_string()),
        FormulaKind::False => (9, "false".to_string()),
        FormulaKind::Atom(a) => (9, app_dsl(a, false)),
        FormulaKind::Cmp(a, op, b) => (
            9,
            format!("{} {} {}", term_dsl(a), op.symbol(), term_dsl(b)),
        ),
        FormulaKind::Not(x) => (4, format!("not {}", formula_dsl(x, 4))),
        FormulaKind::And(xs) if xs.is_empty() => (9, "true".to_string()),
        FormulaKind::Or(xs) if xs.is_empty() => (9, "false".to_string()),
        FormulaKind::And(xs) => (
            3,
            xs.iter()
                .map(|x| formula_dsl(x, 3))
                .collect::<Vec<_>>()
                .join(" and "),
        ),
        FormulaKind::Or(xs) => (
            2,
            xs.iter()
                .map(|x| formula_dsl(x, 2))
                .collect::<Vec<_>>()
                .join(" or "),
        ),
        FormulaKind::Implies(a, b) => (
            1,
            format!("{} implies {}", formula_dsl(a, 2), formula_dsl(b, 1)),
        ),
        FormulaKind::Forall(q, b) => (
            0,
            format!("forall {} . {}", quant_dsl(q), formula_dsl(b, 0)),
        ),
        FormulaKind::Exists(q, b) => (
            0,
            format!("exists {} . {}", quant_dsl(q), formula_dsl(b, 0)),
        ),
    };
    // A quantifier's body runs as far as it can, so it needs parentheses anywhere but last.
    let needs = if prec == 0 { ctx > 0 } else { prec < ctx };
    if needs { format!("({s})") } else { s }
}

/// A spec as JSON (the form `front::spec::json` reads).
pub fn to_json(spec: &SpecAst) -> Value {
    json!({ "constraints": spec.statements.iter().map(statement_json).collect::<Vec<_>>() })
}

fn statement_json(st: &Statement) -> Value {
    let mut m = Map::new();
    if let Some(l) = &st.label {
        m.insert("label".into(), json!(l.name));
    }
    if !st.prefix.is_empty() {
        m.insert(
            "prefix".into(),
            Value::Array(st.prefix.iter().map(quant_json).collect()),
        );
    }
    let f = formula_json;
    let n = |x: &Number| x.int.map_or_else(|| num_json(x.value), |i| json!(i));
    let body = match &st.body {
        Body::Goal(x)
        | Body::Always(x)
        | Body::Never(x)
        | Body::Sometime(x)
        | Body::AtMostOnce(x)
        | Body::AtEnd(x) => f(x),
        Body::SometimeBefore(a, b) | Body::SometimeAfter(a, b) => json!([f(a), f(b)]),
        Body::Within(t, x) | Body::HoldAfter(t, x) => json!([n(t), f(x)]),
        Body::AlwaysWithin(t, a, b) => json!([n(t), f(a), f(b)]),
        Body::HoldDuring(a, b, x) => json!([n(a), n(b), f(x)]),
        Body::Forbid {
            action,
            filter,
            condition,
        } => {
            let mut o = Map::new();
            o.insert("action".into(), app_json(action));
            if let Some(w) = filter {
                o.insert("where".into(), f(w));
            }
            if let Some((r, c)) = condition {
                o.insert(r.keyword().into(), f(c));
            }
            Value::Object(o)
        }
    };
    m.insert(st.body.keyword().into(), body);
    Value::Object(m)
}

fn num_json(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        json!(x as i64)
    } else {
        json!(x)
    }
}

fn quant_json(q: &Quant) -> Value {
    let mut m = Map::new();
    let vars: Vec<Value> = q
        .binders
        .iter()
        .map(|b| match &b.ty {
            Some(t) => json!({"var": b.var.name, "type": t.name}),
            None => json!({"var": b.var.name}),
        })
        .collect();
    m.insert("vars".into(), Value::Array(vars));
    if let Some(w) = &q.filter {
        m.insert("where".into(), formula_json(w));
    }
    Value::Object(m)
}

fn app_json(a: &App) -> Value {
    let mut v = vec![json!(a.name.name)];
    v.extend(a.args.iter().map(term_json));
    Value::Array(v)
}

fn term_json(t: &Term) -> Value {
    match t {
        Term::Var(i) | Term::Name(i) => json!(i.name),
        Term::Number(n) => num_json(n.value),
        Term::Str(s, _) => json!(s),
        Term::App(a) => json!({"attr": app_json(a)}),
    }
}

fn formula_json(f: &Formula) -> Value {
    match &f.kind {
        FormulaKind::True => json!(true),
        FormulaKind::False => json!(false),
        FormulaKind::Atom(a) => json!({"atom": app_json(a)}),
        FormulaKind::Cmp(a, op, b) => {
            let mut m = Map::new();
            m.insert(op.symbol().into(), json!([term_json(a), term_json(b)]));
            Value::Object(m)
        }
        FormulaKind::Not(x) => json!({"not": formula_json(x)}),
        FormulaKind::And(xs) => json!({"and": xs.iter().map(formula_json).collect::<Vec<_>>()}),
        FormulaKind::Or(xs) => json!({"or": xs.iter().map(formula_json).collect::<Vec<_>>()}),
        FormulaKind::Implies(a, b) => json!({"implies": [formula_json(a), formula_json(b)]}),
        FormulaKind::Forall(q, b) | FormulaKind::Exists(q, b) => {
            let mut inner = quant_json(q);
            inner["body"] = formula_json(b);
            let k = if matches!(f.kind, FormulaKind::Forall(..)) {
                "forall"
            } else {
                "exists"
            };
            let mut m = Map::new();
            m.insert(k.into(), inner);
            Value::Object(m)
        }
    }
}

/// The checked IR back as an AST (with empty spans), to print it in either form.
pub fn unlower(task: &Task, spec: &ir::Spec) -> SpecAst {
    SpecAst {
        statements: spec
            .constraints
            .iter()
            .map(|c| unlower_one(task, c))
            .collect(),
    }
}

/// One checked constraint back as an AST statement.
pub fn unlower_one(task: &Task, c: &ir::SpecConstraint) -> Statement {
    let u = Un {
        task,
        fd: FormulaDisplay::for_task(task),
    };
    let f = |x: &SFormula| u.formula(x);
    let n = |x: u64| Number {
        value: x as f64,
        int: Some(x),
        span: NOSPAN,
    };
    let body = match &c.body {
        ir::Body::Goal(x) => Body::Goal(f(x)),
        ir::Body::Always(x) => Body::Always(f(x)),
        ir::Body::Never(x) => Body::Never(f(x)),
        ir::Body::Sometime(x) => Body::Sometime(f(x)),
        ir::Body::AtMostOnce(x) => Body::AtMostOnce(f(x)),
        ir::Body::AtEnd(x) => Body::AtEnd(f(x)),
        ir::Body::SometimeBefore(a, b) => Body::SometimeBefore(f(a), f(b)),
        ir::Body::SometimeAfter(a, b) => Body::SometimeAfter(f(a), f(b)),
        ir::Body::Within(t, x) => Body::Within(n(*t), f(x)),
        ir::Body::AlwaysWithin(t, a, b) => Body::AlwaysWithin(n(*t), f(a), f(b)),
        ir::Body::HoldDuring(a, b, x) => Body::HoldDuring(n(*a), n(*b), f(x)),
        ir::Body::HoldAfter(t, x) => Body::HoldAfter(n(*t), f(x)),
        ir::Body::Implication {
            action,
            args,
            filter,
            condition,
            ..
        } => Body::Forbid {
            action: App {
                name: ident(&task.domain.action(*action).name),
                args: args.iter().map(|t| u.term(t)).collect(),
                span: NOSPAN,
            },
            filter: filter.as_ref().map(f),
            condition: condition.as_ref().map(|(r, x)| (*r, f(x))),
        },
    };
    Statement {
        label: c.label.as_ref().map(|l| ident(l)),
        prefix: c.prefix.iter().map(|q| u.quant(q)).collect(),
        body,
        span: NOSPAN,
        pointer: None,
    }
}

const NOSPAN: Span = Span {
    file: FileId(u32::MAX),
    start: 0,
    end: 0,
};

fn ident(s: &str) -> Ident {
    Ident {
        name: s.to_string(),
        span: NOSPAN,
    }
}

struct Un<'a> {
    task: &'a Task,
    fd: FormulaDisplay<'a>,
}

impl Un<'_> {
    fn term(&self, t: &IrTerm) -> Term {
        match t {
            IrTerm::Var(v) => Term::Var(ident(v)),
            IrTerm::Obj(o) => Term::Name(ident(self.fd.object_name(*o))),
        }
    }

    fn value(&self, v: &AttrValue) -> Term {
        match v {
            AttrValue::Num(x) => Term::Number(Number {
                value: *x,
                int: None,
                span: NOSPAN,
            }),
            AttrValue::Str(s) if crate::ir::is_plain_name(s) => Term::Name(ident(s)),
            other => Term::Str(other.show().trim_matches('"').to_string(), NOSPAN),
        }
    }

    fn operand(&self, o: &Operand) -> Term {
        match o {
            Operand::Attr { attr, of } => Term::App(App {
                name: ident(attr),
                args: vec![self.term(of)],
                span: NOSPAN,
            }),
            Operand::Value(v) => self.value(v),
        }
    }

    fn quant(&self, q: &ir::Quant) -> Quant {
        Quant {
            binders: self.binders(&q.params),
            filter: q.filter.as_ref().map(|f| Box::new(self.formula(f))),
            span: NOSPAN,
        }
    }

    fn binders(&self, ps: &[Param]) -> Vec<Binder> {
        ps.iter()
            .map(|p| Binder {
                var: ident(&p.name),
                ty: if p.ty == crate::ir::TypeSpec::object() {
                    None
                } else {
                    Some(ident(&self.task.domain.spec_name(&p.ty)))
                },
            })
            .collect()
    }

    fn formula(&self, f: &SFormula) -> Formula {
        let kind = match f {
            SFormula::True => FormulaKind::True,
            SFormula::False => FormulaKind::False,
            SFormula::Atom(a) => FormulaKind::Atom(App {
                name: ident(&self.task.domain.pred(a.pred).name),
                args: a.args.iter().map(|t| self.term(t)).collect(),
                span: NOSPAN,
            }),
            SFormula::Eq(a, b) => FormulaKind::Cmp(self.term(a), CmpOp::Eq, self.term(b)),
            SFormula::Not(x) => match x.as_ref() {
                SFormula::Eq(a, b) => FormulaKind::Cmp(self.term(a), CmpOp::Ne, self.term(b)),
                other => FormulaKind::Not(Box::new(self.formula(other))),
            },
            SFormula::Attr(t) => match t {
                AttrTest::Flag { attr, of } => FormulaKind::Atom(App {
                    name: ident(attr),
                    args: vec![self.term(of)],
                    span: NOSPAN,
                }),
                AttrTest::Has { attr, of, value } => FormulaKind::Atom(App {
                    name: ident(attr),
                    args: vec![self.term(of), self.value(value)],
                    span: NOSPAN,
                }),
                AttrTest::Compare { left, op, right } => {
                    FormulaKind::Cmp(self.operand(left), *op, self.operand(right))
                }
            },
            SFormula::And(xs) => FormulaKind::And(xs.iter().map(|x| self.formula(x)).collect()),
            SFormula::Or(xs) => FormulaKind::Or(xs.iter().map(|x| self.formula(x)).collect()),
            SFormula::Imply(a, b) => {
                FormulaKind::Implies(Box::new(self.formula(a)), Box::new(self.formula(b)))
            }
            SFormula::Forall(q, b) => FormulaKind::Forall(self.quant(q), Box::new(self.formula(b))),
            SFormula::Exists(q, b) => FormulaKind::Exists(self.quant(q), Box::new(self.formula(b))),
        };
        Formula { kind, span: NOSPAN }
    }
}
