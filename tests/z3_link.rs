//! With the `z3` feature: the linked libz3 answers SMT-LIB scripts (the path CI installs).
#![cfg(feature = "z3")]

use castl::back::z3::{Answer, check_smtlib};

#[test]
fn z3_answers_sat_and_unsat() {
    let sat = "(declare-const a Bool) (declare-const b Bool) (assert (or a b)) (assert (not a))";
    assert_eq!(check_smtlib(sat), Some(Answer::Sat));
    let unsat = "(declare-const a Bool) (assert a) (assert (not a))";
    assert_eq!(check_smtlib(unsat), Some(Answer::Unsat));
    assert_eq!(check_smtlib("(assert true)\0"), None);
}
