//! PDDL text for IR pieces (terms, atoms, formulas, effects, constraints), used by the file
//! printer and by every message that shows a formula. One line per piece; layout is the
//! printer's business.

use super::*;
use std::fmt::{self, Write};

/// Formats a number the same way everywhere: integers without a fraction (`5`), others in the
/// shortest form that reads back to the same value (`0.75`).
pub fn fmt_number(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else {
        format!("{x}")
    }
}

/// Names for printing: the domain, and the problem's objects when there is a problem.
#[derive(Debug, Clone, Copy)]
pub struct FormulaDisplay<'a> {
    pub domain: &'a Domain,
    pub objects: &'a [Object],
}

impl<'a> FormulaDisplay<'a> {
    pub fn new(domain: &'a Domain, problem: Option<&'a Problem>) -> Self {
        FormulaDisplay {
            domain,
            objects: problem.map_or(&[], |p| &p.objects),
        }
    }
    pub fn for_task(task: &'a Task) -> Self {
        Self::new(&task.domain, Some(&task.problem))
    }

    pub fn object_name(&self, o: ObjId) -> &'a str {
        let i = o.0 as usize;
        let k = self.domain.constants.len();
        if i < k {
            &self.domain.constants[i].name
        } else {
            &self.objects[i - k].name
        }
    }

    pub fn term_string(&self, t: &Term) -> String {
        match t {
            Term::Var(v) => v.clone(),
            Term::Obj(o) => self.object_name(*o).to_string(),
        }
    }

    pub fn atom(&self, a: &Atom) -> String {
        let mut s = format!("({}", self.domain.pred(a.pred).name);
        for t in &a.args {
            s.push(' ');
            s.push_str(&self.term_string(t));
        }
        s.push(')');
        s
    }

    pub fn ground_atom(&self, a: &GroundAtom) -> String {
        let mut s = format!("({}", self.domain.pred(a.pred).name);
        for &o in &a.args {
            s.push(' ');
            s.push_str(self.object_name(o));
        }
        s.push(')');
        s
    }

    /// `?x ?y - block ?r - room`: consecutive parameters of one type share it.
    /// Works for objects too (`a b - block c`).
    pub fn params(&self, ps: &[Param]) -> String {
        self.typed(ps.iter().map(|p| (p.name.as_str(), &p.ty)).collect())
    }

    /// `a b - t c`: names with their types, consecutive equal types shared.
    pub fn typed(&self, ps: Vec<(&str, &TypeSpec)>) -> String {
        let mut out = String::new();
        let mut i = 0;
        while i < ps.len() {
            let mut j = i;
            while j < ps.len() && ps[j].1 == ps[i].1 {
                j += 1;
            }
            for p in &ps[i..j] {
                if !out.is_empty() {
                    out.push(' ');
                }
                out.push_str(p.0);
            }
            // An untyped last group needs no `- object` (and so needs no `:typing`).
            if !(j == ps.len() && *ps[i].1 == TypeSpec::object()) {
                let _ = write!(out, " - {}", self.domain.spec_name(ps[i].1));
            }
            i = j;
        }
        out
    }

    pub fn formula(&self, f: &Formula) -> String {
        let mut s = String::new();
        let _ = self.write_formula(&mut s, f);
        s
    }

    fn write_list<T>(
        &self,
        out: &mut String,
        head: &str,
        items: &[T],
        each: impl Fn(&Self, &mut String, &T) -> fmt::Result,
    ) -> fmt::Result {
        write!(out, "({head}")?;
        for x in items {
            out.push(' ');
            each(self, out, x)?;
        }
        out.push(')');
        Ok(())
    }

    pub fn write_formula(&self, out: &mut String, f: &Formula) -> fmt::Result {
        match f {
            Formula::True => out.write_str("(and)"),
            Formula::Atom(a) => out.write_str(&self.atom(a)),
            Formula::Eq(a, b) => write!(out, "(= {} {})", self.term_string(a), self.term_string(b)),
            Formula::Not(x) => {
                out.write_str("(not ")?;
                self.write_formula(out, x)?;
                out.write_str(")")
            }
            Formula::And(xs) => self.write_list(out, "and", xs, Self::write_formula),
            Formula::Or(xs) => self.write_list(out, "or", xs, Self::write_formula),
            Formula::Imply(a, b) => {
                out.write_str("(imply ")?;
                self.write_formula(out, a)?;
                out.write_str(" ")?;
                self.write_formula(out, b)?;
                out.write_str(")")
            }
            Formula::Forall(ps, x) | Formula::Exists(ps, x) => {
                let q = if matches!(f, Formula::Forall(..)) {
                    "forall"
                } else {
                    "exists"
                };
                write!(out, "({q} ({}) ", self.params(ps))?;
                self.write_formula(out, x)?;
                out.write_str(")")
            }
            Formula::Preference(name, x) => {
                out.write_str("(preference ")?;
                if let Some(n) = name {
                    write!(out, "{n} ")?;
                }
                self.write_formula(out, x)?;
                out.write_str(")")
            }
        }
    }

    pub fn num_expr(&self, e: &NumExpr) -> String {
        match e {
            NumExpr::Number(x) => fmt_number(*x),
            NumExpr::Fluent(f, args) => {
                let mut s = format!("({}", self.domain.func(*f).name);
                for t in args {
                    s.push(' ');
                    s.push_str(&self.term_string(t));
                }
                s.push(')');
                s
            }
            NumExpr::IsViolated(n) => format!("(is-violated {n})"),
            NumExpr::TotalTime => "(total-time)".to_string(),
            NumExpr::Add(xs) => self.num_list("+", xs),
            NumExpr::Mul(xs) => self.num_list("*", xs),
            NumExpr::Sub(a, b) => format!("(- {} {})", self.num_expr(a), self.num_expr(b)),
            NumExpr::Div(a, b) => format!("(/ {} {})", self.num_expr(a), self.num_expr(b)),
            NumExpr::Neg(a) => format!("(- {})", self.num_expr(a)),
        }
    }

    fn num_list(&self, op: &str, xs: &[NumExpr]) -> String {
        let parts: Vec<String> = xs.iter().map(|x| self.num_expr(x)).collect();
        format!("({op} {})", parts.join(" "))
    }

    pub fn effect(&self, e: &Effect) -> String {
        match e {
            Effect::Add(a) => self.atom(a),
            Effect::Del(a) => format!("(not {})", self.atom(a)),
            Effect::And(es) => {
                let parts: Vec<String> = es.iter().map(|x| self.effect(x)).collect();
                if parts.is_empty() {
                    "(and)".to_string()
                } else {
                    format!("(and {})", parts.join(" "))
                }
            }
            Effect::Forall(ps, x) => format!("(forall ({}) {})", self.params(ps), self.effect(x)),
            Effect::When(c, x) => format!("(when {} {})", self.formula(c), self.effect(x)),
            Effect::IncreaseCost(x) => format!("(increase (total-cost) {})", self.num_expr(x)),
        }
    }

    pub fn constraint(&self, c: &Constraint) -> String {
        let f = |x: &Formula| self.formula(x);
        let n = |x: f64| fmt_number(x);
        match c {
            Constraint::And(cs) => {
                let parts: Vec<String> = cs.iter().map(|x| self.constraint(x)).collect();
                format!("(and {})", parts.join(" "))
            }
            Constraint::Forall(ps, x) => {
                format!("(forall ({}) {})", self.params(ps), self.constraint(x))
            }
            Constraint::Preference(name, x) => match name {
                Some(nm) => format!("(preference {nm} {})", self.constraint(x)),
                None => format!("(preference {})", self.constraint(x)),
            },
            Constraint::AtEnd(x) => format!("(at end {})", f(x)),
            Constraint::Always(x) => format!("(always {})", f(x)),
            Constraint::Sometime(x) => format!("(sometime {})", f(x)),
            Constraint::Within(t, x) => format!("(within {} {})", n(*t), f(x)),
            Constraint::AtMostOnce(x) => format!("(at-most-once {})", f(x)),
            Constraint::SometimeAfter(a, b) => format!("(sometime-after {} {})", f(a), f(b)),
            Constraint::SometimeBefore(a, b) => format!("(sometime-before {} {})", f(a), f(b)),
            Constraint::AlwaysWithin(t, a, b) => {
                format!("(always-within {} {} {})", n(*t), f(a), f(b))
            }
            Constraint::HoldDuring(a, b, x) => {
                format!("(hold-during {} {} {})", n(*a), n(*b), f(x))
            }
            Constraint::HoldAfter(t, x) => format!("(hold-after {} {})", n(*t), f(x)),
        }
    }
}
