//! The SMT-LIB 2.6 text outlet of the planning encoder: plain Booleans (`QF_UF`), readable
//! names (`on_b1_b2@3`), one `check-sat-assuming` per horizon checked. z3, cvc5 (with
//! `--incremental` for several checks) and yices read it as it is.

use crate::encode::{Answer, Expr, Outlet, Var};
use std::fmt::Write;

/// Records the encoding as SMT-LIB text.
#[derive(Debug, Default)]
pub struct TextOutlet {
    pub text: String,
    names: Vec<String>,
}

impl TextOutlet {
    /// A script with its header; `title` goes into the first comment line.
    pub fn new(title: &str) -> Self {
        let mut text = String::new();
        let _ = writeln!(text, "; {title}");
        text.push_str("(set-option :produce-models true)\n(set-option :produce-unsat-cores true)\n(set-logic QF_UF)\n");
        TextOutlet {
            text,
            names: Vec::new(),
        }
    }

    fn sym(&self, v: Var) -> &str {
        &self.names[v.0 as usize]
    }

    fn write_expr(&self, out: &mut String, e: &Expr) {
        match e {
            Expr::True => out.push_str("true"),
            Expr::False => out.push_str("false"),
            Expr::Var(v) => out.push_str(self.sym(*v)),
            Expr::Not(x) => {
                out.push_str("(not ");
                self.write_expr(out, x);
                out.push(')');
            }
            Expr::And(xs) | Expr::Or(xs) => {
                out.push_str(if matches!(e, Expr::And(_)) {
                    "(and"
                } else {
                    "(or"
                });
                for x in xs {
                    out.push(' ');
                    self.write_expr(out, x);
                }
                out.push(')');
            }
            Expr::Implies(a, b) | Expr::Iff(a, b) => {
                out.push_str(if matches!(e, Expr::Implies(..)) {
                    "(=> "
                } else {
                    "(= "
                });
                self.write_expr(out, a);
                out.push(' ');
                self.write_expr(out, b);
                out.push(')');
            }
        }
    }
}

impl Outlet for TextOutlet {
    fn declare(&mut self, v: Var, name: &str) {
        debug_assert_eq!(v.0 as usize, self.names.len());
        let s = crate::names::quoted_symbol(name);
        let _ = writeln!(self.text, "(declare-const {s} Bool)");
        self.names.push(s);
    }
    fn assert(&mut self, e: &Expr) {
        let mut s = String::from("(assert ");
        self.write_expr(&mut s, e);
        s.push_str(")\n");
        self.text.push_str(&s);
    }
    fn check(&mut self, assumptions: &[Var]) -> Answer {
        let names: Vec<&str> = assumptions.iter().map(|v| self.sym(*v)).collect();
        let _ = writeln!(self.text, "(check-sat-assuming ({}))", names.join(" "));
        Answer::Unknown
    }
    fn value(&mut self, _: Var) -> bool {
        false
    }
    fn core(&mut self) -> Vec<Var> {
        Vec::new()
    }
    fn comment(&mut self, text: &str) {
        let _ = writeln!(self.text, "; {text}");
    }
}
