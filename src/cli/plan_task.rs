//! What `compile` and `solve` share: a checked task with its spec and scene, ground.

use super::check::load_checked;
use super::{EXIT_BAD_INPUT, Session, TaskArgs};
use crate::ground::{Grounded, ground};
use crate::ir::Task;
use crate::ir::scene::Scene;
use crate::ir::spec::Spec;

/// A task ready to encode.
#[derive(Debug)]
pub struct Prepared {
    pub task: Task,
    pub spec: Spec,
    pub scene: Scene,
    pub grounded: Grounded,
}

/// Loads, checks and grounds. On a mistake it prints the diagnostics and gives the exit code.
pub fn prepare(s: &mut Session, t: &TaskArgs) -> Result<Prepared, u8> {
    prepare_quiet(s, t).ok_or_else(|| {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    })
}

fn prepare_quiet(s: &mut Session, t: &TaskArgs) -> Option<Prepared> {
    let checked = load_checked(
        s,
        &t.domain,
        Some(&t.problem),
        t.spec.as_deref(),
        t.scene.as_deref(),
    );
    if s.diags.has_errors() {
        return None;
    }
    let task = checked.parsed.into_task()?;
    let spec = checked.spec.unwrap_or(Spec {
        constraints: vec![],
    });
    let grounded = ground(&task, Some(&spec), &checked.scene, &mut s.diags)?;
    Some(Prepared {
        task,
        spec,
        scene: checked.scene,
        grounded,
    })
}

/// The plan made of ground actions (indices into `grounded.actions`), as the validator reads it.
pub fn plan_of(p: &Prepared, actions: &[usize]) -> crate::front::plan::Plan {
    let g = &p.grounded;
    let steps = actions
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            let ga = &g.actions[a];
            let k = p.task.domain.action(ga.schema).params.len();
            crate::front::plan::Step {
                action: ga.schema,
                args: ga.args[..k].to_vec(),
                text: ga.name.clone(),
                line: i + 1,
                span: crate::diag::Span::new(crate::diag::FileId(0), 0, 0),
            }
        })
        .collect();
    crate::front::plan::Plan {
        steps,
        claimed_cost: None,
    }
}
