//! Back ends: IR out to text other tools read.

pub mod classical;
pub mod pddl;
pub mod pddl3;
pub mod sat;
pub mod smtlib;
#[cfg(feature = "z3")]
pub mod z3;

use crate::ground::{FluentId, Grounded, Prop};
use crate::ir::{Atom, Formula, PredId, Term};

/// A ground formula as a PDDL formula of ground atoms. Fluent ids past the task's own are
/// monitors of a compilation, 0-ary predicates numbered from `monitor0`.
pub(crate) fn ground_formula(p: &Prop, g: &Grounded, monitor0: usize) -> Formula {
    match p {
        Prop::True => Formula::True,
        Prop::False => Formula::Or(Vec::new()),
        Prop::Lit(f, pos) => {
            let atom = Formula::Atom(ground_atom(*f, g, monitor0));
            if *pos {
                atom
            } else {
                Formula::Not(Box::new(atom))
            }
        }
        Prop::And(xs) => Formula::And(xs.iter().map(|x| ground_formula(x, g, monitor0)).collect()),
        Prop::Or(xs) => Formula::Or(xs.iter().map(|x| ground_formula(x, g, monitor0)).collect()),
    }
}

/// The atom of a fluent (or of a monitor, numbered from `monitor0`).
pub(crate) fn ground_atom(f: FluentId, g: &Grounded, monitor0: usize) -> Atom {
    let (f, nf) = (f as usize, g.fluents.len());
    match g.fluents.get(f) {
        Some(a) => Atom {
            pred: a.pred,
            args: a.args.iter().map(|&o| Term::Obj(o)).collect(),
        },
        None => Atom {
            pred: PredId((monitor0 + f - nf) as u32),
            args: Vec::new(),
        },
    }
}
