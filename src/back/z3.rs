//! The live Z3 outlet (cargo feature `z3`, which links the system libz3; see ARCHITECTURE.md).
//!
//! What is here now: checking SMT-LIB 2 text with the linked Z3, the way the tests compare
//! castl's `.smt2` output with the command-line solvers. The incremental planning session
//! comes with the SMT back end.

/// A solver's answer.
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
