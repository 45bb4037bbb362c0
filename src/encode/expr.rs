//! The encoding's language: variables, Boolean expressions, and the [`Outlet`] interface
//! every back end (SMT-LIB text, CaDiCaL, Z3) implements.

/// A variable of the encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var(pub u32);

/// A Boolean expression over variables.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    True,
    False,
    Var(Var),
    Not(Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    Implies(Box<Expr>, Box<Expr>),
    Iff(Box<Expr>, Box<Expr>),
}

impl Expr {
    pub fn negate(e: Expr) -> Expr {
        match e {
            Expr::True => Expr::False,
            Expr::False => Expr::True,
            Expr::Not(x) => *x,
            x => Expr::Not(Box::new(x)),
        }
    }
    pub fn and(v: Vec<Expr>) -> Expr {
        let mut out = Vec::new();
        for e in v {
            match e {
                Expr::True => {}
                Expr::False => return Expr::False,
                Expr::And(xs) => out.extend(xs),
                x => out.push(x),
            }
        }
        match out.len() {
            0 => Expr::True,
            1 => out.pop().unwrap_or(Expr::True),
            _ => Expr::And(out),
        }
    }
    pub fn or(v: Vec<Expr>) -> Expr {
        let mut out = Vec::new();
        for e in v {
            match e {
                Expr::False => {}
                Expr::True => return Expr::True,
                Expr::Or(xs) => out.extend(xs),
                x => out.push(x),
            }
        }
        match out.len() {
            0 => Expr::False,
            1 => out.pop().unwrap_or(Expr::False),
            _ => Expr::Or(out),
        }
    }
    pub fn implies(a: Expr, b: Expr) -> Expr {
        match (&a, &b) {
            (Expr::False, _) | (_, Expr::True) => Expr::True,
            (Expr::True, _) => b,
            (_, Expr::False) => Expr::negate(a),
            _ => Expr::Implies(Box::new(a), Box::new(b)),
        }
    }
    pub fn iff(a: Expr, b: Expr) -> Expr {
        Expr::Iff(Box::new(a), Box::new(b))
    }
}

/// A solver's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    Sat,
    Unsat,
    Unknown,
}

/// Where the encoding goes: a text file, or a live solver.
pub trait Outlet {
    /// Declares a Boolean variable with a readable name.
    fn declare(&mut self, v: Var, name: &str);
    /// Asserts an expression (permanently).
    fn assert(&mut self, e: &Expr);
    /// Checks satisfiability under assumptions (activation literals).
    fn check(&mut self, assumptions: &[Var]) -> Answer;
    /// Checks like `check`, but gives up (`Unknown`) after about `conflicts` conflicts when
    /// the solver counts them ([`Outlet::budgets`]); others ignore the budget. A budget in
    /// conflicts, unlike one in time, gives the same answers on every run.
    fn check_within(&mut self, assumptions: &[Var], conflicts: u32) -> Answer {
        let _ = conflicts;
        self.check(assumptions)
    }
    /// Whether [`Outlet::check_within`] honours its budget.
    fn budgets(&self) -> bool {
        false
    }
    /// A variable's value in the last model (after `Sat`).
    fn value(&mut self, v: Var) -> bool;
    /// The assumptions of the last `Unsat` that are to blame.
    fn core(&mut self) -> Vec<Var>;
    /// A comment, for text outlets (others ignore it).
    fn comment(&mut self, _text: &str) {}
    /// Whether `declare` reads the names: a solver that does not lets the encoder skip
    /// making a `String` for each of its (millions of) variables.
    fn wants_names(&self) -> bool {
        true
    }
}

/// A boxed outlet is an outlet, so a caller can choose the backend at run time.
impl<O: Outlet + ?Sized> Outlet for Box<O> {
    fn declare(&mut self, v: Var, name: &str) {
        (**self).declare(v, name);
    }
    fn assert(&mut self, e: &Expr) {
        (**self).assert(e);
    }
    fn check(&mut self, assumptions: &[Var]) -> Answer {
        (**self).check(assumptions)
    }
    fn check_within(&mut self, assumptions: &[Var], conflicts: u32) -> Answer {
        (**self).check_within(assumptions, conflicts)
    }
    fn budgets(&self) -> bool {
        (**self).budgets()
    }
    fn value(&mut self, v: Var) -> bool {
        (**self).value(v)
    }
    fn core(&mut self) -> Vec<Var> {
        (**self).core()
    }
    fn wants_names(&self) -> bool {
        (**self).wants_names()
    }
    fn comment(&mut self, text: &str) {
        (**self).comment(text);
    }
}
