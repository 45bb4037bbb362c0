//! The live Z3 outlet of the planning encoder (cargo feature `z3`, which links the system
//! libz3; see ARCHITECTURE.md): the encoder's expressions become Z3 terms in one incremental
//! session, checked under assumptions, so learned clauses survive as the horizon grows.
//! Also: checking SMT-LIB 2 text with the linked Z3, as the tests do with castl's `.smt2`.

use crate::encode::{self, Expr, Outlet, Var};
use z3::ast::Bool;

/// A solver's answer to an SMT-LIB script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    Sat,
    Unsat,
    Unknown,
}

/// Checks the assertions of an SMT-LIB 2 script with Z3. A script with a NUL byte is not
/// SMT-LIB and gives `None`.
pub fn check_smtlib(script: &str) -> Option<Answer> {
    if script.contains('\0') {
        return None;
    }
    let solver = z3::Solver::new();
    solver.from_string(script);
    Some(match solver.check() {
        z3::SatResult::Sat => Answer::Sat,
        z3::SatResult::Unsat => Answer::Unsat,
        z3::SatResult::Unknown => Answer::Unknown,
    })
}

/// An incremental Z3 session.
pub struct Z3Outlet {
    solver: z3::Solver,
    vars: Vec<Bool>,
    model: Option<z3::Model>,
    core: Vec<Var>,
}

impl std::fmt::Debug for Z3Outlet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Z3Outlet")
            .field("vars", &self.vars.len())
            .finish()
    }
}

impl Z3Outlet {
    /// A session; `timeout_ms` bounds each check.
    pub fn new(timeout_ms: Option<u32>) -> Self {
        let solver = z3::Solver::new();
        if let Some(ms) = timeout_ms {
            let mut p = z3::Params::new();
            p.set_u32("timeout", ms.max(1));
            solver.set_params(&p);
        }
        Z3Outlet {
            solver,
            vars: Vec::new(),
            model: None,
            core: Vec::new(),
        }
    }

    fn term(&self, e: &Expr) -> Bool {
        match e {
            Expr::True => Bool::from_bool(true),
            Expr::False => Bool::from_bool(false),
            Expr::Var(v) => self.vars[v.0 as usize].clone(),
            Expr::Not(x) => self.term(x).not(),
            Expr::And(xs) => Bool::and(&xs.iter().map(|x| self.term(x)).collect::<Vec<_>>()),
            Expr::Or(xs) => Bool::or(&xs.iter().map(|x| self.term(x)).collect::<Vec<_>>()),
            Expr::Implies(a, b) => self.term(a).implies(self.term(b)),
            Expr::Iff(a, b) => self.term(a).iff(self.term(b)),
        }
    }
}

impl Outlet for Z3Outlet {
    fn declare(&mut self, v: Var, name: &str) {
        debug_assert_eq!(v.0 as usize, self.vars.len());
        self.vars.push(Bool::new_const(name));
    }
    fn assert(&mut self, e: &Expr) {
        let t = self.term(e);
        self.solver.assert(&t);
    }
    fn check(&mut self, assumptions: &[Var]) -> encode::Answer {
        let lits: Vec<Bool> = assumptions
            .iter()
            .map(|v| self.vars[v.0 as usize].clone())
            .collect();
        self.model = None;
        self.core.clear();
        match self.solver.check_assumptions(&lits) {
            z3::SatResult::Sat => {
                self.model = self.solver.get_model();
                encode::Answer::Sat
            }
            z3::SatResult::Unsat => {
                let core = self.solver.get_unsat_core();
                let names: Vec<String> = core.iter().map(|b| b.to_string()).collect();
                self.core = assumptions
                    .iter()
                    .zip(&lits)
                    .filter(|(_, l)| names.contains(&l.to_string()))
                    .map(|(v, _)| *v)
                    .collect();
                encode::Answer::Unsat
            }
            z3::SatResult::Unknown => encode::Answer::Unknown,
        }
    }
    fn value(&mut self, v: Var) -> bool {
        let Some(m) = &self.model else { return false };
        m.eval(&self.vars[v.0 as usize], true)
            .and_then(|b| b.as_bool())
            .unwrap_or(false)
    }
    fn core(&mut self) -> Vec<Var> {
        self.core.clone()
    }
}
