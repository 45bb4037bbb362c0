//! A plan resolved against its task: ground steps, each with where it was written.

use super::{ActionId, ObjId};
use crate::diag::Span;

/// One step of a plan, resolved against the task.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub action: ActionId,
    pub args: Vec<ObjId>,
    /// The step as written, `(stack c b)`, lower-cased.
    pub text: String,
    /// The 1-based line in the plan file.
    pub line: usize,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    pub steps: Vec<Step>,
    /// The cost a `; cost = N` comment claims, if any.
    pub claimed_cost: Option<f64>,
}
