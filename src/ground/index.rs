//! Look-ups from names and atoms to the ids of a ground task, for callers that hold names
//! (the TAMP loop turning a motion failure into a lemma, tests), and the plan of ground
//! actions as the validator reads it.

use super::{FluentId, Grounded, mark_changed};
use crate::ir::plan::{Plan, Step};
use crate::ir::{ActionId, GroundAtom, ObjId, Task};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

/// A lemma: the action (an index into `Grounded::actions`) may not be taken in a state
/// where all the literals hold and every history condition holds. [`Index::lemma`] builds
/// one from facts, deciding the fixed ones when it is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Lemma {
    pub action: usize,
    pub state: Vec<(FluentId, bool)>,
    /// Conditions on the steps before (monitors): all must hold for the lemma to apply.
    pub since: Vec<Since>,
}

/// A condition on the plan so far: the last action taken among `among` is one of `last`,
/// or, when `or_none`, none of `among` has been taken yet. "Green has not moved since the
/// start" is `among` = the actions that move green, `last` empty, `or_none`; "the robot
/// last entered the kitchen through door 2" is `among` = the moves into the kitchen,
/// `last` = those through door 2. Action indices are into `Grounded::actions`, sorted;
/// `last` is a subset of `among`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Since {
    pub among: Vec<usize>,
    pub last: Vec<usize>,
    pub or_none: bool,
}

impl Since {
    /// "None of these actions has been taken yet."
    pub fn none_of(mut among: Vec<usize>) -> Since {
        among.sort_unstable();
        among.dedup();
        Since {
            among,
            last: Vec::new(),
            or_none: true,
        }
    }

    /// Whether it holds after the plan prefix `actions` (the reading the encoding enforces).
    pub fn holds_after(&self, actions: &[usize]) -> bool {
        match actions.iter().rev().find(|a| self.among.contains(a)) {
            Some(a) => self.last.contains(a),
            None => self.or_none,
        }
    }
}

/// What an atom is in a ground task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fact {
    /// A fluent: its truth changes from state to state.
    Fluent(FluentId),
    /// Its truth never changes: a static atom (true when `:init` has it), or a fluent atom
    /// that no state can reach (false).
    Fixed(bool),
}

/// The ids of a ground task by schema and objects, built once.
#[derive(Debug)]
pub struct Index<'a> {
    task: &'a Task,
    g: &'a Grounded,
    actions: HashMap<(ActionId, &'a [ObjId]), usize>,
    fluents: HashMap<&'a GroundAtom, FluentId>,
    static_pred: Vec<bool>,
    init: HashSet<&'a GroundAtom>,
}

impl<'a> Index<'a> {
    pub fn new(task: &'a Task, g: &'a Grounded) -> Self {
        let mut static_pred = vec![true; task.domain.predicates.len()];
        for a in &task.domain.actions {
            mark_changed(&a.effect, &mut static_pred);
        }
        let actions = g
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let k = task.domain.action(a.schema).params.len();
                ((a.schema, &a.args[..k]), i)
            })
            .collect();
        Index {
            task,
            g,
            actions,
            fluents: g
                .fluents
                .iter()
                .enumerate()
                .map(|(i, f)| (f, i as FluentId))
                .collect(),
            static_pred,
            init: task.problem.init.iter().collect(),
        }
    }

    /// The ground action of a schema with these parameter objects (the first one, for a
    /// schema with `:vars`), if grounding kept it.
    pub fn action(&self, schema: ActionId, args: &[ObjId]) -> Option<usize> {
        self.actions.get(&(schema, args)).copied()
    }

    /// The ground action named `(name args...)`, if the names exist and grounding kept it.
    pub fn action_named(&self, name: &str, args: &[&str]) -> Option<usize> {
        let schema = self.task.domain.find_action(name)?;
        let objs = self.objects(args)?;
        self.action(schema, &objs)
    }

    /// What a ground atom is: a fluent, or fixed true or false.
    pub fn fact(&self, atom: &GroundAtom) -> Fact {
        if self.static_pred[atom.pred.0 as usize] {
            return Fact::Fixed(self.init.contains(atom));
        }
        match self.fluents.get(atom) {
            Some(&f) => Fact::Fluent(f),
            None => Fact::Fixed(false),
        }
    }

    /// The fact `(pred args...)`; `None` when a name is unknown or the arity is wrong.
    pub fn fact_named(&self, pred: &str, args: &[&str]) -> Option<Fact> {
        let p = self.task.domain.find_pred(pred)?;
        if self.task.domain.pred(p).params.len() != args.len() {
            return None;
        }
        let atom = GroundAtom {
            pred: p,
            args: self.objects(args)?,
        };
        Some(self.fact(&atom))
    }

    fn objects(&self, names: &[&str]) -> Option<Vec<ObjId>> {
        names.iter().map(|n| self.task.find_object(n)).collect()
    }

    /// The lemma "never `action` in a state where every literal holds", with the fixed facts
    /// decided now: a fixed literal that holds is dropped, and one that fails makes the
    /// lemma vacuous (`None`: it never applies).
    pub fn lemma(&self, action: usize, literals: &[(Fact, bool)]) -> Option<Lemma> {
        let mut state = Vec::new();
        for &(fact, positive) in literals {
            match fact {
                Fact::Fluent(f) => state.push((f, positive)),
                Fact::Fixed(v) if v == positive => {}
                Fact::Fixed(_) => return None,
            }
        }
        state.sort_unstable();
        state.dedup();
        debug_assert!(action < self.g.actions.len());
        Some(Lemma {
            action,
            state,
            since: Vec::new(),
        })
    }
}

impl Grounded {
    /// Ground actions (indices into `actions`) as the plan the validator reads.
    pub fn plan(&self, task: &Task, actions: &[usize]) -> Plan {
        let steps = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let ga = &self.actions[a];
                let k = task.domain.action(ga.schema).params.len();
                Step {
                    action: ga.schema,
                    args: ga.args[..k].to_vec(),
                    text: ga.name.clone(),
                    line: i + 1,
                    span: crate::diag::Span::new(crate::diag::FileId(0), 0, 0),
                }
            })
            .collect();
        Plan {
            steps,
            claimed_cost: None,
        }
    }
}
