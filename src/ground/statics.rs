//! The static side of grounding, for lowerings that keep formulas lifted.

use super::{FluentId, Grounded, Grounder};
use crate::ir::scene::Scene;
use crate::ir::spec::{AttrTest, Quant};
use crate::ir::{ObjId, Task};

/// The static side of grounding, for lowerings that keep formulas lifted (PDDL3 output): the
/// bindings a spec quantifier keeps (its filter decided as grounding decides it) and the truth
/// of attribute tests.
pub struct Statics<'a> {
    c: Grounder<'a>,
}

impl std::fmt::Debug for Statics<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Statics").finish_non_exhaustive()
    }
}

impl<'a> Statics<'a> {
    /// For a task, its scene and its grounding (whose fluents decide what a filter's fluent
    /// atoms mean, exactly as in `ground`).
    pub fn new(task: &'a Task, scene: &'a Scene, g: &Grounded) -> Self {
        let (mut c, _) = Grounder::new(task, scene);
        for (i, f) in g.fluents.iter().enumerate() {
            c.index.insert(f, i as FluentId);
        }
        Statics { c }
    }

    /// The bindings of a quantifier under `env` that its filter keeps.
    pub fn quant<'s>(
        &mut self,
        q: &'s Quant,
        env: &[(&'s str, ObjId)],
    ) -> Vec<Vec<(&'s str, ObjId)>> {
        self.c.quant(q, env)
    }

    /// Whether an attribute test holds under `env`.
    pub fn attr(&self, t: &AttrTest, env: &[(&str, ObjId)]) -> bool {
        self.c.attr(t, env)
    }
}
