//! The embedded SAT outlet of the planning encoder, the default backend: the encoder's
//! expressions become CNF (Tseitin, structure-preserving, each definition only in the
//! direction its polarity needs: Plaisted and Greenbaum 1986), solved incrementally by
//! CaDiCaL under assumptions. Failed assumptions are the unsat core, as with Z3.
//!
//! CaDiCaL comes from the `cadical` crate, which builds its bundled C++ sources with the
//! system compiler and nothing else (`rustsat-cadical` needs libclang for bindgen, which a
//! fresh machine lacks); at-most-one constraints come from rustsat's encodings through the
//! encoder, so every outlet gets the same clauses.

use crate::encode::{Answer, Expr, Outlet, Var};
use crate::stop::{Lane, Stop};
use std::time::Instant;

/// Stops CaDiCaL at a deadline, when its stop is cancelled (the portfolio's other side
/// answered on the clock, or the caller cancelled), or once it has lost a race by work: each
/// termination check (CaDiCaL asks every ten turns of its search loop, at the same points on
/// every run) is a unit of the race's work.
#[derive(Debug, Clone, Default)]
struct Deadline(Option<Instant>, Option<Stop>, Option<Lane>, u64);

impl cadical::Callbacks for Deadline {
    fn terminate(&mut self) -> bool {
        if let Some(l) = &self.2 {
            l.spend(self.3);
            if l.over() {
                return true;
            }
        }
        self.0.is_some_and(|d| Instant::now() >= d) || self.1.as_ref().is_some_and(Stop::cancelled)
    }
}

/// Which direction of a definition `d ⇔ e` is needed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pol {
    /// `d ⇒ e` (d occurs positively).
    Pos,
    /// `e ⇒ d`.
    Neg,
    Both,
}

impl Pol {
    fn flip(self) -> Pol {
        match self {
            Pol::Pos => Pol::Neg,
            Pol::Neg => Pol::Pos,
            Pol::Both => Pol::Both,
        }
    }
    fn pos(self) -> bool {
        self != Pol::Neg
    }
    fn neg(self) -> bool {
        self != Pol::Pos
    }
}

/// Counts of what the solver holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SatStats {
    pub vars: usize,
    pub clauses: usize,
}

/// How a session's CaDiCaL is set up, by the kind of search that uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Profile {
    /// CaDiCaL's defaults: a formula that grows by one horizon between checks (the linear
    /// schedule, its proofs above all).
    #[default]
    Default,
    /// Many horizons of one growing formula, each checked in short turns (the interleaved
    /// schedule). No inprocessing (CaDiCaL's `plain` configuration): variable elimination,
    /// subsumption and probing pass over the whole formula, millions of clauses on large
    /// tasks, whatever small part a turn needs, and the clauses every new step adds start
    /// them again. And every encoder variable is false until decided otherwise (its solver
    /// variable is negated: CaDiCaL's first phase is true), as in SAT planners'
    /// own solvers: the steps past the horizon checked, and the actions a plan does not
    /// need, then cost no conflicts. On 16 blocksworld and childsnack tasks, SAT side alone,
    /// the first plan came sooner on 12 and as soon on the others (the commit that chose it
    /// has the figures).
    ///
    /// Clauses stay where they were allocated (`--arena=0`): CaDiCaL's default moves every
    /// clause kept into a new arena at each collection of learned clauses, and holds both
    /// copies for a while, besides the freed clauses its allocator keeps. The SAT side
    /// alone on blocksworld instance-30 peaks at 43 MiB instead of 56, childsnack
    /// satisficing 10 at 151 MiB instead of 210, with the same plans at about the same
    /// times.
    Interleaved,
}

/// An incremental CaDiCaL session.
pub struct SatOutlet {
    solver: cadical::Solver<Deadline>,
    /// `Profile::Interleaved`: encoder variables map to negative solver literals.
    negate: bool,
    /// The solver variable (DIMACS, from 1) of each encoder variable.
    map: Vec<i32>,
    next: i32,
    /// A literal fixed true, made on first use.
    truth: Option<i32>,
    clause: Vec<i32>,
    core: Vec<Var>,
    pub stats: SatStats,
}

impl std::fmt::Debug for SatOutlet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SatOutlet")
            .field("stats", &self.stats)
            .finish()
    }
}

impl Default for SatOutlet {
    fn default() -> Self {
        Self::new(None)
    }
}

impl SatOutlet {
    /// A session; every check stops at `deadline` (and answers `Unknown`).
    pub fn new(deadline: Option<Instant>) -> Self {
        Self::with_stop(deadline, None)
    }

    /// A session whose checks also stop (answering `Unknown`) once `stop` is cancelled.
    pub fn with_stop(deadline: Option<Instant>, stop: Option<Stop>) -> Self {
        Self::with_profile(deadline, stop, Profile::Default)
    }

    /// A session set up for the search `profile` names.
    pub fn with_profile(deadline: Option<Instant>, stop: Option<Stop>, profile: Profile) -> Self {
        Self::racing(deadline, stop, profile, None)
    }

    /// The same, counting its work in `lane` of a race by work and stopping once it lost.
    pub fn racing(
        deadline: Option<Instant>,
        stop: Option<Stop>,
        profile: Profile,
        lane: Option<Lane>,
    ) -> Self {
        let mut solver = match profile {
            Profile::Default => cadical::Solver::new(),
            // "plain" is one of CaDiCaL's own configurations: it cannot fail.
            Profile::Interleaved => {
                cadical::Solver::with_config("plain").unwrap_or_else(|_| cadical::Solver::new())
            }
        };
        if profile == Profile::Interleaved {
            // Without it the session only holds more memory.
            let _ = set_options(&mut solver, &["arena=0"]);
        }
        solver.set_callbacks(Some(Deadline(deadline, stop, lane, 1)));
        SatOutlet {
            solver,
            negate: profile == Profile::Interleaved,
            map: Vec::new(),
            next: 1,
            truth: None,
            clause: Vec::new(),
            core: Vec::new(),
            stats: SatStats::default(),
        }
    }

    /// The version of the bundled CaDiCaL.
    pub fn signature(&self) -> String {
        self.solver.signature().to_string()
    }

    fn fresh(&mut self) -> i32 {
        let v = self.next;
        self.next += 1;
        self.stats.vars += 1;
        v
    }

    fn add(&mut self, lits: &[i32]) {
        self.solver.add_clause(lits.iter().copied());
        self.stats.clauses += 1;
    }

    fn truth(&mut self) -> i32 {
        if let Some(t) = self.truth {
            return t;
        }
        let t = self.fresh();
        self.add(&[t]);
        self.truth = Some(t);
        t
    }

    fn lit_of(&self, v: Var) -> i32 {
        self.map[v.0 as usize]
    }

    /// A literal equivalent to `e` in the directions `pol` needs.
    fn define(&mut self, e: &Expr, pol: Pol) -> i32 {
        match e {
            Expr::True => self.truth(),
            Expr::False => -self.truth(),
            Expr::Var(v) => self.lit_of(*v),
            Expr::Not(x) => -self.define(x, pol.flip()),
            Expr::And(xs) | Expr::Or(xs) => {
                let and = matches!(e, Expr::And(_));
                let kids: Vec<i32> = xs.iter().map(|x| self.define(x, pol)).collect();
                let d = self.fresh();
                // and: d ⇒ each kid; all kids ⇒ d.   or: d ⇒ some kid; each kid ⇒ d.
                let (each, all) = if and {
                    (pol.pos(), pol.neg())
                } else {
                    (pol.neg(), pol.pos())
                };
                let s = if and { 1 } else { -1 };
                if each {
                    for &k in &kids {
                        self.add(&[-s * d, s * k]);
                    }
                }
                if all {
                    let mut c: Vec<i32> = kids.iter().map(|&k| -s * k).collect();
                    c.push(s * d);
                    self.add(&c);
                }
                d
            }
            Expr::Implies(a, b) => {
                let or = Expr::Or(vec![Expr::Not(a.clone()), (**b).clone()]);
                self.define(&or, pol)
            }
            Expr::Iff(a, b) => {
                let (la, lb) = (self.define(a, Pol::Both), self.define(b, Pol::Both));
                let d = self.fresh();
                if pol.pos() {
                    self.add(&[-d, -la, lb]);
                    self.add(&[-d, la, -lb]);
                }
                if pol.neg() {
                    self.add(&[d, la, lb]);
                    self.add(&[d, -la, -lb]);
                }
                d
            }
        }
    }

    /// The literals of `e` (or of ¬e when `sign` is false) read as a disjunction.
    fn disjuncts(&mut self, e: &Expr, sign: bool, out: &mut Vec<i32>) {
        match (e, sign) {
            (Expr::Or(xs), true) | (Expr::And(xs), false) => {
                for x in xs {
                    self.disjuncts(x, sign, out);
                }
            }
            (Expr::Implies(a, b), true) => {
                self.disjuncts(a, false, out);
                self.disjuncts(b, true, out);
            }
            (Expr::Not(x), s) => self.disjuncts(x, !s, out),
            (Expr::Var(v), s) => {
                let l = self.lit_of(*v);
                out.push(if s { l } else { -l });
            }
            (Expr::False, true) | (Expr::True, false) => {}
            (Expr::True, true) | (Expr::False, false) => {
                let t = self.truth();
                out.push(t);
            }
            (x, true) => {
                let l = self.define(x, Pol::Pos);
                out.push(l);
            }
            (x, false) => {
                let l = self.define(x, Pol::Neg);
                out.push(-l);
            }
        }
    }

    /// Asserts `e` (or ¬e when `sign` is false) as clauses.
    fn assert_signed(&mut self, e: &Expr, sign: bool) {
        match (e, sign) {
            (Expr::And(xs), true) | (Expr::Or(xs), false) => {
                for x in xs {
                    self.assert_signed(x, sign);
                }
            }
            (Expr::Not(x), s) => self.assert_signed(x, !s),
            (Expr::Implies(a, b), false) => {
                self.assert_signed(a, true);
                self.assert_signed(b, false);
            }
            (Expr::Iff(a, b), s) => {
                let (la, lb) = (self.define(a, Pol::Both), self.define(b, Pol::Both));
                if s {
                    self.add(&[-la, lb]);
                    self.add(&[la, -lb]);
                } else {
                    self.add(&[la, lb]);
                    self.add(&[-la, -lb]);
                }
            }
            // a ⇒ (b1 ∧ … ∧ bk), an action's precondition or a goal under its horizon: k
            // clauses ¬a ∨ bi, ¬a's literals made once, instead of a Tseitin variable for
            // the conjunction and k + 1 clauses (one variable fewer per action and step, and
            // the action implies each precondition directly, in binary clauses).
            (Expr::Implies(a, b), true) if conjuncts(b).is_some() => {
                let (xs, s) = conjuncts(b).unwrap_or((&[], true));
                let mut head = Vec::new();
                self.disjuncts(a, false, &mut head);
                let mut c = std::mem::take(&mut self.clause);
                for x in xs {
                    c.clear();
                    c.extend_from_slice(&head);
                    self.disjuncts(x, s, &mut c);
                    self.add(&c);
                }
                self.clause = c;
            }
            _ => {
                let mut c = std::mem::take(&mut self.clause);
                c.clear();
                self.disjuncts(e, sign, &mut c);
                self.add(&c);
                self.clause = c;
            }
        }
    }
}

/// Sets CaDiCaL options that the `cadical` crate has no call for (`name=value`, CaDiCaL's
/// long option names), the way CaDiCaL's DIMACS reader takes them: as `c --name=value`
/// comment lines before the header of an empty formula, read here through a pipe
/// (`/dev/fd/N`), before the first clause. False where that cannot be done (no pipe, no
/// `/dev/fd`); the session then keeps CaDiCaL's defaults. CaDiCaL ignores an unknown name
/// without a word: a test checks that an option read this way acts.
fn set_options<C: cadical::Callbacks>(solver: &mut cadical::Solver<C>, options: &[&str]) -> bool {
    #[cfg(unix)]
    {
        use std::io::Write;
        use std::os::fd::AsRawFd;
        let Ok((reader, mut writer)) = std::io::pipe() else {
            return false;
        };
        let mut text = String::new();
        for o in options {
            text.push_str("c --");
            text.push_str(o);
            text.push('\n');
        }
        text.push_str("p cnf 0 0\n");
        // A few bytes: the pipe's buffer holds them, and closing the writer ends the file.
        if writer.write_all(text.as_bytes()).is_err() {
            return false;
        }
        drop(writer);
        let path = format!("/dev/fd/{}", reader.as_raw_fd());
        solver.read_dimacs(std::path::Path::new(&path)).is_ok()
    }
    #[cfg(not(unix))]
    {
        let _ = (solver, options);
        false
    }
}

/// `e` read as a conjunction: its conjuncts and the sign each is asserted with (`b1 ∧ … ∧
/// bk`, or `¬(b1 ∨ … ∨ bk)` as `¬b1 ∧ … ∧ ¬bk`); `None` for anything else.
fn conjuncts(e: &Expr) -> Option<(&[Expr], bool)> {
    match e {
        Expr::And(xs) => Some((xs, true)),
        Expr::Not(x) => match &**x {
            Expr::Or(xs) => Some((xs, false)),
            _ => None,
        },
        _ => None,
    }
}

impl Outlet for SatOutlet {
    fn wants_names(&self) -> bool {
        false
    }
    fn declare(&mut self, v: Var, _name: &str) {
        debug_assert_eq!(v.0 as usize, self.map.len());
        let l = self.fresh();
        self.map.push(if self.negate { -l } else { l });
    }
    fn assert(&mut self, e: &Expr) {
        self.assert_signed(e, true);
    }
    fn check(&mut self, assumptions: &[Var]) -> Answer {
        // No limit: CaDiCaL's limits hold for one call, and -1 lifts this one.
        let _ = self.solver.set_limit("conflicts", -1);
        self.solve(assumptions)
    }
    fn check_within(&mut self, assumptions: &[Var], conflicts: u32) -> Answer {
        let n = i32::try_from(conflicts).unwrap_or(i32::MAX);
        if self.solver.set_limit("conflicts", n).is_err() {
            return self.check(assumptions);
        }
        self.solve(assumptions)
    }
    fn budgets(&self) -> bool {
        true
    }
    fn value(&mut self, v: Var) -> bool {
        self.solver.value(self.lit_of(v)).unwrap_or(false)
    }
    fn core(&mut self) -> Vec<Var> {
        self.core.clone()
    }
}

impl SatOutlet {
    fn solve(&mut self, assumptions: &[Var]) -> Answer {
        self.core.clear();
        // A turn of CaDiCaL's loop propagates over watch lists that grow with the clauses:
        // in a race by work, a termination check counts as more work on a larger formula.
        let units = 1 + self.solver.num_clauses() as u64 / 4096;
        if let Some(d) = self.solver.get_callbacks() {
            d.3 = units;
        }
        let lits: Vec<i32> = assumptions.iter().map(|&v| self.lit_of(v)).collect();
        match self.solver.solve_with(lits.iter().copied()) {
            Some(true) => Answer::Sat,
            Some(false) => {
                self.core = assumptions
                    .iter()
                    .zip(&lits)
                    .filter(|(_, l)| self.solver.failed(**l))
                    .map(|(v, _)| *v)
                    .collect();
                Answer::Unsat
            }
            None => Answer::Unknown,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(i: u32) -> Expr {
        Expr::Var(Var(i))
    }

    const PROFILES: [Profile; 2] = [Profile::Default, Profile::Interleaved];

    fn outlet_with(n: u32, profile: Profile) -> SatOutlet {
        let mut o = SatOutlet::with_profile(None, None, profile);
        for i in 0..n {
            o.declare(Var(i), &format!("x{i}"));
        }
        o
    }

    /// Every assignment of three variables: the CNF of each formula admits exactly the
    /// assignments that satisfy it, under either profile (negated solver literals included).
    #[test]
    fn tseitin_agrees_with_truth_tables() {
        let forms = [
            Expr::iff(v(0), Expr::and(vec![v(1), v(2)])),
            Expr::Not(Box::new(Expr::iff(v(0), Expr::or(vec![v(1), v(2)])))),
            Expr::implies(
                Expr::and(vec![v(0), Expr::negate(v(1))]),
                Expr::or(vec![v(2)]),
            ),
            Expr::Not(Box::new(Expr::implies(v(0), Expr::iff(v(1), v(2))))),
            Expr::or(vec![
                Expr::and(vec![v(0), v(1)]),
                Expr::Not(Box::new(Expr::or(vec![v(1), v(2)]))),
            ]),
            Expr::iff(Expr::iff(v(0), v(1)), Expr::Not(Box::new(v(2)))),
            Expr::implies(v(0), Expr::and(vec![v(1), Expr::negate(v(2))])),
            Expr::implies(
                Expr::or(vec![v(0), Expr::and(vec![v(1), v(2)])]),
                Expr::negate(Expr::or(vec![v(1), Expr::negate(v(2))])),
            ),
        ];
        let eval = |e: &Expr, m: &[bool]| -> bool {
            fn go(e: &Expr, m: &[bool]) -> bool {
                match e {
                    Expr::True => true,
                    Expr::False => false,
                    Expr::Var(v) => m[v.0 as usize],
                    Expr::Not(x) => !go(x, m),
                    Expr::And(xs) => xs.iter().all(|x| go(x, m)),
                    Expr::Or(xs) => xs.iter().any(|x| go(x, m)),
                    Expr::Implies(a, b) => !go(a, m) || go(b, m),
                    Expr::Iff(a, b) => go(a, m) == go(b, m),
                }
            }
            go(e, m)
        };
        for (f, profile) in forms.iter().flat_map(|f| PROFILES.map(|p| (f, p))) {
            for bits in 0..8u32 {
                let m: Vec<bool> = (0..3).map(|k| bits >> k & 1 == 1).collect();
                let mut o = outlet_with(3, profile);
                o.assert(f);
                for (k, &b) in m.iter().enumerate() {
                    let x = v(k as u32);
                    o.assert(&if b { x } else { Expr::negate(x) });
                }
                let want = if eval(f, &m) {
                    Answer::Sat
                } else {
                    Answer::Unsat
                };
                assert_eq!(o.check(&[]), want, "{f:?} under {m:?}, {profile:?}");
                if want == Answer::Sat {
                    // The model read back is the assignment forced.
                    let got: Vec<bool> = (0..3).map(|k| o.value(Var(k))).collect();
                    assert_eq!(got, m, "{f:?}, {profile:?}");
                }
            }
        }
    }

    /// `a ⇒ (b1 ∧ … ∧ bk)` (and `a ⇒ ¬(b1 ∨ … ∨ bk)`) becomes k clauses, with no Tseitin
    /// variable for the conjunction; what `a` needs defined is defined once, not once per
    /// conjunct. (The truth tables above cover its meaning.)
    #[test]
    fn an_implied_conjunction_is_one_clause_per_conjunct() {
        let cases = [
            (
                Expr::implies(v(0), Expr::and(vec![v(1), Expr::negate(v(2)), v(3)])),
                3,
                0,
            ),
            (
                Expr::implies(v(0), Expr::negate(Expr::or(vec![v(1), v(2)]))),
                2,
                0,
            ),
            // x0 ∧ (x1 ∨ x2) ⇒ x3 ∧ x4: one variable d for x1 ∨ x2 (x1 ⇒ d, x2 ⇒ d) serves
            // both clauses ¬x0 ∨ ¬d ∨ x3 and ¬x0 ∨ ¬d ∨ x4.
            (
                Expr::implies(
                    Expr::and(vec![v(0), Expr::or(vec![v(1), v(2)])]),
                    Expr::and(vec![v(3), v(4)]),
                ),
                4,
                1,
            ),
        ];
        for (f, clauses, fresh) in &cases {
            let mut o = outlet_with(5, Profile::Default);
            let before = o.stats;
            o.assert(f);
            assert_eq!(o.stats.vars - before.vars, *fresh, "{f:?}");
            assert_eq!(o.stats.clauses - before.clauses, *clauses, "{f:?}");
        }
        // x0 ⇒ x1 ∧ ¬x2 ∧ x3: x0 forces all three; once x1 is false, so is x0.
        let mut o = outlet_with(4, Profile::Interleaved);
        o.assert(&cases[0].0);
        assert_eq!(o.check(&[Var(0)]), Answer::Sat);
        assert!(o.value(Var(1)) && !o.value(Var(2)) && o.value(Var(3)));
        o.assert(&Expr::negate(v(1)));
        assert_eq!(o.check(&[Var(0)]), Answer::Unsat);
        assert_eq!(o.check(&[]), Answer::Sat);
        assert!(!o.value(Var(0)));
    }

    /// Options reach CaDiCaL through the empty formula `set_options` makes. Without its
    /// "lucky" assignments tried first, `x1 ∨ x2` is decided all true by default, and with
    /// `--phase=0` x2 (the newer variable, decided first) false, so x1 true; with them,
    /// all true either way.
    #[test]
    fn options_read_as_a_dimacs_header_act() {
        let first_model = |options: &[&str]| {
            let mut s: cadical::Solver = cadical::Solver::new();
            assert!(set_options(&mut s, options), "{options:?}");
            s.add_clause([1, 2]);
            assert_eq!(s.solve(), Some(true));
            (s.value(1), s.value(2))
        };
        assert_eq!(first_model(&["lucky=0"]), (Some(true), Some(true)));
        assert_eq!(
            first_model(&["lucky=0", "phase=0"]),
            (Some(true), Some(false))
        );
        assert_eq!(first_model(&["phase=0"]), (Some(true), Some(true)));
        // The one the interleaved profile sets is read the same way, and the session works.
        assert_eq!(first_model(&["arena=0"]), (Some(true), Some(true)));
    }

    #[test]
    fn failed_assumptions_are_the_core() {
        for profile in PROFILES {
            // x0 ⇒ x2, x1 ⇒ ¬x2: assuming x0, x1 and x3 fails on x0 and x1 only.
            let mut o = outlet_with(4, profile);
            o.assert(&Expr::implies(v(0), v(2)));
            o.assert(&Expr::implies(v(1), Expr::negate(v(2))));
            assert_eq!(o.check(&[Var(0), Var(1), Var(3)]), Answer::Unsat);
            assert_eq!(o.core(), vec![Var(0), Var(1)], "{profile:?}");
            assert_eq!(o.check(&[Var(0), Var(3)]), Answer::Sat);
            assert!(o.value(Var(0)) && o.value(Var(2)) && o.value(Var(3)));
        }
    }
}
