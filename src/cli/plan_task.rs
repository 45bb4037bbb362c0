//! What `compile` and `solve` share: a checked task with its spec and scene, ground.

use super::Session;
use super::check::load_checked;
use crate::ground::{Grounded, ground};
use crate::ir::Task;
use crate::ir::scene::Scene;
use crate::ir::spec::Spec;
use std::path::Path;

/// A task ready to encode.
#[derive(Debug)]
#[cfg_attr(not(feature = "z3"), allow(dead_code))]
pub struct Prepared {
    pub task: Task,
    pub spec: Spec,
    pub scene: Scene,
    pub grounded: Grounded,
}

/// Loads, checks and grounds; `None` when something went wrong (diagnostics in the session).
pub fn prepare(
    s: &mut Session,
    domain: &Path,
    problem: &Path,
    spec: Option<&Path>,
    scene: Option<&Path>,
) -> Option<Prepared> {
    let checked = load_checked(s, domain, Some(problem), spec, scene);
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
