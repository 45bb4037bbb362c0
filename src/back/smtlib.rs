//! The SMT-LIB 2.6 text outlet of the planning encoder: plain Booleans (`QF_UF`), readable
//! names (`on_b1_b2@3`), one `check-sat-assuming` per horizon checked. z3, cvc5 (with
//! `--incremental` for several checks) and yices read it as it is.

use crate::encode::{Answer, Expr, Outlet, Var};
use std::fmt::Write;

/// Records the encoding as SMT-LIB text: in `text`, or streamed to a writer
/// ([`TextOutlet::streaming`]) so that a long horizon never sits in memory whole.
#[derive(Default)]
pub struct TextOutlet {
    pub text: String,
    names: Vec<String>,
    sink: Option<Box<dyn std::io::Write>>,
    error: Option<std::io::Error>,
}

impl std::fmt::Debug for TextOutlet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextOutlet")
            .field("bytes", &self.text.len())
            .field("streaming", &self.sink.is_some())
            .finish()
    }
}

/// How much text a streaming outlet holds before it writes it out.
const CHUNK: usize = 1 << 16;

impl TextOutlet {
    /// A script with its header; `title` goes into the first comment line.
    pub fn new(title: &str) -> Self {
        let mut text = String::new();
        let _ = writeln!(text, "; {title}");
        text.push_str("(set-option :produce-models true)\n(set-option :produce-unsat-cores true)\n(set-logic QF_UF)\n");
        TextOutlet {
            text,
            ..TextOutlet::default()
        }
    }

    /// The same script, written to `sink` as it is made (in chunks); call
    /// [`TextOutlet::finish`] at the end.
    pub fn streaming(title: &str, sink: Box<dyn std::io::Write>) -> Self {
        TextOutlet {
            sink: Some(sink),
            ..TextOutlet::new(title)
        }
    }

    fn spill(&mut self, all: bool) {
        let Some(sink) = self.sink.as_mut() else {
            return;
        };
        if self.error.is_none() && (all || self.text.len() >= CHUNK) {
            if let Err(e) = sink.write_all(self.text.as_bytes()) {
                self.error = Some(e);
            }
            self.text.clear();
        }
    }

    /// Writes what is left to the sink and flushes it; the first write error, if any.
    pub fn finish(&mut self) -> std::io::Result<()> {
        self.spill(true);
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        match self.sink.as_mut() {
            Some(s) => s.flush(),
            None => Ok(()),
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
        self.spill(false);
    }
    fn assert(&mut self, e: &Expr) {
        let mut s = String::from("(assert ");
        self.write_expr(&mut s, e);
        s.push_str(")\n");
        self.text.push_str(&s);
        self.spill(false);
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
